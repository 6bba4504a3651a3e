r"""Pseudo-arclength continuation of steady states in one parameter (issue 21, item 3).

A branch is a curve (u(s), p(s)) of zeros of F(u, p) = P(L_p u + N_p(u)), p a number the
model is built from (a scene key such as ``model.material.sigma_e``; :class:`Family`
builds the model of each p). From a point (u₀, p₀) with unit tangent τ₀ = (u̇₀, ṗ₀) the
next point is predicted at (u₀, p₀) + ds τ₀ and corrected by Newton's method on Keller's
pseudo-arclength system

    F(u, p) = 0,        n(u, p) = ⟨u̇₀, u − u₀⟩ + ṗ₀ (p − p₀) − ds = 0,

with the phase conditions of :mod:`.symmetry`. ⟨f, g⟩ = ∫ f g dω / |S| is the area mean,
so that u's part of the arclength weighs as its RMS whatever the surface's size. Each
Newton step solves the bordered system (:class:`~.newton.Border`)

    [ J    F_p   G ] [δu]   [−F]
    [ u̇₀ᵀ  ṗ₀    0 ] [δp] = [−n]
    [ Gᵀ   0     0 ] [μ ]   [ 0]

which stays regular at a simple fold, where J alone is singular. J v is exact (the
model's linearisation); F_p = ∂F/∂p is the central difference of F in p (F is affine in
the coefficients, and they are smooth in p). The tangent at a new point solves the same
matrix with right-hand side (0, 1, 0) and keeps the sense of the previous tangent.

Step control: a correction that needs more than :data:`MAX_CORRECTOR` Newton steps, whose
residual grows, or whose tangent turns by more than arccos(:data:`MIN_COSINE`) is
rejected and ds halved, down to ``min_step``; an easy one (≤ 3 steps, the tangent turned
by less than arccos(:data:`SMOOTH_COSINE`)) grows ds by :data:`GROWTH`, up to
``max_step``.

Special points between consecutive points a and c:

- a fold: ṗ changes sign;
- a branch point (a real eigenvalue through 0) or a Hopf point (a complex pair): the count
  of unstable modes (symmetry modes excluded, :mod:`.stability`) changes; in a step that
  also holds a fold, on the side of the located fold where it changes;
- two crossings of one eigenvalue within the step, which leave the count the same at a
  and c (a window of stability narrower than the step): where the cubic through the
  values and derivatives of an eigenvalue beside zero turns inside the step towards zero
  (:data:`HIDDEN_SHARE`), a regular point is added there, and the steps on each side of it
  are searched as above, up to :data:`MAX_PROBES` probes per step (:func:`_probe_at`).

Each is located on the arclength from a, on the test function dp/ds (fold) or Re λ_{m+1}
(branch/Hopf: the (m+1)-th eigenvalue, m the smaller count, which is stable on one side
and unstable on the other), to |Δs| ≤ ``locate_tol`` × ds, by the root of the polynomial
the bracket's ends fix (:func:`_locate_root`): for λ the cubic through its values and
derivatives (:func:`eigenvalue_slope`), for dp/ds the quadratic through its values and
the mean Δp/Δs; Illinois' regula falsi where that root leaves the bracket. The located
point is inserted into the branch before c, with its multiplicity: the eigenvalues that
sit together at the critical one there (2l + 1 where a degree l of the sphere's trivial
branch crosses), bounded by the change of the count across the step
(:func:`_multiplicity`).

Branch switching: :func:`switch_tangent` gives the tangent (φ, 0) along a critical
eigenvector at a located branch point, from which :func:`trace` follows the new branch;
:func:`deflated_solutions` (with :func:`~.newton.solve`'s ``deflate``) finds distinct
steady states at one parameter (Farrell, Birkisson & Funke 2015).

Invariant subspace: with ``Family(..., subspace="axisymmetric")`` (``continuation.subspace``)
the branch is followed among the θ1-independent states of a surface of revolution
(:mod:`.subspace`): the predicted and corrected states, every Newton update, the tangent and
the Krylov vectors are restricted to the θ1 mean, and the phase conditions with no part in
that subspace are dropped. The stability of each point, and so the branch and Hopf points,
are the full space's: the ring state's unstable modes m ≠ 0 are counted.

Library choice: pacopy was evaluated first. Its PyPI release (0.2.29) is proprietary (a
license manager, compiled code) and its GPL-3 sources (0.1) continue without phase
conditions, without eigenvalue-based detection and without branch switching; the
bordered Krylov solves here use scipy's ``gmres`` and ``eigs`` directly.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from geometries.fields import SurfaceScalarField

from .newton import TOLERANCE, Border, NewtonError, bordered_solve, solve, transverse_rate
from .stability import ZERO_TOL, Stability, stability
from .subspace import DIRECTION_RTOL, subspace_of
from .symmetry import symmetry_directions
from .system import PreconditionerCache, SteadySystem, one_blas_thread

Array = np.ndarray

MAX_CORRECTOR = 8
"""Most Newton steps of one correction before the step is halved."""
GROWTH = 1.5
"""Factor of ds after an easy correction (≤ 3 Newton steps)."""
MIN_COSINE = 0.7
"""Consecutive tangents must agree to this cosine (else the step jumped: halve it). A
fold turns the tangent by 90° within a short arclength: at R = 40 h the hexagon
branch's tangent turns by 37° over ds = 0.006 into its fold at Σe ≈ −0.2177, each step's
correction converging in 3 Newton steps; at 0.9 (25°) every step there was halved, down
to ds ~ 1e-3."""
SMOOTH_COSINE = 0.95
"""ds grows only after a step whose tangent turned by less than arccos of this (18°)."""
TANGENT_TOL = 1e-10
"""GMRES's relative residual for the tangent's bordered system."""
OVERSOLVE = 0.05
"""A corrector step's GMRES tolerance is at least this × tol / ‖F‖: the step leaves
about η‖F‖ + O(‖F‖²), and asking for far less than tol (η ∝ ‖F‖ alone: 33 iterations
to 1e-9 in the last step, at R = 60 h) only adds iterations."""
DERIVATIVE_STEP = 1e-6
"""Relative step of the central difference ∂F/∂p."""
HIDDEN_SHARE = 0.25
"""A step whose ends show no sign change of the eigenvalues beside zero is probed where
the cubic model of one (values and derivatives at the ends) has an extremum that crosses
zero, or comes within this share of the smaller end value of it (:func:`_probe_at`): a
window of stability narrower than a step has the same count at both ends (the R = 80 h
ring state on 576 × 288: stable over Σe ≈ 0.822 … 0.861, its pair within ±3e-7 of zero,
all inside one step from 0.820 to 1.005). A quarter, because the cubic is a model: a dip
it puts short of zero may reach it."""
MAX_PROBES = 3
"""Most probes per step (:func:`_step_points`). The cubic through a step's ends can put
the turn well off the true one: at R = 80 h on 576 × 288 the step 0.820 … 1.005 was
probed at 0.874 (the pair +1.3e-7 there), past the window that single steady states put
at 0.822 … 0.861; a second probe, in the half 0.820 … 0.874, models the dip with that
point's value and derivative."""
KINDS = ("fold", "branch", "hopf")
"""Kinds of special points."""


