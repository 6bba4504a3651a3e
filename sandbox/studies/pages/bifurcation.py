"""The page of the study ``bifurcation``: each radius' bifurcation points in words beside
the seed's predictions and the time-stepping studies' edges, and the diagrams (max|u|
against Σe/ρκ² per radius, stable solid, unstable dashed, special points marked, the
time-stepping intervals shaded)."""

from __future__ import annotations

import math

import numpy as np

from ..bifurcation import REFINEMENT_TOL
from .branch import MARKERS, draw_branch

EDGE_WORDS = {
    "hexagon_lower": "the hexagons' lower edge",
    "hexagon_upper": "the hexagons' upper stability limit (b2)",
    "labyrinth_lower": "the stripe-like (ring) state's lower stability limit (b1)",
}
PREDICTED = {
    "hexagon_lower": "Eq. (76) −ρκ²/20",
    "hexagon_upper": "Eq. (76) 4ρκ²",
    "labyrinth_lower": "Eq. (76) ρκ²",
}
TRIAD = {"hexagon_lower": "−9ρκ²/80", "hexagon_upper": "9ρκ²", "labyrinth_lower": "9ρκ²/4"}
VERDICT_WORDS = {
    "agrees": "holds the bifurcation point",
    "transient": (
        "lies beyond it: the pattern outlived its stability limit within a finite stage "
        "(a transient)"
    ),
    "left early": (
        "lies inside the branch's stable range: the time-stepped pattern changed while "
        "this steady state is stable (a different state, a kick or the step's tolerance)"
    ),
}


def _refinement(row) -> str:
    """The sentence on the finer grid's edge (``refinement`` of the study's table)."""
    verdict, finer = row["refinement"], row["refined_on"]
    there, here = row["refined_sigma_e"], row["sigma_e"]
    if verdict == "neither":
        return f" The finer {finer} grid finds none either, over its own range."
    if verdict not in ("agrees", "differs"):
        return ""
    if math.isnan(there):  # the finer grid does not reach it (words only where they exist)
        bound = row["refined_bound"]
        return (
            f" The finer {finer} grid does not reproduce it"
            + (f" ({bound})" if bound else "")
            + ": this grid is too coarse for it."
        )
    if math.isnan(here):
        return f" The finer {finer} grid finds it at Σe = {there:.4g}: this grid is too coarse."
    shift = f"{abs(here - there) / row['rho_kappa2']:.2g} ρκ² away"
    if verdict == "agrees":
        return f" It holds on the finer {finer} grid (Σe = {there:.6g}, {shift})."
    return (
        f" The finer {finer} grid puts it at Σe = {there:.6g}, {shift}, more than the check's "
        f"{REFINEMENT_TOL:g} ρκ²: this grid is too coarse for it."
    )


def _interval(low: float, high: float) -> str:
    return f"{min(low, high):.4g} … {max(low, high):.4g}"


def _found(row) -> str:
    if math.isnan(row["sigma_e"]):
        text = f"not reached ({row['bound']})"
        if np.isfinite(row["end_extrapolated"]):
            text += (
                f"; at its last point the least stable eigenvalue {row['end_eigenvalue']:.3g} "
                f"(×{row['end_multiplicity']}) heads for zero, reached at Σe ≈ "
                f"{row['end_extrapolated']:.4g} ({row['end_extrapolated'] / row['rho_kappa2']:.3g}"
                " ρκ²) on the line through the last two points"
            )
        return text
    kind = {"fold": "a fold", "branch": "a branch point", "hopf": "a Hopf point"}
    return (
        f"{kind.get(row['kind'], 'a special point')} at Σe = {row['sigma_e']:.4g} "
        f"({row['sigma_e_rho_kappa2']:.3g} ρκ²)"
    )


def findings(result) -> list[str]:
    findings = []
    for _, row in result.table.iterrows():
        text = (
            f"R = {row['radius']:g} h (ρκ² = {row['rho_kappa2']:.4g}; {row['grid']}), "
            f"{EDGE_WORDS[row['edge']]}: {_found(row)}; {PREDICTED[row['edge']]} = "
            f"{row['eq76']:.4g}, Eq. (75) {row['eq75']:.4g}, triad {TRIAD[row['edge']]} = "
            f"{row['triad76']:.4g} (Eq. 75: {row['triad75']:.4g})"
        )
        if np.isfinite(row["eq78_measured_Bu"]):
            measured = row["eq78_measured_Bu"]
            text += f", Eq. (78) −4(Bu*)²/45 with the hysteresis study's Bu*: {measured:.4g}"
        text += "."
        if row["beyond_a_zero"]:
            text += (
                f" It lies past Table I's a = 0 (Σe = {row['a_zero']:.4g}), outside the "
                "normal form."
            )
        elif row["edge"] != "hexagon_lower" and np.isfinite(row["a_zero"]):
            text += f" (Table I's a = 0 at Σe = {row['a_zero']:.4g}.)"
        text += _refinement(row)
        findings.append(text)
        for study, low, high, verdict, extra in (
            (
                "hysteresis",
                row["hysteresis_low"],
                row["hysteresis_high"],
                row["hysteresis_verdict"],
                f" ({row['hysteresis_found']} realisations)" if row["hysteresis_found"] else "",
            ),
            (
                "phase diagram",
                row["phase_low"],
                row["phase_high"],
                row["phase_verdict"],
                f" ({row['phase_note']})" if row["phase_note"] else "",
            ),
        ):
            if np.isnan(low) or np.isnan(high):
                if study == "phase diagram" and row["phase_note"]:
                    findings.append(
                        f"  Time stepping (phase diagram): {row['phase_note']} over its range."
                    )
                continue
            sentence = f"  Time stepping ({study}): Σe in {_interval(low, high)}{extra}"
            if verdict:
                against = (
                    " (against the extrapolated zero)"
                    if row["compared_with"] == "extrapolation"
                    else ""
                )
                sentence += f"; it {VERDICT_WORDS[verdict]}{against}."
            else:
                sentence += "; the branch gives no point to compare."
            findings.append(sentence)
    for _, row in result.tables["branches"].iterrows():
        krylov = (
            f" ({row['krylov_per_newton']:.3g} GMRES iterations per step, at most "
            f"{row['krylov_max']})"
            if np.isfinite(row["krylov_per_newton"])
            else ""
        )
        lattice = (
            f", {row['start_dimples']} dimples, strain {100 * row['start_strain']:+.2g} % "
            "against Eq. (71)'s spacing at λc"
            if row["start_dimples"]
            else ""
        )
        findings.append(
            f"Branch R = {row['radius']:g} h ({row['grid']}), {row['pattern']} from Σe = "
            f"{row['start']:.4g}: "
            f"{row['points']} points over Σe {_interval(row['low'], row['high'])}, "
            f"{row['start_unstable_modes']} unstable modes at the start "
            f"({row['start_pattern']}{lattice}), "
            f"stable for Σe in {row['stable_stretches'] or 'none of its points'}, "
            f"{row['newton_per_point']:.2g} Newton steps per point{krylov}, residual ≤ "
            f"{row['largest_residual']:.1e}, "
            + (
                f"{row['seconds']:.0f} s; ended: {row['ended']}."
                if row["ended"]
                else "not finished (the file holds the points found so far)."
            )
        )
    return findings


