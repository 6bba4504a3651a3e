"""Fig. S1 from random data to t = 10⁴: adaptive ETDRK2 against ETD1 at dt = 2.

    python benchmarks/fig_s1_to_1e4.py [--rtols 1e-3,1e-4] [--t-end 10000]

Eq. (43) with the Fig. S1 coefficients on the sphere R = 80, lmax = 127 (256 × 128), from
random data of amplitude 0.01 (seed 1). Each run is a fresh Python process (this file with
``--worker``), so its wall time includes interpreter start-up, imports and set-up; the
worker reports the final area-RMS of ∂t u (``model.evolution_rate(state)`` weighted by
``grid.cell_volumes``), U = max u − min u and the energy, and saves its final state, which
the parent compares between runs. The table also gives the RMS of the projection of ∂t u
on the harmonics l ≤ lmax and the area-weighted relative difference of the final states to
the ETD1 baseline and to the tightest adaptive run. Prints a table and writes
``benchmarks/results/fig_s1_to_1e4.csv``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _results import write_rows


def worker(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    import numpy as np
    import pde

    import geometries
    import sandbox.solvers  # noqa: F401  (registers the solvers)
    from sandbox.bench import fig_s1_coefficients
    from sandbox.models import SphereWrinklingPDE
    from sandbox.solvers.linear import laplacian_basis

    imported = time.perf_counter()
    grid = geometries.Sphere(80.0).make_grid((256, 128))
    model = SphereWrinklingPDE(**fig_s1_coefficients())
    rng = np.random.default_rng(1)
    state = pde.ScalarField(grid, 0.01 * rng.standard_normal(grid.shape))
    if args.worker == "etdrk2-adaptive":
        kwargs = {"solver": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": args.rtol}
    else:
        kwargs = {"solver": args.worker, "dt": args.dt}
    solve_start = time.perf_counter()
    state, info = model.solve(state, t_range=args.t_end, tracker=None, ret_info=True, **kwargs)
    solved = time.perf_counter()
    rate = model.evolution_rate(state).data
    volumes = grid.cell_volumes
    rms = float(np.sqrt(np.sum(volumes * rate**2) / np.sum(volumes)))
    # the part of ∂t u the spectral solvers evolve: its projection on the Y_lm, l ≤ lmax
    # (N(u) has degrees up to 3 lmax; on the F1 grid the rest is not cancelled by L u)
    basis = laplacian_basis(grid)
    projected = basis.backward(basis.forward(rate))
    rms_projected = float(np.sqrt(np.sum(volumes * projected**2) / np.sum(volumes)))
    np.save(args.save, state.data)
    solver_info = info["solver"]
    print(
        json.dumps(
            {
                "import_s": imported - start,
                "solve_s": solved - solve_start,
                "steps": int(solver_info["steps"]),
                "rejected": int(solver_info.get("rejected", 0)),
                "t_final": float(info["controller"]["t_final"]),
                "rms_rate": rms,
                "rms_rate_projected": rms_projected,
                "U": float(np.ptp(state.data)),
                "energy": float(model.energy(state)),
            }
        )
    )
    return 0


def run(label: str, extra: list[str], t_end: float, folder: Path) -> dict:
    save = folder / f"{label}.npy"
    command = [sys.executable, __file__, "--t-end", str(t_end), "--save", str(save), *extra]
    env = dict(os.environ, OPENBLAS_NUM_THREADS=os.environ.get("OPENBLAS_NUM_THREADS", "1"))
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=False, env=env)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        tail = done.stderr.strip().splitlines()[-1:] or ["?"]
        return {"run": label, "wall_s": wall, "notes": f"failed: {tail[0][:200]}"}
    result = json.loads(done.stdout.strip().splitlines()[-1])
    return {"run": label, "wall_s": wall, **result, "state": save, "notes": ""}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--save", help=argparse.SUPPRESS)
    parser.add_argument("--rtol", type=float, default=1e-3, help=argparse.SUPPRESS)
    parser.add_argument("--dt", type=float, default=2.0, help=argparse.SUPPRESS)
    parser.add_argument("--t-end", type=float, default=1e4)
    parser.add_argument("--rtols", default="1e-3,1e-4,1e-5", help="tolerances of adaptive etdrk2")
    parser.add_argument("--baseline-dt", type=float, default=2.0, help="dt of the etd1 baseline")
    args = parser.parse_args(argv)
    if args.worker:
        return worker(args)

    import numpy as np

    runs = [
        (f"etdrk2-adaptive rtol={r}", ["--worker", "etdrk2-adaptive", "--rtol", r])
        for r in args.rtols.split(",")
    ]
    runs.append(
        (f"etd1 dt={args.baseline_dt:g}", ["--worker", "etd1", "--dt", str(args.baseline_dt)])
    )
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in runs:
            row = run(label.replace(" ", "_"), extra, args.t_end, Path(tmp))
            row["run"] = label
            rows.append(row)
            print(f"  {label}: {row.get('wall_s', float('nan')):.1f} s {row['notes']}", flush=True)
        import geometries

        volumes = geometries.Sphere(80.0).make_grid((256, 128)).cell_volumes
        states = {row["run"]: np.load(row["state"]) for row in rows if row.get("state")}

        def difference(u, v):
            return float(np.sqrt(np.sum(volumes * (u - v) ** 2) / np.sum(volumes * v**2)))

        baseline = runs[-1][0]
        tightest = next((label for label, _ in reversed(runs[:-1]) if label in states), None)
        for row in rows:
            u = states.get(row["run"])
            if u is None:
                continue
            if baseline in states:
                row["rel_diff_to_etd1"] = difference(u, states[baseline])
            if tightest is not None:
                row["rel_diff_to_tightest"] = difference(u, states[tightest])
    for row in rows:
        row.pop("state", None)
    print(f"\nFig. S1 (sphere R = 80, 256x128) from random data to t = {args.t_end:g}")
    print(
        f"{'run':28s} {'wall s':>7s} {'solve s':>8s} {'steps':>6s} {'rejected':>8s} "
        f"{'RMS dtu':>10s} {'RMS P dtu':>10s} {'U':>7s} {'energy':>11s} "
        f"{'diff etd1':>10s} {'diff tightest':>13s}"
    )
    for row in rows:
        if row["notes"]:
            print(f"{row['run']:28s} {row['wall_s']:7.1f}  {row['notes']}")
            continue
        print(
            f"{row['run']:28s} {row['wall_s']:7.1f} {row['solve_s']:8.1f} {row['steps']:6d} "
            f"{row['rejected']:8d} {row['rms_rate']:10.3e} {row['rms_rate_projected']:10.3e} "
            f"{row['U']:7.4f} {row['energy']:11.5g} "
            f"{row.get('rel_diff_to_etd1', float('nan')):10.3e} "
            f"{row.get('rel_diff_to_tightest', float('nan')):13.3e}"
        )
    print(
        "RMS dtu: area-RMS of model.evolution_rate(state); RMS P dtu: of its projection on "
        "the spherical harmonics l <= 127 (what the spectral solvers evolve)"
    )
    write_rows(rows, "fig_s1_to_1e4.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