class ContinuationError(RuntimeError):
    """A branch could not be started (Newton failed at the start)."""


# --- the family of models --------------------------------------------------------------------
class Family:
    """The models of a parameter p on one grid: p ↦ model, F(u, p), ∂F/∂p.

    Args:
        model_at: p ↦ the model (a :class:`~sandbox.models.base.WrinklingPDE` with
            ``nonlinear_jvp``).
        grid: the surface grid.
        name: the parameter's name (for messages and files).
        subspace: None, or one of :data:`.subspace.SUBSPACES`: the branch is followed in
            that invariant subspace (``"axisymmetric"``: the θ1-independent states of a
            surface of revolution; the predicted and corrected states, every Newton
            update, the tangent and the Krylov vectors restricted to it, :mod:`.subspace`).
            The stability of each point is the full space's.

    Raises:
        SubspaceError: a ``subspace`` that is unknown or that the grid does not have.
    """

    def __init__(
        self,
        model_at: Callable[[float], Any],
        grid,
        name: str = "p",
        subspace: str | None = None,
    ):
        self.model_at = model_at
        self.grid = grid
        self.name = name
        self.subspace = subspace_of(grid, subspace)
        self._systems: dict[float, SteadySystem] = {}
        # one cache of preconditioners for the models of every p: a step's corrector
        # iterations, its tangent and its eigenvalues each see another p, and a rebuild
        # per p was most of a point's cost (five 6 s builds per point at R = 60 h)
        self._preconditioners = PreconditionerCache()

    def system(self, p: float) -> SteadySystem:
        """The :class:`SteadySystem` of the model at p (the last few are kept)."""
        p = float(p)
        if p not in self._systems:
            if len(self._systems) >= 8:
                self._systems.pop(next(iter(self._systems)))
            self._systems[p] = SteadySystem(self.model_at(p), self.grid, self._preconditioners)
        return self._systems[p]

    def model(self, p: float):
        return self.system(p).pde

    def parameter_derivative(self, u: Array, p: float) -> Array:
        """∂F/∂p at (u, p), the central difference with step DERIVATIVE_STEP × max(|p|, 1)."""
        h = DERIVATIVE_STEP * max(abs(p), 1.0)
        return (self.system(p + h).rate(u) - self.system(p - h).rate(u)) / (2 * h)

    def restrict(self, u: Array) -> Array:
        """Π u: grid values restricted to the subspace (u itself without one)."""
        return u if self.subspace is None else self.subspace.restrict(u)

    def restricted(self, linear: Callable[[Array], Array]) -> Callable[[Array], Array]:
        """v ↦ Π linear(Π v) (``linear`` itself without a subspace)."""
        return linear if self.subspace is None else self.subspace.operator(linear)

    def directions(self, system: SteadySystem, u: Array) -> Array:
        """The phase-condition directions at u (in the subspace: their parts in it)."""
        directions, _ = symmetry_directions(system, u)
        return directions if self.subspace is None else self.subspace.directions(system, directions)


# --- points of a branch ----------------------------------------------------------------------
@dataclass
class BranchPoint:
    """One steady state on a branch.

    Attributes:
        parameter: p.
        u: the state (grid values).
        tangent: (u̇, ṗ), unit in the area-mean norm.
        arclength: s from the branch's first point.
        step: the ds that reached it (0 for the first point).
        residual: ‖F(u)‖/‖u‖ (the RMS of F where u = 0).
        newton_iterations: Newton steps of its correction.
        krylov_iterations: GMRES iterations of each step.
        amplitude: max |u|.
        energy: the model's energy E(u).
        stability: its leading eigenvalues (None where not computed).
        kind: ``regular`` or the kind of special point it is.
        multiplicity: of a special point: eigenvalues crossing there.
        slopes: dλ/dσ of its index-th eigenvalue, once computed (:func:`eigenvalue_slope`).
    """

    parameter: float
    u: Array
    tangent: tuple[Array, float]
    arclength: float
    step: float
    residual: float
    newton_iterations: int
    krylov_iterations: list[int]
    amplitude: float
    energy: float
    stability: Stability | None = None
    kind: str = "regular"
    multiplicity: int = 0
    slopes: dict[int, float | None] = field(default_factory=dict, repr=False)

    @property
    def unstable_modes(self) -> int:
        return -1 if self.stability is None else self.stability.unstable_modes

    @property
    def stable(self) -> bool | None:
        return None if self.stability is None else self.stability.unstable_modes == 0


