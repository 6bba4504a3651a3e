"""Per-step cost of the ellipsoid and mesh paths against the sphere's spectral and
finite-volume steps at equal unknowns (issue 23, Performance), all in one run.

At each icosphere level K (N = 10·4^K + 2 vertices) the rows are, on surfaces of the same
area (the sphere of R = 20 h):

- ``sphere spectral`` and ``sphere fd``: Eq. (43) on (2n, n) cells, 2n² ≈ N (spherical
  harmonics; finite volumes in their θ1-mode eigenbasis);
- ``icosphere mesh``: Eq. (43) on the mesh (CG preconditioned with the factorised
  operator), as benchmarks/mesh_step.py;
- ``sphere fd eq34`` and ``ellipsoid fd eq34``: Eq. (34) with the coefficients of
  benchmarks/general_metric_step.py on the sphere and on the ellipsoid a : b : c =
  1 : 1.25 : 1.5 of the same area (a = 16.04 h), (2n, n) cells (the ellipsoid's solves by
  CG preconditioned with the axisymmetric average, sandbox/solvers/krylov.py).

Setup: building the stepper and its first two steps; then the best of R runs of N steps
(benchmarks/_stepping.py), dt = 1. Ratios against the sphere's spectral and fd step of the
same solver in the same run; the mean CG iterations per solve; the 1-minute load average
per row (the machine is shared). Prints a table and writes
``benchmarks/results/ellipsoid_step.csv``.

    python benchmarks/ellipsoid_step.py [--steps N] [--repeats R] [--levels K ...]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from _results import write_rows

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # reproducible timings on a shared machine

import numpy as np

RADIUS = 20.0
AXES = (1.0, 1.25, 1.5)
AREA_RADIUS = 1.2467468  # sqrt(A / 4π) of the ellipsoid 1 : 1.25 : 1.5 (a = 1)
SOLVERS = ("sbdf2", "stabilized")


def ellipsoid_of_the_sphere_area():
    """The ellipsoid a : b : c = 1 : 1.25 : 1.5 with the area of the sphere of RADIUS."""
    import geometries

    a = RADIUS / AREA_RADIUS
    return geometries.get("ellipsoid", a=a * AXES[0], b=a * AXES[1], c=a * AXES[2])


def rows_at(level: int, steps: int, repeats: int) -> list[dict]:
    """The rows of one icosphere level (module docstring)."""
    import general_metric_step as general
    import mesh_step

    import geometries
    from geometries.mesh import Mesh
    from geometries.mesh_samples import icosphere, write_surface

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "icosphere.ply"
        write_surface(path, *icosphere(RADIUS, level))
        mesh = Mesh(path).make_grid()
        n2 = round((mesh.shape[0] / 2) ** 0.5)
        shape = (2 * n2, n2)
        sphere = geometries.Sphere(RADIUS)
        eq43 = {
            "sphere spectral": sphere.make_grid(shape, "spectral"),
            "sphere fd": sphere.make_grid(shape, "fd"),
            "icosphere mesh": mesh,
        }
        eq34 = {
            "sphere fd eq34": lambda: geometries.Sphere(RADIUS),
            "ellipsoid fd eq34": ellipsoid_of_the_sphere_area,
        }
        rows = []
        for solver_name in SOLVERS:
            for label, grid in eq43.items():
                row = {"level": level, "grid": label, "unknowns": int(np.prod(grid.shape))}
                row["solver"] = solver_name
                cost = mesh_step.step_cost(grid, solver_name, steps, repeats)
                row.update(setup_s=cost["setup_s"], ms_per_step=cost["ms_per_step"])
                row.update(cg_iterations=cost["cg"])
                rows.append(row)
            for label, make in eq34.items():
                row = {"level": level, "grid": label, "unknowns": int(np.prod(shape))}
                row["solver"] = solver_name
                cost = general.step_cost(make, shape, solver_name, steps, repeats)
                row.update(setup_s=cost["setup_s"], ms_per_step=cost["ms_per_step"])
                row.update(cg_iterations=cost["cg_iterations"])
                rows.append(row)
            same = [r for r in rows if r["solver"] == solver_name]
            base = {r["grid"]: r["ms_per_step"] for r in same}
            for row in same:
                row["x_sphere_spectral"] = row["ms_per_step"] / base["sphere spectral"]
                row["x_sphere_fd"] = row["ms_per_step"] / base["sphere fd"]
                row["x_sphere_fd_eq34"] = row["ms_per_step"] / base["sphere fd eq34"]
                row["load_1min"] = os.getloadavg()[0]
        return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--levels", type=int, nargs="+", default=[5, 6], help="icosphere levels")
    args = parser.parse_args(argv)
    from sandbox.solvers import registered

    registered()
    rows = []
    print(f"{'grid':18s} {'unknowns':>8s} {'solver':10s} {'setup s':>8s} {'ms/step':>8s}"
          f" {'CG its':>7s} {'x spec':>7s} {'x fd':>6s} {'load':>5s}")  # fmt: skip
    for level in args.levels:
        for row in rows_at(level, args.steps, args.repeats):
            rows.append(row)
            print(
                f"{row['grid']:18s} {row['unknowns']:>8d} {row['solver']:10s} "
                f"{row['setup_s']:>8.2f} {row['ms_per_step']:>8.1f} {row['cg_iterations']:>7.1f} "
                f"{row['x_sphere_spectral']:>7.2f} {row['x_sphere_fd']:>6.2f} "
                f"{row['load_1min']:>5.1f}",
                flush=True,
            )
    loads = ", ".join(f"{load:.2f}" for load in os.getloadavg())
    print(f"load average (1, 5, 15 min) at the end: {loads} on {os.cpu_count()} cores")
    write_rows(rows, "ellipsoid_step.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
