"""The hysteresis study's page (:mod:`sandbox.studies.hysteresis`): the branch edges of
each continuation against Eqs. (76), (82) and the triad, Bu* and δU_H against (81), (82),
and U(Σe) per radius."""

from __future__ import annotations

import numpy as np

from ..hysteresis import ABSENT, EDGES, NEVER_LEFT, closest, inside
from . import rerun_in_words

__all__ = ["check_findings", "figure", "findings"]


def findings(result) -> list[str]:
    table = result.table
    several = table.groupby("radius")["realisation"].transform("count") > 1
    findings = _spread(result.tables["spread"])
    for row, more in zip(table.itertuples(), several, strict=True):
        r = f"R = {row.radius:g} h (ρκ² = {row.rho_kappa2:.3g})"
        r += f", {row.realisation}" if more else ""
        findings.append(
            f"{r}: {row.steady_stages} of {row.stages} stages ended on the steady-state "
            f"criterion, the others ran for t_max: each edge below is where the state "
            f"changed within that time, not a converged stability limit."
        )
        if row.stages_a_negative:
            findings.append(
                f"{r}: Table I's a vanishes at Σe = {row.sigma_a_zero:.3g} "
                f"({row.sigma_a_zero / row.rho_kappa2:.2f} ρκ²); the {row.stages_a_negative} "
                "stages above it lie where the uniform mode of Eq. (43) grows and the normal "
                "form behind Eqs. (75)–(82) does not hold."
            )
        edges = (
            ("hexagons survive going up to", row.hexagons_up_to, "hexagons_until", "4ρκ²", "9ρκ²"),
            (
                "labyrinths survive coming down to",
                row.labyrinths_down_to,
                "labyrinths_from",
                "ρκ²",
                "9ρκ²/4",
            ),
            (
                "the pattern survives going down to",
                row.pattern_down_to,
                "hexagons_from",
                "−δΣe = −ρκ²/20",
                "−9ρκ²/80",
            ),
        )
        for words, interval, column, seed_name, triad_name in edges:
            seed_value = getattr(row, f"{column}_averaged")
            triad_value = getattr(row, f"{column}_triad")
            values = {
                f"{seed_name} = {seed_value:.3g} (seed, Eq. 76/82)": seed_value,
                f"{triad_name} = {triad_value:.3g} (triad)": triad_value,
            }
            if interval == NEVER_LEFT:
                findings.append(f"{r}: {words} … the end of the continuation's range.")
                continue
            if interval == ABSENT:
                findings.append(f"{r}: {words} … there is no such state on that branch.")
                continue
            within = [name for name, value in values.items() if inside(interval, value)]
            nearest = closest(interval, values)
            verdict = (
                f"the interval contains {' and '.join(within)}"
                if within
                else f"closest to {nearest}"
            )
            findings.append(f"{r}: {words} Σe in {interval}; {verdict}.")
        returns = {
            NEVER_LEFT: "does not return going up again: the surface stays flat to the end",
            ABSENT: "is never flat on the way up again",
        }.get(row.pattern_returns_at, f"returns going up again at Σe in {row.pattern_returns_at}")
        findings.append(f"{r}: the pattern {returns} (linear onset of Table I: Σe = 0).")
        findings.append(
            f"{r}: Bu* from {row.B_u_star_stages} hexagon stages near onset (Eq. 78 "
            f"inverted): {row.B_u_star_measured:.3g}; Eq. (81) {row.B_u_star_averaged:.3g}, "
            f"triad {row.B_u_star_triad:.3g}. U_H at Σe = 0: {row.dU_H_measured:.3g} h; "
            f"δU_H of Eq. (82) {row.dU_H_averaged:.3g} h, triad {row.dU_H_triad:.3g} h. "
            f"Eq. (78) with the measured Bu* puts the hexagons' lower edge at "
            f"−4(Bu*)²/45 = {-4 * row.B_u_star_measured**2 / 45:.3g}."
        )
    return findings


EDGE_WORDS = {
    "hexagons_up_to": "hexagons survive going up to",
    "labyrinths_down_to": "labyrinths survive coming down to",
    "pattern_down_to": "the pattern survives going down to",
    "pattern_returns_at": "the pattern returns going up again at",
    "B_u_star_measured": "Bu* (Eq. 78 inverted)",
    "dU_H_measured": "U_H at Σe = 0",
}