@dataclass
class SpecialPoint:
    """A located fold, branch point or Hopf point: its kind, parameter, index in the
    branch's points, the count of eigenvalues crossing, the critical eigenvalue, and
    whether the count is exact (False: every computed eigenvalue was unstable on one side,
    so more may cross: ask for more eigenvalues)."""

    kind: str
    parameter: float
    index: int
    multiplicity: int
    eigenvalue: complex
    exact: bool = True


@dataclass
class Branch:
    """The points of a branch in arclength order, its special points, and why it ended."""

    parameter: str
    points: list[BranchPoint] = field(default_factory=list)
    special: list[SpecialPoint] = field(default_factory=list)
    ended: str = ""
    seconds: float = 0.0


# --- one corrected point ---------------------------------------------------------------------
@dataclass
class _Correction:
    u: Array
    p: float
    residual: float
    iterations: int
    krylov: list[int]


def _mean(system: SteadySystem, f: Array, g: Array) -> float:
    return system.inner(f, g) / system.area


def correct(
    family: Family,
    anchor: tuple[Array, float],
    direction: tuple[Array, float],
    target: float,
    guess: tuple[Array, float],
    tol: float = TOLERANCE,
) -> _Correction | None:
    """Newton on F(u, p) = 0, ⟨r_u, u − u₀⟩ + r_p (p − p₀) = target, phase conditions.

    ``anchor`` is (u₀, p₀), ``direction`` (r_u, r_p): the tangent for the arclength
    condition (target ds), or (0, 1) to fix p = p₀ + target. Returns None where Newton
    does not converge in :data:`MAX_CORRECTOR` steps or its residual grows."""
    (u0, p0), (row_u, row_p) = anchor, direction
    u, p = family.restrict(np.array(guess[0], dtype=float)), float(guess[1])
    krylov: list[int] = []
    previous = math.inf
    for _ in range(MAX_CORRECTOR + 1):
        system = family.system(p)
        rate = system.rate(u)
        directions = family.directions(system, u)
        condition = _mean(system, row_u, u - u0) + row_p * (p - p0) - target
        # relative to the larger of u and the anchor: where a branch passes through u = 0
        # (a transcritical crossing of the trivial branch) ‖F‖/‖u‖ alone cannot be met;
        # F transverse to the symmetry orbit, as in Newton (relative equilibria, .newton)
        transverse = transverse_rate(system, u, rate, directions)[0]
        residual = system.rms(transverse) / (max(system.rms(u), system.rms(u0)) or 1.0)
        if not (np.isfinite(residual) and np.isfinite(condition)):
            return None
        done = residual <= tol and abs(condition) <= tol * max(abs(target), 1.0)
        if done:
            return _Correction(u, p, residual, len(krylov), krylov)
        if len(krylov) == MAX_CORRECTOR or (len(krylov) > 1 and residual > 2 * previous):
            return None
        previous = residual
        arclength = Border(
            family.restrict(family.parameter_derivative(u, p))[None],
            (family.restrict(row_u) / system.area)[None],
            np.array([[row_p]]),
            np.array([-condition]),
        )
        needed = OVERSOLVE * tol / residual if residual > 0 else 1.0
        eta = float(np.clip(max(residual, needed), 1e-12, 1e-2))
        preconditioner, refresh = system.kept_preconditioner(u, tol=eta, through=family.restricted)
        solved = bordered_solve(
            system,
            family.restricted(system.jacobian(u)),
            family.restrict(-rate),
            arclength + Border.phase(directions),
            eta,
            preconditioner,
            refresh=refresh,
        )
        krylov.append(solved.iterations)
        u = family.restrict(system.project(u + solved.delta))
        p = p + float(solved.extra[0])
    return None


def _first_point(
    family: Family, system: SteadySystem, u0: Array, start: float, tol: float
) -> tuple[_Correction | None, str]:
    """The branch's first point by :func:`~.newton.solve` (pseudo-transient continuation
    where the line search stalls), for a start too far for :func:`correct`; (None, why)
    where that fails too."""
    subspace = None if family.subspace is None else family.subspace.name
    try:
        found = solve(
            family.model(start), SurfaceScalarField(system.grid, u0), tol=tol, subspace=subspace
        )
    except NewtonError as err:
        return None, str(err).split(";")[0]
    u = np.asarray(found.u.data, dtype=float)
    point = _Correction(u, start, found.residual, found.newton_iterations, found.krylov_iterations)
    return point, ""


def tangent(
    family: Family, u: Array, p: float, previous: tuple[Array, float]
) -> tuple[Array, float]:
    """The unit tangent (u̇, ṗ) of the branch at (u, p), in the sense of ``previous``:

    [J F_p G; u̇ₚᵀ ṗₚ 0; Gᵀ 0 0] (z, a, μ) = (0, 1, 0), then (z, a)/‖(z, a)‖."""
    system = family.system(p)
    row_u, row_p = previous
    directions = family.directions(system, u)
    border = Border(
        family.restrict(family.parameter_derivative(u, p))[None],
        (family.restrict(row_u) / system.area)[None],
        np.array([[row_p]]),
        np.array([1.0]),
    ) + Border.phase(directions)
    preconditioner, refresh = system.kept_preconditioner(
        u, tol=TANGENT_TOL, through=family.restricted
    )
    solved = bordered_solve(
        system,
        family.restricted(system.jacobian(u)),
        np.zeros(system.shape),
        border,
        TANGENT_TOL,
        preconditioner,
        refresh=refresh,
    )
    z, a = family.restrict(system.project(solved.delta)), float(solved.extra[0])
    size = math.sqrt(_mean(system, z, z) + a * a)
    return z / size, a / size


def _cosine(system: SteadySystem, first: tuple[Array, float], second: tuple[Array, float]) -> float:
    return _mean(system, first[0], second[0]) + first[1] * second[1]


