"""Strong scaling of one run: the per-step cost of ETD1 at 1 … T threads, in one process.

    python benchmarks/scaling.py [--threads 1,2] [--steps N] [--repeats R] [--scenes ...]

For each scene one grid, model and ``etd1`` stepper (made at one thread, 20 steps from
band-limited random data of RMS 0.5: past the first steps, where max|u| moves), then
rounds that step N more under each thread count in turn
(:func:`geometries.operators.threads.using`: ducc0, the FFTs, numba and the BLAS); the
cost per step is the best round. Scenes: the Fig. S1 sphere (Eq. 43) at lmax 127 and 255
on both grids, the Fig. S2 torus (Eq. 34) at 512 × 128 and scaled to 1024 × 256. Prints
a table (speed-up = time at 1 thread / time at T) and writes
``benchmarks/results/scaling.csv``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

from _results import write_rows
from _warm import warm_etd1

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # threadpoolctl raises it per count


DT = 1.0
SCENES = {
    "sphere_127_f1": ("sphere", {"radius": 80.0}, (256, 128), "uniform"),
    "sphere_127_gl": ("sphere", {"radius": 80.0}, (256, 128), "gauss_legendre"),
    "sphere_255_f1": ("sphere", {"radius": 80.0}, (512, 256), "uniform"),
    "sphere_255_gl": ("sphere", {"radius": 80.0}, (512, 256), "gauss_legendre"),
    "torus_512": ("torus", {"R1": 80.0, "R2": 16.0}, (512, 128), "uniform"),
    "torus_1024": ("torus", {"R1": 160.0, "R2": 32.0}, (1024, 256), "uniform"),
}


def measure(name: str, counts: list[int], steps: int, repeats: int) -> list[dict]:

    import geometries
    from geometries.operators import threads
    from sandbox.bench import TORUS_S2, fig_s1_coefficients
    from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE

    kind, parameters, shape, nodes = SCENES[name]
    geometry = geometries.get(kind, **parameters)
    grid = geometry.make_grid(shape, nodes=nodes)
    if kind == "torus":
        model = SurfaceWrinklingPDE(geometry, **TORUS_S2)
    else:
        model = SphereWrinklingPDE(**fig_s1_coefficients())
    with threads.using(1):
        state, stepper, reached = warm_etd1(grid, model, DT)
    best = dict.fromkeys(counts, math.inf)
    for round_ in range(repeats + 1):  # the first round warms up every count
        for count in counts:
            with threads.using(count):
                start = time.perf_counter()
                reached = stepper(state, reached, reached + steps * DT)
                elapsed = time.perf_counter() - start
            if round_:
                best[count] = min(best[count], elapsed / steps)
    one = best[counts[0]]
    return [
        {
            "scene": name,
            "shape": f"{shape[0]}x{shape[1]}",
            "nodes": nodes,
            "threads": count,
            "ms_per_step": 1e3 * best[count],
            "speedup": one / best[count],
        }
        for count in counts
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", default="1,2")
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--scenes", default=",".join(SCENES))
    args = parser.parse_args(argv)
    counts = [int(c) for c in args.threads.split(",")]
    rows = []
    print(f"{'scene':16s} {'threads':>7s} {'ms/step':>9s} {'speed-up':>9s}")
    for name in args.scenes.split(","):
        for row in measure(name, counts, args.steps, args.repeats):
            rows.append(row)
            print(
                f"{row['scene']:16s} {row['threads']:>7d} {row['ms_per_step']:>9.2f} "
                f"{row['speedup']:>9.2f}",
                flush=True,
            )
    write_rows(rows, "scaling.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
