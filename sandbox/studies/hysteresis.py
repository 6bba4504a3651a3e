"""Hysteresis on spheres (the seed's Fig. 4): U(Σe) along a quasi-static continuation.

Each run of the sweep is one continuation of Σe (``protocol.continuation``) on a sphere of
radius R (κ = h/R): up through the bistable band, back down through onset, and up again.
Its result file holds per stage the final state's peak-to-peak U = max u − min u
(``amplitude_stage``) and class (``pattern_stage``). The seed's theory (normal form of
Eq. 43 with Table I, ρ = 1/c1²) predicts

- hexagons U_H = 9A_H/2 (79), A_H = (2/15)[Bu* + √((Bu*)² + 45Σe/4)] (78), stable from
  Σe = −δΣe up to 4ρκ², labyrinths U_L = 2√Σe (80) stable above ρκ² (76);
- the shifts δΣe = ρκ²/20 and δU_H = U_H(Σe = 0) = 9κ/(10c1) (82), with Bu* ≈ 3κ/(4c1)
  (81).

With the resonant-triad projection of Eq. (43)'s quadratic terms (NOTES.md, "Found
since"; ``reduction="triad"`` in :mod:`sandbox.theory`) Bu* ≈ 9κ/(8c1) and every
boundary moves by 9/4: −9ρκ²/80, 9ρκ²/4, 9ρκ². The report gives both.

Measured per run, from the stages (each the steady state or the state at ``t_max``):

- the branches (``up``, ``down`` by the sign of the step in Σe) and on them the edges:
  the largest Σe at which hexagons survive going up (against 4ρκ², 9ρκ²), the smallest
  at which labyrinths survive coming down (ρκ², 9ρκ²/4), the smallest at which the
  pattern survives going down through onset (−δΣe), and where it returns going up again;
- U on each branch against U_H and U_L of both reductions, per stage;
- Bu* from the hexagon stages near onset (|Σe| ≤ ρκ²), inverting Eq. (78) for each:
  Bu* = (s² − 45Σe/4)/(2s), s = 5U/3, against (81) and the triad value; and δU_H, U
  interpolated to Σe = 0 along the hexagon branch coming down, against (82).

An edge is given as the interval between the last stage in the old state and the first in
the new one: its width is the continuation's step there.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import xarray as xr

from .. import theory
from . import Report, ReportError, paired, provenance, run_files
from .phase import uniform_onset

__all__ = ["EDGES", "branches", "check", "report"]

REDUCTIONS = ("averaged", "triad")


def branches(sigma: np.ndarray) -> list[str]:
    """``start`` for stage 0, then ``up`` or ``down`` by the sign of the step to each stage
    (a repeated value keeps the branch it is on)."""
    labels = ["start"]
    for previous, current in itertools.pairwise(sigma):
        if current > previous:
            labels.append("up")
        elif current < previous:
            labels.append("down")
        else:
            labels.append(labels[-1] if labels[-1] != "start" else "up")
    return labels


def _segments(labels: list[str]) -> list[tuple[str, list[int]]]:
    """Runs of one direction: [(direction, stage indices)], the start joining the first."""
    segments: list[tuple[str, list[int]]] = []
    for index, label in enumerate(labels):
        direction = "up" if label == "start" else label
        if segments and segments[-1][0] == direction:
            segments[-1][1].append(index)
        else:
            start = [index - 1] if segments else []  # the turning stage begins the new one
            segments.append((direction, [*start, index]))
    return segments


def _edge(sigma, classes, indices, keeps) -> tuple[float, float] | None:
    """(last Σe in a state ``keeps`` accepts, first Σe after it in another) along the
    stages ``indices``; None where the state never starts or never ends there."""
    started = False
    for previous, current in itertools.pairwise(indices):
        started = started or keeps(classes[previous])
        if started and keeps(classes[previous]) and not keeps(classes[current]):
            return float(sigma[previous]), float(sigma[current])
    return None


NEVER_LEFT, ABSENT = "not left in the range", "none on the branch"
"""What an edge reads where the branch keeps its state to the end, or never has it."""


def _interval(edge: tuple[float, float] | None, present: bool = True) -> str:
    if edge is None:
        return NEVER_LEFT if present else ABSENT
    return f"{edge[0]:.4g} → {edge[1]:.4g}"


def _run(path) -> dict:
    from ..analysis import open_result, scene_of

    with open_result(path, frames="last") as run:
        scene = scene_of(run)
        if "stage" not in run.dims or "amplitude_stage" not in run:
            raise ReportError(f"{path}: not a continuation (no stage dimension)")
        names = [c for c in run.coords if run[c].dims == ("stage",) and c != "stage"]
        key = next((c for c in names if run[c].attrs.get("key") == "model.material.sigma_e"), None)
        if key is None:
            raise ReportError(f"{path}: the continuation is not one of model.material.sigma_e")
        finished = np.isfinite(np.asarray(run["t_stage"].values, dtype=float))
        return {
            "scene": scene,
            "sigma": np.asarray(run[key].values, dtype=float)[finished],
            "U": np.asarray(run["amplitude_stage"].values, dtype=float)[finished],
            "pattern": [str(p) for p in np.asarray(run["pattern_stage"].values)[finished]],
            "steady": np.asarray(run["steady_stage"].values)[finished].astype(bool),
        }


def _tables(ds: xr.Dataset):
    """(one row per radius: edges and shifts against the theory, one row per stage)."""
    import pandas as pd

    files = run_files(ds)
    if not files:
        raise ReportError("no run file of the sweep found: nothing to report")
    stages, summary = [], []
    for index in sorted(files):
        run = _run(files[index])
        scene = run["scene"]
        radius = float(scene["geometry"]["radius"])
        material = scene["model"]["material"]
        kappa, c1 = 1 / radius, float(material.get("c1", theory.C1))
        rho_k2 = kappa**2 / c1**2
        sigma, U, classes = run["sigma"], run["U"], run["pattern"]
        labels = branches(sigma)
        theories = {
            reduction: float(theory.b_u_star_leading_order(kappa, c1, reduction=reduction))
            for reduction in REDUCTIONS
        }
        # Table I's a vanishes here: beyond it the uniform mode of Eq. (43) grows
        table1 = {"c1": c1, "eta": float(material["eta"]), "nu": float(material.get("nu", 0.5))}
        a_zero = uniform_onset(kappa, table1) * rho_k2
        for k, (s, u, c, label) in enumerate(zip(sigma, U, classes, labels, strict=True)):
            row = {"radius": radius, "stage": k, "branch": label, "sigma_e": s, "U": u}
            row["sigma_over_rho_kappa2"] = s / rho_k2
            row["a_negative"] = bool(s > a_zero)
            row["pattern"] = c
            row["steady"] = bool(run["steady"][k])
            for reduction, bu in theories.items():
                amplitude = theory.hexagon_amplitude_from_excess_stress(s, bu)
                row[f"U_H_{reduction}"] = float(theory.hexagon_peak_to_peak(amplitude))
            row["U_L"] = float(theory.labyrinth_peak_to_peak(s)) if s >= 0 else math.nan
            stages.append(row)
        summary.append(
            _summary(radius, kappa, c1, sigma, U, classes, run["steady"], labels, theories)
            | {"sigma_a_zero": a_zero, "stages_a_negative": int(np.sum(sigma > a_zero))}
            | {
                "shape": "x".join(str(n) for n in scene["grid"]["shape"]),
                "t_max": float(scene["protocol"]["continuation"].get("t_max") or math.nan),
            }
        )
    return pd.DataFrame(summary), pd.DataFrame(stages)


EDGES = ("hexagons_up_to", "labyrinths_down_to", "pattern_down_to", "pattern_returns_at")
"""The branch edges of a continuation, as intervals of Σe (``_summary``)."""


def report(ds: xr.Dataset) -> Report:
    """The hysteresis study's tables, figure and findings from its combined file."""
    import matplotlib.pyplot as plt

    table, stage_table = _tables(ds)
    notes = {**provenance(ds, len(run_files(ds))), "stages": len(stage_table)}
    notes["stages of every run"] = "the .stages.csv beside this page (U against the theory)"
    figure = _figure(stage_table, plt)
    return Report("hysteresis", table, _findings(table), figure, notes, {"stages": stage_table})


