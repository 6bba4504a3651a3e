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

An edge found this way depends on the realisation: the seed of the random start, the
lattice history it leads to, and, with ``protocol.continuation.kick`` (a small seeded
perturbation at the start of every stage, so that a flat state is not a noise-free
u ~ 1e-59 that no instability can grow from in a stage), the seed of the kicks. Where a
sweep holds several realisations of one radius (experiments/hysteresis_realisations_sweep.yaml:
three seeds), :func:`spread` gives each edge over them as min, median and max of the
intervals' middles, with the lowest and highest end, and how many realisations keep the
state to the end of the range or never have it.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import xarray as xr

from .. import theory
from . import ReportError, Result, paired, provenance, rerun_changes, run_files
from .phase import uniform_onset

__all__ = [
    "ABSENT",
    "CHECK_KEYS",
    "CHECK_VERDICT",
    "EDGES",
    "NEVER_LEFT",
    "branches",
    "check",
    "closest",
    "compute",
    "inside",
    "spread",
]

CHECK_KEYS = ["radius", "seed"]
CHECK_VERDICT = "same edges"
"""What identifies a continuation of :func:`check`'s table (its radius and the seed of its
start), and its column saying that it kept every edge (:func:`sandbox.studies.confirm`)."""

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
        kick = scene["protocol"]["continuation"].get("kick") or {}
        return {
            "scene": scene,
            "seed": int(scene["initial"].get("seed") or 0),
            "kick": kick,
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
        realisation = _realisation(run["seed"], run["kick"])
        for k, (s, u, c, label) in enumerate(zip(sigma, U, classes, labels, strict=True)):
            row = {"radius": radius, "seed": run["seed"], "realisation": realisation}
            row |= {"stage": k, "branch": label, "sigma_e": s, "U": u}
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
            {"radius": radius, "seed": run["seed"], "realisation": realisation}
            | _summary(radius, kappa, c1, sigma, U, classes, run["steady"], labels, theories)
            | {"sigma_a_zero": a_zero, "stages_a_negative": int(np.sum(sigma > a_zero))}
            | {
                "shape": "x".join(str(n) for n in scene["grid"]["shape"]),
                "t_max": float(scene["protocol"]["continuation"].get("t_max") or math.nan),
                "kick_amplitude": float(run["kick"].get("amplitude", 0.0)),
                "kick_seed": run["kick"].get("seed", ""),
                "file": str(files[index]),
            }
        )
    return pd.DataFrame(summary), pd.DataFrame(stages)


def _realisation(seed: int, kick: dict) -> str:
    """A continuation's realisation in words: the seed of its start and of its kicks."""
    if not kick:
        return f"seed {seed}"
    return f"seed {seed}, kicks {kick['amplitude']:g} (seed {kick['seed']})"


EDGES = ("hexagons_up_to", "labyrinths_down_to", "pattern_down_to", "pattern_returns_at")
"""The branch edges of a continuation, as intervals of Σe (``_summary``)."""


def compute(ds: xr.Dataset) -> Result:
    """The hysteresis study's tables from its combined file: one row per radius, and one
    per stage (``tables["stages"]``); its page: :mod:`.pages.hysteresis`."""
    table, stage_table = _tables(ds)
    notes = {**provenance(ds, len(run_files(ds))), "stages": len(stage_table)}
    notes["stages of every run"] = "the .stages.csv beside this page (U against the theory)"
    tables = {"stages": stage_table, "spread": spread(table)}
    return Result("hysteresis", table, notes, tables)


SPREAD_MEASURES = ("B_u_star_measured", "dU_H_measured")
"""The numbers of a continuation whose spread over realisations :func:`spread` gives
beside the edges."""


def _ends(interval: str) -> tuple[float, float] | None:
    """(low, high) of an edge's interval ``"a → b"``; None for NEVER_LEFT or ABSENT."""
    if interval in (NEVER_LEFT, ABSENT) or " → " not in str(interval):
        return None
    low, high = sorted(float(v) for v in str(interval).split(" → "))
    return low, high


def spread(table):
    """Per radius and edge (:data:`EDGES`, then :data:`SPREAD_MEASURES`): the realisations
    (rows of ``table``, one per continuation), how many of them have the edge inside the
    range (``found``), the min, median and max of the intervals' middles, the lowest and
    the highest end of the intervals, and how many keep the state to the end
    (NEVER_LEFT) or never have it (ABSENT). A measure gives min, median and max of its
    finite values."""
    import pandas as pd

    rows = []
    for radius, group in table.groupby("radius", sort=True):
        for edge in (*EDGES, *SPREAD_MEASURES):
            values = group[edge].tolist()
            row: dict = {"radius": radius, "edge": edge, "realisations": len(values)}
            if edge in SPREAD_MEASURES:
                numbers = np.asarray(values, dtype=float)
                middles = numbers[np.isfinite(numbers)]
                lows = highs = middles
                row.update(never_left=0, absent=0)
            else:
                ends = [e for e in (_ends(v) for v in values) if e is not None]
                middles = np.array([(low + high) / 2 for low, high in ends])
                lows = np.array([low for low, _ in ends])
                highs = np.array([high for _, high in ends])
                row.update(
                    never_left=sum(v == NEVER_LEFT for v in values),
                    absent=sum(v == ABSENT for v in values),
                )
            row["found"] = len(middles)
            if len(middles):
                row.update(
                    min=float(np.min(middles)),
                    median=float(np.median(middles)),
                    max=float(np.max(middles)),
                    lowest=float(np.min(lows)),
                    highest=float(np.max(highs)),
                )
            else:
                row.update(min=math.nan, median=math.nan, max=math.nan)
                row.update(lowest=math.nan, highest=math.nan)
            row["intervals"] = "; ".join(str(v) for v in values)
            rows.append(row)
    return pd.DataFrame(rows)


def check(ds: xr.Dataset, reference: xr.Dataset):
    """The continuations of ``ds`` (a rerun: finer grids, longer stages, or a tighter time
    step) against the same radius and seed of the ``reference`` hysteresis sweep: does
    each branch edge fall in the same interval, and what did the rerun change
    (:func:`sandbox.studies.rerun_changes`)? One row per continuation."""
    import pandas as pd

    rows = []
    pairs = paired(_tables(ds)[0], _tables(reference)[0], CHECK_KEYS, "radius and seed")
    for row, old in pairs:
        entry = {"radius": row["radius"], "seed": row["seed"]}
        for name in ("shape", "t_max"):
            entry[name], entry[f"{name}_rerun"] = old[name], row[name]
        for edge in EDGES:
            entry[edge], entry[f"{edge}_rerun"] = old[edge], row[edge]
        entry["B_u_star_measured"] = old["B_u_star_measured"]
        entry["B_u_star_measured_rerun"] = row["B_u_star_measured"]
        entry["same edges"] = all(entry[e] == entry[f"{e}_rerun"] for e in EDGES)
        entry.update(rerun_changes(old["file"], row["file"]))
        rows.append(entry)
    return pd.DataFrame(rows)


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


def inside(interval: str, value: float) -> bool:
    """Whether ``value`` lies in an edge's interval ``"low → high"`` (either order)."""
    low, high = sorted(float(v) for v in interval.split(" → "))
    return low <= value <= high


def closest(interval: str, candidates: dict[str, float]) -> str:
    """The name of the candidate value nearest the middle of an edge's interval."""
    middle = float(np.mean([float(v) for v in interval.split(" → ")]))
    return min(candidates, key=lambda name: abs(candidates[name] - middle))
