"""Per-step cost of Eq. (43) on a triangulated mesh (issue 23 item 3, Performance): an
icosphere of R = 20 h against the sphere's finite-volume and spectral steps at about the
same number of unknowns.

The mesh (geometries.mesh: robust-laplacian's cotangent stiffness, libigl's Voronoi mass)
has no basis in which Δ is diagonal: p(Δ)⁻¹ by CG preconditioned with the ``factorised``
operator (sandbox/solvers/krylov.py: the sparse LU of p(Δ) by its linear factors, made once
per polynomial; CG's mean iterations per solve reported). The sphere rows use the same
model on (2n, n) cells with about as many unknowns (fd: θ1-mode eigenbasis; spectral:
spherical harmonics). Coefficients of the DESIGN example (B = 0.33). Setup: building the
stepper and its first two steps (factorisations); then the best of R runs of N steps, as in
benchmarks/per_step.py; "x sphere fd": ms per step against the sphere's fd step of the same
solver in the same run. The 1-minute load average is recorded per row (the machine is
shared). Prints a table and writes ``benchmarks/results/mesh_step.csv``.

    python benchmarks/mesh_step.py [--steps N] [--repeats R] [--subdivisions K]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from _results import write_rows
from _stepping import timed_steps

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # reproducible timings on a shared machine

import numpy as np

COEFFICIENTS = dict(gamma0=-0.08, gamma2=1 / 12, a=0.0151, b=8.8e-6, c=0.0095)
COEFFICIENTS.update(Gamma1=0.009375, Gamma2=0.000117)
SOLVERS = ("sbdf2", "stabilized")
RADIUS = 20.0


def step_cost(grid, solver_name: str, steps: int, repeats: int) -> dict:
    """Setup and the best ms per step of ``solver_name`` on ``grid`` from a smooth start."""
    from per_step import make_solver

    from geometries.fields import SurfaceScalarField
    from sandbox.models.eq43 import SphereWrinklingPDE

    start = time.perf_counter()
    rng = np.random.default_rng(1)
    state = SurfaceScalarField(grid, 0.01 * rng.standard_normal(grid.shape))
    solver, dt = make_solver(solver_name, SphereWrinklingPDE(**COEFFICIENTS))
    stepper = solver.make_stepper(state, dt)
    krylov = getattr(solver.basis, "krylov", None)
    t = stepper(state, 0.0, 2 * dt)  # the first steps build what the solves need
    setup = time.perf_counter() - start
    ms_per_step, mean, _ = timed_steps(stepper, state, t, dt, steps, repeats, krylov)
    return {"setup_s": setup, "ms_per_step": ms_per_step, "dt": dt, "cg": mean}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--subdivisions", type=int, default=5, help="icosphere level")
    args = parser.parse_args(argv)
    import geometries
    from geometries.mesh import Mesh
    from geometries.mesh_samples import icosphere, write_surface
    from sandbox.solvers import registered

    registered()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "icosphere.ply"
        write_surface(path, *icosphere(RADIUS, args.subdivisions))
        mesh = Mesh(path).make_grid()
        n2 = round((mesh.shape[0] / 2) ** 0.5)
        sphere = geometries.Sphere(RADIUS)
        grids = {
            "sphere fd": sphere.make_grid((2 * n2, n2), "fd"),
            "sphere spectral": sphere.make_grid((2 * n2, n2), "spectral"),
            "icosphere mesh": mesh,
        }
        rows = []
        print(f"{'grid':16s} {'unknowns':>8s} {'solver':10s} {'setup s':>8s} {'ms/step':>8s}"
              f" {'CG its':>7s} {'x fd':>6s} {'load':>5s}")  # fmt: skip
        for label, grid in grids.items():
            for solver_name in SOLVERS:
                row = {"grid": label, "unknowns": int(np.prod(grid.shape)), "solver": solver_name}
                row.update(step_cost(grid, solver_name, args.steps, args.repeats))
                base = [r["ms_per_step"] for r in rows if r["grid"] == "sphere fd"
                        and r["solver"] == solver_name]  # fmt: skip
                ratio = row["ms_per_step"] / base[0] if base else 1.0
                row.update(x_sphere_fd=ratio, load_1min=os.getloadavg()[0])
                rows.append(row)
                print(
                    f"{label:16s} {row['unknowns']:>8d} {solver_name:10s} {row['setup_s']:>8.2f} "
                    f"{row['ms_per_step']:>8.1f} {row['cg']:>7.1f} {row['x_sphere_fd']:>6.2f} "
                    f"{row['load_1min']:>5.1f}",
                    flush=True,
                )
    loads = ", ".join(f"{load:.2f}" for load in os.getloadavg())
    print(f"load average (1, 5, 15 min) at the end: {loads} on {os.cpu_count()} cores")
    write_rows(rows, "mesh_step.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