# --- tracing ---------------------------------------------------------------------------------
@one_blas_thread
def trace(
    family: Family,
    state: Array,
    start: float,
    stop: float,
    step: float,
    *,
    max_points: int = 100,
    direction: int | None = None,
    max_step: float | None = None,
    min_step: float | None = None,
    eigenvalues: int = 8,
    tol: float = TOLERANCE,
    locate_tol: float = 1e-4,
    first_tangent: tuple[Array, float] | None = None,
    resume: list[BranchPoint] | None = None,
    on_point: Callable[[BranchPoint], None] | None = None,
    on_special: Callable[[SpecialPoint], None] | None = None,
) -> Branch:
    """Follow the branch through the steady state nearest ``state`` at p = ``start``.

    Args:
        family: the models of p.
        state: the guess at ``start`` (grid values or a field); on a branch point with
            ``first_tangent`` given, the steady state there.
        start, stop: the branch ends where p leaves the interval between them.
        step: the first arclength step ds (in units of p where the tangent is along p).
        max_points: most points (special points included).
        direction: +1 or −1, the sign of dp/ds at the start (default: towards ``stop``).
        max_step, min_step: bounds of ds (default 4 × and 1/1024 × ``step``).
        eigenvalues: leading eigenvalues per point (0: no stability, no branch points).
        tol: Newton's ‖F‖/‖u‖.
        locate_tol: a special point is located to this fraction of its step.
        first_tangent: the tangent at the start (branch switching: :func:`switch_tangent`).
        resume: the points of a branch computed before (its last two give the tangent).
        on_point, on_special: called with each point and special point as it is found
            (to stream them to a file).

    Raises:
        ContinuationError: Newton fails at the start.
    """
    started = time.perf_counter()
    if direction is None:
        direction = 1 if stop >= start else -1
    low, high = min(start, stop), max(start, stop)
    max_step = 4 * step if max_step is None else max_step
    min_step = step / 1024 if min_step is None else min_step
    branch = Branch(family.name)
    ds = step
    warm: list[Stability] = [p.stability for p in (resume or [])[-1:] if p.stability is not None]

    def keep(point: BranchPoint) -> None:
        branch.points.append(point)
        if on_point:
            on_point(point)

    def mark(
        point: BranchPoint, kind: str, multiplicity: int, eigenvalue: complex, exact: bool
    ) -> None:
        point.kind, point.multiplicity = kind, multiplicity
        if point.stability is not None:
            _count_without_crossing(point.stability, multiplicity)
        keep(point)
        index = len(branch.points) - 1
        special = SpecialPoint(kind, point.parameter, index, multiplicity, eigenvalue, exact)
        branch.special.append(special)
        if on_special:
            on_special(special)

    def describe(
        corrected: _Correction,
        tangent_: tuple[Array, float],
        s: float,
        ds_: float,
        with_stability: bool = True,
        near: BranchPoint | None = None,
    ) -> BranchPoint:
        model = family.model(corrected.p)
        u_field = SurfaceScalarField(family.grid, corrected.u, label="u")
        stable = None
        if eigenvalues and with_stability:
            # the eigenvectors of the last point (or of ``near``, the nearest one where a
            # special point is located) start the eigensolver: along a branch they are
            # close to this point's
            warm_start = near.stability if near is not None else None
            warm_start = warm_start or (warm[0] if warm else None)
            stable = stability(
                model,
                u_field,
                eigenvalues,
                system=family.system(corrected.p),
                start=warm_start.eigenvectors if warm_start else None,
            )
            warm[:] = [stable]
        return BranchPoint(
            parameter=corrected.p,
            u=corrected.u,
            tangent=tangent_,
            arclength=s,
            step=ds_,
            residual=corrected.residual,
            newton_iterations=corrected.iterations,
            krylov_iterations=corrected.krylov,
            amplitude=float(np.max(np.abs(corrected.u))),
            energy=float(model.energy(u_field)),
            stability=stable,
        )

    if resume:
        branch.points.extend(resume)
        current = resume[-1]
        previous = (np.zeros(current.u.shape), float(direction))
        if len(resume) > 1:  # the secant of the last two points gives the sense
            before = resume[-2]
            secant = (current.u - before.u, current.parameter - before.parameter)
            # unit, as a tangent: the tangent's border row is the previous tangent, and
            # the raw secant (length ds ~ 0.005 at R = 60 h) took GMRES 517 iterations
            size = math.sqrt(_cosine(family.system(current.parameter), secant, secant))
            previous = (secant[0] / size, secant[1] / size) if size > 0 else previous
            ds = current.step or step
        current.tangent = tangent(family, current.u, current.parameter, previous)
    else:
        u0 = np.asarray(getattr(state, "data", state), dtype=float)
        if family.subspace is not None:
            u0 = family.subspace.guess(u0)
        system = family.system(start)
        fixed = correct(
            family,
            (u0, start),
            (np.zeros(system.shape), 1.0),
            0.0,
            (system.project(u0), start),
            tol,
        )
        why = ""
        if fixed is None:  # outside the corrector's basin: Newton, globalised
            fixed, why = _first_point(family, system, u0, start, tol)
        if fixed is None:
            msg = (
                f"Newton found no steady state at {family.name} = {start:g} from the initial "
                f"state ({why}); start from a state closer to one (e.g. a time-integrated one)"
            )
            raise ContinuationError(msg)
        previous = first_tangent or (np.zeros(system.shape), float(direction))
        start_tangent = first_tangent or tangent(family, fixed.u, start, previous)
        current = describe(fixed, start_tangent, 0.0, 0.0)
        keep(current)

    while len(branch.points) < max_points:
        if not low - 1e-12 <= current.parameter <= high + 1e-12:
            branch.ended = f"{family.name} left [{low:g}, {high:g}]"
            break
        candidate = _step(family, current, ds, tol)
        if candidate is None:
            ds /= 2
            if ds < min_step:
                branch.ended = (
                    f"Newton failed at the smallest step ds = {ds * 2:.3g} after {family.name} = "
                    f"{current.parameter:.6g}: the branch may end or turn sharply there; lower "
                    "the continuation's step or raise max_points"
                )
                break
            continue
        corrected, new_tangent, cosine = candidate
        point = describe(corrected, new_tangent, current.arclength + ds, ds)
        _step_points(family, current, point, ds, tol, locate_tol, eigenvalues, describe, mark, keep)
        if len(branch.points) >= max_points:  # filled by the located special points
            branch.ended = f"max_points = {max_points} reached"
            break
        keep(point)
        current = point
        easy = corrected.iterations <= 3 and cosine >= SMOOTH_COSINE
        ds = min(max_step, ds * GROWTH) if easy else ds
    else:
        branch.ended = f"max_points = {max_points} reached"
    branch.seconds = time.perf_counter() - started
    return branch


