r"""Newton–Krylov for steady states F(u) = P(Lu + N(u)) = 0, with phase conditions.

Each Newton step solves the bordered system (Lagrange multipliers μ for the m
symmetry directions g_k, an area-orthonormal basis of span{G_k u} at the current u,
:mod:`.symmetry`)

    [ J(u)   g ] [δ]   [−F(u)]
    [ gᵀW    0 ] [μ] = [  0  ],        J(u)v = P(Lv + N'(u)v) (exact, matrix-free),

so the correction is orthogonal to the group orbit and J's null directions are gone:
Newton converges quadratically to the state on the orbit nearest the guess. The system
is solved by GMRES (scipy.sparse.linalg.gmres) in the coordinates √w f, right-
preconditioned by blockdiag(M, 1), M ≈ J(u)^{-1} of :meth:`.system.SteadySystem.preconditioner`,
to the forcing tolerance η_k = clip(max(r_k max(1, η_max/r_0), tol/(2 r_k)), η_min, η_max)
(r_k the relative residual, r_0 the guess's: η_k ∝ ‖F_k‖ keeps the convergence
quadratic; the factor max(1, η_max/r_0) makes the first step's η_max where the guess is
already close (r_0 < η_max: a time-integrated guess, r_0 ~ 1e-4, was solved to 1e-4 at
once), and tol/(2 r_k) stops solving past what the stopping test needs: η_k r_k ≲ tol/2).
A backtracking line search on ‖F‖ (Armijo, halving the step) safeguards the steps far
from the solution.

The residual reported per iteration is ‖F(u)‖/‖u‖ (area-weighted RMS of both);
:class:`NewtonError` carries the history when Newton does not converge.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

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


@dataclass(frozen=True)
class Border:
    """k extra unknowns q and k extra equations bordering J:

        J δ + Σ_j c_j q_j = rhs,        ∫ r_i δ dω + Σ_j D_ij q_j = e_i.

    Phase conditions are the border c = r = g_k (the symmetry directions), D = 0, e = 0:
    q are then the Lagrange multipliers μ. Pseudo-arclength continuation adds the
    parameter (:mod:`.continuation`: c = ∂F/∂p, r = the tangent's state part).

    Attributes:
        columns: c_j, grid values, shape ``(k, n1, n2)``.
        rows: r_i, grid values, shape ``(k, n1, n2)``.
        corner: D, shape ``(k, k)``.
        values: e, shape ``(k,)``.
    """

    columns: Array
    rows: Array
    corner: Array
    values: Array

    @classmethod
    def phase(cls, directions: Array) -> Border:
        """The phase conditions ⟨g_k, δ⟩ = 0 with multipliers μ_k."""
        m = len(directions)
        return cls(directions, directions, np.zeros((m, m)), np.zeros(m))

    @property
    def size(self) -> int:
        return len(self.columns)

    def __add__(self, other: Border) -> Border:
        """Both borders: this one's unknowns first (the corner block diagonal)."""
        k, m = self.size, other.size
        corner = np.zeros((k + m, k + m))
        corner[:k, :k], corner[k:, k:] = self.corner, other.corner
        return Border(
            np.concatenate([self.columns, other.columns]),
            np.concatenate([self.rows, other.rows]),
            corner,
            np.concatenate([self.values, other.values]),
        )


class BorderedSolution(NamedTuple):
    """δ and the extra unknowns q of a :class:`Border`, the Krylov iterations, and
    whether GMRES reached its tolerance."""

    delta: Array
    extra: Array
    iterations: int
    converged: bool


def bordered_solve(
    system: SteadySystem,
    jacobian,
    rhs: Array,
    border: Border | None,
    rtol: float,
    preconditioner=None,
    max_krylov: int = 600,
) -> BorderedSolution:
    """δ and q of the bordered system of ``border`` (none: J δ = rhs).

    GMRES in Krylov coordinates with the right preconditioner blockdiag(M, 1)
    (M: ``preconditioner``, default the system's M_s = (L − s)^{-1}). ``jacobian`` may be
    any linear map of grid values (J − σ for the shift-invert of :mod:`.stability`)."""
    precondition = preconditioner or system.shifted_inverse()
    n = system.size
    if border is None:
        border = Border.phase(np.zeros((0, *system.shape)))
    k = border.size
    if not np.any(rhs) and not np.any(border.values):
        return BorderedSolution(np.zeros(system.shape), np.zeros(k), 0, True)
    columns = np.array([system.to_krylov(c) for c in border.columns]).reshape(k, n)
    rows = np.array([system.to_krylov(r) for r in border.rows]).reshape(k, n)

    def operator(z: Array) -> Array:
        delta = precondition(system.from_krylov(z[:n]))
        out = np.empty(n + k)
        out[:n] = system.to_krylov(jacobian(delta))
        if k:
            out[:n] += columns.T @ z[n:]
            out[n:] = rows @ system.to_krylov(delta) + border.corner @ z[n:]
        return out

    linear = scipy.sparse.linalg.LinearOperator((n + k, n + k), matvec=operator, dtype=float)
    b = np.concatenate([system.to_krylov(rhs), border.values])
    count = [0]

    def counted(_residual: float) -> None:
        count[0] += 1

    solution, info = scipy.sparse.linalg.gmres(
        linear,
        b,
        rtol=rtol,
        atol=0.0,
        restart=min(RESTART, n + k),
        maxiter=max(1, -(-max_krylov // RESTART)),
        callback=counted,
        callback_type="pr_norm",
    )
    delta = precondition(system.from_krylov(solution[:n]))
    return BorderedSolution(delta, solution[n:], count[0], info == 0)


def forcing_tolerance(
    residuals: Sequence[float], tol: float, forcing: tuple[float, float]
) -> float:
    """GMRES's relative tolerance of the next Newton step (module docstring): η_max at the
    guess, then ∝ the residual, never below tol/(2 r_k) (no oversolving)."""
    low, high = forcing
    first, last = residuals[0], residuals[-1]
    eta = last * max(1.0, high / first) if first > 0 else high
    return float(np.clip(max(eta, 0.5 * tol / last if last > 0 else high), low, high))


def _deflation_factor(system: SteadySystem, u: Array, known, deflation) -> float:
    """η(u) = Π_k (‖u − u_k‖^{-q} + σ) (1 without known states)."""
    power, shift = deflation
    return float(np.prod([system.rms(u - k) ** -power + shift for k in known]))


def _deflation_slope(system: SteadySystem, u: Array, delta: Array, known, deflation) -> float:
    """⟨∇ log η(u), δ⟩ = Σ_k −q ‖d_k‖^{-q-2} ⟨d_k, δ⟩ / (‖d_k‖^{-q} + σ), d_k = u − u_k
    (⟨·,·⟩ the area mean, as ‖·‖)."""
    power, shift = deflation
    slope = 0.0
    for k in known:
        d = u - k
        size = system.rms(d)
        along = system.inner(d, delta) / system.area
        slope += -power * size ** (-power - 2) * along / (size**-power + shift)
    return slope


def solve(
    pde_model,
    state: pde.ScalarField,
    *,
    tol: float = TOLERANCE,
    max_iterations: int = MAX_ITERATIONS,
    phase_conditions: bool = True,
    forcing: tuple[float, float] = (1e-12, 1e-2),
    deflate: Sequence[Array] = (),
    deflation: tuple[float, float] = (2.0, 1.0),
    verbose: bool = False,
) -> SteadyState:
    """The steady state of ``pde_model`` nearest ``state`` by Newton–Krylov.

    With ``deflate`` (known steady states u_k), Newton runs on the deflated residual
    G(u) = η(u) F(u), η = Π_k (‖u − u_k‖^{-q} + σ) ((q, σ) = ``deflation``, ‖·‖ the
    area RMS; Farrell, Birkisson & Funke 2015), whose zeros are F's other zeros: the step
    is F's Newton step δ scaled by 1/(1 − ⟨∇ log η, δ⟩) (Sherman–Morrison on the rank-one
    term of G's Jacobian), and the line search decreases η‖F‖.

    Args:
        pde_model: a :class:`~sandbox.models.base.WrinklingPDE` with ``nonlinear_jvp``.
        state: the guess (e.g. a time-integrated state).
        tol: stop when ‖F(u)‖/‖u‖ ≤ tol.
        max_iterations: most Newton steps.
        phase_conditions: impose ⟨δ, G_k u⟩ = 0 for the surface's symmetry generators.
        forcing: (η_min, η_max) of the GMRES tolerance
            η_k = clip(max(r_k max(1, η_max/r_0), tol/(2 r_k)), η_min, η_max).
        deflate: steady states to deflate (none: plain Newton).
        deflation: (q, σ): the power and shift of the deflation operator.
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
            symmetry_directions(system, u)
            if phase_conditions
            else (np.zeros((0, *system.shape)), [])
        )
        eta = forcing_tolerance(residuals, tol, forcing)
        delta, multipliers, iterations, _ = bordered_solve(
            system,
            system.jacobian(u),
            -rate,
            Border.phase(directions),
            eta,
            system.preconditioner(u),
        )
        krylov.append(iterations)
        delta = delta / (1.0 - _deflation_slope(system, u, delta, deflate, deflation))
        merit = system.norm(rate) * _deflation_factor(system, u, deflate, deflation)
        step = 1.0
        while True:
            trial = u + step * delta
            trial_rate = system.rate(trial)
            trial_merit = system.norm(trial_rate) * _deflation_factor(
                system, trial, deflate, deflation
            )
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
