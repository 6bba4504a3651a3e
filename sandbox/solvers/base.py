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
    """The solution stopped being finite or bounded; the last finite state is kept."""

    def __init__(
        self, message: str, *, t: float, step: int, dt: float, last_state: Array | None = None
    ):
        super().__init__(message)
        self.t, self.step, self.dt = t, step, dt
        self.last_state = last_state
        """Grid values of the last finite state (also written into the stepped field)."""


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
    """

    name: ClassVar[str] = ""
    order: ClassVar[int] = 1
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
            adaptive_solvers = sorted(cls.name for cls in _registered() if cls.supports_adaptive)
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
        self._cache: dict[tuple[float, tuple[float, float]], dict[str, Array]] = {}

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
        """``stepper(state, t_start, t_end) -> t_reached`` for py-pde's controller."""
        self.prepare(state.grid, laplacian_basis(state.grid))
        self.dt_initial = float(dt) if dt is not None else 1e-2
        self._dt_next = self.dt_initial
        self._t_last: float | None = None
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
            if self._t_last is None or not math.isclose(self._t_last, t_start, abs_tol=1e-12):
                self.reset()  # a new start (or a changed state): no multistep history
            coefficients = self.basis.forward(state_.data)
            with np.errstate(over="ignore", invalid="ignore"):  # the guard reports these
                try:
                    advance = self._advance_adaptive if self.adaptive else self._advance_fixed
                    coefficients, t = advance(coefficients, t_start, t_end)
                    u = self.basis.backward(coefficients)
                    amplitude = float(np.max(np.abs(u)))
                    if amplitude > self.max_amplitude:
                        coefficients = self.basis.forward(state_.data)  # the interval's start
                        self._blowup(
                            f"max |u| = {amplitude:.3g} exceeds max_amplitude="
                            f"{self.max_amplitude:g}",
                            t,
                            self._dt_next,
                            coefficients,
                            kept_t=t_start,
                        )
                except NumericalBlowupError as error:
                    state_.data[...] = error.last_state
                    raise
            state_.data[...] = u
            self._t_last = t
            return t

        return stepper

    def _advance_fixed(self, coefficients: Array, t: float, t_end: float) -> tuple[Array, float]:
        """Steps of dt_initial until t_end is reached (py-pde's convention: may overshoot)."""
        dt = self.dt_initial
        previous, t_previous = coefficients, t  # in bounds when the next step fails
        for _ in range(max(1, math.ceil((t_end - t) / dt - 1e-9))):
            try:
                self._measure_stiffness = self.auto_shift
                new, _ = self.step(coefficients, dt)
                if self._update_shift(dt):  # N was stiffer at this state than S allowed for
                    new, _ = self.step(coefficients, dt)
            except StepFailureError as failure:  # a stage (maybe this state) is out of bounds
                self._blowup(str(failure), t, dt, previous, kept_t=t_previous)
            previous, t_previous = coefficients, t
            self.info["steps"] += 1
            if not np.all(np.isfinite(new)):
                self._blowup("the solution is no longer finite", t, dt, coefficients)
            coefficients, t = new, t + dt
        return coefficients, t

    def _advance_adaptive(self, coefficients: Array, t: float, t_end: float) -> tuple[Array, float]:
        """Error-controlled steps that end exactly at t_end."""
        dt = self._dt_next
        while t < t_end - 1e-12 * max(1.0, abs(t_end)):
            step_size = min(dt, t_end - t)
            try:
                self._measure_stiffness = self.auto_shift
                new, error = self.step(coefficients, step_size)
                if self._update_shift(step_size):  # N was stiffer than S allowed for
                    new, error = self.step(coefficients, step_size)
                ratio = self._error_norm(error, new)
            except StepFailureError as failure:  # a stage left the bounds: retry smaller
                if step_size <= self.dt_min:
                    self._blowup(str(failure), t, step_size, coefficients, adaptive=True)
                new, ratio = None, math.inf
            if ratio <= 1.0:
                coefficients, t = new, t + step_size
                self.info["steps"] += 1
            else:
                self.info["rejected"] += 1
                if step_size <= self.dt_min:
                    self._blowup(
                        f"the error estimate {ratio:.3g} stays above tolerance at "
                        f"dt_min={self.dt_min:g}",
                        t,
                        step_size,
                        coefficients,
                        adaptive=True,
                    )
            dt = self._next_dt(step_size, ratio)
        self._dt_next = self.info["dt_last"] = dt
        return coefficients, t

    def _next_dt(self, dt: float, ratio: float) -> float:
        """The ladder rung dt0·2^(k/4) nearest to the usual controller's proposal."""
        factor = min(2.0, max(0.2, 0.9 * ratio ** (-1 / (self.order + 1))))
        proposal = min(max(dt * factor, self.dt_min), self.dt_max)
        rung = round(4 * math.log2(proposal / self.dt_initial))
        return self.dt_initial * 2 ** (rung / 4)

    def _blowup(
        self,
        reason: str,
        t: float,
        dt: float,
        finite: Array,
        *,
        kept_t: float | None = None,
        adaptive: bool = False,
    ) -> None:
        """Stop the run: the step from time t failed (``finite``: the state before it)."""
        step = self.info["steps"] + 1
        kept_t = t if kept_t is None else kept_t
        if adaptive:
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
            f"numerical blow-up in the step from t={t:.6g} (step {step}, dt={dt:.3g}): "
            f"{reason}. Remedy: {remedy}; the state holds the last finite values "
            f"(t={kept_t:.6g})."
        )
        raise NumericalBlowupError(
            msg, t=t, step=step, dt=dt, last_state=self.basis.backward(finite)
        )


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


def _registered() -> list[type[StiffSolver]]:
    return [
        cls
        for cls in SolverBase._subclasses.values()
        if isinstance(cls, type) and issubclass(cls, StiffSolver) and cls.name
    ]
