"""``sandbox steady``: a scene's steady state and its stability, into a netCDF file.

The scene is built as for a run (:func:`sandbox.plan.make_plan`); its initial state is
Newton's guess (``initial.kind: file`` continues a time-integrated state). Layout::

    dimensions   time (1), theta1, theta2 (plane: x, y), iteration, newton_step,
                 eigenvalue
    coordinates  time(time) = 0, the grid's axes as in run files
    variables    u(time, theta1, theta2)       the steady state, units "h"
                 residual(iteration)           ‖F(u)‖/‖u‖ of the guess and each iterate
                 newton_iterations             Newton steps
                 krylov_iterations(newton_step)
                 eigenvalues_real, eigenvalues_imag (eigenvalue), leading first
                 eigenvalue_residual(eigenvalue)  ‖Jv − λv‖/‖v‖
                 symmetry_mode(eigenvalue)     1 where the mode is a symmetry's
                 unstable_modes, symmetry_modes
    attributes   config (the scene as YAML), geometry, grid, model (JSON),
                 header_checksum (of those four, as in run files), the
                 versions of run files (:func:`sandbox.trackers.netcdf.versions`),
                 symmetries (the phase conditions imposed), subspace (where Newton
                 ran in one: ``--subspace``), created
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from sandbox.trackers.netcdf import (
    DEFAULT_FORMAT,
    auxiliary_coordinates,
    create_time_and_axes,
    set_attributes,
    unit_attributes,
    write_header,
)

from .newton import SteadyState
from .stability import Stability


def default_output(source: str) -> Path:
    """``<scene>_steady.nc`` in the current folder (beside, not over, a run's file)."""
    return Path(Path(source).stem + "_steady.nc")


def write_steady(
    path: str | Path,
    plan: Any,
    result: SteadyState,
    stability: Stability | None,
) -> Path:
    """Write the steady-state file of ``plan`` (see the module docstring)."""
    import netCDF4

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    grid, geometry = plan.grid, plan.geometry
    with netCDF4.Dataset(path, "w", format=DEFAULT_FORMAT) as ds:
        ax1, ax2 = grid.axes
        create_time_and_axes(ds, grid, frames=1)
        ds.createDimension("iteration", len(result.residuals))
        ds.createDimension("newton_step", max(1, result.newton_iterations))
        count = 0 if stability is None else len(stability.eigenvalues)
        ds.createDimension("eigenvalue", count)
        ds["time"][:] = [0.0]
        u = ds.createVariable("u", "f8", ("time", ax1, ax2))
        u[0] = np.asarray(result.u.data, dtype=float)
        set_attributes(u, unit_attributes("h", "steady state u (Newton-Krylov)"))
        if auxiliary_coordinates(grid):
            u.coordinates = auxiliary_coordinates(grid)
        residual = ds.createVariable("residual", "f8", ("iteration",))
        residual[:] = result.residuals
        residual.long_name = (
            "||F(u)|| / ||u|| (area-weighted; F transverse to the symmetry orbit) of the guess "
            "and each iterate"
        )
        newton = ds.createVariable("newton_iterations", "i4", ())
        newton.assignValue(result.newton_iterations)
        krylov = ds.createVariable("krylov_iterations", "i4", ("newton_step",))
        krylov[:] = result.krylov_iterations or [0]
        krylov.long_name = "GMRES iterations of each Newton step"
        for name, values, long_name in _eigen_variables(stability):
            var = ds.createVariable(name, "f8", ("eigenvalue",))
            var[:] = values
            var.long_name = long_name
        for name in ("unstable_modes", "symmetry_modes"):
            var = ds.createVariable(name, "i4", ())
            var.assignValue(-1 if stability is None else getattr(stability, name))
            var.long_name = f"{name.replace('_', ' ')} among the leading eigenvalues"
            if stability is not None and name == "unstable_modes":
                var.complete = int(stability.complete)
        write_header(
            ds, "wrinkling sandbox steady state", plan.scene.to_yaml(), geometry, grid, plan.model
        )
        ds.symmetries = " ".join(result.symmetries)
        if result.subspace:
            ds.subspace = result.subspace
        ds.newton_seconds = result.seconds
        ds.pseudo_transient_steps = result.pseudo_steps
        ds.orbit_drift = result.drift  # ||F - F_perp|| / ||u|| (sandbox.steady.newton)
        if stability is not None:  # which eigensolver, and its cost (sandbox.steady.stability)
            ds.eigensolver = stability.method
            ds.eigensolver_products = stability.products
    return path


def _eigen_variables(stability: Stability | None) -> list[tuple[str, Any, str]]:
    if stability is None:
        return [
            (name, [], "")
            for name in (
                "eigenvalues_real",
                "eigenvalues_imag",
                "eigenvalue_residual",
                "symmetry_mode",
            )
        ]
    return [
        ("eigenvalues_real", stability.eigenvalues.real, "Re of the leading eigenvalues of J"),
        ("eigenvalues_imag", stability.eigenvalues.imag, "Im of the leading eigenvalues of J"),
        ("eigenvalue_residual", stability.residuals, "||J v - lambda v|| / ||v||"),
        ("symmetry_mode", stability.symmetry.astype(float), "1: a symmetry mode (G u)"),
    ]


def steady_scene(
    scene: Any,
    output: str | Path | None = None,
    *,
    eigenvalues: int = 6,
    overwrite: bool = False,
    tol: float | None = None,
    globalisation: str = "auto",
    subspace: str | None = None,
) -> dict[str, Any]:
    """Newton from the scene's initial state (``globalisation``: one of
    :data:`~.newton.GLOBALISATIONS`; ``subspace``: None or one of
    :data:`~.subspace.SUBSPACES`, Newton in that invariant subspace), the stability of the
    result (in the full space), the file.

    Raises:
        SceneError: bad input (a protocol, a model without linearisation, an output
            that exists without ``overwrite`` or cannot be written, a ``subspace`` the
            geometry does not have).
        NewtonError: no convergence (the residual history in the message).
    """
    from geometries.operators import threads
    from sandbox.config import SceneError
    from sandbox.experiment import check_output
    from sandbox.locking import ResultLock
    from sandbox.plan import make_plan

    from .newton import TOLERANCE, solve
    from .stability import stability as leading
    from .subspace import SubspaceError, subspace_of

    if not isinstance(eigenvalues, int) or eigenvalues < 0:
        raise SceneError([f"--eigenvalues: {eigenvalues!r} must be an integer >= 0"], scene.source)
    path = Path(output) if output else default_output(scene.source)
    check_output(path, scene, overwrite=overwrite, resumable=False)  # one state: no --resume
    plan = make_plan(scene)
    if plan.protocol is not None:
        msg = "protocol: a steady state is of one model; remove the protocol section"
        raise SceneError([msg], scene.source)
    try:
        subspace_of(plan.grid, subspace)
    except SubspaceError as err:
        raise SceneError([f"--{err}"], scene.source) from None
    model = plan.model
    try:
        model.nonlinear_jvp(plan.state.data, plan.state.data, plan.grid)
    except NotImplementedError as err:
        raise SceneError([f"model.equation: {err}"], scene.source) from None
    # one writer per file, as for runs (sandbox.locking); the scene's solver.threads for
    # ducc0's transforms and numba's kernels, as in a run (the dense solves keep one BLAS
    # thread: .system.one_blas_thread)
    with ResultLock(path), threads.using(plan.solver.threads):
        result = solve(
            model,
            plan.state,
            tol=TOLERANCE if tol is None else tol,
            globalisation=globalisation,
            subspace=subspace,
        )
        stable = None
        if eigenvalues:
            stable = leading(model, result.u, eigenvalues, system=result.system)
        write_steady(path, plan, result, stable)
    return {"path": path, "result": result, "stability": stable}
