"""Per-step cost of each solver on the Fig. S1 sphere (lmax 127, 255) and the Fig. S2 torus.

    python benchmarks/per_step.py [--steps N] [--repeats R]

For each scene and solver: a fresh grid, ``make_stepper(state, dt)`` (timed as setup: for
our solvers the basis in which L is cheap and the per-dt functions, on the torus the
eigenvectors of the 257 θ1-mode blocks), one warm-up step, then the best of R timings of
``stepper(state, t, t + N·dt)``; the cost per step is that time / N. Our solvers step at
dt = 1; py-pde's explicit ``euler`` and ``runge-kutta`` (fixed-step RK4 here) at dt = 1e-3,
which they can take on every scene (cost per step does not depend on dt). Initial data:
a band-limited random field of standard deviation 0.5 (seed 1). Prints a table and writes
``benchmarks/results/per_step.csv``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from _results import write_rows

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # reproducible timings on a shared machine

import numpy as np

OURS = ("etd1", "etdrk2", "etdrk4", "sbdf2", "stabilized")
PYPDE = ("euler", "runge-kutta")


def scenes():
    import geometries
    from sandbox.bench import TORUS_S2, fig_s1_coefficients
    from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE

    s1 = fig_s1_coefficients()
    return {
        "sphere_s1 lmax=127": (
            lambda: geometries.Sphere(80.0),
            (256, 128),
            lambda g: SphereWrinklingPDE(**s1),
        ),
        "sphere_s1 lmax=255": (
            lambda: geometries.Sphere(80.0),
            (512, 256),
            lambda g: SphereWrinklingPDE(**s1),
        ),
        "torus_s2 512x128": (
            lambda: geometries.Torus(80.0, 16.0),
            (512, 128),
            lambda g: SurfaceWrinklingPDE(g, **TORUS_S2),
        ),
    }


def initial_data(make_geometry, shape) -> np.ndarray:
    from sandbox.solvers.linear import laplacian_basis

    grid = make_geometry().make_grid(shape)
    basis = laplacian_basis(grid)
    rng = np.random.default_rng(1)
    u = basis.backward(basis.forward(rng.standard_normal(shape)))
    return 0.5 * u / np.std(u)


def make_solver(name: str, model):
    import pde

    from sandbox.solvers import registered

    if name in OURS:
        return registered()[name](model), 1.0
    if name == "euler":
        return pde.solvers.EulerSolver(model, backend="numpy"), 1e-3
    return pde.solvers.RungeKuttaSolver(model, backend="numpy"), 1e-3


def measure(label, make_geometry, shape, make_model, solver_name, u0, steps, repeats):
    import pde

    start = time.perf_counter()
    geometry = make_geometry()
    grid = geometry.make_grid(shape)
    model = make_model(geometry)
    state = pde.ScalarField(grid, u0.copy())
    solver, dt = make_solver(solver_name, model)
    stepper = solver.make_stepper(state, dt)
    setup = time.perf_counter() - start
    t = stepper(state, 0.0, dt)  # warm-up step
    times = []
    for _ in range(repeats):
        begin = time.perf_counter()
        t = stepper(state, t, t + steps * dt)
        times.append(time.perf_counter() - begin)
    per_step = min(times) / steps
    finite = bool(np.all(np.isfinite(state.data)))
    return {
        "scene": label,
        "shape": f"{shape[0]}x{shape[1]}",
        "solver": solver_name,
        "dt": dt,
        "steps_timed": steps,
        "setup_s": setup,
        "ms_per_step": 1e3 * per_step,
        "finite": finite,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    import sandbox.solvers  # noqa: F401  (registers the solvers)

    rows = []
    print(f"{'scene':20s} {'solver':12s} {'dt':>6s} {'setup s':>8s} {'ms/step':>9s}")
    for label, (make_geometry, shape, make_model) in scenes().items():
        u0 = initial_data(make_geometry, shape)
        for solver_name in OURS + PYPDE:
            row = measure(
                label, make_geometry, shape, make_model, solver_name, u0, args.steps, args.repeats
            )
            rows.append(row)
            note = "" if row["finite"] else "  (state not finite)"
            print(
                f"{label:20s} {solver_name:12s} {row['dt']:>6g} {row['setup_s']:>8.2f} "
                f"{row['ms_per_step']:>9.2f}{note}",
                flush=True,
            )
    write_rows(rows, "per_step.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
