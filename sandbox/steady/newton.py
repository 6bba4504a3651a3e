r"""Newton–Krylov for steady states F(u) = P(Lu + N(u)) = 0, with phase conditions.

Each Newton step solves the bordered system (Lagrange multipliers μ for the m
symmetry directions g_k, an area-orthonormal basis of span{G_k u} at the current u,
:mod:`.symmetry`)

    [ J(u)   g ] [δ]   [−F(u)]
    [ gᵀW    0 ] [μ] = [  0  ],        J(u)v = P(Lv + N'(u)v) (exact, matrix-free),

so the correction is orthogonal to the group orbit and J's null directions are gone:
Newton converges quadratically to the state on the orbit nearest the guess. The system
is solved by GMRES (scipy.sparse.linalg.gmres) in the coordinates √w f, right-
preconditioned by the block elimination of [M⁻¹ g; gᵀW 0] (:func:`bordered_solve`),
M ≈ J(u)^{-1} of :meth:`.system.SteadySystem.preconditioner`, to the forcing tolerance
η_k = clip(max(r_k max(1, η_max/r_0), tol/(2 r_k)), η_min, η_max)
(r_k the relative residual, r_0 the guess's: η_k ∝ ‖F_k‖ keeps the convergence
quadratic; the factor max(1, η_max/r_0) makes the first step's η_max where the guess is
already close (r_0 < η_max: a time-integrated guess, r_0 ~ 1e-4, was solved to 1e-4 at
once), and tol/(2 r_k) stops solving past what the stopping test needs: η_k r_k ≲ tol/2).
A backtracking line search on ‖F‖ (Armijo, halving the step) safeguards the steps far
from the solution.

Far from a steady state (a time-integrated state that is still coarsening, a random start)
the line search stalls or creeps: Newton's direction is no descent direction of ‖F‖
there. Then (``globalisation="auto"``, the default: where the line search fails, or has
shortened :data:`DAMPED_STEPS` steps in a row) :func:`solve` goes on by pseudo-transient
continuation (Kelley & Keyes, SIAM J. Numer. Anal. 35, 508 (1998)): implicit Euler steps
of the flow ∂t u = F(u) of growing length τ, each one Newton step of

    (J(u) − 1/τ) δ = −F(u)                (the same border: the steps stay off the orbit),

with τ_0 = 1/scale (scale: the linear part's size, :attr:`.system.SteadySystem.linear_extent`)
and the switched evolution relaxation, kept from shrinking on an accepted step,
τ_{k+1} = τ_k · g · max(1, ‖F(u_{k−1})‖/‖F(u_k)‖), g = :data:`PSEUDO_GAIN` (the residual
of a coarsening flow grows for a while, and plain SER then shrinks τ until the steps
follow the physical transient, hundreds of them): τ grows geometrically and the steps
become Newton's (once 1/τ is below
:data:`NEWTON_SHIFT` × scale the shift is dropped and the line search is back). A step
whose residual is not finite or grows by more than :data:`PSEUDO_GROWTH` is refused and
τ is divided by 4. Because it follows the gradient flow, it ends on a steady state the
flow reaches from the guess (a stable one, or a saddle only if the guess lies on its
stable manifold); with ``globalisation="pseudo_transient"`` it is used from the first step.

Those steps are linearised (one Newton step each) and τ grows on every accepted one, so
that on a slowly coarsening lattice they stop following the flow: a refused step is one
whose residual grows tenfold. ``globalisation="implicit_euler"`` solves each step instead
(:func:`_implicit_euler_step`: Newton on G(v) = F(v) − (v − u)/τ, each iteration
contracting ‖G‖, halved up to :data:`EULER_BACKTRACKS` times, to ‖G‖ ≤ :data:`EULER_RTOL`
‖F(u)‖ in at most :data:`EULER_ITERATIONS` iterations), refuses a step it cannot solve so
(τ / :data:`EULER_CUT`), and lets τ grow (SER, at least × :data:`EULER_GAIN`) only after a
step solved in at most :data:`EULER_EASY` iterations: the iterates then follow the
gradient flow (its steps are a gradient flow's minimising movements, where J − 1/τ is
negative definite), and end, as τ → ∞, in Newton's quadratic convergence. Measured:
on the tests' 10 : 12.5 : 15 h ellipsoid (48 × 24, Eq. 34, random data at t = 3000) the
line search fails, "auto" converges after 87 pseudo-time steps whose residual jumps
between 1.3e-4 and 2.7e-3 (τ up to 1e9 and back, 15 s), "implicit_euler" after 47
(τ ≤ 650 until the last 4, 19 s; tests/test_steady_implicit_euler.py). On the 100k
ellipsoid (448 × 224, ``benchmarks/ellipsoid_hexagons_100k.py``) the flow itself does
not settle in reach: from t = 7000 (76 disclinations) its rate falls to a minimum at
t ≈ 56000 (RMS ∂t u / RMS u = 4.8e-6), near a saddle (2 unstable eigenvalues of J,
+1.5e-5 and +2.2e-6), and grows again as the state leaves it; J there has three
eigenvalues −1.0e-7, −4.7e-7, −1.1e-6 whose modes are 94–97 % the pattern's rigid
rotations (symmetries of a sphere that the triaxial surface breaks weakly), and Newton's
step, 3.8 ‖u‖, is 96 % along the softest: far beyond the linear model, so Newton fails
there too (``benchmarks/ellipsoid_soft_modes.py``).

The residual reported per iteration is ‖F_⊥(u)‖/‖u‖ (area-weighted RMS of both), F_⊥ = F
− Σ_k ⟨F, g_k⟩ g_k the rate transverse to the group orbit: the bordered system solves
F(u) + Σ_k μ_k g_k = 0, whose solutions are the relative equilibria. Where the grid
keeps the symmetry exactly (the plane's translations, the axial rotation of a torus) a
relative equilibrium of a gradient flow is steady (F = 0); where it breaks it (on the
sphere's Gauss grid the products of the nonlinear terms alias, so rotations about x and
y are symmetries of the continuous equation only) the state drifts along its orbit at
the speed ‖F − F_⊥‖/‖u‖ (:attr:`SteadyState.drift`: 5e-8 for an R = 8 state on 64 × 32
from random data), which Newton on ‖F‖ could never remove. :class:`NewtonError` carries
the history when Newton does not converge.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
import pde
import scipy.linalg
import scipy.sparse.linalg

from geometries.fields import SurfaceScalarField

from .subspace import Subspace, subspace_of
from .symmetry import symmetry_directions
from .system import SteadySystem, one_blas_thread, rebuild_budget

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
PATIENCE = 2.0
"""A solve with a kept preconditioner that has not converged after this × its rebuild
budget (:func:`.system.rebuild_budget` of its tolerance) goes on with a fresh one, for the
residual left (:func:`bordered_solve`'s ``refresh``): a stale M costs at most that many
iterations and a build, and what they reached is kept (a restart from zero, the rule
until stop 38, gave the same counts along the R = 60 h unstable branch's folds, points
34–36 resumed: [12, 29, 9], [11, 29, 18, 13], [15, 30, 43]; a patience of 1 or 0.5 there
gave [12, 37, 11] … and [12, 39, 8] …: the counts above 30 are the fresh M's, near the
folds, not a stale one's). The budget rule judges M by the solve before, and along the
R = 60 h unstable hexagons a corrector step moves u by up to 180 % of its RMS: with a rule
that kept M longer, one solve with an M kept after a 23-iteration solve took 204
iterations (fresh: 15–35); with this patience that point took 72 CPU s instead of 90."""
GLOBALISATIONS = ("auto", "line_search", "pseudo_transient", "implicit_euler")
"""How :func:`solve` reaches the basin of Newton's convergence (module docstring)."""
MAX_PSEUDO_STEPS = 300
"""Most pseudo-transient steps of :func:`solve`."""
NEWTON_SHIFT = 1e-8
"""A pseudo-transient shift 1/τ below this × scale is dropped: the steps are Newton's."""
DAMPED_STEPS = 3
"""After this many shortened Newton steps in a row ``"auto"`` turns to pseudo-time steps."""
FLOOR_RESIDUAL = 1e-9
"""A residual this small that no step reduces is the rounding floor of the discrete F (6e-13
on the tests' 32 × 20 plane), not a guess outside Newton's basin. Above it a stall is a
soft mode (Newton creeping from 5e-8 to 3.4e-8 on the R = 40 h hexagons of Table I): the
pseudo-time steps go on there."""
STALL_STEPS = 3
"""... when this many steps in a row have not halved it."""
PSEUDO_GAIN = 1.5
"""τ grows by at least this factor on every accepted pseudo-transient step."""
SHIFT_LEVELS = 8.0
"""Pseudo-transient preconditioners are built at shifts scale · 8^k only (k ≤ 0)."""
PSEUDO_GROWTH = 10.0
"""A pseudo-transient step whose residual grows by more than this is refused."""
EULER_RTOL = 0.1
"""``"implicit_euler"``: a pseudo-time step is solved, ‖G(v)‖ ≤ this × ‖F(u)‖ (G of
:func:`_implicit_euler_step`) ..."""
EULER_ITERATIONS = 4
"""... in at most this many Newton iterations, each contracting ‖G‖ (else it is refused
and τ divided by :data:`EULER_CUT`)."""
EULER_BACKTRACKS = 3
"""... where a full iteration does not decrease ‖G_⊥‖, it is halved up to this many times."""
EULER_GAIN = 2.0
"""τ grows by at least this factor after a step solved in at most :data:`EULER_EASY`
iterations ..."""
EULER_EASY = 2
"""... (more: τ is kept)."""
EULER_CUT = 4.0
"""A refused implicit Euler step is retried with τ divided by this."""


class NewtonError(RuntimeError):
    """Newton did not converge; ``history`` holds the residual of every iterate and
    ``state`` the last iterate's grid values (None where there was none)."""

    def __init__(self, message: str, history: list[float], state: Array | None = None):
        shown = ", ".join(f"{r:.3e}" for r in history)
        super().__init__(f"{message}; residual ‖F(u)‖/‖u‖ per iteration: [{shown}]")
        self.history = list(history)
        self.state = state


@dataclass
class SteadyState:
    """What :func:`solve` found.

    Attributes:
        u: the steady state (a :class:`~geometries.fields.SurfaceScalarField`).
        residuals: ‖F_⊥(u)‖/‖u‖ (the rate transverse to the symmetry orbit; ‖F‖/‖u‖
            without phase conditions) of the guess and of every Newton iterate.
        drift: ‖F(u) − F_⊥(u)‖/‖u‖ of the returned state: its speed along the orbit of
            the continuous symmetries where the grid breaks them (module docstring).
        newton_iterations: Newton steps taken.
        krylov_iterations: GMRES iterations of each Newton step.
        step_lengths: the line search's step of each Newton step (1: a full step; 0 for a
            pseudo-transient step).
        pseudo_steps: pseudo-transient steps among the iterations (0: plain Newton).
        pseudo_times: the pseudo-time step τ of each of them.
        euler_iterations: ``"implicit_euler"``: the Newton iterations that solved each
            pseudo-time step (empty otherwise).
        symmetries: names of the generators whose phase conditions were imposed.
        subspace: the invariant subspace Newton ran in (None: the full space).
        multipliers: the Lagrange multipliers μ of the last step (≈ 0 at convergence).
        seconds: wall time.
        system: the :class:`~sandbox.steady.system.SteadySystem` (for stability).
    """

    u: pde.ScalarField
    residuals: list[float]
    newton_iterations: int
    krylov_iterations: list[int]
    drift: float = 0.0
    step_lengths: list[float] = field(default_factory=list)
    pseudo_steps: int = 0
    pseudo_times: list[float] = field(default_factory=list)
    euler_iterations: list[int] = field(default_factory=list)
    symmetries: list[str] = field(default_factory=list)
    multipliers: list[float] = field(default_factory=list)
    seconds: float = 0.0
    system: Any = None
    subspace: str | None = None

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
    refresh=None,
) -> BorderedSolution:
    """δ and q of the bordered system of ``border`` (none: J δ = rhs).

    GMRES in Krylov coordinates on A = [J C; R D], right-preconditioned by the block
    elimination of its approximation [M⁻¹ C; R D] (M: ``preconditioner``, default the
    system's M_s = (L − s)^{-1}):

        P [x; y] = [w − (M C) q; q],   w = M x,   q = S⁻¹ (y − R w),   S = D − R M C,

    so that A P = 1 where M = J⁻¹: the border's k unknowns are eliminated exactly (k
    applications of M per solve, for M C) instead of being left to GMRES, as
    blockdiag(M, 1) left them. ``jacobian`` may be any linear map of grid values (J − σ
    for the shift-invert of :mod:`.stability`).
    ``refresh``: None, or a kept M's (:meth:`.SteadySystem.kept_preconditioner`): after
    :data:`PATIENCE` × :func:`.system.rebuild_budget` iterations without converging, the
    residual left is solved for with the M ``refresh()`` builds at this state and added
    (the iterations count both stages)."""
    precondition = preconditioner or system.shifted_inverse()
    n = system.size
    if border is None:
        border = Border.phase(np.zeros((0, *system.shape)))
    k = border.size
    if not np.any(rhs) and not np.any(border.values):
        return BorderedSolution(np.zeros(system.shape), np.zeros(k), 0, True)
    columns = np.array([system.to_krylov(c) for c in border.columns]).reshape(k, n)
    rows = np.array([system.to_krylov(r) for r in border.rows]).reshape(k, n)

    def bordered(delta: Array, extra: Array) -> Array:  # A (δ, q), Krylov coordinates
        out = np.empty(n + k)
        out[:n] = system.to_krylov(jacobian(delta))
        if k:
            out[:n] += columns.T @ extra
            out[n:] = rows @ system.to_krylov(delta) + border.corner @ extra
        return out

    b = np.concatenate([system.to_krylov(rhs), border.values])
    count = [0]

    def counted(_residual: float) -> None:
        count[0] += 1

    def run(eliminate, right: Array, tolerance: float, limit: int, restart: int):
        """GMRES on A P z = right, at most ``limit`` iterations; (δ, q) = P z and info."""
        linear = scipy.sparse.linalg.LinearOperator(
            (n + k, n + k), matvec=lambda z: bordered(*eliminate(z)), dtype=float
        )
        z, info = scipy.sparse.linalg.gmres(
            linear,
            right,
            rtol=tolerance,
            atol=0.0,
            restart=min(restart, n + k, max(limit, 1)),
            maxiter=max(1, -(-limit // restart)),
            callback=counted,
            callback_type="pr_norm",
        )
        return (*eliminate(z), info)

    eliminate = _elimination(system, border, rows, precondition)
    if refresh is None:
        delta, extra, info = run(eliminate, b, rtol, max_krylov, RESTART)
        return BorderedSolution(delta, extra, count[0], info == 0)
    # a kept M: one restart cycle of PATIENCE × its budget, then (not converged: M is
    # stale) the residual's correction with the M refresh() builds here, so that the
    # first stage's iterations are not lost
    patience = max(1, math.ceil(PATIENCE * rebuild_budget(rtol)))
    delta, extra, info = run(eliminate, b, rtol, min(patience, max_krylov), patience)
    if info == 0 or count[0] >= max_krylov:
        return BorderedSolution(delta, extra, count[0], info == 0)
    left = b - bordered(delta, extra)
    size, remaining = np.linalg.norm(b), np.linalg.norm(left)
    if not remaining > rtol * size:  # converged after all (GMRES's estimate was above)
        return BorderedSolution(delta, extra, count[0], bool(np.isfinite(remaining)))
    eliminate = _elimination(system, border, rows, refresh())
    more, extra_more, info = run(
        eliminate, left, rtol * size / remaining, max_krylov - count[0], RESTART
    )
    return BorderedSolution(delta + more, extra + extra_more, count[0], info == 0)


def _elimination(system: SteadySystem, border: Border, rows: Array, precondition):
    """z = [x; y] (Krylov coordinates; y the border's k unknowns) ↦ (δ, q) = P z, the
    block elimination of :func:`bordered_solve` with M = ``precondition``; S is solved by
    least squares where it is singular to working precision. M C is applied by the
    uncounted M where the preconditioner has one (``uncounted``,
    :meth:`.SteadySystem.preconditioner`): a kept M is rebuilt after a solve that applied
    it more often than its budget, and these k applications say nothing of its age."""
    n, k = system.size, border.size

    def plain(z: Array) -> tuple[Array, Array]:  # blockdiag(M, 1)
        return precondition(system.from_krylov(z[:n])), z[n:]

    if not k:
        return plain
    uncounted = getattr(precondition, "uncounted", precondition)
    applied = np.array([uncounted(c) for c in border.columns])  # M c_j, grid values
    schur = border.corner - rows @ np.array([system.to_krylov(a) for a in applied]).T
    if not np.all(np.isfinite(schur)):  # M broke down: GMRES's result shows it, not a raise
        return plain
    if np.linalg.cond(schur) > 1 / np.finfo(float).eps:  # singular: least squares
        solve = np.linalg.pinv(schur).__matmul__
    else:
        solve = functools.partial(scipy.linalg.lu_solve, scipy.linalg.lu_factor(schur))

    def apply(z: Array) -> tuple[Array, Array]:
        w = precondition(system.from_krylov(z[:n]))
        q = solve(z[n:] - rows @ system.to_krylov(w))
        return w - np.tensordot(q, applied, axes=1), q

    return apply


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


@one_blas_thread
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
    globalisation: str = "auto",
    max_pseudo_steps: int = MAX_PSEUDO_STEPS,
    subspace: str | None = None,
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
        max_iterations: most Newton steps in a row (after the last pseudo-transient one).
        phase_conditions: impose ⟨δ, G_k u⟩ = 0 for the surface's symmetry generators.
        forcing: (η_min, η_max) of the GMRES tolerance
            η_k = clip(max(r_k max(1, η_max/r_0), tol/(2 r_k)), η_min, η_max).
        deflate: steady states to deflate (none: plain Newton).
        deflation: (q, σ): the power and shift of the deflation operator.
        globalisation: one of :data:`GLOBALISATIONS`: ``"auto"`` (the line search, and
            pseudo-transient continuation where it stalls), ``"line_search"`` (give up
            where it stalls), ``"pseudo_transient"`` (from the first step). With
            ``deflate`` the line search alone (pseudo-time steps would follow the flow
            into the deflated states).
        max_pseudo_steps: most pseudo-transient steps, refused ones included.
        subspace: None, or one of :data:`.subspace.SUBSPACES`: ``"axisymmetric"`` solves
            among the θ1-independent u of a surface of revolution (:mod:`.subspace`: the
            guess, every update and the Krylov vectors restricted to the θ1 mean; a guess
            that is not axisymmetric is restricted with a warning). The residual is the
            full F's.
        verbose: print a line per iteration.

    Returns:
        the :class:`SteadyState`.

    Raises:
        ValueError: an unknown ``globalisation``;
            :class:`~.subspace.SubspaceError`: a ``subspace`` that is unknown or that
            the surface does not have.
        NewtonError: no convergence in ``max_iterations`` (or ``max_pseudo_steps``), a
            failed line search (``"line_search"``) or a non-finite residual; the message
            and ``history`` hold the residuals.
    """
    if globalisation not in GLOBALISATIONS:
        msg = f"globalisation: {globalisation!r} is not one of {', '.join(GLOBALISATIONS)}"
        raise ValueError(msg)
    if deflate:  # pseudo-time steps follow the flow, into the very states deflated
        if globalisation in ("pseudo_transient", "implicit_euler"):
            msg = f"globalisation: {globalisation!r} cannot deflate; use 'auto'"
            raise ValueError(msg)
        globalisation = "line_search"
    started = time.perf_counter()
    restricted = subspace_of(state.grid, subspace)
    system = SteadySystem(pde_model, state.grid)
    _, scale = system.linear_extent
    u = system.project(state.data)
    if restricted is not None:
        u = restricted.guess(u)
    rate = system.rate(u)
    residuals: list[float] = []
    directions, names, drift = _measure(system, u, rate, phase_conditions, restricted, residuals)
    krylov: list[int] = []
    steps: list[float] = []
    pseudo_times: list[float] = []
    attempts = 0  # pseudo-transient steps tried, refused ones included
    newton_steps = 0  # Newton steps since the last pseudo-transient one
    damped = 0  # Newton steps in a row that the line search shortened
    multipliers = np.zeros(0)
    if not np.isfinite(residuals[0]):
        raise NewtonError("the guess has a non-finite rate", residuals)
    euler = globalisation == "implicit_euler"
    euler_iterations: list[int] = []  # Newton iterations of each implicit Euler step
    shift = scale if globalisation in ("pseudo_transient", "implicit_euler") else 0.0  # 1/τ
    while residuals[-1] > tol:
        if not shift and newton_steps >= max_iterations:
            msg = f"Newton did not reach ‖F‖/‖u‖ ≤ {tol:g} in {max_iterations} iterations"
            raise NewtonError(msg, residuals, u)
        if shift and attempts >= max_pseudo_steps:
            msg = (
                f"pseudo-transient continuation did not reach ‖F‖/‖u‖ ≤ {tol:g} in "
                f"{max_pseudo_steps} steps"
            )
            raise NewtonError(msg, residuals, u)
        eta = forcing_tolerance(residuals, tol, forcing)
        if euler:  # an implicit Euler step of length τ = 1/shift, solved
            attempts += 1
            stepped = _implicit_euler_step(system, u, rate, shift, directions, eta, restricted)
            if stepped is None:
                shift *= EULER_CUT  # refused: a shorter pseudo-time step
                continue
            trial, trial_rate, iterations, inner, multipliers = stepped
            trial_residual = system.residual(
                trial, transverse_rate(system, trial, trial_rate, directions)[0]
            )
            step, newton_steps = 0.0, 0
            pseudo_times.append(1.0 / shift)
            euler_iterations.append(inner)
            if inner <= EULER_EASY:  # switched evolution relaxation, at least EULER_GAIN
                shift /= max(EULER_GAIN, residuals[-1] / max(trial_residual, 1e-300))
            shift = max(shift, NEWTON_SHIFT * scale)  # there the steps are Newton's
            krylov.append(iterations)
            u, rate = trial, trial_rate
            steps.append(step)
            directions, names, drift = _measure(
                system, u, rate, phase_conditions, restricted, residuals
            )
            if residuals[-1] > tol and shift <= NEWTON_SHIFT * scale and _stalled(residuals):
                raise _floor_error(residuals, tol, u)
            if verbose:
                print(
                    f"newton {len(krylov):2d}: residual {residuals[-1]:.3e}, "
                    f"{iterations} Krylov iterations, implicit Euler step {pseudo_times[-1]:.3g} "
                    f"({inner} Newton iterations), symmetries {names}"
                )
            continue
        # shift: (J − 1/τ) δ = −F, one implicit Euler step of length τ; else Newton's
        delta, multipliers, iterations = _shifted_solve(
            system, u, -rate, shift, directions, eta, restricted
        )
        delta = delta / (1.0 - _deflation_slope(system, u, delta, deflate, deflation))
        if shift:
            attempts += 1
            trial = u + delta
            trial_rate = system.rate(trial)
            trial_residual = system.residual(
                trial, transverse_rate(system, trial, trial_rate, directions)[0]
            )
            if not (
                np.isfinite(trial_residual) and trial_residual <= PSEUDO_GROWTH * residuals[-1]
            ):
                shift *= 4.0  # refused: a shorter pseudo-time step
                continue
            step, newton_steps = 0.0, 0
            pseudo_times.append(1.0 / shift)
            # switched evolution relaxation, never shrinking τ on an accepted step (the
            # residual of a coarsening flow grows for a while, and τ must not follow it)
            shift *= min(1.0, trial_residual / residuals[-1]) / PSEUDO_GAIN
            if shift < NEWTON_SHIFT * scale:
                shift = 0.0
        else:
            found = _line_search(system, u, rate, delta, directions, deflate, deflation)
            if found is None:
                if _stalled(residuals):
                    raise _floor_error(residuals, tol, u)
                if globalisation == "line_search":
                    trial = u + MIN_STEP * delta
                    trial_rate = system.rate(trial)
                    trial_rate = transverse_rate(system, trial, trial_rate, directions)[0]
                    residuals.append(system.residual(trial, trial_rate))
                    msg = (
                        "the line search found no decrease of ‖F‖ along the Newton direction "
                        f"(step down to {MIN_STEP:.1e}): the guess is too far from a steady "
                        "state"
                    )
                    raise NewtonError(msg, residuals, u)
                shift = scale  # go on by pseudo-transient continuation from here
                continue
            step, trial, trial_rate = found
            newton_steps += 1
            damped = damped + 1 if step < 1 else 0
            if globalisation == "auto" and damped >= DAMPED_STEPS and not _stalled(residuals):
                shift, damped = scale, 0  # outside Newton's basin: pseudo-time steps next
        krylov.append(iterations)
        u, rate = trial, trial_rate
        steps.append(step)
        directions, names, drift = _measure(
            system, u, rate, phase_conditions, restricted, residuals
        )
        if step and residuals[-1] > tol and _stalled(residuals):  # Newton steps only: a
            raise _floor_error(residuals, tol, u)  # pseudo-time transient may creep slowly
        if verbose:
            kind = f"pseudo-time step {pseudo_times[-1]:.3g}" if not step else f"step {step:g}"
            print(
                f"newton {len(krylov):2d}: residual {residuals[-1]:.3e}, "
                f"{iterations} Krylov iterations, {kind}, symmetries {names}, "
                f"multipliers {np.array2string(np.asarray(multipliers), precision=2)}"
            )
    u_field = SurfaceScalarField(state.grid, u, label="u")
    return SteadyState(
        u=u_field,
        residuals=residuals,
        newton_iterations=len(krylov),
        krylov_iterations=krylov,
        drift=drift,
        step_lengths=steps,
        pseudo_steps=len(pseudo_times),
        pseudo_times=pseudo_times,
        euler_iterations=euler_iterations,
        symmetries=names,
        multipliers=[float(mu) for mu in multipliers],
        seconds=time.perf_counter() - started,
        system=system,
        subspace=subspace,
    )


def _implicit_euler_step(
    system: SteadySystem,
    u: Array,
    rate: Array,
    shift: float,
    directions: Array,
    eta: float,
    restricted: Subspace | None,
) -> tuple[Array, Array, int, int, Array] | None:
    """The implicit Euler step v of length τ = 1/``shift`` from u, solved:

        G(v) = F(v) − (v − u)/τ = 0        (transverse to the orbit at u: the border),

    by Newton from v = u, (J(v) − 1/τ) d = −G(v) by GMRES (tolerance ``eta``, the
    preconditioner of J − 1/τ at v, kept across iterations and steps: :mod:`.system`),
    to ‖G_⊥(v)‖ ≤ :data:`EULER_RTOL` ‖F_⊥(u)‖ in at most :data:`EULER_ITERATIONS`
    iterations, each decreasing ‖G_⊥‖. Returns (v, F(v), GMRES iterations, Newton
    iterations, the last multipliers), or None where the step is not solved so (then
    τ is too long for the nonlinearity: the caller shortens it). For τ → ∞ the step is
    Newton's on F."""
    size = system.norm(transverse_rate(system, u, rate, directions)[0])
    v, g = u, rate
    g_size, total = size, 0
    for inner in range(1, EULER_ITERATIONS + 1):
        delta, multipliers, iterations = _shifted_solve(
            system, v, -g, shift, directions, eta, restricted
        )
        total += iterations
        for _ in range(EULER_BACKTRACKS + 1):  # the full step, then halved ones
            trial = v + delta
            trial_rate = system.rate(trial)
            trial_g = trial_rate - shift * (trial - u)
            trial_size = system.norm(transverse_rate(system, trial, trial_g, directions)[0])
            if np.isfinite(trial_size) and trial_size < g_size:
                break
            delta = 0.5 * delta
        else:
            return None
        v, g, g_size = trial, trial_g, trial_size
        if g_size <= EULER_RTOL * size:
            return v, trial_rate, total, inner, multipliers
    return None


def _shifted_solve(
    system: SteadySystem,
    u: Array,
    rhs: Array,
    shift: float,
    directions: Array,
    eta: float,
    restricted: Subspace | None,
) -> tuple[Array, Array, int]:
    """(J(u) − ``shift``) δ = ``rhs`` with the phase conditions' border, by GMRES to
    ``eta`` with the kept preconditioner of J − shift (shift 0: Newton's J), in
    ``restricted``'s subspace where one is given: (δ, multipliers, GMRES iterations)."""
    jacobian = system.jacobian(u)
    operator, kept_shift = jacobian, None
    if shift:
        kept_shift = _preconditioner_shift(shift, system.linear_extent[1])

        def operator(v: Array) -> Array:
            return jacobian(v) - shift * system.project(v)

    through = None if restricted is None else restricted.operator
    preconditioner, refresh = system.kept_preconditioner(u, kept_shift, tol=eta, through=through)
    if restricted is not None:  # Krylov vectors and updates in the subspace
        operator = restricted.operator(operator)
        rhs = restricted.restrict(rhs)
    delta, multipliers, iterations, _ = bordered_solve(
        system, operator, rhs, Border.phase(directions), eta, preconditioner, refresh=refresh
    )
    if restricted is not None:
        delta = restricted.restrict(delta)
    return delta, multipliers, iterations


def _preconditioner_shift(shift: float, scale: float) -> float | None:
    """The shift of the preconditioner serving J − ``shift``: ``shift`` rounded to a power
    of :data:`SHIFT_LEVELS` times ``scale`` (a build costs seconds on large grids, and M
    only has to approximate), None (J's own) once it is below scale/:data:`SHIFT_LEVELS`²."""
    if shift < scale / SHIFT_LEVELS**2:
        return None
    return scale * SHIFT_LEVELS ** round(np.log(shift / scale) / np.log(SHIFT_LEVELS))


def _measure(system, u: Array, rate: Array, phase_conditions, restricted, residuals: list):
    """The symmetry directions at an accepted iterate u (with their names), the drift along
    them, and ‖F_⊥(u)‖/‖u‖ appended to ``residuals``."""
    directions, names = _directions(system, u, phase_conditions, restricted)
    transverse, drift = transverse_rate(system, u, rate, directions)
    residuals.append(system.residual(u, transverse))
    return directions, names, drift


def _directions(
    system: SteadySystem, u: Array, phase_conditions: bool, subspace: Subspace | None = None
) -> tuple[Array, list[str]]:
    """The orthonormal symmetry directions g_k at u and their names (none without phase
    conditions; in a ``subspace``, their parts in it: :meth:`.subspace.Subspace.directions`,
    named as the generators where any is left)."""
    if not phase_conditions:
        return np.zeros((0, *system.shape)), []
    directions, names = symmetry_directions(system, u)
    if subspace is None:
        return directions, names
    kept = subspace.directions(system, directions)
    return kept, names if len(kept) else []


def transverse_rate(
    system: SteadySystem, u: Array, rate: Array, directions: Array
) -> tuple[Array, float]:
    """F_⊥ = F − Σ_k ⟨F, g_k⟩ g_k (``directions``: orthonormal g_k) and the drift
    ‖F − F_⊥‖/‖u‖ (module docstring)."""
    if not len(directions):
        return rate, 0.0
    along = np.tensordot([system.inner(rate, g) for g in directions], directions, axes=1)
    size = system.norm(u)
    return rate - along, (system.norm(along) / size if size > 0 else 0.0)


def _line_search(
    system: SteadySystem, u: Array, rate: Array, delta: Array, directions, deflate, deflation
) -> tuple[float, Array, Array] | None:
    """(t, u + tδ, F(u + tδ)) of the first t = 1, 1/2, ... ≥ :data:`MIN_STEP` that
    decreases the merit η‖F_⊥‖ by Armijo's rule (F_⊥ transverse to the orbit at u);
    None where none does."""
    merit = system.norm(transverse_rate(system, u, rate, directions)[0])
    merit *= _deflation_factor(system, u, deflate, deflation)
    step = 1.0
    while step >= MIN_STEP:
        trial = u + step * delta
        trial_rate = system.rate(trial)
        trial_merit = system.norm(transverse_rate(system, trial, trial_rate, directions)[0])
        trial_merit *= _deflation_factor(system, trial, deflate, deflation)
        if np.isfinite(trial_merit) and trial_merit <= (1 - ARMIJO * step) * merit:
            return step, trial, trial_rate
        step /= 2
    return None


def _floor_error(residuals: Sequence[float], tol: float, state: Array) -> NewtonError:
    """The refusal of a tolerance below the rounding floor (:data:`FLOOR_RESIDUAL`)."""
    best = min(residuals)
    msg = (
        f"Newton stalled at ‖F‖/‖u‖ ≈ {best:.1e} above tol = {tol:g}: no step reduces it, "
        f"the rounding floor of this grid and model; ask for a tolerance above it "
        f"(--tol {10 ** math.ceil(math.log10(best)):g})"
    )
    return NewtonError(msg, list(residuals), state)


def _stalled(residuals: Sequence[float]) -> bool:
    """At the rounding floor: small, and not halved over the last :data:`STALL_STEPS`."""
    if len(residuals) <= STALL_STEPS or residuals[-1] > FLOOR_RESIDUAL:
        return False
    return min(residuals[-STALL_STEPS:]) > 0.5 * min(residuals[:-STALL_STEPS])
