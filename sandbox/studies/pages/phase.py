"""The phase study's page (:mod:`sandbox.studies.phase`): the classes of the runs against
Eqs. (75), (76) and the triad, region by region and boundary by boundary, and the phase
diagram per start."""

from __future__ import annotations

import math

import numpy as np

from ..phase import CHECK_KEYS, EDGES, GROWN, NULL_MODEL, STARTS, THEORIES, strain_separates
from . import confirmation_findings as confirmed_points
from . import rerun_in_words

__all__ = ["MARKERS", "check_findings", "confirmation_findings", "figure", "findings"]


def findings(result) -> list[str]:
    """The runs, each theory's agreement on the issue's regions, which one the runs
    follow best, the simulated boundaries against the theories', and the runs apart
    (below onset, outside the normal form, not grown, mixed)."""
    table, runs, edges = result.table, result.tables["runs"], result.tables["edges"]
    n = len(runs)
    findings = [
        f"{n} runs at {runs[['radius', 'ratio']].drop_duplicates().shape[0]} (κ, Σe) points "
        f"from {runs['start'].nunique()} starts, R = {runs['radius'].min():g} … "
        f"{runs['radius'].max():g} h; classes: "
        + ", ".join(f"{c} {k}" for c, k in runs["pattern"].value_counts().items())
        + "."
    ]
    asked = table[table["asked by the issue"]]
    scores = {}
    for name in THEORIES:
        agree, points = int(asked[f"{name} agree"].sum()), int(asked[f"{name} points"].sum())
        scores[name] = agree / points if points else math.nan
        parts = ", ".join(
            f"{row['start']} → {row['prediction']}: {row[f'{name} agree']}/{row[f'{name} points']}"
            for row in asked.to_dict("records")
        )
        findings.append(f"{name}: {agree} of {points} agree ({scores[name]:.0%}) — {parts}.")
    best = max(scores, key=lambda k: -1 if math.isnan(scores[k]) else scores[k])
    overall = {
        name: int(table[f"{name} agree"].sum()) / max(1, int(table[f"{name} points"].sum()))
        for name in THEORIES
    }
    findings.append(
        f"The simulations follow {best} best ({scores[best]:.0%} of the issue's regions; "
        + ", ".join(f"{k} {v:.0%}" for k, v in scores.items() if k != best)
        + "). Over every predicted class of the table (stripes below b1, hexagons above "
        "b2 and below the lower edge included): "
        + ", ".join(f"{k} {v:.0%}" for k, v in overall.items())
        + "."
    )
    for start, edge, words in (
        ("hexagons", "bistable_labyrinth", "hexagons started give way to labyrinths"),
        ("stripes", "hexagon_bistable", "stripes started give way to hexagons"),
        ("random", "hexagon_bistable", "random starts give labyrinths instead of hexagons"),
    ):
        mine = edges[(edges["start"] == start) & (edges["edge"] == edge)]
        found = mine.dropna(subset=["low"])
        if not len(found):
            findings.append(f"Nowhere do {words}.")
            continue
        inside = {name: int(np.sum(found[f"{name} off by"] == 0)) for name in THEORIES}
        findings.append(
            f"The {words} between Σe/ρκ² = "
            + ", ".join(f"{r.low:g}–{r.high:g} (R = {r.radius:g})" for r in found.itertuples())
            + "; the boundary lies inside on "
            + ", ".join(f"{name} {k}/{len(found)}" for name, k in inside.items())
            + "; off by at most "
            + ", ".join(f"{name} {found[f'{name} off by'].max():.2g}" for name in THEORIES)
            + " ρκ²."
        )
    findings.extend(_persistence(result.tables["persistence"]))
    findings.extend(_strain(result.tables["strain"]))
    lower = edges[edges["edge"] == "hexagon_lower"]
    if len(lower):
        findings.append(
            "Hexagons below onset: "
            + ", ".join(f"R = {r.radius:g}: {r.note}" for r in lower.itertuples())
            + f" (lower edge: Eq. (76) {lower['Eq. (76)'].iloc[0]:.3g}, triad "
            f"{lower['triad (76)'].iloc[0]:.3g} ρκ²)."
        )
    outside = runs[~runs["normal_form"]]
    if len(outside):
        points = outside[["radius", "ratio"]].drop_duplicates()
        findings.append(
            f"Outside the normal form (a ≤ 0, the uniform mode grows; left out of the "
            f"agreement): {len(points)} points, "
            + "; ".join(
                f"R = {r.radius:g} at Σe = {r.ratio:g} ρκ² ("
                + ", ".join(
                    f"{row.start}: {row.pattern}"
                    for row in outside[
                        (outside.radius == r.radius) & (outside.ratio == r.ratio)
                    ].itertuples()
                )
                + ")"
                for r in points.itertuples()
            )
            + "."
        )
    young = runs[~runs["grown"] & (runs["ratio"] > 0)]
    if len(young):
        findings.append(
            f"Not grown by their end (random starts with U < {GROWN:g} × their start at "
            "Σe > 0; left out where a pattern is predicted): "
            + ", ".join(f"R = {r.radius:g}, Σe = {r.ratio:g} ρκ²" for r in young.itertuples())
            + "."
        )
    mixed = runs[(runs["pattern"] == "mixed") & runs["normal_form"]]
    if len(mixed):
        findings.append(
            f"{len(mixed)} runs inside the normal form end 'mixed' (domains of both, or a "
            "state the classifier cannot name), counted as disagreeing: "
            + ", ".join(
                f"{r.start} at R = {r.radius:g}, Σe = {r.ratio:g} ρκ²" for r in mixed.itertuples()
            )
            + "."
        )
    return findings


