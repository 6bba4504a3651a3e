"""The hexagons study's page (:mod:`sandbox.studies.hexagons`): the classes, the lattice
against Euler's formula and U against the planar hexagon, per radius; the runs that are
not hexagons, with the votes they failed."""

from __future__ import annotations

import numpy as np

from ..hexagons import GROWN
from . import rerun_in_words

__all__ = ["check_findings", "figure", "findings"]


def findings(result) -> list[str]:
    """The findings on the table, the lattices' strain, then on the runs that do not end
    as hexagons."""
    runs = result.tables["runs"]
    return _findings(result.table) + _strain(result.table, runs) + _not_hexagons(runs)


def _strain(table, runs) -> list[str]:
    """The geodesic start's strain per radius (the phase study's hexagons start) and the
    strain of the lattices that formed from random data (their dimple counts)."""
    findings = [
        "The geodesic lattice N = 10m² + 2 nearest Eq. (71)'s spacing (the phase study's "
        "hexagons start) is strained against 2λc/√3 by "
        + ", ".join(
            f"{s:+.1%} (m = {m}) at R = {r:g}"
            for r, m, s in zip(
                table["radius"], table["geodesic_frequency"], table["geodesic_strain"], strict=True
            )
        )
        + "."
    ]
    if "lattice_strain" in runs and len(runs):
        findings.append(
            "The lattices that formed from random data (their dimple count N against "
            "4πR²/((√3/2)(2λc/√3)²)) have strains "
            + ", ".join(
                f"{s:+.1%} (N = {n}, R = {r:g}, seed {k})"
                for r, k, n, s in zip(
                    runs["radius"],
                    runs["seed"],
                    runs["n_dimples"],
                    runs["lattice_strain"],
                    strict=True,
                )
            )
            + "."
        )
    return findings


def _findings(table) -> list[str]:
    n, runs = len(table), int(table["runs"].sum())
    hexagonal = table[table["hexagons"] == table["runs"]]
    twelve = int(
        np.sum(table["defect_charges"].map(lambda s: all(float(v) == 12 for v in s.split())))
    )
    findings = [
        f"{int(table['hexagons'].sum())} of {runs} runs end as hexagons; every run of "
        f"{len(hexagonal)} of {n} radii does.",
        f"Σ(6 − z) = 12 in every run on {twelve} of {n} radii (Euler's formula for a "
        f"triangulated sphere); six-fold fraction {table['six_fold_fraction'].min():.2f} to "
        f"{table['six_fold_fraction'].max():.2f}.",
    ]
    growing = table[~table["grown"]]
    if len(growing):
        findings.append(
            "Still growing at their end (U < "
            f"{GROWN:g} U_H), left out of the amplitudes: R = "
            + ", ".join(
                f"{r:g} h (U/U_H = {q:.2f} at t = {t:g})"
                for r, q, t in zip(
                    growing["radius"],
                    growing["U_over_U_H_averaged"],
                    growing["t_reached"],
                    strict=True,
                )
            )
            + "."
        )
    grown = table[table["grown"]]
    for reduction, words in (("averaged", "the seed's Eq. (78, 79)"), ("triad", "the triad")):
        if not len(grown):
            break
        ratio = grown[f"U_over_U_H_{reduction}"]
        findings.append(
            f"U / U_H of the planar hexagon ({words}) on the grown radii: "
            + ", ".join(f"R = {r:g}: {q:.3f}" for r, q in zip(grown["radius"], ratio, strict=True))
            + "."
        )
    relative = table["wavelength_spectral"] / table["lambda_c"] - 1
    findings.append(
        f"Wavelength of the degree of most power against λc (47b): {relative.min():+.1%} to "
        f"{relative.max():+.1%}."
    )
    return findings


def _not_hexagons(runs) -> list[str]:
    """Per run that does not end as hexagons: its dimples and the votes it failed, and
    whether it is a dimple phase all the same (every spot an isolated dimple, no vote for
    labyrinths: only the lattice's order is below the hexagons' threshold)."""
    odd = runs[runs["pattern"] != "hexagons"]
    if not len(odd):
        return []

    def described(r: dict) -> str:
        text = (
            f"R = {r['radius']:g} h, seed {r['seed']}: {r['pattern']} ({r['n_dimples']} "
            f"dimples, {r['n_defects']} of them not six-fold, relative hexagonal area "
            f"{r['hex_area_relative']:.2f}; {r['reason']})"
        )
        if (
            r["n_dimples"]
            and r["n_isolated"] == r["n_dimples"]
            and r["reason"].endswith("labyrinth evidence: none")
        ):
            text += ": every spot is an isolated dimple, a dimple phase whose lattice is disordered"
        return text

    return ["Not hexagons: " + "; ".join(described(r) for r in odd.to_dict("records")) + "."]


def check_findings(table) -> list[str]:
    same = int(table["same class"].sum())
    factor_t = float(np.median(table["t_reached_rerun"] / table["t_reached"]))
    horizon = f" (t × {factor_t:g})" if factor_t != 1 else ""  # a tolerance rerun: t × 1
    findings = [
        f"Rerun {rerun_in_words(table)}{horizon}: {same} of {len(table)} runs "
        f"keep their class; U moves by {table['U change'].abs().max():.1%} at most, the "
        f"wavelength of the degree of most power by {table['wavelength change'].abs().max():.1%}."
    ]
    changed = table[~table["same class"] | (table["pattern"] != "hexagons")]
    if len(changed):
        findings.append(
            "Not hexagons before or after: "
            + "; ".join(
                f"R = {r['radius']:g} h, seed {r['seed']}: {r['pattern']} on {r['shape']} to "
                f"t = {r['t_reached']:g} ({r['n_defects']} not six-fold) → "
                f"{r['pattern_rerun']} on {r['shape_rerun']} to t = {r['t_reached_rerun']:g} "
                f"({r['n_defects_rerun']} not six-fold)"
                for r in changed.to_dict("records")
            )
            + "."
        )
    return findings


def figure(result):
    import matplotlib.pyplot as plt

    from ...plotting import DIMENSIONLESS, labelled, readable_figure, readable_ticks

    table = result.table
    figure, axes = plt.subplots(1, 2, figsize=(9.6, 3.8))
    axes[0].plot(table["radius"], table["U"], "o", label="sphere: U = max u − min u")
    axes[0].plot(table["radius"], table["U_H_averaged"], "k-", label="planar U_H (78, 79)")
    axes[0].plot(table["radius"], table["U_H_triad"], "k--", label="planar U_H, triad")
    axes[0].set_ylabel(labelled("U = max u − min u", "h"))
    axes[1].set_ylabel(labelled("six-fold fraction of the dimples", DIMENSIONLESS))
    axes[1].plot(table["radius"], table["six_fold_fraction"], "s-", label="six-fold fraction")
    right = axes[1].twinx()
    right.plot(table["radius"], table["defect_charge"], "r^", label="Σ(6 − z)")
    right.axhline(12, color="r", ls=":", lw=0.8)
    right.set_ylabel(labelled("charge Σ(6 − z)", DIMENSIONLESS), color="r")
    for axis in axes:
        axis.set_xlabel(labelled("R", "h"))
        axis.set_xscale("log")
        axis.legend(fontsize=8, loc="lower right")
    readable_figure(figure)
    readable_ticks(right)
    figure.tight_layout()
    return figure
