"""What the phase-diagram sweep costs, and what the steady-state stop and adaptive steps do.

    python benchmarks/phase_budget.py [--sweep experiments/phase_diagram_sphere_sweep.yaml]
        [--shipped out/phase_diagram_sphere_sweep.nc] [--out bench_out/phase_budget]
        [--parts sweeps,adaptive] [--sample-ratio 1.5]

1. ``shipped``: the study's sweep as shipped (every run to its t_end) on 2 pool workers.
   With ``--shipped`` naming its combined file (a finished ``sandbox sweep --workers 2``),
   its wall clock is read from its run records (first start to last finish); otherwise it
   is run here and timed.
2. ``steady``: the same sweep with a steady-state stop (``set: trackers.steady_state:
   {tol: 1e-9, rtol: 1e-4}``: a run ends once it changes by less than 1e-4 of itself per
   τ), on 2 workers, timed here. Reported: the runs it ended early, the share of Σ t_end
   not computed, and the points whose class differs from ``shipped``. A saddle (stripes
   below their stability, hexagons beyond theirs) barely changes before its instability
   has grown out of the noise, so a stop can end it there.
3. ``adaptive``: at one point per radius (the hexagons start at Σe = ``--sample-ratio``
   ρκ², or the nearest ratio), the steps adaptive ETDRK2 (rtol 1e-3) takes to t_end
   (py-pde's solver info) and its wall time (set-up included), against fixed steps of
   dt = 1 (the sweep's first step): their cost per step (50 steps, set-up excluded),
   times t_end/dt.

Prints the tables and writes ``benchmarks/results/phase_budget.csv`` (one row per sweep
variant), ``phase_budget_classes.csv`` (points whose class differs) and
``phase_budget_adaptive.csv``.
"""

from __future__ import annotations

import argparse
import copy
import datetime
import io
import json
import time
from pathlib import Path

import numpy as np
from _results import write_rows

STEADY = {"tol": 1.0e-9, "rtol": 1.0e-4}


def span_of_records(folder: Path) -> float:
    """Seconds from the first run's start to the last run's finish (outcome records)."""
    starts, ends = [], []
    for record in folder.glob("*.json"):
        outcome = json.loads(record.read_text(encoding="utf-8"))
        if "started" in outcome and "finished" in outcome:
            starts.append(datetime.datetime.fromisoformat(outcome["started"]))
            ends.append(datetime.datetime.fromisoformat(outcome["finished"]))
    if not starts:
        raise SystemExit(f"{folder}: no run records with start and finish times")
    return (max(ends) - min(starts)).total_seconds()


def run_sweep(raw: dict, output: Path) -> tuple[float, Path]:
    """Run the sweep mapping ``raw`` into ``output`` on 2 workers; (wall s, combined file)."""
    import sandbox.sweep

    raw = copy.deepcopy(raw)
    raw["output"] = {"path": str(output)}
    started = time.perf_counter()
    sandbox.sweep.run(raw, workers=2, stream=io.StringIO())
    return time.perf_counter() - started, output


def summary(name: str, path: Path, wall: float) -> dict:
    import xarray as xr

    with xr.open_dataset(path) as ds:
        t_end = np.broadcast_to(ds["t_end"].values[:, None], ds["t_reached"].shape)
        reached = ds["t_reached"].values
        return {
            "variant": name,
            "runs": int(reached.size),
            "ok": int(np.sum(ds["status"].values == "ok")),
            "wall_s": round(wall, 1),
            "sum_run_wall_s": round(float(np.nansum(ds["wall_time"].values)), 1),
            "ended_early": int(np.sum(reached < t_end)),
            "tau_not_computed": round(float(1 - np.nansum(reached) / np.sum(t_end)), 3),
        }


def differing_classes(shipped: Path, steady: Path) -> list[dict]:
    import xarray as xr

    rows = []
    with xr.open_dataset(shipped) as a, xr.open_dataset(steady) as b:
        for i in range(a.sizes["sigma_e"]):
            for j in range(a.sizes["kind"]):
                first = str(a["pattern"].values[i, j])
                second = str(b["pattern"].values[i, j])
                if first != second:
                    rows.append(
                        {
                            "radius": float(a["radius"].values[i]),
                            "sigma_e": float(a["sigma_e"].values[i]),
                            "start": str(a["kind"].values[j]),
                            "shipped": first,
                            "t_shipped": float(a["t_reached"].values[i, j]),
                            "steady": second,
                            "t_steady": float(b["t_reached"].values[i, j]),
                        }
                    )
    return rows