def figure(result):
    import matplotlib.pyplot as plt

    from ...plotting import labelled, readable_figure

    diagrams = result.data["diagrams"]
    radii = sorted({d["radius"] for d in diagrams})
    figure, axes = plt.subplots(
        1, len(radii), figsize=(4.4 * len(radii), 3.8), squeeze=False, sharey=False
    )
    colours = {"hexagons": "k", "stripes": "tab:purple"}
    for axis, radius in zip(axes[0], radii, strict=True):
        for diagram in (d for d in diagrams if d["radius"] == radius):
            table = diagram["table"].copy()
            table["r"] = table["sigma_e"] / diagram["rho_kappa2"]
            before = len(axis.get_lines())
            draw_branch(axis, table, "r", "amplitude")
            for line in axis.get_lines()[before:]:
                line.set_color(colours[diagram["pattern"]])
            special = diagram["special"]
            for kind, (marker, colour) in MARKERS.items():
                rows = special[special["kind"] == kind]
                if len(rows):
                    at = table.loc[rows["point"].to_numpy()]
                    axis.plot(at["r"], at["amplitude"], marker, color=colour, ms=6, ls="")
        rows = result.table[result.table["radius"] == radius]
        left, right = axis.get_xlim()  # the drawn branches': an open interval ends there
        for _, row in rows.iterrows():
            scale = row["rho_kappa2"]
            for low, high, colour in (
                (row["hysteresis_low"], row["hysteresis_high"], "tab:orange"),
                (row["phase_low"], row["phase_high"], "tab:green"),
            ):
                if not (np.isnan(low) or np.isnan(high)):
                    low = low if np.isfinite(low) else left * scale  # an open end
                    high = high if np.isfinite(high) else right * scale
                    axis.axvspan(low / scale, high / scale, color=colour, alpha=0.2, lw=0)
            axis.axvline(row["eq76"] / scale, color="0.5", ls=":", lw=1)
            axis.axvline(row["triad76"] / scale, color="0.5", ls="-.", lw=1)
            if np.isfinite(row["a_zero"]):
                axis.axvline(row["a_zero"] / scale, color="tab:red", ls="-", lw=0.8)
        shown = [left, right, *(rows["a_zero"] / rows["rho_kappa2"]).dropna()]
        for column in ("hysteresis_low", "hysteresis_high", "phase_low", "phase_high"):
            ends = (rows[column] / rows["rho_kappa2"]).to_numpy(dtype=float)
            shown += list(ends[np.isfinite(ends)])
        margin = 0.05 * (max(shown) - min(shown)) or 0.1
        axis.set_xlim(min(shown) - margin, max(shown) + margin)  # theory lines beyond: words
        axis.set_title(f"R = {radius:g} h")
        axis.set_xlabel("Σe / ρκ²")
        axis.set_ylabel(labelled("max |u|", "h"))
    handles = [
        plt.Line2D([], [], color="k", ls="-", label="hexagons, stable"),
        plt.Line2D([], [], color="k", ls="--", label="unstable"),
        plt.Line2D([], [], color="tab:purple", ls="-", label="rings (stripes)"),
        plt.Line2D([], [], color="0.5", ls=":", label="Eq. (76)"),
        plt.Line2D([], [], color="0.5", ls="-.", label="triad"),
        plt.Line2D([], [], color="tab:red", label="a = 0"),
        plt.Rectangle((0, 0), 1, 1, color="tab:orange", alpha=0.2, label="hysteresis edge"),
        plt.Rectangle((0, 0), 1, 1, color="tab:green", alpha=0.2, label="phase-diagram edge"),
    ]
    figure.legend(handles=handles, loc="lower center", ncol=4, frameon=False)
    figure.suptitle("branches of steady states against the time-stepping edges")
    readable_figure(figure)
    figure.tight_layout(rect=(0, 0.12, 1, 1))
    return figure
