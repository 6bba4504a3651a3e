"""The time-discretisation error of a run, estimated while it runs (Richardson windows).

Exponential and stabilised schemes are stable at any dt, so a step that is too large
gives a wrong answer without a blow-up. :class:`TimeErrorEstimate` measures the error the
run's own steps make, on sampled windows of the main sequence of steps: a window of
``2m`` main steps from the state at t_w is retraced by a *shadow* of ``m`` steps of twice
the size (the same scheme, from the same state, on a copy that leaves the solver as it
was). With p the scheme's order, Richardson extrapolation gives the error the main steps
made over the window,

    e_w ≈ ‖u_main(t_w + W) − u_shadow(t_w + W)‖ / (2^p − 1),

as the area-RMS relative to the area-RMS of u there. Each window's error per step stands
for every main step from its start to the next window's (the first from the run's
start), and the estimate is their sum,

    E = Σ_w (e_w / 2m) · n_w,   n_w the main steps window w stands for.

Adding the errors without letting them decay is exact where an error is kept (the growth
of a pattern, where an error in the path is an error in time), and errs on the safe side
where the flow contracts towards a steady state and forgets earlier errors (the schemes'
fixed points are exact: a steady state adds no error). Inferring that decay from the
window itself was tried and dropped: the error made in a window shrinks as the dynamics
slows, which reads as decay, and the estimate fell 3–25× below the true error.
tests/test_accuracy.py checks E against the true error of a fine reference on a plane, a
sphere and a torus (within a factor 3) and shows where it is off more: 5.5× above on a
plane where the pattern saturates early (etd1 at dt = 0.5), 4× below on a torus growing
from random data (errors there grow faster than the pattern). One window every
:data:`WINDOW_STRIDE` main steps costs m / WINDOW_STRIDE of the run's steps (5 %).
Multistep schemes (``sbdf2``) start the shadow afresh (its first step is the scheme's
one-step starter), which overstates their error.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

Array = np.ndarray

__all__ = [
    "SHADOW_STEPS",
    "WINDOW_STRIDE",
    "TimeErrorEstimate",
    "TimeErrorTooLarge",
    "Window",
    "remedy",
]

SHADOW_STEPS = 4
"""m: steps of the shadow per window (the window is 2m main steps long)."""
WINDOW_STRIDE = 80
"""Main steps from the start of one window to the start of the next."""


class TimeErrorTooLarge(RuntimeError):  # noqa: N818 (a verdict on a finished run)
    """The run's estimated time error exceeds ``solver.accuracy.tol`` (action: error);
    ``error``: the estimate. The result file is complete."""

    def __init__(self, message: str, *, error: float):
        super().__init__(message)
        self.error = error


def remedy(error: float, tol: float, dt: float, order: int, *, adaptive: bool) -> str:
    """What brings an estimated time error below tol: the error of a scheme of this
    order scales as dt^order, so dt·(tol/error)^(1/order) with a margin of 0.8 (at most
    a tenth of dt: beyond that the estimate is outside the range where it scales)."""
    if adaptive:
        return (
            f"lower solver.rtol (about 10x per decade of error) or set solver.dt_max below {dt:.3g}"
        )
    target = 0.8 * dt * (tol / error) ** (1 / order) if math.isfinite(error) else 0.0
    if target < dt / 10:
        return (
            f"reduce solver.dt at least tenfold (below {dt / 10:.3g}) and run again: at "
            f"dt={dt:.3g} the steps do not follow the dynamics"
        )
    return f"reduce solver.dt to about {target:.3g} (the error scales as dt^{order})"


@dataclass(frozen=True)
class Window:
    """One measured window: its first step and start time, its main steps, and the
    relative error e the main steps made in it (Richardson)."""

    step: int
    t: float
    steps: int
    error: float

    @property
    def per_step(self) -> float:
        return self.error / self.steps


@dataclass
class _Open:
    """A window under way: the main sequence's state where it began, and the sizes of
    the main steps taken since."""

    coefficients: Array
    t: float
    step: int
    sizes: list[float] = field(default_factory=list)


class TimeErrorEstimate:
    """The relative time error of a run (module docstring).

    The solver sets the scheme's order and :attr:`norm` (the area-RMS of u from basis
    coordinates) with :meth:`restart`, calls :meth:`begin` where its main sequence
    starts and :meth:`after_step` after each main step; :attr:`current` is E at the last
    main step. A continuation's stages share one estimate (:meth:`restart` between
    them): :attr:`largest` is the largest over the stages so far.

    Args:
        shadow_steps: m.
        stride: main steps between the starts of two windows.
    """

    def __init__(self, shadow_steps: int = SHADOW_STEPS, stride: int = WINDOW_STRIDE):
        if shadow_steps < 1:
            raise ValueError(f"shadow_steps={shadow_steps!r} must be >= 1")
        self.shadow_steps, self.stride = int(shadow_steps), int(stride)
        self.order = 1
        self.norm: Callable[[Array], float] | None = None
        self.windows: list[Window] = []
        self.finished: list[float] = []
        """E at the end of every earlier stage (:meth:`restart`)."""
        self._open: _Open | None = None
        self._t, self._step = math.nan, 0
        self._first: int | None = None  # the step E counts from
        self._settled = 0.0  # what the windows before the last add to E

    def restart(self, order: int, norm: Callable[[Array], float]) -> None:
        """A new run or stage of a scheme of this order: the windows so far are done
        (their E is kept in :attr:`finished`)."""
        if self.windows:
            self.finished.append(self.current)
        self.order, self.norm = int(order), norm
        self.windows, self._open, self._first, self._settled = [], None, None, 0.0
        self._t, self._step = math.nan, 0

    def begin(self, coefficients: Array, t: float, step: int) -> None:
        """The main sequence (re)starts from this state (the initial state, or one a
        tracker changed): a window under way is void, and one opens here where due (the
        first steps from an initial state are often those with the largest error)."""
        if self._first is None:
            self._first = step
        self._open = None
        self._t, self._step = t, step
        self._open_if_due(coefficients, t, step)

    def after_step(
        self,
        coefficients: Array,
        t: float,
        step: int,
        shadow: Callable[[Array, float, list[float]], Array | None],
    ) -> None:
        """After main step ``step`` (its state and time): close the window opened 2m
        steps before with ``shadow(start, t_start, sizes)`` (the state after steps of
        these sizes, or None where it could not be computed), and open one every
        :attr:`stride` steps. The shadow doubles pairs of equal main steps; a window
        in which the two steps of a pair differ (the adaptive step changed) is dropped,
        and another opened at once."""
        if self._first is None:
            self._first = step - 1
        window = self._open
        if window is not None:
            window.sizes.append(t - self._t)
            sizes = window.sizes
            if len(sizes) % 2 == 0 and not math.isclose(sizes[-1], sizes[-2], rel_tol=1e-9):
                self._open = None
            elif len(sizes) == 2 * self.shadow_steps:
                self._open = None
                measured = self._measured(window, coefficients, shadow)
                if self.windows:  # the window before now stands for the steps up to this one
                    self._settled += self._contribution(self.windows[-1], measured.step)
                self.windows.append(measured)
        self._t, self._step = t, step
        self._open_if_due(coefficients, t, step)

    def _open_if_due(self, coefficients: Array, t: float, step: int) -> None:
        due = not self.windows or step - self.windows[-1].step >= self.stride
        if self._open is None and due:
            self._open = _Open(coefficients, t, step)

    def _measured(self, window: _Open, end: Array, shadow) -> Window:
        sizes = window.sizes
        doubled = [sizes[k] + sizes[k + 1] for k in range(0, len(sizes), 2)]
        shadowed = shadow(window.coefficients, window.t, doubled)
        if shadowed is None:  # out of bounds: the doubled steps do not hold the state
            error = math.inf
        else:
            error = self._relative(end - shadowed, end) / (2**self.order - 1)
        return Window(window.step, window.t, len(sizes), error)

    def _relative(self, difference: Array, state: Array) -> float:
        gap = self.norm(difference)
        if gap == 0:
            return 0.0
        size = self.norm(state)
        return gap / size if size > 0 else math.inf

    @property
    def current(self) -> float:
        """E at the last main step of the current run or stage: every window's error per
        step times the main steps it stands for (to the next window; the first from the
        start, the last to now); NaN before the first window closed."""
        if not self.windows:
            return math.nan
        last = self.windows[-1]
        begin = self._first if len(self.windows) == 1 else last.step
        return self._settled + self._contribution(last, max(self._step, begin + last.steps))

    def _contribution(self, window: Window, end: int) -> float:
        begin = self._first if window is self.windows[0] else window.step
        return window.per_step * (end - begin) if window.error else 0.0  # exact: nothing

    @property
    def largest(self) -> float:
        """The largest E over the finished stages and the current one (NaN: none)."""
        values = [v for v in [*self.finished, self.current] if not math.isnan(v)]
        return max(values) if values else math.nan
