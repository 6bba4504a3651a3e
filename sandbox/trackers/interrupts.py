"""Interrupts at exact simulation times, for trackers whose frames must carry their own time.

py-pde's controller hands every tracker the state whenever the current time lies within
half a step of that tracker's next time (``t > t_next − dt/2``), so a tracker may be
called early, at a time set by another tracker — a progress line that fires on wall-clock
time, for example. A writer that saved such a call would save the frame at a time that
depends on the machine's load. :class:`ScheduledInterrupts` keeps a fixed schedule
(times computed as ``start + k·interval``, so they do not accumulate rounding) and
tells the tracker whether a call is :meth:`~ScheduledInterrupts.due`; an early call
leaves the schedule where it was, and the sandbox's solvers then step to the scheduled
time exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from pde.trackers.base import TrackerBase
from pde.trackers.interrupts import InterruptData, InterruptsBase, parse_interrupt

__all__ = ["ScheduledInterrupts", "called_early", "scheduled"]


class ScheduledInterrupts(InterruptsBase):
    """Interrupts at ``start + k·interval`` (k = 0, 1, …) and at the given ``times``.

    Args:
        interval: spacing of the regular times (None: only ``times``).
        times: further times (e.g. the end of the run).
        start: the first regular time (None: the time the run starts).
        tolerance: relative tolerance (of the interval or the time) within which a call
            counts as due.
    """

    def __init__(
        self,
        interval: float | None = None,
        times: Sequence[float] = (),
        *,
        start: float | None = None,
        tolerance: float = 1e-9,
    ):
        if interval is not None and not (math.isfinite(interval) and interval > 0):
            msg = f"ScheduledInterrupts: interval={interval!r} must be a positive number"
            raise ValueError(msg)
        self.interval = None if interval is None else float(interval)
        self.times = np.unique(np.asarray(times, dtype=float))
        self.start = None if start is None else float(start)
        self.tolerance = float(tolerance)
        self.dt = self.interval if self.interval is not None else math.inf
        self._next = math.inf

    def copy(self) -> ScheduledInterrupts:
        return ScheduledInterrupts(
            self.interval, self.times, start=self.start, tolerance=self.tolerance
        )

    def _slack(self, t: float) -> float:
        scale = self.interval if self.interval is not None else max(1.0, abs(t))
        return self.tolerance * scale

    def _first_after(self, t: float) -> float:
        """The earliest scheduled time that is not before t (within the tolerance)."""
        candidates = []
        if self.interval is not None:
            start = self._start
            k = max(0, math.ceil((t - start) / self.interval - self.tolerance))
            candidates.append(start + k * self.interval)
        later = self.times[self.times >= t - self._slack(t)]
        if len(later):
            candidates.append(float(later[0]))
        return min(candidates, default=math.inf)

    def initialize(self, t: float) -> float:
        self._start = float(t) if self.start is None else self.start
        self._next = self._first_after(float(t))
        return self._next

    def due(self, t: float) -> bool:
        """Whether a call at time t is the scheduled one (not an early call)."""
        return abs(float(t) - self._next) <= self._slack(self._next)

    def next(self, t: float) -> float:
        """The next scheduled time after a call at t: the same one if the call was early."""
        t = float(t)
        if t >= self._next - self._slack(self._next):
            self._next = self._first_after(t + 2 * self._slack(t))
        return self._next


def scheduled(interrupts: InterruptData, end: float | None = None) -> InterruptsBase:
    """``interrupts`` as :class:`ScheduledInterrupts` where it is a number (an interval),
    with ``end`` added to the times; other py-pde interrupt data unchanged."""
    if isinstance(interrupts, ScheduledInterrupts):
        return interrupts
    if isinstance(interrupts, int | float) and not isinstance(interrupts, bool):
        return ScheduledInterrupts(float(interrupts), () if end is None else (end,))
    return parse_interrupt(interrupts)


def called_early(tracker: TrackerBase, t: float) -> bool:
    """Whether py-pde called ``tracker`` before its scheduled time (it should then wait)."""
    interrupt = tracker.interrupt
    return isinstance(interrupt, ScheduledInterrupts) and not interrupt.due(t)
