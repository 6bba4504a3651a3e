"""What the stiff solvers share: py-pde integration, stepping loop, dt control, blow-up guard.

A :class:`StiffSolver` advances ∂t u = L u + N(u) of a
:class:`~sandbox.models.base.WrinklingPDE` in the coordinates of a
:class:`~sandbox.solvers.linear.LaplacianBasis` (spectral coefficients or finite-volume
cell values): the state stays there between steps, N is evaluated on the grid, and only
the result is transformed back. A scheme implements :meth:`StiffSolver.step`, which gets
N at the step's start from the stepping loop (where the stiffness is measured on the
same u, Δu, ∇u and the stabilising shift of :mod:`.shift` is chosen before the step).

The loop keeps a main sequence of steps (:mod:`.sequence`) that depends on the solver's
settings only; output times between two steps are reached by transient steps that
leave the solver as it was. Adaptive schemes return an error estimate with each step;
the step size follows the ladder dt0·2^(k/4) of :class:`~.sequence.StepLadder`.

A step that produces NaN, inf, or an amplitude above ``max_amplitude`` stops the run
with :class:`NumericalBlowupError`, which names the time, the step, dt and a remedy; the
state passed to the stepper keeps the last state within bounds.

Time-dependent models (``pde.explicit_time_dependence``, e.g. the ramps of
:class:`~sandbox.models.ramp.RampedPDE`) keep L constant and put the time dependence in
N(u, t): the loop sets :attr:`StiffSolver.t_step` to the start time of each step and a
scheme evaluates its stages with :meth:`StiffSolver.nonlinear` ``(c, at)``, ``at`` the
stage's offset from that start, so that ``nonlinear_rate(u, grid, ..., t=t_step + at)``
gets the stage's own time (the schemes then keep their order, tests/test_protocols.py).

Additive noise (``noise``: a :class:`~.noise.Noise`, the scene's ``model.noise``) enters
in one place for every scheme: :meth:`StiffSolver._accept` adds the increment of each
accepted main step to the scheme's deterministic result (and a frame between two steps
its Brownian bridge, the time-error estimate's shadow the same increments), see
:mod:`.noise`.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from collections.abc import Callable
from typing import Any, ClassVar

import numba as nb
import numpy as np
from pde.solvers import registered_solvers
from pde.solvers.base import SolverBase

from geometries.plugins import PluginRegistry

from .accuracy import TimeErrorEstimate
from .linear import LaplacianBasis, Polynomial, laplacian_basis
from .noise import Noise
from .sequence import NONLINEAR_STEP, MainSequence, StepLadder
from .shift import StabilizingShift

Array = np.ndarray


@nb.njit(cache=True)
def _largest_magnitude(u):  # pragma: no cover - compiled
    """max |u| of a 2-D array in one pass without a temporary (NaN where u has one)."""
    largest = 0.0
    n1, n2 = u.shape
    for i in range(n1):
        for j in range(n2):
            magnitude = abs(u[i, j])
            if magnitude != magnitude:
                return magnitude
            largest = max(largest, magnitude)
    return largest


def largest_magnitude(u: Array) -> float:
    """max |u| of grid values (NaN where u has one), read in the order of their layout
    (a mesh's vertex values (n,) as one row)."""
    u = np.asarray(u, dtype=float)
    if u.ndim != 2:
        u = u.reshape(1, -1)
    return float(_largest_magnitude(u.T if u.flags.f_contiguous else u))


class NumericalBlowupError(RuntimeError):
    """The solution stopped being finite or bounded; the last state within bounds is kept.

    ``t``, ``step``, ``dt``: the step that failed (its start time, its number, its size);
    ``last_state``, ``last_t``, ``last_step``: the grid values of the last state known to
    be finite and within max_amplitude, with that state's own time and step number."""

    def __init__(
        self,
        message: str,
        *,
        t: float,
        step: int,
        dt: float,
        last_state: Array | None = None,
        last_t: float | None = None,
        last_step: int | None = None,
    ):
        super().__init__(message)
        self.t, self.step, self.dt = t, step, dt
        self.last_state = last_state
        self.last_t = t if last_t is None else last_t
        self.last_step = step - 1 if last_step is None else last_step


class RunInterrupted(Exception):  # noqa: N818 (a requested stop, not an error)
    """A stop was requested (``should_stop``) and honoured between two steps.

    ``t``, ``step`` and ``last_state``: the last completed step, whose state the stepped
    field holds."""

    def __init__(self, message: str, *, t: float, step: int, last_state: Array):
        super().__init__(message)
        self.t, self.step, self.last_state = t, step, last_state


class StepFailureError(ArithmeticError):
    """Raised inside a step when its result cannot be used (the run is then stopped)."""


DEFAULT_RTOL = 1e-4
"""The adaptive tolerance of the stiff solvers where neither rtol nor tolerance is given."""


class StiffSolver(SolverBase):
    """Base of the sandbox's stiff solvers (registered with py-pde by ``name``).

    Args:
        pde: a :class:`~sandbox.models.base.WrinklingPDE`.
        adaptive: choose dt from an embedded error estimate (schemes that have one).
        rtol, atol: tolerances of the error estimate (RMS over the surface).
        tolerance: py-pde's name of the adaptive tolerance (its ``AdaptiveSolverBase``):
            the same as ``rtol`` (give one of them, or both equal).
        dt_min, dt_max: bounds of the adaptive step.
        max_amplitude: max |u| beyond which the run counts as blown up.
        stabilization: "auto" (shift the split by S = s0 − s1Δ where N is stiff at the
            step size, :mod:`.shift`), "off", or a fixed pair (s0, s1) ≥ 0.
        should_stop: called after every step; where it returns True the run stops there
            with :class:`RunInterrupted` (the runner's SIGINT and SIGTERM handling).
        time_error: the :class:`~.accuracy.TimeErrorEstimate` to keep (a runner passes
            one to read it per frame), True for one of the solver's own
            (:attr:`time_error`), False for none (no shadow steps).
        nonlinear_step: adaptive steps keep dt·σ ≤ this, σ the stiffness of N at the
            pattern's scale (:meth:`nonlinear_step_limit`); inf: no such bound.
        noise: additive white noise ξ, ⟨ξξ⟩ = σ² δ_S δ(t − t′), added once per accepted
            step after the deterministic one (:mod:`.noise`); None: none.
        preconditioner: CG's preconditioner where p(Δ)⁻¹ runs by CG (:mod:`.krylov`:
            finite volumes of general metrics, meshes): 'auto' (the grid's default) or
            one of :data:`.krylov.PRECONDITIONERS`; elsewhere without effect.
    """

    name: ClassVar[str] = ""
    order: ClassVar[int] = 1
    """Order of convergence of the scheme."""
    error_order: ClassVar[int | None] = None
    """Order of the embedded error estimate that adaptive steps follow (None: ``order``)."""
    needs_diagonal: ClassVar[bool] = False
    """True for schemes that need functions of hL (exponential integrators)."""
    supports_adaptive: ClassVar[bool] = False
    splits_stiffness: ClassVar[bool] = True
    """Whether ``stabilization`` applies (schemes with their own safeguard opt out)."""
    supports_time_dependence: ClassVar[bool] = True
    """Whether the scheme evaluates N(u, t) at its stage times (time-dependent models)."""

    def __init__(
        self,
        pde,
        *,
        backend: str = "auto",
        adaptive: bool = False,
        rtol: float | None = None,
        atol: float = 1e-8,
        dt_min: float = 1e-10,
        dt_max: float = math.inf,
        max_amplitude: float = 1e6,
        stabilization: str | tuple[float, float] = "auto",
        should_stop: Callable[[], bool] | None = None,
        time_error: TimeErrorEstimate | bool = True,
        nonlinear_step: float = NONLINEAR_STEP,
        tolerance: float | None = None,
        noise: Noise | None = None,
        preconditioner: str = "auto",
    ):
        super().__init__(pde, backend=backend)
        if noise is not None and not isinstance(noise, Noise):
            raise TypeError(f"noise={noise!r} must be a sandbox.solvers.noise.Noise or None")
        self.noise: Noise | None = noise if noise is not None and noise.active else None
        """The additive noise (None: a deterministic run)."""
        self._increments: dict[int, Array] = {}  # main step -> its noise (the shadow's)
        if tolerance is not None and rtol is not None and float(tolerance) != float(rtol):
            msg = (
                f"solver {self.name!r}: tolerance={tolerance!r} (py-pde's name) and "
                f"rtol={rtol!r} are the same option; give one of them"
            )
            raise ValueError(msg)
        if rtol is None:
            rtol = DEFAULT_RTOL if tolerance is None else tolerance
        from sandbox.models.base import WrinklingPDE

        if not isinstance(pde, WrinklingPDE):
            msg = (
                f"solver {self.name!r} needs a sandbox model (WrinklingPDE) with a linear "
                f"part L and a nonlinear rate N, not {type(pde).__name__}"
            )
            raise TypeError(msg)
        if adaptive and not self.supports_adaptive:
            adaptive_solvers = sorted(n for n, c in registered().items() if c.supports_adaptive)
            msg = (
                f"solver {self.name!r} has no error estimate for adaptive steps; adaptive "
                f"solvers: {adaptive_solvers}"
            )
            raise ValueError(msg)
        if pde.explicit_time_dependence and not self.supports_time_dependence:
            able = sorted(n for n, c in registered().items() if c.supports_time_dependence)
            msg = (
                f"solver {self.name!r} cannot step a time-dependent model (its N(u, t)); "
                f"use one of {able}"
            )
            raise ValueError(msg)
        self.adaptive = bool(adaptive)
        self.rtol, self.atol = float(rtol), float(atol)
        self.dt_min, self.dt_max = float(dt_min), float(dt_max)
        self.max_amplitude = float(max_amplitude)
        try:
            self.stabilization = StabilizingShift(stabilization, enabled=self.splits_stiffness)
        except ValueError as error:
            raise ValueError(f"solver {self.name!r}: stabilization={error}") from None
        self.should_stop = should_stop
        if time_error is True:
            time_error = TimeErrorEstimate()
        self.time_error: TimeErrorEstimate | None = time_error or None
        """The run's time-error estimate (None: not estimated)."""
        self.nonlinear_step = float(nonlinear_step)
        from .krylov import PRECONDITIONERS

        if preconditioner not in ("auto", *PRECONDITIONERS):
            msg = (
                f"solver {self.name!r}: preconditioner={preconditioner!r} is not valid; "
                f"use one of {['auto', *PRECONDITIONERS]}"
            )
            raise ValueError(msg)
        self.preconditioner = preconditioner
        """CG's preconditioner where the implicit solves run by CG (:mod:`.krylov`):
        'auto' (the grid's default: :func:`~.krylov.default_preconditioner`) or a name."""
        if not self.nonlinear_step > 0:
            raise ValueError(f"nonlinear_step={nonlinear_step!r} must be > 0 (inf: no bound)")
        # the stiffness of N is measured where the shift follows it, and where the
        # adaptive step is bounded by it
        self._measures = self.stabilization.auto or (
            self.adaptive and math.isfinite(self.nonlinear_step)
        )
        # set per stepper (make_stepper → prepare):
        self.grid: Any = None
        self.basis: LaplacianBasis | None = None
        self.unshifted: Polynomial = (0.0, 0.0, 0.0)
        """L = p(Δ) without the shift."""
        self.linear: Polynomial = (0.0, 0.0, 0.0)
        """L − S: what the schemes treat exactly."""
        self.dt_initial = 0.0
        self.ladder: StepLadder | None = None
        self._main: MainSequence | None = None
        self._returned: tuple[float, Array] | None = None  # what the stepper last handed out
        self._cache: dict[tuple[float, tuple[float, float]], dict[str, Array]] = {}
        self._transient_depth = 0
        self._keep_functions = False
        self._krylov_start: int | None = None  # CG iterations before this stepper
        self.t_step = 0.0
        """Start time of the step being taken (the time of N(u, t) at its stages)."""

    # --- what a scheme provides ---------------------------------------------------------------
    def prepare(self, grid, basis: LaplacianBasis) -> None:
        """Called once per stepper with the grid and its basis (precompute here)."""
        if self.needs_diagonal and not basis.diagonal:
            msg = (
                f"solver {self.name!r} needs a basis in which Δ is diagonal (spectral grids); "
                f"this {grid.method!r} grid of {grid.geometry!r} has none: use 'sbdf2' or "
                "'stabilized', which solve (I − dt L) with a sparse factorisation"
            )
            raise ValueError(msg)
        self.grid, self.basis = grid, basis
        krylov = getattr(basis, "krylov", None)  # CG on finite volumes of general metrics
        self._krylov_start = None
        if krylov is not None:
            from .krylov import default_preconditioner, solve_tolerance

            krylov.rtol = solve_tolerance(self.rtol)  # tied to the steps' error
            chosen = self.preconditioner
            if chosen == "auto":
                chosen = default_preconditioner(krylov.shape)
            if chosen != krylov.kind:  # the basis is shared: switch only where it differs
                krylov.use(chosen)
            self._krylov_start = krylov.iterations
        gamma0, gamma2, a = self.pde.linear_coefficients
        self.unshifted = (-a, gamma0, -gamma2)
        self.stabilization.restart()
        self._apply_shift()

    def step(self, coefficients: Array, dt: float, n_u: Array) -> tuple[Array, Array | None]:
        """One step of size dt from ``coefficients`` at time :attr:`t_step`, given ``n_u``
        = N + S there (the loop evaluates it): the new coefficients and an error estimate
        (or None). Stages evaluate N with ``self.nonlinear(c, at)`` at t_step + at."""
        raise NotImplementedError  # pragma: no cover - every registered scheme overrides

    def reset(self) -> None:
        """Forget history (multistep schemes): the next step starts afresh."""

    def noise_response(self, increment: Array, dt: float) -> Array:
        """What a noise increment ΔW (basis coordinates) adds to the state after the
        step of size dt just taken: ΔW itself for one-step schemes (u' = Φ_dt(u) + ΔW); a
        multistep scheme returns the response of its step to the forcing ΔW/dt (so that
        its history does not extrapolate the noise, :mod:`.imex`)."""
        return increment

    def perturbed(self) -> None:
        """The state the last step returned was changed after the step (the noise's
        increment): a scheme that keeps a quantity of it (the energy of ``stabilized``)
        refreshes it here."""

    # --- the stabilising shift S = s0 − s1Δ ------------------------------------------------------
    @property
    def shift(self) -> tuple[float, float]:
        """(s0, s1) of the shift S = s0 − s1Δ in use."""
        return self.stabilization.value

    def _apply_shift(self) -> None:
        """Split L − S and N + S: ``self.linear`` is what the schemes treat exactly."""
        s0, s1 = self.shift
        p0, p1, p2 = self.unshifted
        self.linear = (p0 - s0, p1 + s1, p2)
        self.info["stabilization"] = list(self.shift)

    def _follow_stiffness(self, dt: float) -> None:
        """The shift the measured stiffness needs at dt (auto mode), before the step."""
        if self.stabilization.follow(dt, self.basis.spectral_radius):
            self._apply_shift()
            self.reset()  # multistep history holds N + S of the old shift
            self.info["stabilization_raised"] = self.stabilization.raised
            self.info["stabilization_lowered"] = self.stabilization.lowered

    # --- shared pieces -------------------------------------------------------------------------
    def _nonlinear_unshifted(
        self, coefficients: Array, *, measure: bool = False, t: float | None = None
    ) -> Array:
        """forward(N(backward(c), t)) (t: :attr:`t_step` if None; only time-dependent
        models get it); with ``measure``, the model's stiffness on the same u, Δu, ∂u as
        well (where :class:`~.shift.StabilizingShift` wants it).

        In a diagonal basis Δu is backward(μ c) and ∂_α u comes from c where the basis
        offers it, which saves forward transforms."""
        if self.basis.diagonal:
            u, laplace_u, du = self.basis.fields(
                coefficients, self.pde.nonlinear_uses_laplace(), self.pde.nonlinear_uses_gradient()
            )
        else:
            u, laplace_u, du = self.basis.backward(coefficients), None, None
        amplitude = largest_magnitude(u)
        if not amplitude <= self.max_amplitude:  # also catches NaN
            if math.isnan(amplitude):
                raise StepFailureError("the solution is no longer finite (NaN)")
            msg = f"max |u| = {amplitude:.3g} exceeds max_amplitude={self.max_amplitude:g}"
            raise StepFailureError(msg)
        at = {"t": self.t_step if t is None else t} if self.pde.explicit_time_dependence else {}
        rate = self.pde.nonlinear_rate(u, self.grid, laplace_u=laplace_u, du=du, **at)
        if measure and self.stabilization.wants_measurement(amplitude, self.info["steps"]):
            stiffness = self.pde.nonlinear_stiffness(u, self.grid, laplace_u, du, **at)
            self.stabilization.stiffness = stiffness
        return self.basis.forward(rate)

    def _shifted(self, unshifted: Array, coefficients: Array) -> Array:
        """N + S c from N."""
        if self.shift == (0.0, 0.0):
            return unshifted
        s0, s1 = self.shift
        return unshifted + self.basis.apply((s0, -s1, 0.0), coefficients)

    def nonlinear(self, coefficients: Array, at: float = 0.0) -> Array:
        """N + S in basis coordinates at time t_step + ``at``: forward(N(backward(c), t)) + S c
        (the schemes' stages; ``at`` matters only for time-dependent models)."""
        t = self.t_step + at
        return self._shifted(self._nonlinear_unshifted(coefficients, t=t), coefficients)

    def functions(self, dt: float) -> dict[str, Array]:
        """Per-dt precomputed arrays (cached for ladder step sizes and shifts)."""
        key = (dt, self.shift)
        if key not in self._cache:
            if self._transient_depth and not self._keep_functions:  # an output step's size
                return self.precompute(dt)
            if len(self._cache) >= 16:
                self._cache.pop(next(iter(self._cache)))
            self._cache[key] = self.precompute(dt)
        return self._cache[key]

    def precompute(self, dt: float) -> dict[str, Array]:
        """Arrays a scheme needs for step size dt (override where useful)."""
        return {}

    def linear_eigenvalues(self) -> Array:
        """Eigenvalues of L per coefficient (diagonal bases only)."""
        return self.basis.values(self.linear)

    def _error_norm(self, error: Array, new: Array) -> float:
        """RMS error over the surface relative to atol + rtol × RMS of the new state.

        inf for a new state that is not finite or exceeds max_amplitude: the step is then
        rejected, so an accepted state is always in bounds."""
        u = self.basis.backward(new)
        if not largest_magnitude(u) <= self.max_amplitude:
            return math.inf
        err = self._area_rms(self.basis.backward(error))
        size = self._area_rms(u)
        scale = self.atol + self.rtol * size
        if scale == 0:  # atol = 0 and u ≡ 0: an exact step has no error, any other fails
            return 0.0 if err == 0 else math.inf
        return err / scale

    # --- py-pde interface ----------------------------------------------------------------------
    def make_stepper(self, state, dt: float | None = None):
        """``stepper(state, t_start, t_end) -> t_reached`` for py-pde's controller.

        The solver keeps its own sequence of steps (the *main* sequence: fixed dt from the
        start time, or the adaptive controller's choices), which depends on the solver's
        settings only. A call that asks for a time between two of its steps advances it to
        the last step before ``t_end`` and reaches ``t_end`` itself by a *transient* step
        from there, taken on a copy that leaves the solver as it was; the next call goes on
        from the main sequence. Saving frames or showing progress therefore never changes
        what is computed, and ``t_end`` is never overshot. If the state handed in is not
        the one this stepper returned (a tracker changed it, or a new start), the main
        sequence restarts from it."""
        self._cache.clear()  # per-dt functions belong to one grid and one model
        self.info.update({"steps": 0, "rejected": 0, "adaptive": self.adaptive})
        self.info["stochastic"] = self.noise is not None
        self._increments = {}
        self.prepare(state.grid, laplacian_basis(state.grid))
        self.dt_initial = float(dt) if dt is not None else 1e-2
        self.info["dt"] = self.dt_initial
        error_order = self.order if self.error_order is None else self.error_order
        self.ladder = StepLadder(self.dt_initial, self.dt_min, self.dt_max, error_order)
        self._main, self._returned = None, None
        self.reset()
        if self.time_error is not None:
            self.time_error.restart(self.order, self._rms)
        if self._measures:  # S for the first step, and the step's bound, from u(0)
            with contextlib.suppress(StepFailureError):  # out of bounds: the first step says so
                self._nonlinear_unshifted(self.basis.forward(state.data), measure=True)
            self._follow_stiffness(self.dt_initial)

        def stepper(state_, t_start: float, t_end: float) -> float:
            returned = self._returned
            if (
                self._main is None
                or returned is None
                or returned[0] != t_start
                or not np.array_equal(returned[1], state_.data)
            ):
                self.reset()  # a new start (or a changed state): no multistep history
                self._main = MainSequence(
                    self.basis.forward(state_.data), float(t_start), self.info["steps"]
                )
                if self.time_error is not None:
                    self.time_error.begin(self._main.coefficients, self._main.t, self._main.step)
            with np.errstate(over="ignore", invalid="ignore"):  # the guard reports these
                try:
                    if self.adaptive:
                        self._advance_adaptive(self._main, t_end)
                    else:
                        self._advance_fixed(self._main, t_end)
                    coefficients, t = self._reach(self._main, t_end)
                except (NumericalBlowupError, RunInterrupted) as stop:
                    state_.data[...] = stop.last_state
                    self._main = None
                    raise
            state_.data[...] = self.basis.backward(coefficients)
            self._returned = (t, state_.data.copy())
            return t

        return stepper

    def _interrupted(self, main: MainSequence) -> None:
        """Stop between two steps where ``should_stop`` asks for it (SIGINT, SIGTERM)."""
        if self.should_stop is not None and self.should_stop():
            raise RunInterrupted(
                f"stopped on request after step {main.step} at t={main.t:.6g}",
                t=main.t,
                step=main.step,
                last_state=self.basis.backward(main.coefficients),
            )

    def _main_step(
        self, main: MainSequence, dt: float, unshifted: Array | None = None
    ) -> tuple[Array, Array | None, Array]:
        """One step of the main sequence from its current state: N at the start (measuring
        the stiffness there), the shift it needs at dt, then the scheme's step. Returns
        the new state, the error estimate and N at the start (for a retry from there)."""
        self.t_step = main.t
        if unshifted is None:
            unshifted = main.rate
        if unshifted is None:  # a new start: its state is checked here
            unshifted = self._nonlinear_unshifted(main.coefficients, measure=self._measures)
        self._follow_stiffness(dt)
        n_u = self._shifted(unshifted, main.coefficients)
        new, error = self.step(main.coefficients, dt, n_u)
        return new, error, unshifted

    def _advance_fixed(self, main: MainSequence, t_end: float) -> None:
        """Steps of dt_initial, at times t0 + k·dt, while they do not pass t_end."""
        dt = self.dt_initial
        tolerance = 1e-9 * dt
        while True:
            t_next = main.t0 + (main.fixed_steps + 1) * dt
            if t_next > t_end + tolerance:
                return
            try:
                new, _, _ = self._main_step(main, dt)
            except StepFailureError as failure:  # a stage (maybe this state) is out of bounds
                self._blowup(str(failure), main, dt)
            self._accept(main, new, t_next, dt, fixed=True)
            self._interrupted(main)

    def _advance_adaptive(self, main: MainSequence, t_end: float) -> None:
        """Error-controlled steps, each of the controller's size, while they fit before
        t_end (a step is never shortened to land on t_end: :meth:`_reach` does that).
        A rejected step is retried from the same state with N there reused."""
        ladder = self.ladder
        unshifted = None
        while main.t + ladder.next <= t_end + 1e-9 * ladder.next:
            step_size = ladder.next
            try:
                new, error, unshifted = self._main_step(main, step_size, unshifted)
                ratio = self._error_norm(error, new)
            except StepFailureError as failure:  # a stage left the bounds: retry smaller
                if step_size <= self.dt_min:
                    self._blowup(str(failure), main, step_size, adaptive=True)
                new, ratio = None, math.inf
            if ratio <= 1.0:
                self._accept(main, new, main.t + step_size, step_size)
                unshifted = None
            else:
                self.info["rejected"] += 1
                if step_size <= self.dt_min:
                    self._blowup(
                        f"the error estimate {ratio:.3g} stays above tolerance at "
                        f"dt_min={self.dt_min:g}",
                        main,
                        step_size,
                        adaptive=True,
                    )
            ladder.propose(step_size, ratio)
            self.info["dt_last"] = ladder.cap(self.nonlinear_step_limit())
            if ratio <= 1.0:
                self._interrupted(main)

    def nonlinear_step_limit(self) -> float:
        """The largest adaptive step that still represents the slow dynamics of the state:
        :data:`~.sequence.NONLINEAR_STEP` / σ with σ = σ0 + σ1·k_c², where (σ0, σ1) is the
        measured stiffness of N (:meth:`~sandbox.models.base.WrinklingPDE.nonlinear_stiffness`:
        its coupling C and the coefficient D of Δ in N') and k_c² = −γ0/(2γ2) the pattern's
        wavenumber squared (0 where γ0 ≥ 0). The modes beyond the pattern's scale are damped
        by L and their stiffness is the shift's business; inf where N is not stiff."""
        if not (self.adaptive and math.isfinite(self.nonlinear_step)):
            return math.inf
        gamma0, gamma2, _ = self.pde.linear_coefficients
        k_squared = max(0.0, -gamma0 / (2 * gamma2)) if gamma2 > 0 else 0.0
        sigma0, sigma1 = self.stabilization.stiffness
        sigma = sigma0 + sigma1 * k_squared
        return self.nonlinear_step / sigma if sigma > 0 else math.inf

    def _accept(
        self, main: MainSequence, new: Array, t: float, dt: float, *, fixed: bool = False
    ) -> None:
        """Make ``new`` (reached at t by a step of dt) the main sequence's state once it is
        checked: N is evaluated on it (finite, max|u| ≤ max_amplitude; the next step
        starts from this N), so no state out of bounds is ever handed out, saved or
        stepped from. Then the time-error estimate sees the step."""
        self.info["steps"] += 1  # the count the stiffness measurements are scheduled by
        krylov = getattr(self.basis, "krylov", None)
        if krylov is not None and self._krylov_start is not None:  # shadow steps included
            self.info["krylov_iterations"] = krylov.iterations - self._krylov_start
        if self.noise is not None:  # ΔW of the step [main.t, t], after the scheme's step
            new = self._with_noise(new, main.step + 1, main.t, dt)
        self.t_step = t
        try:
            rate = self._nonlinear_unshifted(new, measure=self._measures)
        except StepFailureError as failure:
            self.info["steps"] -= 1  # the step is not taken
            self._blowup(str(failure), main, dt, start_ok=True)
        main.advance(new, t, rate, fixed=fixed)
        if self.time_error is not None:
            self.time_error.after_step(new, t, main.step, self._shadow)
            self.info["time_error_estimate"] = self.time_error.current

    def _with_noise(self, new: Array, step: int, t: float, dt: float) -> Array:
        """``new`` + ΔW of main step ``step`` ([t, t + dt]) in basis coordinates; the
        increment is kept for the time-error estimate's shadow of the current window."""
        increment = self.basis.forward(self.noise.increment(self.grid, t, dt))
        if self.time_error is not None:
            self._increments[step] = increment
            while len(self._increments) > 2 * self.time_error.shadow_steps:
                self._increments.pop(next(iter(self._increments)))
        self.perturbed()
        return new + self.noise_response(increment, dt)

    def _shadow_increments(self, doubled: int) -> list[Array] | None:
        """ΔW of each doubled step of the shadow that ends at the current main step: the
        sum of the increments of its two main steps (None: no noise)."""
        if self.noise is None:
            return None
        last = self._main.step
        steps = range(last - 2 * doubled + 1, last + 1)
        if any(k not in self._increments for k in steps):  # pragma: no cover - kept above
            raise RuntimeError("the noise of the time-error window was not kept")
        kept = [self._increments[k] for k in steps]
        return [kept[2 * j] + kept[2 * j + 1] for j in range(doubled)]

    def _shadow(self, start: Array, t_start: float, sizes: list[float]) -> Array | None:
        """The state after steps of ``sizes`` from ``start`` at t_start (the time-error
        estimate's shadow), on a copy that leaves the solver as it was; None where a
        step leaves the bounds. With noise each doubled step adds the increments of its
        two main steps (the same path: :mod:`.noise`)."""
        increments = self._shadow_increments(len(sizes))
        with self._transient():
            self._keep_functions = True  # the shadow's step size recurs: keep its functions
            self.reset()
            coefficients, t = start, t_start
            try:
                for k, size in enumerate(sizes):
                    self.t_step = t
                    coefficients, _ = self.step(coefficients, size, self.nonlinear(coefficients))
                    if increments is not None:
                        coefficients = coefficients + self.noise_response(increments[k], size)
                        self.perturbed()
                    t += size
            except StepFailureError:
                return None
        return coefficients if np.all(np.isfinite(coefficients)) else None

    def _rms(self, coefficients: Array) -> float:
        """Area-RMS of u from basis coordinates (the time-error estimate's norm)."""
        return self._area_rms(self.basis.backward(coefficients))

    def _area_rms(self, values: Array) -> float:
        """sqrt(∫ values² dω / ∫ dω) of grid values (the error norms of the solver)."""
        volumes = self.grid.cell_volumes
        return math.sqrt(float(np.sum(volumes * values * values)) / float(volumes.sum()))

    def _reach(self, main: MainSequence, t_end: float) -> tuple[Array, float]:
        """The state at t_end: the main sequence's own where it stands there, else a
        transient step (adaptive: error-controlled transient sub-steps) from it."""
        gap = t_end - main.t
        if gap <= 1e-9 * max(self.ladder.next, self.dt_initial):
            return main.coefficients, (t_end if gap >= 0 else main.t)
        with self._transient():
            coefficients, t, step_size = main.coefficients, main.t, gap
            for _ in range(64):
                try:
                    self.t_step = t
                    if coefficients is main.coefficients and main.rate is not None:
                        n_u = self._shifted(main.rate, coefficients)  # N there is known
                    else:
                        n_u = self.nonlinear(coefficients)
                    new, error = self.step(coefficients, step_size, n_u)
                    ratio = self._error_norm(error, new) if self.adaptive else 0.0
                except StepFailureError as failure:
                    ratio, reason = math.inf, str(failure)
                else:
                    reason = "the solution is no longer finite"
                if ratio <= 1.0 and np.all(np.isfinite(new)):
                    coefficients, t = new, t + step_size
                    if t >= t_end - 1e-12 * max(1.0, abs(t_end)):
                        break
                    step_size = t_end - t
                elif self.adaptive and step_size > self.dt_min:
                    step_size = max(step_size / 2, self.dt_min)
                else:
                    self._blowup(reason, main, gap, start_ok=True, transient=True)
            else:
                self._blowup("no transient step reached the output time", main, gap)
            if self.noise is not None:  # the Brownian bridge of the next main step's ΔW
                step = self.ladder.next if self.adaptive else self.dt_initial
                bridge = self.basis.forward(self.noise.bridge(self.grid, main.t, step, gap))
                coefficients = coefficients + self.noise_response(bridge, step_size)
        return self._checked_output(coefficients, main, gap), t_end

    def _checked_output(self, coefficients: Array, main: MainSequence, gap: float) -> Array:
        u = self.basis.backward(coefficients)
        amplitude = largest_magnitude(u)
        if not amplitude <= self.max_amplitude:
            self._blowup(
                f"max |u| = {amplitude:.3g} exceeds max_amplitude={self.max_amplitude:g}",
                main,
                gap,
                start_ok=True,
                transient=True,
            )
        return coefficients

    @contextlib.contextmanager
    def _transient(self):
        """Steps taken inside leave the solver exactly as it was (its multistep history,
        energy bookkeeping, counters): for output times between main steps. The shift
        is not touched inside (no stiffness is measured there)."""
        saved, info = dict(self.__dict__), dict(self.info)
        self._transient_depth = saved["_transient_depth"] + 1
        try:
            yield
        finally:
            self.__dict__.clear()
            self.__dict__.update(saved)
            self.info.clear()
            self.info.update(info)

    def _in_bounds(self, coefficients: Array) -> bool:
        u = self.basis.backward(coefficients)
        with np.errstate(invalid="ignore"):
            return bool(np.all(np.isfinite(u)) and np.max(np.abs(u)) <= self.max_amplitude)

    def _blowup(
        self,
        reason: str,
        main: MainSequence,
        dt: float,
        *,
        start_ok: bool = False,
        adaptive: bool = False,
        transient: bool = False,
    ) -> None:
        """Stop the run: the step of size dt from the main sequence's state failed.

        The error carries the failed step (its number and start time) and the last state
        known to be finite and within max_amplitude, with that state's own time and step:
        the main sequence's state, or the one before it where that was out of bounds."""
        if start_ok or self._in_bounds(main.coefficients):
            kept = (main.coefficients, main.t, main.step)
        elif main.previous is not None:
            kept = main.previous
        else:  # the initial state itself is out of bounds
            kept = (main.coefficients, main.t, main.step)
        coefficients, kept_t, kept_step = kept
        step = main.step + 1
        what = "the output step" if transient else f"step {step}"
        if main.previous is None and not self._in_bounds(main.coefficients):
            remedy = (
                "the initial state is already out of bounds: lower initial.amplitude, or "
                "raise solver.max_amplitude"
            )
        elif (unbounded := self.pde.unbounded_growth()) is not None:
            remedy = (
                f"the model itself grows without bound ({unbounded}): the blow-up is in "
                "the equation, not in the time stepping"
            )
        elif adaptive:
            remedy = (
                "the solution leaves the model's range at every step size: check the "
                "coefficients (c > 0 bounds the amplitude) and the resolution"
            )
        else:
            remedy = (
                f"reduce dt (e.g. dt={dt / 4:.3g}), use adaptive=True with 'etdrk2', or "
                "the energy-stable 'stabilized' solver"
            )
        msg = (
            f"numerical blow-up in {what} from t={main.t:.6g} (step {step}, dt={dt:.3g}): "
            f"{reason}. Remedy: {remedy}. The last state within bounds is that of step "
            f"{kept_step} at t={kept_t:.6g}."
        )
        raise NumericalBlowupError(
            msg,
            t=main.t,
            step=step,
            dt=dt,
            last_state=self.basis.backward(coefficients),
            last_t=kept_t,
            last_step=kept_step,
        )


GROUP = "sandbox.solvers"
SOLVERS = PluginRegistry(
    GROUP,
    {
        "etd1": "sandbox.solvers.exponential:ETD1Solver",
        "etdrk2": "sandbox.solvers.exponential:ETDRK2Solver",
        "etdrk4": "sandbox.solvers.exponential:ETDRK4Solver",
        "sbdf2": "sandbox.solvers.imex:SBDF2Solver",
        "stabilized": "sandbox.solvers.stabilized:StabilizedSolver",
    },
    StiffSolver,
    "solver",
)
"""The solvers of the entry-point group ``sandbox.solvers`` (the machinery of the
geometry and model plugins, :class:`geometries.plugins.PluginRegistry`)."""


def solver_class(name: str) -> type[StiffSolver]:
    """The solver registered as ``name`` in the group ``sandbox.solvers`` (KeyError with a
    did-you-mean if unknown; TypeError if it is no StiffSolver or declares another name).
    Loading it imports its module, which registers it with py-pde."""
    cls = SOLVERS.load(name)
    if cls.name != name:
        msg = f"{cls.__name__} declares name {cls.name!r}, registered as {name!r}"
        raise TypeError(msg)
    return cls


def registered() -> dict[str, type[StiffSolver]]:
    """The stiff solvers, by name (in py-pde's registration order).

    Every solver of the entry-point group ``sandbox.solvers`` (the built-in ones and those
    of installed plugin packages) is loaded first, which registers it with py-pde; the
    result is then read from py-pde's public :func:`pde.solvers.registered_solvers`: the
    :class:`StiffSolver` subclasses registered under their own ``name`` (a subclass
    defined without an entry point counts too, once its module is imported). A plugin
    that cannot be loaded is left out with a warning, so that it hides no other."""
    for name, target in SOLVERS.targets().items():
        try:
            solver_class(name)
        except Exception as err:  # a broken plugin must not hide the others
            warnings.warn(
                f"solver {name!r} of group {GROUP!r} ({target}) cannot be loaded: {err}",
                stacklevel=2,
            )
    return {
        name: cls
        for name, cls in registered_solvers().items()
        if isinstance(cls, type) and issubclass(cls, StiffSolver) and cls.name == name
    }
