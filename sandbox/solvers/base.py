"""What the stiff solvers share: py-pde integration, stepping loop, dt control, blow-up guard.

A :class:`StiffSolver` advances ∂t u = L u + N(u) of a
:class:`~sandbox.models.base.WrinklingPDE` in the coordinates of a
:class:`~sandbox.solvers.linear.LaplacianBasis` (spectral coefficients or finite-volume
cell values): the state stays there between steps, N is evaluated on the grid, and only
the result is transformed back. A scheme implements :meth:`StiffSolver.step`.

Adaptive schemes return an error estimate with each step; the step size is then chosen
from a geometric ladder dt0·2^(k/4), so the functions of hL that a scheme precomputes
per step size are reused instead of recomputed after every change.

Stiff nonlinearity (``stabilization="auto"``, the default): N is explicit in every scheme
here, and where the pattern is large its linearisation N'(u)v = D(u)Δv + … + C(u)v can be
far stiffer than 1/dt (on a sphere of R = 12h at |u| ≈ R: D ≈ 0.4, C ≈ −5). The split is
then shifted by a stabilising operator S = s0 − s1Δ (s0, s1 ≥ 0),

    ∂t u = (L − S) u + (N(u) + S u),

exact in continuous time, so every scheme stays consistent and of its order, while the
explicit part loses the stiffness that S absorbs (stabilised ETD and IMEX schemes, e.g.
Du, Ju, Li & Qiao, SIAM Review 63, 2021). The model measures σ0 = max(0, −min C) and
σ1 = max(0, max D) on the state
(:meth:`~sandbox.models.base.WrinklingPDE.nonlinear_stiffness`) at the first stage of a
step, whenever max|u| has moved by 5 % since the last time and every 20 steps. s0 = σ0
is switched on once dt·σ0 > 4 and s1 = σ1 once dt·σ1·ρ(Δ) > 4 (ρ: the largest
|eigenvalue| of the discrete Δ; :data:`STIFF_STEP`), rounded up to the ladder 2^(k/2). A
step whose start needs a larger S is repeated with it; S is lowered once 4× larger than
needed, so the per-dt functions of hL are recomputed only a few times. Below the
threshold S = 0 and the schemes are exactly the unshifted ones; a linear problem (N = 0)
is never shifted and stays exact at any dt.

A step that produces NaN, inf, or an amplitude above ``max_amplitude`` stops the run
with :class:`NumericalBlowupError`, which names the time, the step, dt and a remedy; the
state passed to the stepper keeps the last finite values.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from pde.solvers.base import SolverBase

from .linear import LaplacianBasis, Polynomial, laplacian_basis

Array = np.ndarray

STIFF_STEP = 4.0
"""dt·σ above which the stabilising shift switches on. The shift costs accuracy where it
is not needed (planar SH, σ0 ≈ 2: etdrk4 at dt = 1 has error 6.8e-4 unshifted, 1.2e-2
shifted), and explicit N is still stable at dt·σ0 ≈ 4 there; the blow-ups it prevents
start at dt·σ ≈ 5–70 (tests/test_solver_stability.py)."""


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


class StiffSolver(SolverBase):
    """Base of the sandbox's stiff solvers (registered with py-pde by ``name``).

    Args:
        pde: a :class:`~sandbox.models.base.WrinklingPDE`.
        adaptive: choose dt from an embedded error estimate (schemes that have one).
        rtol, atol: tolerances of the error estimate (RMS over the surface).
        dt_min, dt_max: bounds of the adaptive step.
        max_amplitude: max |u| beyond which the run counts as blown up.
        stabilization: "auto" (shift the split by S = s0 − s1Δ where N is stiff at the
            step size, see the module docstring), "off", or a fixed pair (s0, s1) ≥ 0.
        should_stop: called after every step; where it returns True the run stops there
            with :class:`RunInterrupted` (the runner's SIGINT and SIGTERM handling).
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

    def __init__(
        self,
        pde,
        *,
        backend: str = "auto",
        adaptive: bool = False,
        rtol: float = 1e-4,
        atol: float = 1e-8,
        dt_min: float = 1e-10,
        dt_max: float = math.inf,
        max_amplitude: float = 1e6,
        stabilization: str | tuple[float, float] = "auto",
        should_stop: Callable[[], bool] | None = None,
    ):
        super().__init__(pde, backend=backend)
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
        self.adaptive = bool(adaptive)
        self.rtol, self.atol = float(rtol), float(atol)
        self.dt_min, self.dt_max = float(dt_min), float(dt_max)
        self.max_amplitude = float(max_amplitude)
        try:
            self.auto_shift, self.fixed_shift = parse_stabilization(stabilization)
        except ValueError as error:
            raise ValueError(f"solver {self.name!r}: stabilization={error}") from None
        if not self.splits_stiffness:
            self.auto_shift, self.fixed_shift = False, (0.0, 0.0)
        self.should_stop = should_stop
        self._cache: dict[tuple[float, tuple[float, float]], dict[str, Array]] = {}
        self._transient_depth = 0

    # --- what a scheme provides ---------------------------------------------------------------
    def prepare(self, grid, basis: LaplacianBasis) -> None:
        """Called once per stepper with the grid and its basis (precompute here)."""
        self.grid, self.basis = grid, basis
        gamma0, gamma2, a = self.pde.linear_coefficients
        self.unshifted: Polynomial = (-a, gamma0, -gamma2)
        self._set_shift(self.fixed_shift)
        self._measure_stiffness = False
        self._stiffness = (0.0, 0.0)
        self._stiffness_measured: tuple[float, int] | None = None  # (max|u|, step)
        if self.needs_diagonal and not basis.diagonal:
            msg = (
                f"solver {self.name!r} needs a basis in which Δ is diagonal (spectral grids); "
                f"this {grid.method!r} grid of {grid.geometry!r} has none: use 'sbdf2' or "
                "'stabilized', which solve (I − dt L) with a sparse factorisation"
            )
            raise ValueError(msg)

    def step(self, coefficients: Array, dt: float) -> tuple[Array, Array | None]:
        """One step of size dt: the new coefficients and an error estimate (or None)."""
        raise NotImplementedError  # pragma: no cover - every registered scheme overrides

    def reset(self) -> None:
        """Forget history (multistep schemes): the next step starts afresh."""

    # --- the stabilising shift S = s0 − s1Δ ------------------------------------------------------
    def _set_shift(self, shift: tuple[float, float]) -> None:
        """Split L − S and N + S: ``self.linear`` is what the schemes treat exactly."""
        s0, s1 = self.shift = (float(shift[0]), float(shift[1]))
        p0, p1, p2 = self.unshifted
        self.linear = (p0 - s0, p1 + s1, p2)
        self.info["stabilization"] = list(self.shift)

    def _stiffness_stale(self, amplitude: float) -> bool:
        """Whether to measure the stiffness again: it follows the amplitude of the pattern,
        so it is re-measured when max|u| has moved by 5 % since the last measurement, and
        every 20 steps regardless (measuring costs about one evaluation of N on Eq. 34)."""
        last = self._stiffness_measured
        if last is None or self.info["steps"] - last[1] >= 20:
            stale = True
        else:
            stale = not (0.95 * last[0] <= amplitude <= 1.05 * last[0])
        if stale:
            self._stiffness_measured = (amplitude, self.info["steps"])
        return stale

    def _update_shift(self, dt: float) -> bool:
        """Follow the stiffness measured at the step's start (auto mode): raise S at once
        (True: the step is then repeated with the new S), lower it once it is 4× larger
        than needed (hysteresis, so the per-dt functions are rarely recomputed)."""
        if not self.auto_shift:
            return False
        sigma0, sigma1 = self._stiffness
        wanted = (
            _ladder(sigma0) if dt * sigma0 > STIFF_STEP else 0.0,
            _ladder(sigma1) if dt * sigma1 * self.basis.spectral_radius > STIFF_STEP else 0.0,
        )
        old = self.shift
        new = tuple(w if (w > s or 4 * w < s) else s for w, s in zip(wanted, old, strict=True))
        if new == old:
            return False
        raised = any(n > s for n, s in zip(new, old, strict=True))
        self._set_shift(new)
        self.reset()  # multistep history holds N + S of the old shift
        key = "stabilization_raised" if raised else "stabilization_lowered"
        self.info[key] = self.info.get(key, 0) + 1
        return raised

    # --- shared pieces -------------------------------------------------------------------------
    def nonlinear(self, coefficients: Array) -> Array:
        """N + S in basis coordinates: forward(N(backward(c))) + S c.

        In a diagonal basis Δu is backward(μ c) and ∂_α u comes from c where the basis
        offers it, which saves forward transforms. At the first stage of a step (auto
        stabilisation) the model also measures its stiffness on the same u, Δu, ∂u."""
        u = self.basis.backward(coefficients)
        amplitude = float(np.max(np.abs(u)))
        if not amplitude <= self.max_amplitude:  # also catches NaN
            msg = f"max |u| = {amplitude:.3g} exceeds max_amplitude={self.max_amplitude:g}"
            raise StepFailureError(msg)
        laplace_u = du = None
        if self.basis.diagonal:
            if self.pde.nonlinear_uses_laplace():
                laplace_u = self.basis.backward(self.basis.eigenvalues * coefficients)
            if self.basis.covariant_gradient is not None and self.pde.nonlinear_uses_gradient():
                du = self.basis.covariant_gradient(coefficients)
        rate = self.pde.nonlinear_rate(u, self.grid, laplace_u=laplace_u, du=du)
        if self._measure_stiffness:
            self._measure_stiffness = False
            if self._stiffness_stale(amplitude):
                self._stiffness = self.pde.nonlinear_stiffness(u, self.grid, laplace_u, du)
        result = self.basis.forward(rate)
        if self.shift != (0.0, 0.0):
            result = result + self.basis.apply((self.shift[0], -self.shift[1], 0.0), coefficients)
        return result

    def functions(self, dt: float) -> dict[str, Array]:
        """Per-dt precomputed arrays (cached for ladder step sizes and shifts)."""
        key = (dt, self.shift)
        if key not in self._cache:
            if self._transient_depth:  # an output step's size: not worth keeping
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
        if not float(np.max(np.abs(u))) <= self.max_amplitude:
            return math.inf
        volumes = self.grid.cell_volumes
        area = float(volumes.sum())
        err = math.sqrt(float(np.sum(volumes * self.basis.backward(error) ** 2)) / area)
        size = math.sqrt(float(np.sum(volumes * u**2)) / area)
        return err / (self.atol + self.rtol * size)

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
        self.prepare(state.grid, laplacian_basis(state.grid))
        self.dt_initial = float(dt) if dt is not None else 1e-2
        self._dt_next = self.dt_initial
        self._main: _Sequence | None = None
        self._returned: tuple[float, Array] | None = None  # what the stepper last handed out
        self.info.update(
            {
                "dt": self.dt_initial,
                "steps": 0,
                "rejected": 0,
                "adaptive": self.adaptive,
                "stochastic": False,
            }
        )
        self.reset()
        if self.auto_shift:  # S for the first step, from u(0)
            self._measure_stiffness = True
            with contextlib.suppress(StepFailureError):  # out of bounds: the first step says so
                self.nonlinear(self.basis.forward(state.data))
            self._update_shift(self.dt_initial)

        def stepper(state_, t_start: float, t_end: float) -> float:
            returned = self._returned
            if (
                self._main is None
                or returned is None
                or returned[0] != t_start
                or not np.array_equal(returned[1], state_.data)
            ):
                self.reset()  # a new start (or a changed state): no multistep history
                self._main = _Sequence(
                    self.basis.forward(state_.data), float(t_start), self.info["steps"]
                )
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

    def _interrupted(self, main: _Sequence) -> None:
        """Stop between two steps where ``should_stop`` asks for it (SIGINT, SIGTERM)."""
        if self.should_stop is not None and self.should_stop():
            raise RunInterrupted(
                f"stopped on request after step {main.step} at t={main.t:.6g}",
                t=main.t,
                step=main.step,
                last_state=self.basis.backward(main.coefficients),
            )

    def _main_step(self, main: _Sequence, dt: float) -> tuple[Array, Array | None]:
        """One step of the main sequence from its current state (the shift may change)."""
        self._measure_stiffness = self.auto_shift
        new, error = self.step(main.coefficients, dt)
        if self._update_shift(dt):  # N was stiffer at this state than S allowed for
            new, error = self.step(main.coefficients, dt)
        return new, error

    def _advance_fixed(self, main: _Sequence, t_end: float) -> None:
        """Steps of dt_initial, at times t0 + k·dt, while they do not pass t_end."""
        dt = self.dt_initial
        tolerance = 1e-9 * dt
        while True:
            t_next = main.t0 + (main.fixed_steps + 1) * dt
            if t_next > t_end + tolerance:
                return
            try:
                new, _ = self._main_step(main, dt)
            except StepFailureError as failure:  # a stage (maybe this state) is out of bounds
                self._blowup(str(failure), main, dt)
            if not np.all(np.isfinite(new)):
                self._blowup("the solution is no longer finite", main, dt, start_ok=True)
            main.advance(new, t_next, fixed=True)
            self.info["steps"] += 1
            self._interrupted(main)

    def _advance_adaptive(self, main: _Sequence, t_end: float) -> None:
        """Error-controlled steps, each of the controller's size, while they fit before
        t_end (a step is never shortened to land on t_end: :meth:`_reach` does that)."""
        tolerance = 1e-9 * self._dt_next
        while main.t + self._dt_next <= t_end + tolerance:
            step_size = self._dt_next
            try:
                new, error = self._main_step(main, step_size)
                ratio = self._error_norm(error, new)
            except StepFailureError as failure:  # a stage left the bounds: retry smaller
                if step_size <= self.dt_min:
                    self._blowup(str(failure), main, step_size, adaptive=True)
                new, ratio = None, math.inf
            if ratio <= 1.0:
                main.advance(new, main.t + step_size)
                self.info["steps"] += 1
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
            self._dt_next = self.info["dt_last"] = self._next_dt(step_size, ratio)
            if ratio <= 1.0:
                self._interrupted(main)

    def _reach(self, main: _Sequence, t_end: float) -> tuple[Array, float]:
        """The state at t_end: the main sequence's own where it stands there, else a
        transient step (adaptive: error-controlled transient sub-steps) from it."""
        gap = t_end - main.t
        if gap <= 1e-9 * max(self._dt_next, self.dt_initial):
            return main.coefficients, (t_end if gap >= 0 else main.t)
        with self._transient():
            self._measure_stiffness = False
            coefficients, t, step_size = main.coefficients, main.t, gap
            for _ in range(64):
                try:
                    new, error = self.step(coefficients, step_size)
                    ratio = self._error_norm(error, new) if self.adaptive else 0.0
                except StepFailureError as failure:
                    ratio, reason = math.inf, str(failure)
                else:
                    reason = "the solution is no longer finite"
                if not math.isfinite(ratio) and not self.adaptive:
                    ratio = math.inf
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
        return self._checked_output(coefficients, main, gap), t_end

    def _checked_output(self, coefficients: Array, main: _Sequence, gap: float) -> Array:
        u = self.basis.backward(coefficients)
        amplitude = float(np.max(np.abs(u)))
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
        """Steps taken inside leave the solver exactly as it was (its shift, multistep
        history, energy bookkeeping, counters): for output times between main steps."""
        saved, info = dict(self.__dict__), dict(self.info)
        self._transient_depth = saved.get("_transient_depth", 0) + 1
        try:
            yield
        finally:
            self.__dict__.clear()
            self.__dict__.update(saved)
            self.info.clear()
            self.info.update(info)

    def _next_dt(self, dt: float, ratio: float) -> float:
        """The ladder rung dt0·2^(k/4) nearest to the usual controller's proposal."""
        error_order = self.order if self.error_order is None else self.error_order
        factor = min(2.0, max(0.2, 0.9 * ratio ** (-1 / (error_order + 1))))
        proposal = min(max(dt * factor, self.dt_min), self.dt_max)
        rung = round(4 * math.log2(proposal / self.dt_initial))
        return self.dt_initial * 2 ** (rung / 4)

    def _in_bounds(self, coefficients: Array) -> bool:
        u = self.basis.backward(coefficients)
        with np.errstate(invalid="ignore"):
            return bool(np.all(np.isfinite(u)) and np.max(np.abs(u)) <= self.max_amplitude)

    def _blowup(
        self,
        reason: str,
        main: _Sequence,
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


class _Sequence:
    """The main sequence of steps: where it stands, and the state before that.

    Fixed steps are counted from the start time t0, so their times t0 + k·dt do not
    accumulate rounding."""

    def __init__(self, coefficients: Array, t: float, step: int = 0):
        self.coefficients, self.t, self.t0 = coefficients, t, t
        self.step = step
        self.fixed_steps = 0
        self.previous: tuple[Array, float, int] | None = None

    def advance(self, coefficients: Array, t: float, *, fixed: bool = False) -> None:
        self.previous = (self.coefficients, self.t, self.step)
        self.coefficients, self.t = coefficients, t
        self.step += 1
        self.fixed_steps += fixed


def _ladder(value: float) -> float:
    """The smallest 2^(k/2) ≥ value (0 for value ≤ 0)."""
    if value <= 0:
        return 0.0
    return 2.0 ** (math.ceil(2 * math.log2(value) - 1e-12) / 2)


def parse_stabilization(value: Any) -> tuple[bool, tuple[float, float]]:
    """(auto, fixed shift) from a ``stabilization`` value: "auto", "off" or [s0, s1] with
    s0, s1 ≥ 0; a ValueError naming the value and what is valid otherwise (the solvers and
    the scene validation share it)."""
    if value == "off":
        return False, (0.0, 0.0)
    if value == "auto":
        return True, (0.0, 0.0)
    pair = isinstance(value, list | tuple) and len(value) == 2
    if pair and all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v >= 0
        for v in value
    ):
        return False, (float(value[0]), float(value[1]))
    msg = (
        f"{value!r} is not valid; use auto (shift the split where N is stiff at dt), off, "
        "or [s0, s1] with s0, s1 >= 0 (S = s0 - s1 Δ)"
    )
    raise ValueError(msg)


def registered() -> dict[str, type[StiffSolver]]:
    """The stiff solvers in py-pde's solver registry, by name (in registration order).

    py-pde's registry is the only one: a scheme subclasses :class:`StiffSolver` with a
    ``name`` and is known everywhere (scenes, ``sandbox info``, ``sandbox bench``)."""
    return {
        name: cls
        for name, cls in SolverBase._subclasses.items()
        if isinstance(cls, type) and issubclass(cls, StiffSolver) and cls.name == name
    }