def fixed_step_cost(built, name: str, steps: int = 50) -> float:
    """Seconds per fixed step of dt = 1: runs of 10 and 10 + ``steps`` steps, so that
    the set-up of a solve (its φ-functions, the first call) cancels."""
    walls = []
    for n in (10, 10 + steps):
        started = time.perf_counter()
        built.model.solve(built.state.copy(), t_range=float(n), dt=1.0, solver=name, tracker=None)
        walls.append(time.perf_counter() - started)
    return (walls[1] - walls[0]) / steps


def adaptive_sample(sweep_file: str, ratio: float) -> list[dict]:
    """Adaptive steps against fixed dt = 1 at one hexagons-start point per radius."""
    import sandbox.solvers  # noqa: F401  (registers the solvers)
    from sandbox import theory
    from sandbox.plan import make_plan
    from sandbox.sweep.spec import load

    sweep = load(sweep_file)
    chosen: dict[float, tuple[float, object]] = {}
    for point in sweep.points:
        scene = point.scene
        if scene["initial"]["kind"] != "hexagons":
            continue
        radius = float(scene["geometry"]["radius"])
        material = scene["model"]["material"]
        here = material["sigma_e"] / (float(theory.rho(material["c1"])) / radius**2)
        if radius not in chosen or abs(here - ratio) < abs(chosen[radius][0] - ratio):
            chosen[radius] = (here, point)
    rows = []
    for radius, (here, point) in sorted(chosen.items()):
        scene = point.scene
        solver, t_end = scene["solver"], float(scene["time"]["t_end"])
        built = make_plan(scene)
        options = {"rtol": solver["rtol"], "atol": solver["atol"]}
        started = time.perf_counter()
        _, info = built.model.solve(
            built.state.copy(),
            t_range=t_end,
            dt=solver["dt"],
            solver=solver["name"],
            adaptive=True,
            ret_info=True,
            tracker=None,
            **options,
        )
        adaptive_wall = time.perf_counter() - started
        steps = int(info["solver"]["steps"])
        per_step = fixed_step_cost(built, solver["name"])
        rows.append(
            {
                "radius": radius,
                "shape": "x".join(str(n) for n in built.grid.shape),
                "ratio": round(here, 3),
                "t_end": t_end,
                "adaptive_steps": steps,
                "mean_dt": round(t_end / steps, 2),
                "adaptive_wall_s": round(adaptive_wall, 2),
                "fixed_steps": int(t_end),
                "fixed_wall_s_extrapolated": round(per_step * t_end, 1),
                "speedup": round(per_step * t_end / adaptive_wall, 1),
            }
        )
        print(rows[-1], flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sweep", default="experiments/phase_diagram_sphere_sweep.yaml")
    parser.add_argument("--shipped", help="combined file of the shipped sweep, already run")
    parser.add_argument("--out", default="bench_out/phase_budget")
    parser.add_argument(
        "--parts",
        default="sweeps,adaptive",
        help="what to measure: sweeps (shipped and steady), adaptive, or both",
    )
    parser.add_argument("--sample-ratio", type=float, default=1.5)
    args = parser.parse_args()

    from sandbox.config import read_scene_file

    raw = read_scene_file(args.sweep)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    parts = set(args.parts.split(","))
    if "adaptive" in parts:
        write_rows(adaptive_sample(args.sweep, args.sample_ratio), "phase_budget_adaptive.csv")
    if "sweeps" not in parts:
        return
    rows = []
    if args.shipped:
        shipped = Path(args.shipped)
        rows.append(summary("shipped", shipped, span_of_records(shipped.with_suffix(""))))
    else:
        wall, shipped = run_sweep(raw, out / "shipped.nc")
        rows.append(summary("shipped", shipped, wall))
    print(rows[-1], flush=True)
    steady_raw = copy.deepcopy(raw)
    steady_raw["set"] = {**(steady_raw.get("set") or {}), "trackers.steady_state": STEADY}
    wall, steady = run_sweep(steady_raw, out / "steady.nc")
    rows.append(summary("steady", steady, wall))
    print(rows[-1], flush=True)
    differing = differing_classes(shipped, steady)
    rows[-1]["classes_differing"] = len(differing)
    for row in differing:
        print(row)
    write_rows(differing or [{"radius": None}], "phase_budget_classes.csv")
    write_rows(rows, "phase_budget.csv")


if __name__ == "__main__":
    main()
