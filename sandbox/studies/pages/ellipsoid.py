"""The ellipsoid study's page (:mod:`sandbox.studies.ellipsoid`): where the defects sit
against K beside the null model, and where the hexagons give way as Σe goes up."""

from __future__ import annotations

import math

import numpy as np

from ..ellipsoid import (
    CARRIERS,
    CHECK_KEYS,
    CHECK_PARTS,
    NULL_DRAWS,
    REGIONS,
    SIGNIFICANCE,
    give_way,
)
from . import confirmation_findings as point_findings
from . import rerun_in_words

__all__ = ["check_findings", "confirmation_findings", "figure", "findings"]

PART_WORDS = dict(
    zip(
        CHECK_PARTS,
        ("the defects against K (the test's verdict)", "the third that gives way last",
         "the first third to give way and its Σe"),
        strict=True,
    )
)  # fmt: skip
"""Each of :data:`~sandbox.studies.ellipsoid.CHECK_PARTS` as the findings write it."""


def _test_words(test) -> str:
    verdict = (
        "higher K than by chance"
        if test["p_high_K"] < SIGNIFICANCE
        else "no higher K than by chance"
    )
    return (
        f"{test['runs']}: {int(test['n'])} charges, mean K {test['mean_K']:.4g} against the "
        f"area mean {test['mean_K_null']:.4g}, mean area quantile {test['mean_quantile']:.3f} "
        f"(null 0.5 ± {test['null_quantile_sd']:.3f}), p = {test['p_high_K']:.2g} one-sided, "
        f"{test['p_two_sided']:.2g} two-sided, Kolmogorov–Smirnov D = "
        f"{test['ks_statistic']:.3f}, p = {test['ks_p']:.2g}: {verdict}"
    )


def findings(result) -> list[str]:
    table, tables = result.table, result.tables
    findings = []
    lattices = table[table["lattice"]]
    missing = table[~table["lattice"]]
    counts = "; ".join(
        f"seed {r['seed']}: {r['n_dimples']} dimples, {r['n_fivefold']} five-fold and "
        f"{r['n_sevenfold']} seven-fold, {r['n_scars']} scar(s), Σ(6 − z) = "
        f"{r['defect_charge']}, {r['carriers']} positive charges"
        + (" (first stage steady)" if r["steady_first_stage"] else " (first stage at t_max)")
        for r in lattices.to_dict("records")
    )
    if len(lattices):
        findings.append(f"Lattices of the first stage: {counts}.")
    if len(missing):
        findings.append(
            "No lattice (the first stage not classified hexagons), no defects placed: "
            + ", ".join(f"seed {s}" for s in missing["seed"])
            + "."
        )
    tests = tables.get("null")
    if tests is not None and len(tests):
        findings.append(
            f"The {CARRIERS} against as many points placed uniformly by area "
            f"({NULL_DRAWS} draws): "
            + "; ".join(_test_words(t) for t in tests.to_dict("records"))
            + "."
        )
    clusters = tables.get("clusters")
    if clusters is not None and len(clusters):
        positive = clusters[clusters["charge"] > 0]
        weights = positive["charge"].to_numpy()
        thirds = np.minimum((positive["K_quantile"].to_numpy() * 3).astype(int), 2)
        shares = [float(np.sum(weights[thirds == k]) / max(np.sum(weights), 1)) for k in range(3)]
        regions = tables.get("regions")
        screening = (
            "; a continuum screening of the curvature, ∝ ∫K dω: "
            + ", ".join(
                f"{r['region']} {r['curvature_share']:.2f}" for r in regions.to_dict("records")
            )
            if regions is not None and "curvature_share" in regions
            else ""
        )
        findings.append(
            "Share of the positive charge in each third of the area by K, all runs (1/3 "
            f"each by chance{screening}): "
            + ", ".join(f"{r} {s:.2f}" for r, s in zip(REGIONS, shares, strict=True))
            + "."
        )
    regions = tables.get("regions")
    edges = []
    for r in table.to_dict("records"):
        parts = ", ".join(f"{region} {r[f'give_way {region}']}" for region in REGIONS)
        edges.append(f"seed {r['seed']}: {parts}; first: {r['first to give way']}")
    findings.append(
        "Where the hexagons give way going up in Σe (last hexagonal → first other stage): "
        + "; ".join(edges)
        + "."
    )
    order = _order(tables["stages"])
    if order:
        findings.append(
            "Order in which the thirds leave hexagons (the lowest Σe first; a third not "
            "hexagonal at the first stage counts as leaving there; equal Σe joined by '='): "
            + "; ".join(f"seed {seed}: {words}" for seed, words in order.items())
            + "."
        )
    first = table["sigma_e first non-hexagonal"].to_numpy(dtype=float)
    first = first[np.isfinite(first)]
    if len(first):
        findings.append(
            f"Σe where hexagons first give way anywhere: {first.min():g} to {first.max():g} "
            f"over {len(first)} run(s) (median {float(np.median(first)):g})."
        )
    if regions is not None and "bistable_labyrinth_averaged" in regions:
        findings.append(
            "Eq. (75) at each region's κ = sqrt(mean K) (hexagons → bistable, bistable → "
            "labyrinths; averaged / triad): "
            + "; ".join(
                f"{r['region']} κ = 1/{1 / r['kappa_region']:.1f} h: "
                f"{r['hexagon_bistable_averaged']:.3g} / {r['hexagon_bistable_triad']:.3g}, "
                f"{r['bistable_labyrinth_averaged']:.3g} / {r['bistable_labyrinth_triad']:.3g}"
                for r in regions.to_dict("records")
            )
            + "."
        )
    return findings