def _spread(spread) -> list[str]:
    """Per radius with several realisations: each edge's spread over them."""
    findings = []
    for radius, group in spread.groupby("radius"):
        n = int(group["realisations"].iloc[0])
        if n < 2:
            continue
        parts = []
        for row in group.to_dict("records"):
            words = EDGE_WORDS.get(row["edge"], row["edge"])
            if row["found"]:
                text = (
                    f"{words} Σe ≈ {row['min']:.4g} / {row['median']:.4g} / {row['max']:.4g} "
                    f"(min / median / max of {row['found']}; ends {row['lowest']:.4g} … "
                    f"{row['highest']:.4g})"
                    if row["edge"] in EDGES
                    else f"{words} {row['min']:.3g} / {row['median']:.3g} / {row['max']:.3g}"
                )
            else:
                text = f"{words}: no edge in the range"
            others = [
                f"{row[key]} {words_}"
                for key, words_ in (("never_left", NEVER_LEFT), ("absent", ABSENT))
                if row[key]
            ]
            parts.append(text + (f" [{', '.join(others)}]" if others else ""))
        findings.append(f"R = {radius:g} h over {n} realisations: " + "; ".join(parts) + ".")
    return findings


def check_findings(table) -> list[str]:
    findings = [
        f"Rerun {rerun_in_words(table)}: {int(table['same edges'].sum())} of {len(table)} "
        "continuations keep every branch edge: "
        + "; ".join(
            f"R = {r['radius']:g}, seed {r['seed']} ({r['shape']}, t_max {r['t_max']:g} → "
            f"{r['shape_rerun']}, "
            f"t_max {r['t_max_rerun']:g}): "
            + ", ".join(
                f"{edge.replace('_', ' ')} {r[edge]}"
                + ("" if r[edge] == r[f"{edge}_rerun"] else f" (rerun: {r[f'{edge}_rerun']})")
                for edge in EDGES
            )
            + f", Bu* {r['B_u_star_measured']:.3g} → {r['B_u_star_measured_rerun']:.3g}"
            for r in table.to_dict("records")
        )
        + "."
    ]
    return findings


def figure(result):
    """U against Σe per radius, every stage by class and branch, with U_H and U_L."""
    import matplotlib.pyplot as plt

    from ...plotting import DIMENSIONLESS, labelled, readable_figure

    stages = result.tables["stages"]
    radii = sorted(stages["radius"].unique())
    figure, axes = plt.subplots(1, len(radii), figsize=(5.2 * len(radii), 4.0), squeeze=False)
    colours = {
        "hexagons": "tab:blue",
        "labyrinths": "tab:red",
        "mixed": "tab:purple",
        "flat": "grey",
    }
    for axis, radius in zip(axes[0], radii, strict=True):
        run = stages[stages["radius"] == radius]
        for _, realisation in run.groupby("realisation"):
            axis.plot(realisation["sigma_e"], realisation["U"], "-", color="lightgrey", lw=0.8)
        for pattern, colour in colours.items():
            chosen = run[run["pattern"] == pattern]
            for branch, marker in (("up", "^"), ("down", "v"), ("start", "o")):
                points = chosen[chosen["branch"] == branch]
                if len(points):
                    axis.plot(
                        points["sigma_e"],
                        points["U"],
                        marker,
                        color=colour,
                        ms=5,
                        label=f"{pattern} ({branch})",
                    )
        run = run[run["realisation"] == run["realisation"].iloc[0]]  # the theory: once
        order = np.argsort(run["sigma_e"].to_numpy())
        s = run["sigma_e"].to_numpy()[order]
        axis.plot(s, run["U_H_averaged"].to_numpy()[order], "k-", lw=1, label="U_H (78, 79)")
        axis.plot(s, run["U_H_triad"].to_numpy()[order], "k--", lw=1, label="U_H triad")
        axis.plot(s, run["U_L"].to_numpy()[order], "k:", lw=1, label="U_L (80)")
        axis.set_title(f"R = {radius:g} h", fontsize=9)
        axis.set_xlabel(labelled("Σe", DIMENSIONLESS))
        axis.set_ylabel(labelled("U = max u − min u", "h"))
        axis.legend(fontsize=6, ncol=2)
    readable_figure(figure)
    figure.tight_layout()
    return figure
