"""Per-step cost of finite volumes on a non-orthogonal metric (issue 23, Performance):
the triaxial ellipsoid 20 : 25 : 30 h against the sphere of R = 25 h at equal unknowns.

    python benchmarks/general_metric_step.py [--steps N] [--repeats R] [--shape N1 N2]

Eq. (34) with the coefficients of experiments/ellipsoid_hexagons.yaml on (N1, N2) fd cells
(default 256 x 128). The sphere's finite volumes have θ1-mode blocks, so its stiff solvers
work in their eigenbasis; the ellipsoid's Δ varies along θ1 and has only its sparse matrix:
p(Δ)⁻¹ by CG preconditioned with the axisymmetric average (sandbox/solvers/krylov.py; its
mean iterations per solve reported), and for comparison by the sparse LU of p(Δ) (rows
"(LU)"). Also timed: one evaluation of the right-hand side (the cross fluxes of a, b, c).
Setup: building the stepper and its first step (factorisations, preconditioners); then the
best of R runs of N steps, as in benchmarks/per_step.py. The 1-minute load average is
recorded per row (the machine is shared). Prints a table and writes
``benchmarks/results/general_metric_step.csv``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from _results import write_rows

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # reproducible timings on a shared machine

import numpy as np

COEFFICIENTS = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.0003, "c": 0.0095}
COEFFICIENTS["nu"] = -0.5
SOLVERS = ("sbdf2", "stabilized")


def scenes():
    import geometries

    return {
        "ellipsoid 20:25:30": lambda: geometries.get("ellipsoid", a=20.0, b=25.0, c=30.0),
        "sphere R=25": lambda: geometries.Sphere(25.0),
    }


def initial_data(shape) -> np.ndarray:
    t1 = (np.arange(shape[0]) + 0.5) * 2 * np.pi / shape[0]
    t2 = (np.arange(shape[1]) + 0.5) * np.pi / shape[1]
    t1, t2 = np.meshgrid(t1, t2, indexing="ij")
    return 0.5 * np.sin(t2) ** 6 * np.cos(6 * t1) + 0.3 * np.cos(5 * t2)


def rate_cost(make_geometry, shape, repeats: int) -> float:
    import pde

    from sandbox.models import SurfaceWrinklingPDE

    geometry = make_geometry()
    grid = geometry.make_grid(shape, method="fd")
    model = SurfaceWrinklingPDE(geometry, **COEFFICIENTS)
    state = pde.ScalarField(grid, initial_data(shape))
    model.evolution_rate(state)
    times = []
    for _ in range(repeats):
        begin = time.perf_counter()
        model.evolution_rate(state)
        times.append(time.perf_counter() - begin)
    return 1e3 * min(times)


def step_cost(
    make_geometry, shape, solver_name: str, steps: int, repeats: int, lu: bool = False
) -> dict:
    """Setup (the stepper: factorisations, eigenbases, preconditioners: the first step)
    and the best ms per step; ``lu``: the sparse LU instead of CG where both apply."""
    import pde
    from per_step import make_solver

    from sandbox.models import SurfaceWrinklingPDE

    start = time.perf_counter()
    geometry = make_geometry()
    grid = geometry.make_grid(shape, method="fd")
    state = pde.ScalarField(grid, initial_data(shape))
    solver, dt = make_solver(solver_name, SurfaceWrinklingPDE(geometry, **COEFFICIENTS))
    stepper = solver.make_stepper(state, dt)
    krylov = getattr(solver.basis, "krylov", None)
    if lu and krylov is not None:
        solver.basis.krylov = krylov = None
    t = stepper(state, 0.0, 2 * dt)  # the first steps build what the solves need
    setup = time.perf_counter() - start
    times, counts = [], []
    for _ in range(repeats):
        begin = time.perf_counter()
        before = (krylov.iterations, krylov.solves) if krylov is not None else (0, 0)
        t = stepper(state, t, t + steps * dt)
        times.append(time.perf_counter() - begin)
        if krylov is not None:
            counts.append((krylov.iterations - before[0], krylov.solves - before[1]))
    solves = sum(c[1] for c in counts)
    mean = sum(c[0] for c in counts) / solves if solves else float("nan")
    return {
        "setup_s": setup,
        "ms_per_step": 1e3 * min(times) / steps,
        "dt": dt,
        "cg_iterations": mean,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--shape", type=int, nargs=2, default=(256, 128))
    args = parser.parse_args(argv)
    import sandbox.solvers  # noqa: F401  (registers the solvers)

    shape = tuple(args.shape)
    rows = []
    header = f"{'scene':20s} {'solver':14s} {'setup s':>8s} {'ms/step':>9s} {'rhs ms':>8s}"
    print(f"{header} {'CG its':>7s} {'load':>5s}")
    for label, make_geometry in scenes().items():
        rhs = rate_cost(make_geometry, shape, 5)
        for solver_name in SOLVERS:
            variants = (False, True) if label.startswith("ellipsoid") else (False,)
            for lu in variants:
                name = solver_name + (" (LU)" if lu else "")
                row = {"scene": label, "shape": f"{shape[0]}x{shape[1]}", "solver": name}
                row.update(
                    step_cost(make_geometry, shape, solver_name, args.steps, args.repeats, lu)
                )
                row.update(rhs_ms=rhs, load_1min=os.getloadavg()[0])
                rows.append(row)
                print(
                    f"{label:20s} {name:14s} {row['setup_s']:>8.2f} {row['ms_per_step']:>9.1f} "
                    f"{rhs:>8.1f} {row['cg_iterations']:>7.1f} {row['load_1min']:>5.1f}",
                    flush=True,
                )
    print(f"load average (1 min) at the end: {os.getloadavg()[0]:.1f}")
    write_rows(rows, "general_metric_step.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
