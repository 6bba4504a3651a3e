"""What the trust checks of a run cost: the time-error windows and the adaptive step's
bound by the stiffness of N (sandbox.solvers.accuracy, sequence.NONLINEAR_STEP).

    python benchmarks/accuracy_cost.py [--repeats R] [--scenes quickstart,fig_s1]

For each scene (its own solver settings, from experiments/*.yaml, to the scene's t_end
or --t-end) four solver settings run from the same initial state, interleaved R times so
that the machine's load falls on all alike: ``before`` (no time-error windows, no bound:
the solver as it was), ``+windows``, ``+bound`` and ``both`` (the default now). The check
of every accepted step costs no evaluation (it is the next step's first N), so it is in
every row. Reports per setting the best wall time, the steps (accepted, rejected), the
estimated time error and the final amplitude, and the ratios to ``before``; writes
``benchmarks/results/accuracy_cost.csv``.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from _results import write_rows

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
SCENES = {"quickstart": "quickstart.yaml", "fig_s1": "fig_s1_sphere_hexagons.yaml"}
SETTINGS = {
    "before": {"time_error": False, "nonlinear_step": math.inf},
    "+windows": {"time_error": True, "nonlinear_step": math.inf},
    "+bound": {"time_error": False},
    "both": {"time_error": True},
}


def run(scene, built, options: dict, t_end: float) -> dict:
    import numpy as np

    from sandbox.solvers import registered

    solver = scene["solver"]
    kwargs = {k: solver[k] for k in ("rtol", "atol", "dt_max", "max_amplitude", "stabilization")}
    stepper_solver = registered()[solver["name"]](
        built.model, adaptive=solver["adaptive"], **kwargs, **options
    )
    state = built.state.copy()
    begin = time.perf_counter()
    stepper = stepper_solver.make_stepper(state, solver["dt"])
    stepper(state, 0.0, t_end)
    wall = time.perf_counter() - begin
    info = stepper_solver.info
    return {
        "wall_s": wall,
        "steps": info["steps"],
        "rejected": info["rejected"],
        "time_error": info.get("time_error_estimate", math.nan),
        "amplitude": float(np.ptp(state.data)),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--scenes", default=",".join(SCENES))
    parser.add_argument("--t-end", type=float, default=None, help="instead of the scenes'")
    args = parser.parse_args(argv)
    import sandbox.solvers  # noqa: F401  (registers the solvers)
    from sandbox.config import load_scene
    from sandbox.plan import make_plan

    rows = []
    for name in args.scenes.split(","):
        scene = load_scene(str(EXPERIMENTS / SCENES[name]))
        built = make_plan(scene)
        t_end = args.t_end or float(scene["time"]["t_end"])
        run(scene, built, SETTINGS["before"], min(t_end, 50.0))  # compile and warm caches
        best: dict[str, dict] = {}
        for _ in range(args.repeats):
            for label, options in SETTINGS.items():
                result = run(scene, built, options, t_end)
                if label not in best or result["wall_s"] < best[label]["wall_s"]:
                    best[label] = result
        base = best["before"]
        for label, result in best.items():
            row = {"scene": name, "t_end": t_end, "setting": label, **result}
            row["wall_ratio"] = result["wall_s"] / base["wall_s"]
            row["steps_ratio"] = (result["steps"] + result["rejected"]) / (
                base["steps"] + base["rejected"]
            )
            rows.append(row)
            print(
                f"{name:10s} {label:9s} wall {result['wall_s']:7.2f} s ({row['wall_ratio']:.2f}x)"
                f"  steps {result['steps']:5d}+{result['rejected']:<3d}"
                f" ({row['steps_ratio']:.2f}x)  time error {result['time_error']:.2g}"
                f"  amplitude {result['amplitude']:.4f}",
                flush=True,
            )
    write_rows(rows, "accuracy_cost.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
