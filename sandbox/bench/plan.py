"""Which runs the bench makes of a scene: series of :class:`RunSpec`, cheap to expensive.

dt study (every scene): our fixed-step solvers over the scene's dt ladder on the spectral
grid (``sbdf2`` also on the fd grid where the baselines run there: the same-grid
comparison); our adaptive solvers and py-pde's ``runge-kutta`` and ``scipy-bdf`` over
tolerances; py-pde's ``euler`` from 0.9 × its linear stability limit down by halvings. The
baselines run on the spectral grid (py-pde's solvers with our operators) and, where the scene
asks for it (the plane), on the fd grid too: py-pde's own kind of discretisation, whose
Jacobian is sparse, but where nothing gets close to the converged answer. ``scipy-bdf`` runs
on fd grids only (on a spectral grid the Jacobian is dense).

Resolution study (the plane): our fixed-step solvers at the smallest dt, and py-pde's
``euler`` and ``runge-kutta`` on fd grids, over a range of square grids.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from .harness import RunSpec
from .solvers import family, is_adaptive

if TYPE_CHECKING:
    from .scenes import BenchScene

SAME_GRID_SOLVER = "sbdf2"
"""Our solver that also runs on the baselines' fd grid (it runs on any grid)."""
EULER_MARGIN = 0.9
"""py-pde's euler runs at this fraction of its linear stability limit, and below."""
ADAPTIVE_FIRST_DT = {"sandbox": 1.0, "py-pde": 0.1}
"""First step of the adaptive solvers."""
RESOLUTION_TOLERANCE = 1e-6
"""Tolerance of py-pde's runge-kutta in the resolution study."""


def stability_dt(scene: BenchScene, shape: tuple[int, int], method: str) -> float:
    """2/|λ_min| of the linear part L = γ0Δ − γ2Δ² − a on that grid (forward Euler's limit)."""
    from sandbox.solvers.linear import DiagonalLaplacian, laplacian_basis

    built = scene.build(shape, method)
    basis = laplacian_basis(built.grid)
    if isinstance(basis, DiagonalLaplacian):
        mu_min = float(np.min(basis.eigenvalues.real))
    else:
        import scipy.sparse.linalg

        value = scipy.sparse.linalg.eigs(built.grid.operators.laplace_matrix(), k=1, which="LM")
        mu_min = -abs(complex(value[0][0]))
    gamma0, gamma2, a = built.model.linear_coefficients
    return 2 / abs(gamma0 * mu_min - gamma2 * mu_min**2 - a)


def euler_dt(
    scene: BenchScene, shape: tuple[int, int], method: str, at_most: float = math.inf
) -> float:
    """The largest dt ≤ min(at_most, 0.9 × the stability limit) that divides t_end."""
    dt = min(at_most, EULER_MARGIN * stability_dt(scene, shape, method))
    return scene.t_end / math.ceil(scene.t_end / dt - 1e-9)


def series(scene: BenchScene, solvers: Sequence[str], quick: bool) -> list[list[RunSpec]]:
    """The runs of a scene, in series ordered from cheap to expensive (for the budget)."""
    settings, shape, fd_baselines = scene.settings, scene.shape, scene.entry.fd_baselines
    baseline_methods = ("fd", "spectral") if fd_baselines else ("spectral",)
    first_dt = ADAPTIVE_FIRST_DT
    out: list[list[RunSpec]] = []
    for solver in solvers:
        if family(solver) == "sandbox" and not is_adaptive(solver):
            for method in ("spectral", "fd") if solver == SAME_GRID_SOLVER else ("spectral",):
                if method in baseline_methods:
                    out.append([RunSpec(solver, method, shape, dt) for dt in settings.dts])
        elif family(solver) == "sandbox":
            tolerances = settings.tolerances["sandbox"]
            out.append(
                [RunSpec(solver, "spectral", shape, first_dt["sandbox"], tol) for tol in tolerances]
            )
        elif solver == "euler":
            for method in baseline_methods:
                dt0 = euler_dt(scene, shape, method)
                dts = [dt0 / 2**j for j in range(settings.euler_halvings + 1)]
                out.append([RunSpec(solver, method, shape, dt) for dt in dts])
            if not quick and scene.name == "plane":  # py-pde's numba backend, checked once
                note = "numba backend: wall time includes JIT compilation"
                dt0 = euler_dt(scene, shape, "fd")
                out.append([RunSpec(solver, "fd", shape, dt0, backend="numba", note=note)])
        else:  # py-pde's adaptive solvers
            note = "steps = rhs evaluations (nfev)" if solver == "scipy-bdf" else ""
            for method in baseline_methods:
                if solver == "scipy-bdf" and method == "spectral":
                    why = "not run: the Jacobian is dense on a spectral grid"
                    out.append([RunSpec(solver, method, shape, math.nan, not_run=why)])
                    continue
                dt0, tolerances = first_dt["py-pde"], settings.tolerances[solver]
                out.append(
                    [RunSpec(solver, method, shape, dt0, tol, note=note) for tol in tolerances]
                )
    if not settings.resolutions:
        return out
    dt_fixed = min(settings.dts)  # resolution study at fixed dt / tolerance
    for solver in solvers:
        if family(solver) == "sandbox" and not is_adaptive(solver):
            grids = [(n, n) for n in settings.resolutions]
            out.append(
                [RunSpec(solver, "spectral", g, dt_fixed, study="resolution") for g in grids]
            )
        elif solver == "euler":
            grids = [(n, n) for n in settings.fd_resolutions]
            dts = [euler_dt(scene, g, "fd", at_most=dt_fixed) for g in grids]
            out.append(
                [
                    RunSpec(solver, "fd", g, dt, study="resolution")
                    for g, dt in zip(grids, dts, strict=True)
                ]
            )
        elif solver == "runge-kutta":
            grids = [(n, n) for n in settings.fd_resolutions]
            dt0, tol = first_dt["py-pde"], RESOLUTION_TOLERANCE
            out.append([RunSpec(solver, "fd", g, dt0, tol, study="resolution") for g in grids])
    return out