def _order(stages) -> dict[int, str]:
    """Per seed, the thirds in the order they leave hexagons, e.g. "low K < middle K <
    high K (kept: none)"."""
    order = {}
    for seed, rows in stages.groupby("seed"):
        edges = give_way(rows)
        left = sorted((e[1], r) for r, e in edges.items() if e is not None)
        groups: list[list[str]] = []
        for k, (value, region) in enumerate(left):
            if k and value == left[k - 1][0]:
                groups[-1].append(region)
            else:
                groups.append([region])
        kept = [r for r, e in edges.items() if e is None]
        words = " < ".join(" = ".join(g) for g in groups) or "none leaves"
        order[int(seed)] = words + (f" (kept to the end: {', '.join(kept)})" if kept else "")
    return order


def check_findings(table) -> list[str]:
    """The rerun's conclusions per seed beside the reference's."""
    return [
        f"Rerun {rerun_in_words(table)}: {int(table['same conclusions'].sum())} of "
        f"{len(table)} seeds keep the conclusions: "
        + "; ".join(
            f"seed {r['seed']} ({r['shape']} → {r['shape_rerun']}): disclinations "
            f"{r['n_disclinations']} → {r['n_disclinations_rerun']}, mean K quantile "
            f"{r['mean_K_quantile']:.3f} → {r['mean_K_quantile_rerun']:.3f}, p "
            f"{r['p_high_K']:.2g} → {r['p_high_K_rerun']:.2g}, first to give way "
            f"{r['first to give way']} → {r['first to give way_rerun']} at Σe "
            f"{_value(r['sigma_e first non-hexagonal'])} → "
            f"{_value(r['sigma_e first non-hexagonal_rerun'])}"
            + (
                ""
                if r["give-way compared"]
                else f" (the rerun's stages reach Σe = {r['sigma_e reached_rerun']:g} only: "
                "its give-way not compared)"
            )
            + _last_words(r)
            + _part_words(r)
            for r in table.to_dict("records")
        )
        + "."
    ]


def _last_words(row) -> str:
    """The last third to give way before and after, where the check has it."""
    if "last to give way" not in row:
        return ""
    return (
        f", last to give way {row['last to give way']} → {row['last to give way_rerun']} at "
        f"Σe {_value(row['sigma_e last non-hexagonal'])} → "
        f"{_value(row['sigma_e last non-hexagonal_rerun'])}"
    )


def _part_words(row) -> str:
    """Which of the conclusions the rerun keeps (:data:`CHECK_PARTS`), where the check
    has them: "; kept: ..., changed: ..., not reached: ..."."""
    if not all(part in row for part in CHECK_PARTS):
        return ""
    groups = {"kept": [], "changed": [], "not reached": []}
    for part in CHECK_PARTS:
        value = row[part]
        missing = value is None or (isinstance(value, float) and math.isnan(value))
        key = "not reached" if missing else "kept" if bool(value) else "changed"
        groups[key].append(PART_WORDS[part])
    return "".join(f"; {key}: {', '.join(parts)}" for key, parts in groups.items() if parts)


