"""The solvers the bench compares, and how each is called.

The sandbox's own are those in py-pde's registry (:func:`sandbox.solvers.registered`), each
with a fixed dt; one with an error estimate also runs adaptively as ``<name>-adaptive``
(``etdrk2-adaptive``) over a range of tolerances. The baselines are py-pde's built-ins
(:data:`BASELINES`). :func:`prepare` turns a run into the keywords of ``model.solve`` and
builds what the solver needs before its first step (timed as the run's set-up).
"""

from __future__ import annotations

from typing import Any

ADAPTIVE_SUFFIX = "-adaptive"
BASELINES = ("euler", "runge-kutta", "scipy-bdf")
"""py-pde's built-in solvers: ``euler`` (fixed dt), ``runge-kutta`` (adaptive), ``scipy-bdf``
(scipy's BDF through py-pde's ``scipy`` solver, with the Jacobian's sparsity pattern)."""
GRID_REFERENCE = "scipy-dop853"
"""The reference on the grid values (scipy's DOP853; not a benched solver)."""


def sandbox_solvers() -> tuple[str, ...]:
    """The sandbox's solvers in registration order, each adaptive one followed by its
    ``-adaptive`` variant."""
    from sandbox.solvers import registered

    names: list[str] = []
    for name, cls in registered().items():
        names.append(name)
        if cls.supports_adaptive:
            names.append(name + ADAPTIVE_SUFFIX)
    return tuple(names)


def solver_names() -> tuple[str, ...]:
    """Every solver the bench can run: the sandbox's, then the baselines."""
    return sandbox_solvers() + BASELINES


def family(solver: str) -> str:
    """``"py-pde"`` for the built-ins (and the grid reference), ``"sandbox"`` otherwise."""
    return "py-pde" if solver in (*BASELINES, GRID_REFERENCE) else "sandbox"


def is_adaptive(solver: str) -> bool:
    """Whether the solver chooses its steps (the series runs over tolerances)."""
    return solver.endswith(ADAPTIVE_SUFFIX) or solver in ("runge-kutta", "scipy-bdf")


def counts_steps(solver: str) -> bool:
    """Whether ``steps`` counts accepted steps (scipy's BDF reports rhs evaluations)."""
    return solver != "scipy-bdf"


def prepare(solver: str, grid: Any, dt: float, tolerance: float, backend: str) -> dict[str, Any]:
    """The keywords of ``model.solve`` for one run; builds the basis in which L is cheap
    (ours, cached for the solver) or the operator family (py-pde's) on ``grid``."""
    kwargs: dict[str, Any] = {"tracker": None, "ret_info": True, "dt": dt}
    if family(solver) == "sandbox":
        from sandbox.solvers.linear import laplacian_basis

        laplacian_basis(grid)
        if solver.endswith(ADAPTIVE_SUFFIX):
            kwargs.update(
                solver=solver.removesuffix(ADAPTIVE_SUFFIX), adaptive=True, rtol=tolerance
            )
        else:
            kwargs["solver"] = solver
        return kwargs
    grid.operators  # noqa: B018  (build the operator family)
    kwargs["backend"] = backend
    if solver == "euler":
        kwargs["solver"] = "euler"
    elif solver == "runge-kutta":
        kwargs.update(solver="runge-kutta", adaptive=True, tolerance=tolerance)
    elif solver == "scipy-bdf":
        kwargs.update(
            solver="scipy",
            method="BDF",
            rtol=tolerance,
            atol=tolerance * 1e-2,
            jac_sparsity=jacobian_pattern(grid),
        )
    elif solver == GRID_REFERENCE:
        kwargs.update(solver="scipy", method="DOP853", rtol=tolerance, atol=1e-14)
    else:
        raise ValueError(f"not a solver of the bench: {solver!r}")
    return kwargs


def jacobian_pattern(grid: Any) -> Any:
    """Sparsity of ∂(rate)/∂u on a finite-volume grid: I + Δ + Δ² (13-point stencil);
    the nonlinear terms (u², u³, (∇u)², uΔu, u²Δu) stay inside it."""
    import scipy.sparse

    laplace = grid.operators.laplace_matrix()
    pattern = scipy.sparse.identity(laplace.shape[0], format="csr") + laplace + laplace @ laplace
    pattern = pattern.tocsr()
    pattern.data[:] = 1.0
    return pattern
