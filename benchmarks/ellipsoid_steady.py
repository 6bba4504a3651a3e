"""The ellipsoid hexagon study's states polished to steady states by Newton–Krylov
(issue 23, Performance and item 4's tighter tolerance): how long it takes and whether the
defects move.

For each run file (a continuation of experiments/ellipsoid_defects_sweep.yaml) the final
state of a stage (default the first, Σe = 0.3, which the time stepping leaves at
t_max = 16000 with RMS ∂t u / RMS u above the stage's rtol 1e-5) is the guess of
:func:`sandbox.steady.newton.solve` (Eq. (34) at that stage's Σe, phase conditions for the
surface's symmetries, ‖F‖/‖u‖ ≤ ``--tol``). Before and after: the defect analysis
(:func:`sandbox.patterns.defects.analyse_defects`), the study's test of the clusters of
positive charge against K (:func:`sandbox.studies.ellipsoid.null_test`: mean area quantile
of K and its one-sided p), and how far the defect sites moved (each site after to the
nearest site before, in units of the lattice spacing). Timed: the Newton solve (wall and
CPU; the time stepping's wall time is the sweep's, in its outcome records). The 1-minute
load average is recorded (the machine is shared). Prints a table and writes
``benchmarks/results/ellipsoid_steady.csv``.

    python benchmarks/ellipsoid_steady.py RUN.nc [RUN.nc ...] [--stage K] [--tol T]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from _results import write_rows

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # reproducible timings on a shared machine

import numpy as np


def stage_state(path: str, stage: int):
    """(scene, grid, u, Σe, t) of ``stage`` of the continuation in ``path``."""
    from sandbox.analysis import grid_of, open_result, scene_of

    with open_result(path, frames="last") as run:
        scene = scene_of(run)
        grid = grid_of(run)
        u = np.asarray(run["u_stage"].isel(stage=stage).values, dtype=float)
        sigma = float(run["sigma_e"].values[stage])
        t = float(run["t_stage"].values[stage])
    return scene, grid, u, sigma, t


def model_at(scene: dict, sigma: float, grid_state: np.ndarray):
    """The plan of the run's scene without its protocol, at Σe = ``sigma``, with the
    state ``grid_state``."""
    from sandbox.plan import make_plan
    from sandbox.scene import Scene

    config = {key: value for key, value in scene.items() if key != "protocol"}
    config["model"] = {**config["model"], "material": {**config["model"]["material"]}}
    config["model"]["material"]["sigma_e"] = sigma
    config["time"] = {**config.get("time", {}), "t_end": 1.0, "save_every": 1.0}
    plan = make_plan(Scene(config, "<ellipsoid_steady>"))
    plan.state.data[...] = grid_state
    return plan


def defects(u: np.ndarray, grid) -> dict:
    """The counts of the lattice of ``u`` and the study's test of its positive charges."""
    from sandbox.patterns.defects import analyse_defects
    from sandbox.studies import ellipsoid as study

    analysis = analyse_defects(u, grid)
    if not analysis.lattice:
        return {"lattice": False, "analysis": analysis}
    K_cells, area = study._cells(grid)
    _, clusters = study.defect_rows(analysis, K_cells, area)
    test = study.null_test(study.carriers(clusters), K_cells, area)
    return {
        "lattice": True,
        "analysis": analysis,
        "n_disclinations": analysis.n_disclinations,
        "n_scars": analysis.n_scars,
        "mean_K_quantile": test["mean_quantile"],
        "p_high_K": test["p_high_K"],
    }


def moved(before, after) -> tuple[float, float]:
    """(median, largest) distance from each defect site of ``after`` to the nearest of
    ``before``, in units of the median nearest-neighbour distance of the dimples."""
    from scipy.spatial import cKDTree

    sites_before = before.positions[before.sites]
    sites_after = after.positions[after.sites]
    spacing = float(np.median(cKDTree(after.positions).query(after.positions, k=2)[0][:, 1]))
    distance = cKDTree(sites_before).query(sites_after)[0] / spacing
    return float(np.median(distance)), float(np.max(distance))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--stage", type=int, default=0)
    parser.add_argument("--tol", type=float, default=1e-8)
    args = parser.parse_args(argv)
    from sandbox.steady.newton import solve

    rows = []
    for path in args.runs:
        scene, grid, u, sigma, t = stage_state(path, args.stage)
        plan = model_at(scene, sigma, u)
        before = defects(u, grid)
        wall, cpu = time.perf_counter(), time.process_time()
        result = solve(plan.model, plan.state, tol=args.tol)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        after = defects(np.asarray(result.u.data), grid)
        row = {
            "run": os.path.basename(path),
            "unknowns": int(np.prod(grid.shape)),
            "stage": args.stage,
            "sigma_e": sigma,
            "t_stage": t,
            "residual_before": result.residuals[0],
            "residual_after": result.residual,
            "newton_iterations": result.newton_iterations,
            "krylov_iterations": sum(result.krylov_iterations),
            "pseudo_steps": result.pseudo_steps,
            "newton_wall_s": wall,
            "newton_cpu_s": cpu,
            "change_rms": float(np.sqrt(np.mean((np.asarray(result.u.data) - u) ** 2))),
        }
        for label, found in (("before", before), ("after", after)):
            for name in ("n_disclinations", "n_scars", "mean_K_quantile", "p_high_K"):
                row[f"{name}_{label}"] = found.get(name, float("nan"))
        if before["lattice"] and after["lattice"]:
            row["sites_moved_median"], row["sites_moved_max"] = moved(
                before["analysis"], after["analysis"]
            )
        row["load_1min"] = os.getloadavg()[0]
        rows.append(row)
        print(", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                        for k, v in row.items()), flush=True)  # fmt: skip
    loads = ", ".join(f"{load:.2f}" for load in os.getloadavg())
    print(f"load average (1, 5, 15 min) at the end: {loads} on {os.cpu_count()} cores")
    write_rows(rows, "ellipsoid_steady.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