def _share(agree: int, points: int) -> str:
    return f"{agree}/{points}" + (f" ({agree / points:.0%})" if points else "")


def _persistence(table) -> list[str]:
    """Each theory where it predicts that the start persists and where it must change,
    beside the null model "the start never changes", and all on the common points."""
    every = table[table["start"] == "all"].set_index("model")
    findings = []
    for name in THEORIES:
        row = every.loc[name]
        findings.append(
            f"{name} where it predicts that the start persists: "
            f"{_share(row['persists agree'], row['persists points'])} agree; where it "
            f"predicts that the start must change: "
            f"{_share(row['must change agree'], row['must change points'])} (the start "
            f"persisted against it on {row['null model agree where it must change']}). The "
            f"null model 'the start never changes' agrees on "
            f"{_share(row['null model agree'], row['points'])} of the same points "
            f"({name}: {_share(row['agree'], row['points'])})."
        )
    common = int(every.loc[NULL_MODEL, "common points"])
    by_start = table[table["start"] != "all"]
    findings.append(
        f"On the {common} points where every theory makes a definite prediction (inside "
        "the normal form, outside each bistable band, grown): "
        + ", ".join(
            f"{name} {_share(every.loc[name, 'common agree'], common)}"
            for name in (*THEORIES, NULL_MODEL)
        )
        + "; per start ("
        + ", ".join(STARTS)
        + "): "
        + "; ".join(
            f"{name} "
            + ", ".join(
                f"{r['common agree']}/{r['common points']}"
                for r in by_start[by_start["model"] == name].to_dict("records")
            )
            for name in (*THEORIES, NULL_MODEL)
        )
        + "."
    )
    return findings