def _step(
    family: Family, point: BranchPoint, ds: float, tol: float, start: BranchPoint | None = None
):
    """The corrected point at arclength ds from ``point``, its tangent and the cosine
    between the two tangents, or None.

    Newton starts from the prediction along the tangent of ``start`` (default ``point``;
    a point of the same step, at arclength s₁ along ``point``'s tangent τ₀): (u₁, p₁) +
    σ τ₁ with σ = (ds − s₁)/⟨τ₀, τ₁⟩, which reaches arclength ds to first order. A
    locator's trials start from the nearest point found: its correction is then small,
    also beside a simple branch point, where the bordered system is singular and Newton
    from ``point`` (0.039 away at the R = 60 h hexagons' second branch point) fails."""
    start = start or point
    u_dot, p_dot = start.tangent
    sigma = ds
    if start is not point:
        reached = start.arclength - point.arclength
        sigma = (ds - reached) / _cosine(
            family.system(start.parameter), point.tangent, start.tangent
        )
    guess = (start.u + sigma * u_dot, start.parameter + sigma * p_dot)
    corrected = correct(family, (point.u, point.parameter), point.tangent, ds, guess, tol)
    if corrected is None:
        return None
    new_tangent = tangent(family, corrected.u, corrected.p, point.tangent)
    cosine = _cosine(family.system(corrected.p), point.tangent, new_tangent)
    if cosine < MIN_COSINE:
        return None
    return corrected, new_tangent, cosine


def _count_without_crossing(found: Stability, multiplicity: int) -> None:
    """At a located special point its crossing modes, the ``multiplicity`` eigenvalues
    nearest zero, sit at zero to the location's accuracy (+4.9e-11 at the R = 40 h ring
    state's gain of stability, Σe = 2.0896): they are marginal, and the unstable count
    there leaves them out (so a stable stretch starts or ends at the located point).
    Only those within ZERO_TOL × scale of zero: where the crossing lies beyond the
    computed spectrum, the eigenvalues nearest zero are others, unstable beyond doubt
    (+1.1e-5 and +1.2e-5 at the R = 80 h ring state's branch point at Σe = 0.512, whose
    count of 6 is a lower bound)."""
    crossing = _nearest_zero_first(found)[:multiplicity]
    marginal = np.abs(found.eigenvalues[crossing]) <= ZERO_TOL * found.scale
    found.unstable_modes -= int(np.sum(found.counted()[crossing] & marginal))


def _nearest_zero_first(found: Stability) -> Array:
    """The indices of the eigenpairs that are not symmetry modes, nearest zero first."""
    candidates = np.flatnonzero(~found.symmetry)
    return candidates[np.argsort(np.abs(found.eigenvalues[candidates]), kind="stable")]


def _nearest_zero(point: BranchPoint) -> complex:
    """The eigenvalue nearest zero of a point that is not a symmetry mode (a fold's)."""
    return complex(point.stability.eigenvalues[_nearest_zero_first(point.stability)[0]])


def _spectrum_size(point: BranchPoint) -> int:
    """The computed eigenvalues of a point that are not symmetry modes."""
    return int(np.sum(~point.stability.symmetry))


def _crossing(point: BranchPoint, index: int) -> complex:
    """The index-th leading eigenvalue of a point that is not a symmetry mode."""
    found = point.stability
    values = found.eigenvalues[~found.symmetry]
    return complex(values[min(index, len(values) - 1)])


def eigenvalue_slope(family: Family, point: BranchPoint, index: int, reference) -> float | None:
    """dλ/ds of the index-th leading eigenvalue that is not a symmetry mode, s the
    arclength of a step along the unit tangent ``reference`` (τ₀), or None for a complex
    one.

    J is self-adjoint in the area inner product (a gradient flow), so the eigenvalue's
    derivative along the branch is Hellmann–Feynman's

        dλ/dσ = ⟨φ, J'[τ] φ⟩ / ⟨φ, φ⟩,   J'[τ] φ = d/dε J(u + ε u̇, p + ε ṗ) φ at ε = 0,

    σ the arclength and τ = (u̇, ṗ) the point's tangent; J'[τ] φ is the central difference
    of two exact Jacobian products (steps of DERIVATIVE_STEP × max(1, max |u|)). The step's
    s = ⟨τ₀, (u, p) − (u₀, p₀)⟩ grows by ⟨τ₀, τ⟩ per unit σ, which divides it. Two
    Jacobian products: a branch point's trials each cost an eigensolver run (70 products),
    and the derivative at both ends of the bracket lets the locator interpolate by a
    cubic (:func:`_model_root`). dλ/dσ is kept on the point (``slopes``): a step's end is
    the next step's start, and the probe and the locator ask for the same ones."""
    if index not in point.slopes:
        point.slopes[index] = _arclength_derivative(family, point, index)
    change = point.slopes[index]
    if change is None:
        return None
    return change / _cosine(family.system(point.parameter), reference, point.tangent)


