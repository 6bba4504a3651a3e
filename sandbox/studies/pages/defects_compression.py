"""The compression study's page (:mod:`sandbox.studies.defects_compression`): the defect
counts against R/λc with their fitted exponents against the quadratic and the linear law,
the disclination charge against K, the chains' orientation against ∇K, and the lattices in
3-D (dimples coloured by coordination: 5 red, 7 blue)."""

from __future__ import annotations

import math

import numpy as np

from ..defects_compression import AGE_VERDICT, CHECK_VERDICT, MIN_SEEDS
from . import rerun_in_words

__all__ = ["check_findings", "confirmation_findings", "draw_lattices", "figure", "findings"]

COUNT_WORDS = {
    "n_disclinations": "the total number of defects (disclinations, z ≠ 6)",
    "excess_defects": "the excess charge Σ|6 − z| − |6χ|",
}


def _span(values) -> str:
    low, high = f"{values.min():.0f}", f"{values.max():.0f}"
    return low if low == high else f"{low} … {high}"


def _interval(row) -> str:
    return f"{row['exponent']:.2f} [{row['low']:.2f}, {row['high']:.2f}]"


def findings(result) -> list[str]:
    table = result.table
    sizes = table["R_over_lambda_c"]
    found = [
        f"{len(table)} runs on {table['surface'].nunique()} surfaces, R/λc = "
        f"{sizes.min():.3g} … {sizes.max():.3g}; {int(table['lattice'].sum())} end as a "
        "dimple lattice (the others carry no defect counts and are left out of the fits)."
    ]
    if "lattice_age_efolds" in table and table["lattice_age_efolds"].notna().any():
        age, ramp = table["lattice_age_efolds"], table["ramp_efolds"]
        found.append(
            f"Ramps of {_span(ramp)} e-folds of the final growth rate σ(k_c); the counts are "
            f"those of lattices aged {_span(age)} e-folds at the end (t − t_f, t_f: U first "
            "reaches a quarter of its final value)."
        )
    for row in result.tables["fits"].to_dict("records"):
        verdict = "inside" if row["law_inside"] else "outside"
        found.append(
            f"{COUNT_WORDS.get(row['count'], row['count'])} ∝ (R/λc)^α over {row['surfaces']}: "
            f"α = {_interval(row)} (95 %, {row['points']} runs at {row['sizes']} sizes); "
            f"the {row['law']} law α = {row['law_exponent']:g} lies {verdict} the interval."
        )
    for surface, group in table.groupby("surface", sort=False):
        lattice = group[group["lattice"]]
        if not len(lattice):
            found.append(f"{surface}: no run ends as a lattice ({', '.join(group['pattern'])}).")
            continue
        n, excess = lattice["n_disclinations"], lattice["excess_defects"]
        found.append(
            f"{surface} (R/λc = {group['R_over_lambda_c'].iloc[0]:.3g}, {len(lattice)} of "
            f"{len(group)} runs): {lattice['n_dimples'].mean():.0f} dimples, "
            f"{n.mean():.1f} ± {n.std(ddof=1) if len(n) > 1 else math.nan:.1f} disclinations, "
            f"excess {excess.mean():.1f}, {lattice['n_scars'].mean():.1f} scars, "
            f"{lattice['n_dislocations'].mean():.1f} bound 5–7 pairs (mean ± sample deviation "
            "over seeds)."
        )
    found.extend(_charge_findings(result.tables["charge_K"]))
    for row in result.tables["orientation"].to_dict("records"):
        found.append(
            f"{row['family']}: {row['chains']} chains; angle to ∇K mean {row['mean_angle']:.0f}°, "
            f"median {row['median_angle']:.0f}° ({row['below_30']:.0%} below 30°, "
            f"{row['above_60']:.0%} above 60°; random orientations: 45°, 33 %, 33 %; "
            f"Kolmogorov–Smirnov p = {row['ks_p_uniform']:.2g} against uniform)."
            + ("" if math.isfinite(row["mean_angle"]) else " ∇K = 0: no orientation.")
        )
    if not len(result.tables["orientation"]):
        found.append("No chain of two or more sites has a defined angle to ∇K (∇K = 0 on spheres).")
    return found


