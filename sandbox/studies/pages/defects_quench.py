"""The quench study's page (:mod:`sandbox.studies.defects_quench`): the defect density at
formation and after a fixed relaxation, and the onset delay, against τQ with their fitted
exponents against the mean-field Kibble–Zurek values; the lattices in 3-D."""

from __future__ import annotations

import re

import numpy as np

from ..defects_quench import CHECK_VERDICT
from . import rerun_in_words
from .defects_compression import draw_lattices

__all__ = ["check_findings", "figure", "findings"]

WORDS = {
    "density_formation": "the excess defect density at formation",
    "density_relaxed": "the excess defect density after the relaxation",
    "delay": "the onset delay t_f − t_c",
}


def findings(result) -> list[str]:
    table = result.table
    left = result.notes.get("runs left out")
    left = f" ({left})" if left else ""
    found = [
        f"{len(table)} runs{left}; τQ = {table['tau_Q'].min():.3g} … {table['tau_Q'].max():.3g} "
        f"(a factor {table['tau_Q'].max() / table['tau_Q'].min():.3g}); "
        f"{int(np.isfinite(table['t_formation']).sum())} formed a pattern, "
        f"{int(table['formed_in_ramp'].sum())} of them during the ramp; "
        f"a lattice followed formation after {np.nanmedian(table['lattice_lag']):.3g} τ_h "
        "(median)."
    ]
    for row in result.tables["fits"].to_dict("records"):
        if row.get("reason"):
            why = (
                " (a density needs a lattice: a run whose frames stay 'mixed' has none)"
                if row["quantity"].startswith("density")
                else ""
            )
            found.append(
                f"{row['family']} ({row['runs']}): {WORDS[row['quantity']]} not fitted: "
                f"values at {_got(row['reason'])} τQ, three are needed{why}."
            )
            continue
        verdict = "inside" if row["law_inside"] else "outside"
        found.append(
            f"{row['family']} ({row['runs']}): {WORDS[row['quantity']]} ∝ τQ^α with "
            f"α = {row['exponent']:.2f} [{row['low']:.2f}, {row['high']:.2f}] (95 %, "
            f"{int(row['points'])} runs at {int(row['sizes'])} τQ); the mean-field value "
            f"{row['law_exponent']:+g} lies {verdict} the interval."
        )
    for row in result.tables["summary"].to_dict("records"):
        found.append(
            f"{row['surface']}, τQ = {row['tau_Q']:.3g}: {row['formed_in_ramp']} of "
            f"{row['seeds']} formed during the ramp; delay {row['delay_mean']:.3g} ± "
            f"{row['delay_spread']:.2g}; density at formation {row['density_formation_mean']:.3g} "
            f"± {row['density_formation_spread']:.2g}, relaxed "
            f"{row['density_relaxed_mean']:.3g} ± {row['density_relaxed_spread']:.2g} "
            "excess defects per λc²."
        )
    return found


def _got(reason: str) -> str:
    """How many distinct τQ a refused fit had (from its message)."""
    match = re.search(r"got (\d+)", reason)
    return match.group(1) if match else "fewer"


def check_findings(table) -> list[str]:
    kept = int(table[CHECK_VERDICT].sum())
    parts = [
        f"{r['surface']} τQ = {r['tau_Q']:.3g}: {r['density_formation_mean']:.3g} ± "
        f"{r['density_formation_spread']:.2g} → {r['density_formation_mean_rerun']:.3g}"
        for r in table.to_dict("records")
    ]
    return [
        f"Rerun {rerun_in_words(table)}: {kept} of {len(table)} quench times keep the density "
        "at formation within its spread over seeds: " + "; ".join(parts) + "."
    ]


def figure(result):
    """Density and delay against τQ per surface with the fits; the lattices."""
    import matplotlib.pyplot as plt

    table = result.table
    pictures = result.data.get("pictures", {})
    rows = 2 if pictures else 1
    figure = plt.figure(figsize=(15, 5.0 * rows))
    fits = result.tables["fits"]
    for k, quantity in enumerate(("density_formation", "density_relaxed", "delay")):
        axis = figure.add_subplot(rows, 3, k + 1)
        for family, group in table.groupby("family"):
            used = group[np.isfinite(group["t_formation"])]
            late = used[~used["formed_in_ramp"]]
            line = axis.loglog(used["tau_Q"], used[quantity], "o", label=family)[0]
            if len(late):
                axis.loglog(late["tau_Q"], late[quantity], "x", color=line.get_color())
            chosen = (fits["family"] == family) & (fits["quantity"] == quantity)
            fit = fits[chosen & (fits["runs"] == "all formed")]
            if len(fit) and not fit.iloc[0]["reason"]:
                row = fit.iloc[0]
                x = np.geomspace(used["tau_Q"].min(), used["tau_Q"].max(), 20)
                axis.loglog(
                    x,
                    row["prefactor"] * x ** row["exponent"],
                    "-",
                    color=line.get_color(),
                    lw=1,
                    label=f"α = {row['exponent']:.2f} [{row['low']:.2f}, {row['high']:.2f}]",
                )
                law = row["law_exponent"]
                middle = float(np.sqrt(x[0] * x[-1]))
                scale = row["prefactor"] * middle ** row["exponent"] / middle**law
                axis.loglog(x, scale * x**law, ":", color="k", lw=1)
        axis.set_xlabel("τQ (τ_h per ρκ² of Σe)")
        axis.set_ylabel(WORDS[quantity].replace("the ", ""))
        axis.set_title(WORDS[quantity], fontsize=9)
        axis.legend(fontsize=6)
    figure.suptitle(
        "dotted: mean-field slope; x: formed after the ramp ended; lines: fits (all formed runs)",
        fontsize=9,
    )
    if pictures:
        draw_lattices(figure, pictures, rows, 1)
    figure.subplots_adjust(hspace=0.3, wspace=0.3)
    return figure