def _arclength_derivative(family: Family, point: BranchPoint, index: int) -> float | None:
    """dλ/dσ of :func:`eigenvalue_slope` (None for a complex eigenvalue)."""
    found = point.stability
    values = found.eigenvalues[~found.symmetry]
    position = min(index, len(values) - 1)
    if abs(values[position].imag) > 1e-6 * found.scale:
        return None
    vector = found.eigenvectors[~found.symmetry][position]
    vector = (
        vector.real if np.linalg.norm(vector.real) >= np.linalg.norm(vector.imag) else vector.imag
    )
    system = family.system(point.parameter)
    u_dot, p_dot = point.tangent
    h = DERIVATIVE_STEP * max(1.0, point.amplitude)
    forward = family.system(point.parameter + h * p_dot).jacobian(point.u + h * u_dot)(vector)
    backward = family.system(point.parameter - h * p_dot).jacobian(point.u - h * u_dot)(vector)
    return system.inner(vector, forward - backward) / (2 * h * system.inner(vector, vector))


def _step_points(
    family, a, c, ds, tol, locate_tol, eigenvalues, describe, mark, keep, probes=MAX_PROBES
) -> int:
    """Mark and keep what lies between a and c, in arclength order: the special points
    (:func:`_locate_between`), and where :func:`_probe_at` suspects two crossings that the
    ends of the step hide, a regular point there (kept), with each side of it searched
    the same way, up to ``probes`` probes in all. Each special point is located to
    ``locate_tol`` × ds, the whole step's ds. Returns the probes left."""
    s = _probe_at(family, a, c) if eigenvalues and probes > 0 else None
    candidate = None
    if s is not None:
        nearest = a if s <= 0.5 * (c.arclength - a.arclength) else c
        candidate = _step(family, a, s, tol, nearest)
    if candidate is None:
        _locate_between(family, a, c, ds, tol, locate_tol, eigenvalues, describe, mark)
        return probes
    probe = describe(*candidate[:2], a.arclength + s, s, True, nearest)
    search = (ds, tol, locate_tol, eigenvalues, describe, mark, keep)
    probes = _step_points(family, a, probe, *search, probes - 1)
    keep(probe)
    return _step_points(family, probe, c, *search, probes)


def _probe_at(family: Family, a: BranchPoint, c: BranchPoint) -> float | None:
    """The arclength from a at which to probe the step from a to c for two crossings
    that its ends cannot show, or None (:data:`HIDDEN_SHARE`).

    The eigenvalues beside zero are a's least unstable and least stable ones (by sign,
    as the locator sees them). Each with the same sign at c and a real derivative at
    both ends (:func:`eigenvalue_slope`) is modelled by the cubic through its values and
    derivatives (:func:`_hermite`); where that cubic's extremum inside the step crosses
    zero, or comes within HIDDEN_SHARE of the smaller end value of it, the extremum is
    probed (of several, the one farthest towards zero, relative to its ends). A fold's
    step is left to the fold's own test."""
    if a.stability is None or c.stability is None or a.tangent[1] * c.tangent[1] < 0:
        return None
    width = c.arclength - a.arclength
    positive = int(np.sum(a.stability.eigenvalues[~a.stability.symmetry].real > 0))
    size = min(_spectrum_size(a), _spectrum_size(c))
    best: tuple[float, float] | None = None  # (share, t)
    for index in (positive - 1, positive):
        if not 0 <= index < size:
            continue
        f0, f1 = _crossing(a, index).real, _crossing(c, index).real
        if f0 * f1 <= 0:
            continue  # a sign change at the ends: the count's change shows it
        slopes = [eigenvalue_slope(family, point, index, a.tangent) for point in (a, c)]
        if None in slopes:
            continue  # a complex pair: its real part's derivative is not at hand
        cubic = _hermite(f0, f1, width * slopes[0], width * slopes[1])
        turns = np.roots(np.polyder(cubic))
        for t in turns[(np.abs(turns.imag) <= 1e-12) & (turns.real > 0) & (turns.real < 1)].real:
            share = math.copysign(1.0, f0) * np.polyval(cubic, t) / min(abs(f0), abs(f1))
            if share < HIDDEN_SHARE and (best is None or share < best[0]):
                best = (float(share), float(t))
    return None if best is None else best[1] * width


