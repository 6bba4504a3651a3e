"""How fast the Fig. S1 pattern comes to rest: area-RMS of ∂t u against t, over seeds and
initial amplitudes.

    python benchmarks/fig_s1_rate_decay.py [--seeds 1,2,3,4,5,6] [--amplitudes 1e-4,0.01,0.1,1]
                                           [--times 2500,5000,10000,20000,40000]

Eq. (43) with the Fig. S1 coefficients on the sphere R = 80, lmax = 127 (256 × 128), from
random grid values of the given amplitude; adaptive ETDRK2 (rtol 1e-3), one process. At each
time: the area-RMS of ``model.evolution_rate`` (the resolved rate L u + P N(u)), U = max − min
and the pattern class with its six-fold fraction (``sandbox.trackers.classify``). The issue's
target "RMS ∂t u < 2e-6 at t = 10⁴" is a property of the dynamics, not of the solver: this
table shows whether any start reaches it. Writes ``benchmarks/results/fig_s1_rate_decay.csv``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from _results import write_rows

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1,2,3,4,5,6")
    parser.add_argument("--amplitudes", default="1e-4,0.01,0.1,1")
    parser.add_argument("--times", default="2500,5000,10000")
    parser.add_argument("--long-seed", type=int, default=1, help="seed also run to 4e4")
    args = parser.parse_args(argv)

    import numpy as np
    import pde

    import geometries
    import sandbox.solvers  # noqa: F401  (registers the solvers)
    from sandbox.bench import fig_s1_coefficients
    from sandbox.models import SphereWrinklingPDE
    from sandbox.trackers import classify

    grid = geometries.Sphere(80.0).make_grid((256, 128))
    model = SphereWrinklingPDE(**fig_s1_coefficients())
    volumes = grid.cell_volumes
    times = [float(t) for t in args.times.split(",")]
    runs = [
        (int(s), float(a), times) for s in args.seeds.split(",") for a in args.amplitudes.split(",")
    ]
    runs.append((args.long_seed, 0.01, sorted({*times, 20000.0, 40000.0})))
    rows = []
    for seed, amplitude, checkpoints in runs:
        rng = np.random.default_rng(seed)
        state = pde.ScalarField(grid, amplitude * rng.standard_normal(grid.shape))
        t, start = 0.0, time.perf_counter()
        for t_next in checkpoints:
            state = model.solve(
                state,
                t_range=(t, t_next),
                dt=1.0,
                solver="etdrk2",
                adaptive=True,
                rtol=1e-3,
                tracker=None,
            )
            t = t_next
            rate = model.evolution_rate(state).data
            rms = float(np.sqrt(np.sum(volumes * rate**2) / np.sum(volumes)))
            report = classify(state)
            row = {
                "seed": seed,
                "amplitude": amplitude,
                "t": t,
                "rms_rate": rms,
                "U": float(np.ptp(state.data)),
                "pattern": report.pattern,
                "six_fold_fraction": report.six_fold_fraction,
                "wall_s": time.perf_counter() - start,
            }
            rows.append(row)
            print(
                f"seed {seed} amplitude {amplitude:g} t {t:>7g}: RMS ∂t u {rms:.3e}, "
                f"U {row['U']:.4f}, {report.pattern} (six-fold {report.six_fold_fraction:.2f})",
                flush=True,
            )
    at_1e4 = [row["rms_rate"] for row in rows if row["t"] == 10000.0]
    if at_1e4:
        print(
            f"\nRMS ∂t u at t = 1e4 over {len(at_1e4)} starts: "
            f"{min(at_1e4):.2e} … {max(at_1e4):.2e}"
        )
    write_rows(rows, "fig_s1_rate_decay.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