def _strain(table) -> list[str]:
    """The hexagons start's lattice strain per radius against where it gave way."""
    if not len(table):
        return []
    findings = [
        "The hexagons start is the geodesic lattice N = 10m² + 2 nearest Eq. (71)'s "
        "spacing; its strain (area-equivalent spacing against 2λc/√3) and the largest Σe "
        "at which it stayed hexagons: "
        + "; ".join(
            f"R = {r['radius']:g}: m = {r['lattice_frequency']}, N = {r['lattice_dimples']}, "
            f"{r['strain']:+.1%}, "
            + (
                f"hexagons up to {r['hexagons_up_to']:g} ρκ²"
                if math.isfinite(r["hexagons_up_to"])
                else "never hexagons at Σe > 0"
            )
            + (" (a < 0 there)" if r["beyond_a_zero"] else "")
            + (
                f", gave way at {r['edge_low']:g}–{r['edge_high']:g}"
                if math.isfinite(r["edge_low"])
                else (
                    f", lost at {r['first_lost_at']:g}"
                    if math.isfinite(r["first_lost_at"])
                    else ", to the largest Σe run"
                )
            )
            for r in table.to_dict("records")
        )
        + "."
    ]
    split = strain_separates(table)
    gave, kept = split["gave way"], split["kept"]
    untested = table[~table["tested"]]["radius"]
    if len(untested):
        findings.append(
            "Where the runs inside the normal form end below Eq. (76)'s b2 = 4ρκ² (R = "
            + ", ".join(f"{r:g}" for r in untested)
            + " h: Table I's a reaches 0 first) they cannot show the upper edge."
        )
    if len(gave) and len(kept):
        verdict = (
            "a threshold on the signed strain separates them, and one on its size too"
            if split["signed"] and split["size"]
            else "a threshold on the signed strain separates them"
            if split["signed"]
            else (
                "a threshold on the size of the strain separates them"
                if split["size"]
                else "no threshold on the strain or on its size separates them: the strain "
                "does not explain where the upper edge lies"
            )
        )
        chance = split["chance"]
        findings.append(
            "Of the radii whose runs reach beyond b2 inside the normal form, the hexagons "
            "start gave way to labyrinths at R = "
            + ", ".join(
                f"{r:g} ({v:+.1%})" for r, v in zip(split["radii gave way"], gave, strict=True)
            )
            + " and kept hexagons to the end of the normal form at R = "
            + ", ".join(f"{r:g} ({v:+.1%})" for r, v in zip(split["radii kept"], kept, strict=True))
            + f": {verdict}"
            + (
                f" (with {len(gave)} and {len(kept)} radii a random assignment of these "
                f"strains is separated by chance with probability {chance:.2g}: suggestive, "
                "not shown)"
                if split["signed"] or split["size"]
                else ""
            )
            + "."
        )
    return findings


def confirmation_findings(table) -> list[str]:
    """The points confirmed by all three reruns (:func:`sandbox.studies.confirm`), and
    the disagreements with Eq. (76) among them."""
    findings = confirmed_points(table, CHECK_KEYS)
    definite = table[(table["Eq. (76)"] != "either") & (table["pattern"] != table["Eq. (76)"])]
    if not len(definite):
        return findings

    def listed(rows) -> str:
        return "; ".join(
            f"{r['start']} at R = {r['radius']:g}, Σe = {r['ratio']:g} ρκ²: {r['pattern']}, "
            f"Eq. (76) {r['Eq. (76)']}"
            for r in rows.to_dict("records")
        )

    confirmed = definite[definite["confirmed"]]
    findings.append(
        f"Disagreements with Eq. (76) confirmed by all three reruns: {len(confirmed)} of "
        f"{len(definite)}" + (f" ({listed(confirmed)})" if len(confirmed) else "") + "."
    )
    waiting = definite[
        ~definite["confirmed"]
        & definite["kept: finer grid"].eq(True)
        & definite["kept: longer"].eq(True)
        & definite["kept: tighter time step"].isna()
    ]
    if len(waiting):
        findings.append(
            f"Kept on a finer grid and for longer but not yet rerun at a tighter time step "
            f"(not confirmed): {len(waiting)} ({listed(waiting)})."
        )
    return findings