def confirmation_findings(table) -> list[str]:
    """The standard lines (:func:`sandbox.studies.pages.confirmation_findings`: the seeds
    that keep every conclusion on all three reruns), then each conclusion on its own:
    the seeds where a finer grid, a longer time and a tighter time step all keep it, and
    per aspect where one changed it."""
    findings = point_findings(table, CHECK_KEYS)
    for part in CHECK_PARTS:
        column = f"confirmed: {part}"
        if column not in table:
            continue
        kept = table[table[column].astype(bool)]
        findings.append(
            f"Confirmed, {PART_WORDS[part]}: {len(kept)} of {len(table)} seeds"
            + (f" (seed {', '.join(str(s) for s in kept['seed'])})" if len(kept) else "")
            + "."
        )
    return findings


def _value(x) -> str:
    return "never" if not math.isfinite(float(x)) else f"{float(x):g}"


def figure(result):
    import matplotlib.pyplot as plt

    from ...plotting import DIMENSIONLESS, labelled, readable_figure

    tables, data = result.tables, result.data
    figure, axes = plt.subplots(1, 3, figsize=(13.5, 4.0))
    curvature = data["map"]
    mesh = axes[0].pcolormesh(
        curvature["theta1"], curvature["theta2"], curvature["K"].T, shading="auto", cmap="viridis"
    )
    figure.colorbar(mesh, ax=axes[0], label=labelled("K", "1/h²"))
    sites = tables.get("defects")
    if sites is not None and len(sites):
        for z, colour, label in ((5, "red", "z = 5"), (7, "white", "z = 7")):
            chosen = sites[sites["z"] == z]
            axes[0].scatter(
                chosen["theta1"],
                chosen["theta2"],
                s=14,
                c=colour,
                edgecolors="k",
                lw=0.4,
                label=label,
            )
        axes[0].legend(fontsize=7, loc="upper right")
    axes[0].set_xlabel(labelled("θ1", "rad"))
    axes[0].set_ylabel(labelled("θ2", "rad"))
    axes[0].invert_yaxis()
    axes[0].set_title("defects of the first stage (all seeds)", fontsize=9)
    null = np.asarray(data["null_K"])
    bins = np.linspace(null.min(), null.max(), 25)
    axes[1].hist(null, bins=bins, density=True, alpha=0.5, label="uniform by area")
    clusters = tables.get("clusters")
    if clusters is not None and len(clusters):
        positive = clusters[clusters["charge"] > 0]
        K = np.repeat(positive["K"].to_numpy(), positive["charge"].to_numpy().astype(int))
        axes[1].hist(K, bins=bins, density=True, histtype="step", lw=2, label="positive charges")
    axes[1].set_xlabel(labelled("K", "1/h²"))
    axes[1].set_ylabel("density")
    axes[1].legend(fontsize=8)
    stages = tables["stages"]
    styles = ("-", "--", ":", "-.")
    for colour, marker, region in zip(("C0", "C1", "C2"), "os^", REGIONS, strict=True):
        for k, (_, rows) in enumerate(stages[stages["region"] == region].groupby("seed")):
            rows = rows.sort_values("sigma_e")
            hexagonal = rows["pattern"] == "hexagons"
            style = {"color": colour, "marker": marker}
            axes[2].plot(
                rows["sigma_e"], rows["six_fold_fraction"], mfc="none",
                ls=styles[k % len(styles)], label=region if k == 0 else None, **style,
            )  # fmt: skip
            axes[2].plot(
                rows["sigma_e"][hexagonal], rows["six_fold_fraction"][hexagonal], ls="none",
                **style,
            )  # fmt: skip
    axes[2].set_xlabel(labelled("Σe", DIMENSIONLESS))
    axes[2].set_ylabel(labelled("six-fold fraction of the dimples", DIMENSIONLESS))
    axes[2].set_title("filled: classified hexagons; a line style per seed", fontsize=9)
    axes[2].legend(fontsize=8)
    readable_figure(figure)
    figure.tight_layout()
    return figure