def _charge_findings(charge) -> list[str]:
    found = []
    for family, group in charge.groupby("family", sort=True):
        if len(group) == 1:
            row = group.iloc[0]
            found.append(
                f"{family}: net disclination charge {row['net_charge']} in {row['runs']} runs "
                f"(continuum ∫K dA/(π/3) = {row['continuum_charge']:.1f}); "
                f"{row['plus_sites']} five-fold and {row['minus_sites']} seven-fold sites."
            )
            continue
        positive, negative = group[group["KR2_high"] <= 0], group[group["KR2_low"] >= 0]
        parts = []
        for words, part in (("K < 0", positive), ("K > 0", negative)):
            if len(part):
                parts.append(
                    f"where {words}: net charge {int(part['net_charge'].sum())} against the "
                    f"continuum's {part['continuum_charge'].sum():.1f}"
                )
        r = np.corrcoef(group["net_charge"], group["continuum_charge"])[0, 1]
        found.append(
            f"{family}: disclination charge in {len(group)} bins of K·R² ({group['runs'].iloc[0]} "
            f"runs): {'; '.join(parts)}; correlation of the net charge per bin with "
            f"∫_bin K dA/(π/3): {r:.2f}."
        )
    return found


def check_findings(table) -> list[str]:
    kept = int(table[CHECK_VERDICT].sum())
    text = (
        f"Rate check ({rerun_in_words(table)}; ramp rate × "
        f"{table['rate_ratio'].median():.3g}): {kept} of {len(table)} surfaces change their "
        "mean final number of disclinations by less than its spread over seeds (the "
        f"reference's sample deviation, {MIN_SEEDS} seeds or more): "
    )
    parts = []
    for row in table.to_dict("records"):
        seeds = "" if row.get("enough seeds", True) else f", only {row['seeds']} seeds"
        parts.append(
            f"{row['surface']} {row['n_disclinations_mean']:.1f} ± "
            f"{row['n_disclinations_spread']:.1f} → {row['n_disclinations_mean_rerun']:.1f} ± "
            f"{row['n_disclinations_spread_rerun']:.1f} (change "
            f"{row['n_disclinations_change']:+.1f}{seeds})"
        )
    found = [text + "; ".join(parts) + "."]
    if AGE_VERDICT in table:
        aged = [
            f"{row['surface']} {row['n_disclinations_same_age_rerun']:.1f} ± "
            f"{row['n_disclinations_same_age_spread_rerun']:.1f} (change "
            f"{row['n_disclinations_same_age_change']:+.1f})"
            for row in table.to_dict("records")
        ]
        found.append(
            "At the same lattice age (the rerun's count at the frame nearest the reference's "
            f"median age t − t_f at its end, {table['lattice_age_efolds'].median():.0f} "
            "e-folds of σ(k_c), against the reference's final count; the rerun ends at "
            f"{table['lattice_age_efolds_rerun'].median():.0f}): "
            f"{int(table[AGE_VERDICT].sum())} of {len(table)} surfaces within the spread: "
            + "; ".join(aged)
            + "."
        )
    if "n_disclinations_drift" in table:
        drifts = [
            f"{row['surface']} {row['n_disclinations_drift']:+.1f} / "
            f"{row['n_disclinations_drift_rerun']:+.1f}"
            for row in table.to_dict("records")
        ]
        found.append(
            "Still annealing when counted? The mean change of the number of disclinations "
            "over the second half of the hold (reference / rerun): " + "; ".join(drifts) + "."
        )
    return found


def confirmation_findings(table) -> list[str]:
    """The compression study's check reruns at another ramp rate only: the rate check
    above is its verdict; none of its points is rerun on a finer grid or at a tighter
    time step, which the other studies' confirmation asks for."""
    return [
        f"The rate check reruns {len(table)} surfaces at another ramp rate only (not on a "
        "finer grid, not at a tighter time step): it tests the rate, not the resolution."
    ]