def check_findings(table) -> list[str]:
    same = int(table["same class"].sum())
    factor_t = float(np.median(table["t_reached rerun"] / table["t_reached"]))

    def listed(rows) -> str:
        return "; ".join(
            f"{r['start']} at R = {r['radius']:g}, Σe = {r['ratio']:g} ρκ²: {r['pattern']} on "
            f"{r['shape']}"
            + ("" if r["same class"] else f" → {r['pattern rerun']} on {r['shape rerun']}")
            for r in rows.to_dict("records")
        )

    findings = [
        f"Rerun {rerun_in_words(table)} (t × {factor_t:g}): {same} of {len(table)} points "
        "keep their class."
    ]
    if same < len(table):
        findings.append("Changed on the rerun: " + listed(table[~table["same class"]]) + ".")
    if same:
        findings.append("Kept on the rerun: " + listed(table[table["same class"]]) + ".")
    confirmed = table[
        table["same class"]
        & (table["Eq. (76)"] != "either")
        & (table["pattern"] != table["Eq. (76)"])
    ]
    if len(confirmed):
        triad = int(np.sum(confirmed["pattern"] == confirmed["triad (76)"]))
        findings.append(
            f"Disagreements with Eq. (76) this rerun keeps: {len(confirmed)} ("
            + "; ".join(
                f"{r['start']} at R = {r['radius']:g}, Σe = {r['ratio']:g} ρκ²: {r['pattern']}, "
                f"Eq. (76) {r['Eq. (76)']}"
                for r in confirmed.to_dict("records")
            )
            + f"); the triad's boundaries predict {triad} of them."
        )
    return findings


MARKERS = {
    "hexagons": ("h", "tab:blue"),
    "labyrinths": ("s", "tab:red"),
    "mixed": ("X", "tab:purple"),
    "flat": ("o", "0.6"),
}


def figure(result):
    """Σe/ρκ² against R per start, the classes as markers, the theories' boundaries and
    a = 0 as curves (open circles: random starts not grown by t_end)."""
    import matplotlib.pyplot as plt

    from ...plotting import DIMENSIONLESS, labelled, readable_figure

    runs, data = result.tables["runs"], result.data["curves"]
    radii, curves = data["radius"], data["edges"]
    figure, axes = plt.subplots(1, len(STARTS), figsize=(13, 4.2), sharey=True)
    styles = {
        "Eq. (76)": ("k", "-"),
        "Eq. (75)": ("k", "--"),
        "triad (76)": ("tab:green", "-"),
        "triad (75)": ("tab:green", "--"),
    }
    for axis, start in zip(axes, STARTS, strict=True):
        mine = runs[runs["start"] == start]
        for pattern, (marker, color) in MARKERS.items():
            chosen = mine[mine["pattern"] == pattern]
            faded = chosen[~chosen["grown"]]
            axis.scatter(chosen["radius"], chosen["ratio"], marker=marker, c=color, label=pattern)
            if len(faded):
                axis.scatter(
                    faded["radius"],
                    faded["ratio"],
                    marker="o",
                    facecolors="none",
                    edgecolors="k",
                    s=90,
                )
        for name, (color, style) in styles.items():
            for k, edge in enumerate(EDGES):
                axis.plot(
                    radii,
                    curves[name][edge],
                    color=color,
                    ls=style,
                    lw=0.9,
                    label=name if k == 0 else None,
                )
        axis.plot(
            radii,
            data["uniform_onset"],
            color="tab:orange",
            ls=":",
            lw=1.2,
            label="a = 0 (above: uniform mode grows)",
        )
        axis.set_xscale("log")
        ticks = sorted(set(runs["radius"]))
        axis.set_xticks(ticks, [f"{t:g}" for t in ticks], fontsize=7)
        axis.minorticks_off()
        axis.set_yscale("symlog", linthresh=1.0)
        axis.set_ylim(-0.3, 1.5 * runs["ratio"].max())
        axis.set_xlabel(labelled("R = 1/κ", "h"))
        axis.set_title(f"start: {start}", fontsize=9)
    axes[0].set_ylabel(labelled("Σe / (ρκ²)", DIMENSIONLESS))
    handles, labels = axes[-1].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=5, fontsize=7, frameon=False)
    figure.suptitle(
        "phase diagram on spheres: simulated classes against Eqs. (76), (75) and the triad "
        "(open circles: not grown by t_end)",
        fontsize=9,
    )
    readable_figure(figure)
    figure.tight_layout(rect=(0, 0.1, 1, 1))
    return figure
