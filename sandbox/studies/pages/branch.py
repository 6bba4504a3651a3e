"""The page of a branch of steady states: its special points and stability in words, and
the bifurcation diagram (max|u| and energy against the parameter; stable solid, unstable
dashed, stability not computed dotted; folds, branch and Hopf points marked)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..branch import compute, open_branch
from .files import replace_file, study_data

MARKERS = {"fold": ("o", "tab:red"), "branch": ("s", "tab:blue"), "hopf": ("^", "tab:green")}
STYLES = {"stable": "-", "unstable": "--", "not computed": ":"}


def _count(row) -> str:
    at_least = "" if row["multiplicity_exact"] else "at least "
    return f"{at_least}{row['multiplicity']}"


def findings(result) -> list[str]:
    table, name = result.table, result.data["parameter"]
    special, intervals = result.tables["special"], result.tables["stability"]
    values = table[name].to_numpy()
    findings = [
        f"{len(table)} steady states from {name} = {values[0]:.6g} to {values[-1]:.6g} "
        f"(range {values.min():.6g} to {values.max():.6g}); max|u| from "
        f"{table['amplitude'].min():.4g} to {table['amplitude'].max():.4g}; largest residual "
        f"‖F‖/‖u‖ {table['residual'].max():.2e}; Newton steps per point "
        f"{int(table['newton_iterations'].median())} (median), "
        f"{int(table['newton_iterations'].max())} (most). Ended: {result.data['ended']}."
    ]
    for _, row in special.iterrows():
        where = f"{name} = {row[name]:.6g} (point {row['point']})"
        critical = complex(row["critical_real"], row["critical_imag"])
        if row["kind"] == "fold":
            findings.append(f"Fold at {where}: the branch turns back in {name}.")
        elif row["kind"] == "branch":
            findings.append(
                f"Branch point at {where}: {_count(row)} real eigenvalue(s) cross zero "
                f"(critical eigenvalue {critical.real:.2e} there)."
            )
        else:
            findings.append(
                f"Hopf point at {where}: {_count(row)} complex pair(s) cross the imaginary "
                f"axis at frequency {abs(critical.imag):.4g}."
            )
    if special.empty:
        findings.append("No fold, branch or Hopf point along the branch.")
    if "theory" in result.tables:
        findings.extend(theory_findings(result.tables["theory"], name, result.data["rho_kappa2"]))
    for _, row in intervals.iterrows():
        span = f"{name} from {row['from']:.6g} to {row['to']:.6g}"
        points = f"points {row['first_point']}–{row['last_point']}"
        if row["stability"] == "stable":
            findings.append(f"Stable for {span} ({points}).")
        elif row["stability"] == "unstable":
            findings.append(
                f"Unstable with {row['unstable_modes']} unstable mode(s) for {span} ({points})."
            )
        else:
            findings.append(f"Stability not computed for {span} ({points}).")
    return findings


EDGE_WORDS = {
    "hexagon_lower": "the hexagons' lower edge (a fold)",
    "hexagon_bistable": "the labyrinths' lower stability limit b1 (a branch point)",
    "bistable_labyrinth": "the hexagons' upper stability limit b2 (a branch point)",
}


def theory_findings(theory, name: str, rho_kappa2: float) -> list[str]:
    """The seed's edges beside the branch's special points, one sentence per edge."""
    findings = []
    for edge, rows in theory.groupby("edge", sort=False):
        by = {row["reduction"]: row for _, row in rows.iterrows()}
        averaged, triad = by["averaged"], by["triad"]
        predictions = (
            f"Eq. (76) {averaged['eq76']:.4g} ({averaged['eq76_rho_kappa2']:.4g} ρκ²), "
            f"Eq. (75) {averaged['eq75']:.4g}; triad {triad['eq76']:.4g} "
            f"({triad['eq76_rho_kappa2']:.4g} ρκ²), triad Eq. (75) {triad['eq75']:.4g}"
        )
        if np.isnan(averaged["branch"]):
            found = f"no {averaged['kind']} point on this branch"
        else:
            found = (
                f"the nearest {averaged['kind']} point at {name} = {averaged['branch']:.4g} "
                f"({averaged['branch_rho_kappa2']:.3g} ρκ²)"
            )
        findings.append(f"{EDGE_WORDS[edge].capitalize()}: {found}; predicted {predictions}.")
    findings.append(f"(ρκ² = {rho_kappa2:.4g}, ρ = 1/c1².)")
    return findings


def figure(result):
    import matplotlib.pyplot as plt

    from ...plotting import DIMENSIONLESS, key_unit, labelled, readable_figure

    table, name = result.table, result.data["parameter"]
    special = result.tables["special"]
    figure, axes = plt.subplots(1, 2, figsize=(9.6, 3.8), sharex=True)
    for axis, column, label in (
        (axes[0], "amplitude", labelled("max |u|", "h")),
        (axes[1], "energy", labelled("energy E(u), Eq. (37)", DIMENSIONLESS)),
    ):
        draw_branch(axis, table, name, column)
        for kind, (marker, colour) in MARKERS.items():
            rows = special[special["kind"] == kind]
            if rows.empty:
                continue
            at = table.loc[rows["point"].to_numpy()]
            axis.plot(at[name], at[column], marker, color=colour, ms=7, ls="", label=kind)
        low, high = table[name].min(), table[name].max()
        margin = 0.25 * (high - low)
        for _, row in result.tables.get("theory", pd.DataFrame()).iterrows():
            # the seed's edges (Eq. 76) near the branch; the page gives them all
            if low - margin <= row["eq76"] <= high + margin:
                averaged = row["reduction"] == "averaged"
                edge = "Eq. (76)" if averaged else "triad (76)"
                shown = axis is axes[0] and edge not in axis.get_legend_handles_labels()[1]
                axis.axvline(
                    row["eq76"],
                    color="0.6",
                    ls=":" if averaged else "-.",
                    lw=1,
                    label=edge if shown else None,
                )
        axis.set_xlabel(labelled(name, key_unit(result.data["key"])))
        axis.set_ylabel(label)
    handles = [
        plt.Line2D([], [], color="k", ls=style, label=stability)
        for stability, style in STYLES.items()
        if (table["stability"] == stability).any()
    ]
    marked, labels = axes[0].get_legend_handles_labels()
    axes[0].legend(handles=handles + marked, labels=[h.get_label() for h in handles] + labels)
    figure.suptitle(f"branch of steady states in {result.data['key']}")
    readable_figure(figure)
    figure.tight_layout()
    return figure


def draw_branch(axis, table, name: str, column: str) -> None:
    """``column`` against ``name`` along the branch in the styles of the stability: each
    piece between two points takes the style of its end that is not a special point
    (a located fold or branch point is marginal: the stability changes there), else of
    its first end (the change lies somewhere after it)."""
    x, y = table[name].to_numpy(), table[column].to_numpy()
    states, special = table["stability"].tolist(), table["special"].tolist()
    if len(table) == 1:
        axis.plot(x, y, "k.", ms=4)
        return
    pieces = [
        states[i + 1] if special[i] and not special[i + 1] else states[i]
        for i in range(len(table) - 1)
    ]
    start = 0
    for i in range(1, len(pieces) + 1):
        if i < len(pieces) and pieces[i] == pieces[start]:
            continue
        axis.plot(x[start : i + 1], y[start : i + 1], color="k", ls=STYLES[pieces[start]])
        start = i


def plot_branch(path: str | Path, output: str | Path | None = None) -> Path:
    """The bifurcation diagram of the branch file ``path`` as a PNG (default: beside it,
    ``.png``); returns its path. The image replaces its file, never writing through a link."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    output = Path(output) if output is not None else path.with_suffix(".png")
    with open_branch(path) as ds:
        drawn = figure(study_data("branch", lambda: compute(ds)))
    replace_file(output, lambda to: drawn.savefig(to, dpi=110, bbox_inches="tight"))
    plt.close(drawn)
    return output