def draw_lattices(figure, pictures: dict[str, str], rows: int, row: int) -> None:
    """One 3-D panel per picture (family → run file) in row ``row`` of ``rows``: the last
    frame's dimples coloured by coordination (:func:`sandbox.plotting.plot_defects`)."""
    from ...analysis import open_result
    from ...plotting import plot_defects

    n = max(len(pictures), 1)
    for k, (family, path) in enumerate(sorted(pictures.items())):
        axis = figure.add_subplot(rows, n, row * n + k + 1, projection="3d")
        with open_result(path, frames="last") as ds:
            drawn = plot_defects(axis, ds)
        analysis = drawn["analysis"]
        if analysis.lattice:
            counts = analysis.coordination_counts
            axis.set_title(
                f"{family}: {analysis.n_dimples} dimples, {counts.get(5, 0)} five-fold (red), "
                f"{counts.get(7, 0)} seven-fold (blue)",
                fontsize=8,
            )


def figure(result):
    """Counts against R/λc with the fits, charge against K, chain angles; the lattices."""
    import matplotlib.pyplot as plt

    table = result.table
    pictures = result.data.get("pictures", {})
    rows = 2 if pictures else 1
    figure = plt.figure(figsize=(15, 5.0 * rows))
    markers = {"sphere": "o", "prolate": "^", "oblate": "v", "torus": "s"}
    axis = figure.add_subplot(rows, 3, 1)
    for family, group in table[table["lattice"]].groupby("family"):
        marker = markers.get(family, "x")
        axis.loglog(
            group["R_over_lambda_c"], group["n_disclinations"], marker, label=f"{family}: N"
        )
        axis.loglog(
            group["R_over_lambda_c"],
            group["excess_defects"],
            marker,
            mfc="none",
            label=f"{family}: excess",
        )
    x = np.geomspace(table["R_over_lambda_c"].min(), table["R_over_lambda_c"].max(), 50)
    for row in result.tables["fits"].to_dict("records"):
        if row["surfaces"] != "all surfaces":
            continue
        style = "-" if row["count"] == "n_disclinations" else "--"
        axis.loglog(
            x,
            row["prefactor"] * x ** row["exponent"],
            "k" + style,
            lw=1,
            label=f"{row['count']}: α = {_interval(row)}",
        )
    axis.set_xlabel("R/λc")
    axis.set_ylabel("defects")
    axis.legend(fontsize=6)
    axis.set_title("defect count against size (fits: 95 % intervals)", fontsize=9)

    axis = figure.add_subplot(rows, 3, 2)
    charge = result.tables["charge_K"]
    curved = charge[charge.groupby("family")["family"].transform("count") > 1]
    for family, group in curved.groupby("family"):
        middle = (group["KR2_low"] + group["KR2_high"]) / 2
        axis.plot(middle, group["net_charge"], "o-", label=f"{family}: net charge")
        axis.plot(middle, group["continuum_charge"], "k:", lw=1)
    axis.axhline(0, color="grey", lw=0.5)
    axis.set_xlabel("K·R² (R = sqrt(A/4π))")
    axis.set_ylabel("disclination charge per bin")
    axis.set_title("charge against K (dotted: ∫K dA/(π/3))", fontsize=9)
    if len(curved):
        axis.legend(fontsize=6)

    axis = figure.add_subplot(rows, 3, 3)
    chains = result.tables["chains"]
    for family, group in chains.groupby("family"):
        axis.hist(group["angle"], bins=np.linspace(0, 90, 7), histtype="step", label=family)
    axis.set_xlabel("angle between chain axis and ∇K (degrees)")
    axis.set_ylabel("chains")
    axis.set_title("chain orientation (random: flat)", fontsize=9)
    if len(chains):
        axis.legend(fontsize=6)
    if pictures:
        draw_lattices(figure, pictures, rows, 1)
    figure.subplots_adjust(hspace=0.3, wspace=0.3)
    return figure