def _locate_between(family, a, c, ds, tol, locate_tol, eigenvalues, describe, mark) -> None:
    """Locate the folds and branch/Hopf points between a and c (module docstring) and mark
    them in arclength order. Where ṗ changes sign the fold is located first. Its own mode
    crosses zero there and is unstable on one side of it; the other changes of the count
    are branch points, located on the side of the fold where they happen
    (:func:`_fold_sides`): near a lattice's fold many modes may lose stability in the same
    step (the R = 60 h hexagons: 8 within 0.003 of Σe above their fold), and the edge of
    the stable stretch is then the branch point, not the fold."""
    fold = a.tangent[1] * c.tangent[1] < 0
    if not (fold or (eigenvalues and a.unstable_modes != c.unstable_modes)):
        return
    system = family.system(a.parameter)
    evaluated = [a, c]  # the points of this step: each trial starts from the nearest

    def at(s: float, with_stability: bool, sample) -> Sample | None:
        """The sample at arclength s from a: the correction starts from the nearest
        point of the step (:func:`_step`), and its eigensolver from that point's
        eigenvectors (the trials jump about the bracket: the last one's may be the
        farthest)."""
        nearest = min(evaluated, key=lambda p: abs(p.arclength - a.arclength - s))
        candidate = _step(family, a, s, tol, nearest)
        if candidate is None:
            return None
        point = describe(*candidate[:2], a.arclength + s, s, with_stability, nearest)
        evaluated.append(point)
        return sample(point)

    def branch_point(low: BranchPoint, high: BranchPoint) -> None:
        """Every change of the count between ``low`` and ``high`` (points of this step)
        located and marked in arclength order: the (m+1)-th eigenvalue's crossing first, m
        the smaller count; where fewer crossed there (its multiplicity) than the count
        changed by, the next index's crossing between it and the end where the count is
        larger (at the R = 60 h hexagons' lower edge: 3 modes at Σe = −0.1021, then 2 at
        −0.10246, before the fold at −0.10258)."""
        index = min(low.unstable_modes, high.unstable_modes)
        rising = high.unstable_modes > low.unstable_modes
        remaining = abs(high.unstable_modes - low.unstable_modes)
        found: list[tuple[BranchPoint, str, int, complex, bool]] = []
        if _crossing(low, index).real * _crossing(high, index).real >= 0:
            # nothing crosses: where every computed eigenvalue is unstable on both sides
            # of a fold (8 of 8 on the R = 60 h hexagons' unstable branch) the fold's own
            # mode lies beyond them, and _fold_sides may take the nearest one for it: a
            # search here found a "branch point" at the step's start (12 trials, 100 s)
            return

        def sample(point: BranchPoint) -> Sample:
            slope = eigenvalue_slope(family, point, index, a.tangent)
            return Sample(
                point.arclength - a.arclength, _crossing(point, index).real, slope, None, point
            )

        while True:
            located = _locate_root(
                lambda s: at(s, True, sample), sample(low), sample(high), locate_tol * abs(ds)
            )
            if located is None:
                break
            crossing = _crossing(located, index)
            complex_pair = abs(crossing.imag) > 1e-6 * located.stability.scale
            kind = "hopf" if complex_pair else "branch"
            multiplicity, exact = _multiplicity(
                kind, located, crossing, (0, remaining), (low, high)
            )
            found.append((located, kind, multiplicity, crossing, exact))
            remaining -= multiplicity
            index += multiplicity
            low, high = (located, high) if rising else (low, located)
            if remaining <= 0 or min(_spectrum_size(p) for p in (low, high)) <= index:
                break
            width = abs(high.arclength - low.arclength)
            same_sign = _crossing(low, index).real * _crossing(high, index).real >= 0
            if same_sign or width <= locate_tol * abs(ds):
                break  # no further crossing bracketed
        for located, kind, multiplicity, crossing, exact in sorted(
            found, key=lambda f: f[0].arclength
        ):
            mark(located, kind, multiplicity, crossing, exact)

    if not fold:
        branch_point(a, c)
        return

    def turning(point: BranchPoint) -> Sample:
        """dp/ds along the step (ṗ over the tangents' cosine), with p as its level."""
        slope = point.tangent[1] / _cosine(system, a.tangent, point.tangent)
        return Sample(point.arclength - a.arclength, slope, None, point.parameter, point)

    turn = _locate_root(
        lambda s: at(s, False, turning), turning(a), turning(c), locate_tol * abs(ds)
    )
    if turn is None:
        return
    if eigenvalues:  # a fold's test is the tangent: its stability is computed once, here
        corrected = _Correction(
            turn.u, turn.parameter, turn.residual, turn.newton_iterations, turn.krylov_iterations
        )
        turn = describe(corrected, turn.tangent, turn.arclength, turn.step)
        evaluated.append(turn)
    before, after = _fold_sides(a, turn, c) if eigenvalues else (False, False)
    if before:
        branch_point(a, turn)
    crossing = _nearest_zero(turn) if turn.stability is not None else 0j
    complete = all(p.stability is None or p.stability.complete for p in (a, turn))
    mark(turn, "fold", 1, crossing, complete)
    if after:
        branch_point(turn, c)


def _fold_sides(a: BranchPoint, turn: BranchPoint, c: BranchPoint) -> tuple[bool, bool]:
    """Whether the unstable count changes other than by the fold's own mode between a and
    the located fold ``turn``, and between it and c. At the fold its mode (the eigenvalue
    nearest zero) is not counted; it is unstable on a's side or on c's, whichever leaves
    fewer other changes (c's where both do as well)."""
    own = _nearest_zero_first(turn.stability)[0]
    at_turn = turn.unstable_modes - int(turn.stability.counted()[own])
    options = []
    for on_a in (False, True):  # the fold's mode unstable on c's side, or on a's
        own_a, own_c = a.unstable_modes - on_a, c.unstable_modes - (not on_a)
        if min(own_a, own_c) >= 0:
            options.append((own_a != at_turn, own_c != at_turn))
    return min(options, key=sum) if options else (True, True)


def _multiplicity(
    kind: str, point: BranchPoint, crossing: complex, counts, ends
) -> tuple[int, bool]:
    """The eigenvalues crossing at a located point, and whether the count is exact.

    The change of the unstable count between the bracket's ends counts every crossing in
    the step (a lower bound where an end's spectrum was incomplete). At the located point
    the crossing eigenvalues sit together at the critical one: the cluster of non-symmetry
    eigenvalues within ZERO_TOL × scale of it (10 × its distance from the axis where
    location left it off zero). A cluster short of the computed spectrum counts this
    point's crossing alone: it is the count where an end was incomplete (beyond the
    sphere's onset at degree l, l ± 1 turn unstable within the same step), and bounds the
    change from above where neither was (near-degenerate neighbours may fall inside the
    cluster's width). A cluster that reaches the last computed eigenvalue may be cut by
    it: the change where both ends' counts are complete (the plane's hexagons crossing
    u = 0, 4 zero modes at the end of the spectrum, 2 crossing), else its size, a lower
    bound (the next degree's crossing after the onset: 5 of its 2l' + 1 computed; at the
    R = 60 h hexagons, Σe = −0.102465, a pair at the end of the spectrum where the count
    rose by at least 5 over the step: the other crossings lie beyond the computed
    spectrum, wherever they are). (A fold counts
    as one: :func:`_locate_between` locates the count's changes beside it as branch
    points.)"""
    change = abs(counts[1] - counts[0])
    complete = all(p.stability is None or p.stability.complete for p in ends)
    found = point.stability
    if found is None or change == 0:
        return max(change, 1), complete
    values = found.eigenvalues[~found.symmetry]
    width = max(ZERO_TOL * found.scale, 10 * abs(crossing.real))
    if crossing.imag:  # a Hopf pair: the conjugate crosses with it, at the mirror image
        members = np.abs(values.real - crossing.real) <= width
    else:
        members = np.abs(values - crossing) <= width
    cluster = int(np.sum(members))
    if cluster == 0:
        return change, complete
    if members[-1]:  # cut by the end of the computed spectrum
        return (change, True) if complete else (cluster, False)
    return (min(change, cluster) if complete else cluster), True