def check(ds: xr.Dataset, reference: xr.Dataset):
    """The radii of ``ds`` (a rerun: finer grids, longer stages) against the same radii of
    the ``reference`` hysteresis sweep: does each branch edge fall in the same interval?"""
    import pandas as pd

    rows = []
    for row, old in paired(_tables(ds)[0], _tables(reference)[0], ["radius"], "radius"):
        entry = {"radius": row["radius"]}
        for name in ("shape", "t_max"):
            entry[name], entry[f"{name}_rerun"] = old[name], row[name]
        for edge in EDGES:
            entry[edge], entry[f"{edge}_rerun"] = old[edge], row[edge]
        entry["B_u_star_measured"] = old["B_u_star_measured"]
        entry["B_u_star_measured_rerun"] = row["B_u_star_measured"]
        entry["same edges"] = all(entry[e] == entry[f"{e}_rerun"] for e in EDGES)
        rows.append(entry)
    table = pd.DataFrame(rows)
    findings = [
        f"Rerun: {int(table['same edges'].sum())} of {len(table)} radii keep every branch "
        "edge: "
        + "; ".join(
            f"R = {r['radius']:g} ({r['shape']}, t_max {r['t_max']:g} → {r['shape_rerun']}, "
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
    return table, findings


def _summary(radius, kappa, c1, sigma, U, classes, steady, labels, theories) -> dict:
    """One row per radius: the measured edges and shifts against both reductions."""
    rho_k2 = kappa**2 / c1**2
    segments = _segments(labels)
    ups = [indices for direction, indices in segments if direction == "up"]
    downs = [indices for direction, indices in segments if direction == "down"]

    def hexagons(c):
        return c == "hexagons"

    def labyrinths(c):
        return c == "labyrinths"

    def patterned(c):
        return c != "flat"

    row: dict = {"radius": radius, "kappa": kappa, "rho_kappa2": rho_k2}
    row["stages"], row["steady_stages"] = len(sigma), int(np.sum(steady))

    def edge(indices: list[int] | None, keeps) -> str:
        """The edge along a branch, or whether the branch keeps or never has the state."""
        if not indices:
            return ABSENT
        present = any(keeps(classes[k]) for k in indices)
        return _interval(_edge(sigma, classes, indices, keeps), present)

    def flat(c):
        return not patterned(c)

    row["hexagons_up_to"] = edge(ups[0] if ups else None, hexagons)
    row["labyrinths_down_to"] = edge(downs[0] if downs else None, labyrinths)
    row["pattern_down_to"] = edge(downs[0] if downs else None, patterned)
    row["pattern_returns_at"] = edge(ups[1] if len(ups) > 1 else None, flat)
    bounds = {r: theory.phase_boundaries(kappa, c1, reduction=r) for r in REDUCTIONS}
    for reduction, values in bounds.items():
        row[f"hexagons_until_{reduction}"] = float(values["bistable_labyrinth"])
        row[f"labyrinths_from_{reduction}"] = float(values["hexagon_bistable"])
        row[f"hexagons_from_{reduction}"] = float(values["hexagon_lower"])
    # Bu* from the hexagon stages near onset, Eq. (78) inverted
    near = [
        k for k, c in enumerate(classes) if hexagons(c) and abs(sigma[k]) <= rho_k2 and U[k] > 0
    ]
    estimates = [_bu_star(sigma[k], U[k]) for k in near]
    row["B_u_star_measured"] = float(np.median(estimates)) if estimates else math.nan
    row["B_u_star_stages"] = len(estimates)
    for reduction, bu in theories.items():
        row[f"B_u_star_{reduction}"] = bu
        row[f"dU_H_{reduction}"] = float(4.5 * (4 / 15) * bu)  # (82): U_H at Σe = 0
    row["dU_H_measured"] = _at_zero(sigma, U, classes, downs[0] if downs else [])
    return row


def _bu_star(sigma_e: float, U: float) -> float:
    """Bu* of Eq. (78) from one hexagon state: U = (3/5)[x + √(x² + 45Σe/4)]."""
    s = 5 * U / 3
    return (s * s - 45 * sigma_e / 4) / (2 * s)


def _at_zero(sigma, U, classes, indices) -> float:
    """U at Σe = 0 by linear interpolation between the hexagon stages on either side of
    it along ``indices`` (NaN where the branch does not cross 0 in hexagons)."""
    for previous, current in itertools.pairwise(indices):
        a, b = sigma[previous], sigma[current]
        if (a >= 0 >= b or a <= 0 <= b) and a != b:
            if classes[previous] == classes[current] == "hexagons":
                return float(U[previous] + (U[current] - U[previous]) * (0 - a) / (b - a))
    return math.nan


def _inside(interval: str, value: float) -> bool:
    low, high = sorted(float(v) for v in interval.split(" → "))
    return low <= value <= high


def _closest(interval: str, candidates: dict[str, float]) -> str:
    middle = float(np.mean([float(v) for v in interval.split(" → ")]))
    return min(candidates, key=lambda name: abs(candidates[name] - middle))


def _findings(table) -> list[str]:
    findings = []
    for row in table.itertuples():
        r = f"R = {row.radius:g} h (ρκ² = {row.rho_kappa2:.3g})"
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
            inside = [name for name, value in values.items() if _inside(interval, value)]
            closest = _closest(interval, values)
            verdict = (
                f"the interval contains {' and '.join(inside)}"
                if inside
                else f"closest to {closest}"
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


def _figure(stages, plt):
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
        axis.plot(run["sigma_e"], run["U"], "-", color="lightgrey", lw=0.8, zorder=0)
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
        order = np.argsort(run["sigma_e"].to_numpy())
        s = run["sigma_e"].to_numpy()[order]
        axis.plot(s, run["U_H_averaged"].to_numpy()[order], "k-", lw=1, label="U_H (78, 79)")
        axis.plot(s, run["U_H_triad"].to_numpy()[order], "k--", lw=1, label="U_H triad")
        axis.plot(s, run["U_L"].to_numpy()[order], "k:", lw=1, label="U_L (80)")
        axis.set_title(f"R = {radius:g} h", fontsize=9)
        axis.set_xlabel("Σe")
        axis.set_ylabel("U = max u − min u  (h)")
        axis.legend(fontsize=6, ncol=2)
    figure.tight_layout()
    return figure
