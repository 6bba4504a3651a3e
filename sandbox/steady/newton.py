r"""Newton–Krylov for steady states F(u) = P(Lu + N(u)) = 0, with phase conditions.

Each Newton step solves the bordered system (Lagrange multipliers μ for the m
symmetry directions g_k, an area-orthonormal basis of span{G_k u} at the current u,
:mod:`.symmetry`)

    [ J(u)   g ] [δ]   [−F(u)]
    [ gᵀW    0 ] [μ] = [  0  ],        J(u)v = P(Lv + N'(u)v) (exact, matrix-free),

so the correction is orthogonal to the group orbit and J's null directions are gone:
Newton converges quadratically to the state on the orbit nearest the guess. The system
is solved by GMRES (scipy.sparse.linalg.gmres) in the coordinates √w f, right-
preconditioned by blockdiag(M_s, 1), M_s = (L − s)^{-1} of :mod:`.system`, to the
forcing tolerance η_k = min(η_max, max(r_k, η_min)) (r_k the relative residual: η_k ∝
‖F_k‖ keeps the convergence quadratic). A backtracking line search on ‖F‖ (Armijo,
halving the step) safeguards the steps far from the solution.

The residual reported per iteration is ‖F(u)‖/‖u‖ (area-weighted RMS of both);
:class:`NewtonError` carries the history when Newton does not converge.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pde
import scipy.sparse.linalg

from geometries.fields import SurfaceScalarField

from .symmetry import symmetry_directions
from .system import SteadySystem

Array = np.ndarray

TOLERANCE = 1e-10
"""Default relative residual ‖F(u)‖/‖u‖ at which Newton stops."""
MAX_ITERATIONS = 25
"""Default most Newton steps."""
ARMIJO = 1e-4
"""Sufficient decrease of the line search: ‖F(u + tδ)‖ ≤ (1 − ARMIJO t)‖F(u)‖."""
MIN_STEP = 2.0**-12
"""Smallest step of the line search before Newton gives up."""
RESTART = 60
"""GMRES restart length."""


class NewtonError(RuntimeError):
    """Newton did not converge; ``history`` holds the residual of every iterate."""

    def __init__(self, message: str, history: list[float]):
        shown = ", ".join(f"{r:.3e}" for r in history)
        super().__init__(f"{message}; residual ‖F(u)‖/‖u‖ per iteration: [{shown}]")
        self.history = list(history)


@dataclass
class SteadyState:
    """What :func:`solve` found.

    Attributes:
        u: the steady state (a :class:`~geometries.fields.SurfaceScalarField`).
        residuals: ‖F(u)‖/‖u‖ of the guess and of every Newton iterate.
        newton_iterations: Newton steps taken.
        krylov_iterations: GMRES iterations of each Newton step.
        step_lengths: the line search's step of each Newton step (1: a full step).
        symmetries: names of the generators whose phase conditions were imposed.
        multipliers: the Lagrange multipliers μ of the last step (≈ 0 at convergence).
        seconds: wall time.
        system: the :class:`~sandbox.steady.system.SteadySystem` (for stability).
    """

    u: pde.ScalarField
    residuals: list[float]
    newton_iterations: int
    krylov_iterations: list[int]
    step_lengths: list[float] = field(default_factory=list)
    symmetries: list[str] = field(default_factory=list)
    multipliers: list[float] = field(default_factory=list)
    seconds: float = 0.0
    system: Any = None

    @property
    def residual(self) -> float:
        """‖F(u)‖/‖u‖ of the returned state."""
        return self.residuals[-1]


def bordered_solve(
    system: SteadySystem,
    jacobian,
    rhs: Array,
    directions: Array,
    rtol: float,
    preconditioner=None,
    max_krylov: int = 600,
) -> tuple[Array, Array, int, bool]:
    """(δ, μ, Krylov iterations, converged) of J δ + Σ μ_k g_k = rhs, ⟨g_k, δ⟩ = 0.

    GMRES in Krylov coordinates with the right preconditioner blockdiag(M, 1)
    (M: ``preconditioner``, default the system's M_s = (L − s)^{-1}). ``jacobian`` may be any linear
    map of grid values (J − σ for the shift-invert of :mod:`.stability`)."""
    precondition = preconditioner or system.shifted_inverse()
    m, n = len(directions), system.size
    if not np.any(rhs):
        return np.zeros(system.shape), np.zeros(m), 0, True
    columns = np.array([system.to_krylov(g) for g in directions]).reshape(m, n)

    def operator(z: Array) -> Array:
        delta = precondition(system.from_krylov(z[:n]))
        out = np.empty(n + m)
        out[:n] = system.to_krylov(jacobian(delta))
        if m:
            out[:n] += columns.T @ z[n:]
            out[n:] = columns @ system.to_krylov(delta)
        return out

    linear = scipy.sparse.linalg.LinearOperator((n + m, n + m), matvec=operator, dtype=float)
    b = np.concatenate([system.to_krylov(rhs), np.zeros(m)])
    count = [0]

    def counted(_residual: float) -> None:
        count[0] += 1

    solution, info = scipy.sparse.linalg.gmres(
        linear,
        b,
        rtol=rtol,
        atol=0.0,
        restart=min(RESTART, n + m),
        maxiter=max(1, -(-max_krylov // RESTART)),
        callback=counted,
        callback_type="pr_norm",
    )
    delta = precondition(system.from_krylov(solution[:n]))
    return delta, solution[n:], count[0], info == 0


def solve(
    pde_model,
    state: pde.ScalarField,
    *,
    tol: float = TOLERANCE,
    max_iterations: int = MAX_ITERATIONS,
    phase_conditions: bool = True,
    forcing: tuple[float, float] = (1e-12, 1e-2),
    verbose: bool = False,
) -> SteadyState:
    """The steady state of ``pde_model`` nearest ``state`` by Newton–Krylov.

    Args:
        pde_model: a :class:`~sandbox.models.base.WrinklingPDE` with ``nonlinear_jvp``.
        state: the guess (e.g. a time-integrated state).
        tol: stop when ‖F(u)‖/‖u‖ ≤ tol.
        max_iterations: most Newton steps.
        phase_conditions: impose ⟨δ, G_k u⟩ = 0 for the surface's symmetry generators.
        forcing: (η_min, η_max) of the GMRES tolerance η_k = clip(r_k, η_min, η_max).
        verbose: print a line per iteration.

    Returns:
        the :class:`SteadyState`.

    Raises:
        NewtonError: no convergence in ``max_iterations``, a failed line search or a
            non-finite residual; the message and ``history`` hold the residuals.
    """
    started = time.perf_counter()
    system = SteadySystem(pde_model, state.grid)
    u = system.project(state.data)
    rate = system.rate(u)
    residuals = [system.residual(u, rate)]
    krylov: list[int] = []
    steps: list[float] = []
    names: list[str] = []
    multipliers = np.zeros(0)
    if not np.isfinite(residuals[0]):
        raise NewtonError("the guess has a non-finite rate", residuals)
    while residuals[-1] > tol:
        if len(krylov) >= max_iterations:
            msg = f"Newton did not reach ‖F‖/‖u‖ ≤ {tol:g} in {max_iterations} iterations"
            raise NewtonError(msg, residuals)
        directions, names = (
            symmetry_directions(system, u) if phase_conditions else (np.zeros((0,)), [])
        )
        eta = float(np.clip(residuals[-1], *forcing))
        delta, multipliers, iterations, _ = bordered_solve(
            system, system.jacobian(u), -rate, directions, eta, system.preconditioner(u)
        )
        krylov.append(iterations)
        merit = system.norm(rate)
        step = 1.0
        while True:
            trial = u + step * delta
            trial_rate = system.rate(trial)
            trial_merit = system.norm(trial_rate)
            if np.isfinite(trial_merit) and trial_merit <= (1 - ARMIJO * step) * merit:
                break
            step /= 2
            if step < MIN_STEP:
                residuals.append(system.residual(trial, trial_rate))
                msg = (
                    "the line search found no decrease of ‖F‖ along the Newton direction "
                    f"(step down to {step * 2:.1e}): the guess is too far from a steady state"
                )
                raise NewtonError(msg, residuals)
        u, rate = trial, trial_rate
        steps.append(step)
        residuals.append(system.residual(u, rate))
        if verbose:
            print(
                f"newton {len(krylov):2d}: residual {residuals[-1]:.3e}, "
                f"{iterations} Krylov iterations, step {step:g}, symmetries {names}"
            )
    if phase_conditions and not krylov:  # converged as given: name its symmetries
        _, names = symmetry_directions(system, u)
    u_field = SurfaceScalarField(state.grid, u, label="u")
    return SteadyState(
        u=u_field,
        residuals=residuals,
        newton_iterations=len(krylov),
        krylov_iterations=krylov,
        step_lengths=steps,
        symmetries=names,
        multipliers=[float(mu) for mu in multipliers],
        seconds=time.perf_counter() - started,
        system=system,
    )