@dataclass
class Sample:
    """A test function's value at arclength s from a step's start, with what a model of
    it between two samples may use: its derivative there (``slope``: a branch point's
    eigenvalue, :func:`eigenvalue_slope`) or its antiderivative (``level``: p, whose
    derivative is a fold's test); ``point`` is the branch point it was taken at."""

    s: float
    value: float
    slope: float | None = None
    level: float | None = None
    point: BranchPoint | None = None


def _hermite(f0: float, f1: float, d0: float, d1: float) -> list[float]:
    """The coefficients (t³ first) of the cubic on t ∈ [0, 1] with values f0, f1 and
    derivatives d0, d1 (in t) at its ends."""
    return [2 * f0 + d0 - 2 * f1 + d1, -3 * f0 - 2 * d0 + 3 * f1 - d1, d0, f0]


def _model_root(low: Sample, high: Sample) -> float | None:
    """The root between two samples of opposite signs of the polynomial their data fix:
    the cubic Hermite interpolant where both carry slopes, the quadratic with their values
    and the mean (level₁ − level₀)/(s₁ − s₀) where both carry levels; None where neither,
    or where the model has no root strictly between them (of several, the one nearest the
    chord's)."""
    h = high.s - low.s
    f0, f1 = low.value, high.value
    if low.slope is not None and high.slope is not None:
        coefficients = _hermite(f0, f1, h * low.slope, h * high.slope)
    elif low.level is not None and high.level is not None:
        mean = (high.level - low.level) / h
        curvature = 3 * (f0 + f1) - 6 * mean
        coefficients = [curvature, f1 - f0 - curvature, f0]
    else:
        return None
    roots = np.roots(coefficients)
    roots = roots[(np.abs(roots.imag) <= 1e-12) & (roots.real > 0) & (roots.real < 1)].real
    if roots.size == 0:
        return None
    chord = f0 / (f0 - f1)
    return low.s + h * float(roots[np.argmin(np.abs(roots - chord))])


def _locate_root(at, low: Sample, high: Sample, tol: float) -> BranchPoint | None:
    """The point where the test function of ``at`` (s ↦ a :class:`Sample`, or None where
    the correction failed) changes sign between ``low`` and ``high`` (None where their
    values have the same sign: nothing is bracketed), until the bracket is
    at most tol wide or the next estimate lies within tol of the last trial (it converges
    superlinearly: the trial's error is then below tol, and the trial that would only
    confirm it is saved: 16–33 CPU s at the R = 60 h hexagons' branch point).

    Each estimate is the root of the polynomial the bracket's ends fix
    (:func:`_model_root`: with the eigenvalue's derivative at both ends, a cubic, whose
    error falls with the bracket's width to the fourth power); else, or where that root
    leaves the bracket, Illinois' regula falsi (the chord, with the value of an end kept
    twice in a row halved). Where a correction fails (at a simple branch point the
    bordered system is itself singular: Newton slows down right at it) the trial moves
    halfway to an end of the bracket; the last point found is returned."""
    best = None
    if low.value * high.value > 0:
        return None
    scale = [1.0, 1.0]  # Illinois' factors of the two ends' values
    kept = 0  # the end kept by the last trial: −1 low, +1 high

    def estimate() -> float:
        s = _model_root(low, high)
        if s is None:
            f0, f1 = scale[0] * low.value, scale[1] * high.value
            s = high.s - f1 * (high.s - low.s) / (f1 - f0) if f1 != f0 else -math.inf
        inside = min(low.s, high.s) < s < max(low.s, high.s)
        return s if inside else 0.5 * (low.s + high.s)

    for _ in range(40):
        s = estimate()
        found = at(s)
        for end in (low.s, high.s, low.s, high.s):
            if found is not None:
                break
            s = 0.5 * (s + end)
            found = at(s)
        if found is None:
            return best
        best = found.point
        if found.value == 0:
            return best
        if (found.value > 0) == (high.value > 0):
            high, scale[1] = found, 1.0
            scale[0] = scale[0] / 2 if kept == -1 else 1.0
            kept = -1
        else:
            low, scale[0] = found, 1.0
            scale[1] = scale[1] / 2 if kept == 1 else 1.0
            kept = 1
        if abs(high.s - low.s) <= tol or abs(estimate() - s) <= tol:
            return best
    return best


# --- branch switching --------------------------------------------------------------------------
def switch_tangent(
    family: Family, point: BranchPoint, which: int = 0, sense: int = 1
) -> tuple[Array, float]:
    """The tangent (φ/‖φ‖, 0) along the ``which``-th critical eigenvector of a located
    branch point (the eigenvectors of the eigenvalues nearest zero that are not symmetry
    modes), in the sense ``sense`` (±1): the start of :func:`trace` on the new branch."""
    found = point.stability
    if found is None:
        raise ValueError("the point has no eigenvectors: compute its stability first")
    system = family.system(point.parameter)
    full = system.project(np.real(found.eigenvectors[_nearest_zero_first(found)[which]]))
    vector = family.restrict(full)
    size = _mean(system, vector, vector)
    if family.subspace is not None and size <= DIRECTION_RTOL**2 * _mean(system, full, full):
        msg = (
            f"the critical eigenvector {which} has no part in the subspace "
            f"{family.subspace.name!r}: the branch it starts leaves it; switch in a Family "
            "without the subspace"
        )
        raise ValueError(msg)
    return sense * vector / math.sqrt(size), 0.0
