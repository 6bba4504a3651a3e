"""The torus study's page (:mod:`sandbox.studies.torus`): where each region leaves
hexagons against the seed's Fig. S2, and the regional measures against a."""

from __future__ import annotations

from ...patterns.thresholds import EULER_HEXAGONS, HEX_AREA_HEXAGONS, SKEW_HEXAGONS
from ..torus import REGIONS, SEED
from . import rerun_in_words

__all__ = ["check_findings", "crossed_votes", "figure", "findings"]


def findings(result) -> list[str]:
    table, edges = result.table, result.data["edges"]
    a = table["a"].to_numpy()
    findings = []
    for region, words in (("outer", "outer (K > 0)"), ("inner", "inner (K < 0)")):
        classes = table[f"pattern_{region}"].tolist()
        edge = edges[region]
        if edge is None:
            findings.append(
                f"The {words} region is {classes[0]} at the largest a = {a.max():g} and "
                f"does not leave hexagons in between: "
                + ", ".join(f"a = {v:g}: {c}" for v, c in zip(a, classes, strict=True))
                + "."
            )
        else:
            findings.append(
                f"The {words} region leaves hexagons between a = {edge[0]:g} and "
                f"{edge[1]:g} (there: {classes[list(a).index(edge[1])]})."
            )
    if edges["outer"] and edges["inner"]:
        first = (
            "inner"
            if edges["inner"][1] > edges["outer"][1]
            else ("outer" if edges["outer"][1] > edges["inner"][1] else "both at once")
        )
        findings.append(
            f"First to leave hexagons as a decreases: {first} (the seed: inner, between "
            f"a = 0.017 and 0.016; outer between 0.016 and 0.007)."
        )
    seeded = table[table["seed_outer"] != ""]
    if len(seeded):
        same = [
            (row.a, row.pattern_outer == row.seed_outer, row.pattern_inner == row.seed_inner)
            for row in seeded.itertuples()
        ]
        findings.append(
            "At the seed's panels: "
            + "; ".join(
                f"a = {v:g}: outer {'as' if o else 'unlike'} the seed, inner "
                f"{'as' if i else 'unlike'} the seed"
                for v, o, i in same
            )
            + "."
        )
    return findings


def check_findings(table) -> list[str]:
    """The rerun's classes per value of a, the inner region's measures before and after,
    and for a region that changed class the hexagon votes of the classifier that it
    crossed (:func:`crossed_votes`)."""
    findings = [
        f"Rerun {rerun_in_words(table)}: {int(table['same classes'].sum())} of {len(table)} "
        "values of a keep both regional classes: "
        + "; ".join(
            f"a = {r['a']:g}: outer {r['pattern_outer']} → {r['pattern_outer_rerun']}, inner "
            f"{r['pattern_inner']} → {r['pattern_inner_rerun']} ({r['shape']} to t = "
            f"{r['t_reached']:g} → {r['shape_rerun']} to t = {r['t_reached_rerun']:g}; "
            f"inner skewness {r['skewness_inner']:.3f} → {r['skewness_inner_rerun']:.3f}, "
            f"Euler density {r['euler_density_inner']:.3f} → "
            f"{r['euler_density_inner_rerun']:.3f}, relative hex area "
            f"{r['hex_area_relative_inner']:.4f} → {r['hex_area_relative_inner_rerun']:.4f})"
            + (
                f", the seed: outer {r['seed_outer']}, inner {r['seed_inner']}"
                if r["seed_inner"]
                else ""
            )
            for r in table.to_dict("records")
        )
        + "."
    ]
    crossings = [
        f"a = {r['a']:g}, {region}: {', '.join(votes)}"
        for r in table.to_dict("records")
        for region in REGIONS
        if r[f"pattern_{region}"] != r[f"pattern_{region}_rerun"]
        and (votes := crossed_votes(r, region))
    ]
    if crossings:
        findings.append(
            f"Where a class changed, the measures crossed the classifier's hexagon votes "
            f"(|skewness| ≥ {SKEW_HEXAGONS:g}, Euler density ≥ {EULER_HEXAGONS:g}, relative "
            f"hex area ≥ {HEX_AREA_HEXAGONS:g}): " + "; ".join(crossings) + "."
        )
    return findings


def crossed_votes(row, region: str) -> list[str]:
    """The hexagon votes of :mod:`sandbox.patterns.classify` (|skewness|, Euler density,
    relative hex area against :mod:`sandbox.patterns.thresholds`) that the measures of
    ``region`` in a :func:`sandbox.studies.torus.check` row cast differently before and
    after the rerun, each as "<measure> <before> → <after>"."""
    votes = (
        ("|skewness|", "skewness", SKEW_HEXAGONS, abs, ".3f"),
        ("Euler density", "euler_density", EULER_HEXAGONS, float, ".3f"),
        ("relative hex area", "hex_area_relative", HEX_AREA_HEXAGONS, float, ".4f"),
    )
    crossed = []
    for words, name, threshold, value, shown in votes:
        before = value(row[f"{name}_{region}"])
        after = value(row[f"{name}_{region}_rerun"])
        if (before >= threshold) != (after >= threshold):
            crossed.append(f"{words} {before:{shown}} → {after:{shown}}")
    return crossed


def figure(result):
    import matplotlib.pyplot as plt

    from ...plotting import DIMENSIONLESS, labelled, readable_figure

    table = result.table
    figure, axes = plt.subplots(1, 2, figsize=(9.6, 3.8), sharex=True)
    for region, marker in (("outer", "o"), ("inner", "s")):
        axes[0].plot(table["a"], table[f"six_fold_fraction_{region}"], marker, ls="-", label=region)
        axes[1].plot(table["a"], table[f"skewness_{region}"], marker, ls="-", label=region)
    axes[0].set_ylabel(labelled("six-fold fraction of the dimples", DIMENSIONLESS))
    axes[1].set_ylabel(labelled("skewness of u", DIMENSIONLESS))
    for axis in axes:
        axis.set_xlabel(labelled("a", DIMENSIONLESS))
        axis.invert_xaxis()  # decreasing a: increasing excess stress
        for a in SEED:
            axis.axvline(a, color="grey", ls=":", lw=0.8)
        axis.legend(fontsize=8)
    figure.suptitle("torus regions against a (dotted: the seed's Fig. S2 panels)", fontsize=9)
    readable_figure(figure)
    figure.tight_layout()
    return figure
