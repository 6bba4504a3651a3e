"""Per-step cost of finite volumes on a non-orthogonal metric (issue 23, Performance):
the triaxial ellipsoid 20 : 25 : 30 h against the sphere of R = 25 h at equal unknowns.

Eq. (34) with the coefficients of experiments/ellipsoid_hexagons.yaml on (N1, N2) fd cells
(default 256 x 128). The sphere's finite volumes have θ1-mode blocks, so its stiff solvers
work in their eigenbasis; the ellipsoid's Δ varies along θ1 and has only its sparse matrix:
p(Δ)⁻¹ by CG preconditioned with the axisymmetric average (sandbox/solvers/krylov.py; its
mean iterations per solve reported; CG's tolerance from the solver's rtol, warm-started from
the scheme's prediction). For comparison: CG started from 0 (rows "(cold)"), CG to the
fixed 1e-10 used before (rows "(1e-10)"), the sparse LU of p(Δ) (rows "(LU)"), and with
``--amg`` CG preconditioned by pyamg's smoothed aggregation (rows "(AMG)", one step: a solve
takes seconds). Also timed: one evaluation of the right-hand side (the cross fluxes of a, b,
c). Setup: building the stepper and its first two steps (factorisations, preconditioners);
then the best of R runs of N steps, as in benchmarks/per_step.py; "x sphere": ms per step
against the sphere's fd step of the same solver in the same run (the target of issue 23 is
<= 3). The 1-minute load average is recorded per row (the machine is shared). Prints a
table and writes ``benchmarks/results/general_metric_step.csv``.

    python benchmarks/general_metric_step.py [--steps N] [--repeats R] [--shape N1 N2] [--amg]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from _results import write_rows
from _stepping import timed_steps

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


VARIANTS = {"": "cg", " (cold)": "cold", " (1e-10)": "fixed", " (LU)": "lu", " (AMG)": "amg"}
"""Row suffix → how the ellipsoid's solves run (module docstring)."""


def step_cost(
    make_geometry, shape, solver_name: str, steps: int, repeats: int, variant: str = "cg"
) -> dict:
    """Setup (the stepper: factorisations, eigenbases, preconditioners: the first steps)
    and the best ms per step; ``variant``: one of VARIANTS' values, where CG applies."""
    import pde
    from per_step import make_solver

    from sandbox.models import SurfaceWrinklingPDE

    start = time.perf_counter()
    geometry = make_geometry()
    grid = geometry.make_grid(shape, method="fd")
    state = pde.ScalarField(grid, initial_data(shape))
    solver, dt = make_solver(solver_name, SurfaceWrinklingPDE(geometry, **COEFFICIENTS))
    stepper = solver.make_stepper(state, dt)
    basis = solver.basis
    krylov = getattr(basis, "krylov", None)
    if krylov is not None and variant == "lu":
        basis.krylov = krylov = None
    elif krylov is not None and variant == "cold":  # the schemes' guesses dropped
        basis.solve = lambda p, c, guess=None: type(basis).solve(basis, p, c)
    elif krylov is not None and variant == "fixed":
        krylov.rtol = 1e-10
    elif krylov is not None and variant == "amg":
        krylov.use("amg")
    t = stepper(state, 0.0, 2 * dt)  # the first steps build what the solves need
    setup = time.perf_counter() - start
    ms_per_step, mean, _ = timed_steps(stepper, state, t, dt, steps, repeats, krylov)
    return {"setup_s": setup, "ms_per_step": ms_per_step, "dt": dt, "cg_iterations": mean}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--shape", type=int, nargs=2, default=(256, 128))
    parser.add_argument("--amg", action="store_true", help="also pyamg (the amg extra)")
    args = parser.parse_args(argv)
    import sandbox.solvers  # noqa: F401  (registers the solvers)

    shape = tuple(args.shape)
    rows = []
    header = f"{'scene':20s} {'solver':14s} {'setup s':>8s} {'ms/step':>9s} {'rhs ms':>8s}"
    print(f"{header} {'CG its':>7s} {'x sphere':>8s} {'load':>5s}")
    variants = {k: v for k, v in VARIANTS.items() if args.amg or v != "amg"}
    for label, make_geometry in reversed(scenes().items()):  # the sphere first: the ratios
        rhs = rate_cost(make_geometry, shape, 5)
        for solver_name in SOLVERS:
            ellipsoid = label.startswith("ellipsoid")
            for suffix, variant in variants.items() if ellipsoid else {"": "cg"}.items():
                name = solver_name + suffix
                row = {"scene": label, "shape": f"{shape[0]}x{shape[1]}", "solver": name}
                steps, repeats = (1, 1) if variant == "amg" else (args.steps, args.repeats)
                row.update(step_cost(make_geometry, shape, solver_name, steps, repeats, variant))
                sphere = [r for r in rows if r["scene"].startswith("sphere")]
                base = [r["ms_per_step"] for r in sphere if r["solver"] == solver_name]
                ratio = row["ms_per_step"] / base[0] if base else 1.0
                row.update(rhs_ms=rhs, x_sphere=ratio, load_1min=os.getloadavg()[0])
                rows.append(row)
                print(
                    f"{label:20s} {name:14s} {row['setup_s']:>8.2f} {row['ms_per_step']:>9.1f} "
                    f"{rhs:>8.1f} {row['cg_iterations']:>7.1f} {ratio:>8.2f} "
                    f"{row['load_1min']:>5.1f}",
                    flush=True,
                )
    loads = ", ".join(f"{load:.2f}" for load in os.getloadavg())
    print(f"load average (1, 5, 15 min) at the end: {loads} on {os.cpu_count()} cores")
    write_rows(rows, "general_metric_step.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
