"""py-pde trackers of the sandbox: progress, time series, steady state, blow-up, pattern.

All are :class:`pde.trackers.base.TrackerBase` subclasses; pass them to
``model.solve(state, ..., tracker=[...])`` (or ``pde.solve``). ``interrupts`` takes what
py-pde accepts: a number (every so much simulation time), a list of times, or a
real-time string such as ``"0:05"``. A tracker gets the live state: everything kept is
copied. None of them is registered under a py-pde tracker name (py-pde's own
``"progress"`` and ``"steady_state"`` stay what they are).

    ProgressLine(model=None)   one progress line: t, percent, ETA, E, amplitude, rate_l2
    StatisticsTracker(model)      time series .times, .energy, .amplitude, .rate_l2 in memory
    EnergyTracker                 the same class (an alias)
    SteadyStateStop(model, tol, rtol=None)  ends the run once rate_l2 < tol (or
                                  < rtol · rms u); records .t_stop
    BlowupGuard(max_amplitude)    raises NumericalBlowupError naming t if u is not finite
                                  or max|u| > max_amplitude
    PatternTracker()              the pattern class per frame (and per region)

Put a :class:`BlowupGuard` before writers in the tracker list: trackers are handled in
order, and the guard's error then stops the run before a non-finite frame is written.
"""

from __future__ import annotations

import math
import sys
import time as _time
from collections.abc import Mapping
from typing import IO, Any

import numpy as np
from pde.trackers.base import FinishedSimulation, InfoDict, TrackerBase
from pde.trackers.interrupts import InterruptData, RealtimeInterrupts

from ..patterns import FLAT_AMPLITUDE, PatternReport, classify
from .interrupts import called_early, scheduled
from .statistics import FrameStatistics, area_rms, rate_l2

__all__ = [
    "BlowupGuard",
    "PatternTracker",
    "ProgressLine",
    "StatisticsTracker",
    "SteadyStateStop",
]


def _controller(info: InfoDict) -> dict[str, Any]:
    return {} if info is None else dict(info.get("controller", {}) or {})


def _format_duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    seconds = round(seconds)
    hours, rest = divmod(seconds, 3600)
    minutes, secs = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{secs:02d}" if hours else f"{minutes:02d}:{secs:02d}"


class ProgressLine(TrackerBase):
    """A progress line with t, percent done, ETA and live statistics of the state.

    The line reads ``t=… / t_end (…%) elapsed … ETA … | E=… amp=… rate=…`` with E the
    model's energy, amp = max u − min u and rate the area-RMS of ∂t u (without a model:
    amp only). On a terminal the line is rewritten in place (carriage return); on other
    streams (log files) each update is a new line. Updates are throttled by real time:
    at most one per ``min_interval`` seconds; the final state is always shown at the end.

    Args:
        model: the PDE, for E and rate_l2 (optional).
        interrupts: when py-pde calls the tracker; default: every ``min_interval``
            seconds of real time.
        stream: where the line goes (default ``sys.stderr``, looked up at each write).
        min_interval: least real time between two updates, in seconds.
    """

    def __init__(
        self,
        model=None,
        interrupts: InterruptData | None = None,
        *,
        stream: IO[str] | None = None,
        min_interval: float = 1.0,
    ):
        if interrupts is None:
            interrupts = RealtimeInterrupts(duration=max(min_interval, 1e-3))
        super().__init__(interrupts=interrupts)
        self.model = model
        self._stream = stream
        self.min_interval = float(min_interval)
        self.lines_written = 0
        self._last_write = -math.inf
        self._wall_start = _time.monotonic()
        self._first: tuple[float, float] | None = None  # (wall time, t) of the first update
        self._t_start = 0.0
        self._t_end = math.nan
        self._last_field = None
        self._last_t = math.nan
        self._open_line = False

    @property
    def stream(self) -> IO[str]:
        return self._stream if self._stream is not None else sys.stderr

    def initialize(self, field, info: InfoDict = None) -> float:
        controller = _controller(info)
        self._t_start = float(controller.get("t_start", 0.0) or 0.0)
        self._t_end = float(controller.get("t_end", math.nan) or math.nan)
        self._wall_start = _time.monotonic()
        self._first = None
        self._last_write = -math.inf
        return super().initialize(field, info)

    def line(self, field, t: float) -> str:
        """The progress line for ``field`` at time ``t``.

        The ETA extrapolates the pace since the first update (the set-up before the
        first step — compilation, factorisations — is not part of the pace)."""
        now = _time.monotonic()
        elapsed = now - self._wall_start
        if self._first is None:
            self._first = (now, float(t))
        span = self._t_end - self._t_start
        if math.isfinite(span) and span > 0:
            fraction = min(max((t - self._t_start) / span, 0.0), 1.0)
            wall_first, t_first = self._first
            pace = (now - wall_first) / (t - t_first) if t > t_first else math.nan
            eta = pace * (self._t_end - t) if math.isfinite(pace) else math.inf
            head = (
                f"t={t:.6g}/{self._t_end:g} ({100 * fraction:5.1f}%) "
                f"elapsed {_format_duration(elapsed)} ETA {_format_duration(eta)}"
            )
        else:
            head = f"t={t:.6g} elapsed {_format_duration(elapsed)}"
        stats = FrameStatistics.compute(
            self.model,
            field,
            t,
            with_energy=self.model is not None,
            with_rate=self.model is not None,
        )
        if self.model is None:
            tail = f"amp={stats.amplitude:.4g}"
        else:
            tail = stats.line()
        return f"{head} | {tail}"

    def _write(self, text: str, final: bool = False) -> None:
        stream = self.stream
        tty = bool(getattr(stream, "isatty", lambda: False)())
        if tty:
            stream.write("\r" + text + "\x1b[K" + ("\n" if final else ""))
            self._open_line = not final
        else:
            stream.write(text + "\n")
        stream.flush()
        self.lines_written += 1

    def handle(self, field, t: float) -> None:
        now = _time.monotonic()
        self._last_field, self._last_t = field, t
        if now - self._last_write < self.min_interval:
            return
        self._last_write = now
        self._write(self.line(field, t))

    def finalize(self, info: InfoDict = None) -> None:
        super().finalize(info)
        controller = _controller(info)
        state = None if info is None else info.get("last_state")
        field = state if state is not None else self._last_field
        t = controller.get("t_final", self._last_t)
        if field is None or t is None or not math.isfinite(float(t)):
            return
        reason = controller.get("stop_reason")
        suffix = f" [{reason}]" if reason else ""
        self._write(self.line(field, float(t)) + suffix, final=True)


class StatisticsTracker(TrackerBase):
    """Records time series of the run in memory: E, max u − min u and rate_l2.

    Attributes (lists, one entry per handled frame): ``times``, ``energy``,
    ``amplitude``, ``rate_l2``, ``u_min``, ``u_max``; :meth:`as_arrays` returns them as
    numpy arrays. Non-finite frames are recorded with NaN.

    Args:
        model: the PDE (``energy``, ``evolution_rate``).
        interrupts: when to record (py-pde interrupt data; default every 1 time unit).
        energy: record E (one energy evaluation per frame).
        rate: record rate_l2 (one evaluation of the evolution rate per frame).
    """

    def __init__(
        self,
        model,
        interrupts: InterruptData = 1,
        *,
        energy: bool = True,
        rate: bool = True,
    ):
        super().__init__(interrupts=interrupts)
        self.model = model
        self.with_energy = bool(energy)
        self.with_rate = bool(rate)
        self.times: list[float] = []
        self.energy: list[float] = []
        self.amplitude: list[float] = []
        self.rate_l2: list[float] = []
        self.u_min: list[float] = []
        self.u_max: list[float] = []

    def handle(self, field, t: float) -> None:
        stats = FrameStatistics.compute(
            self.model, field, t, with_energy=self.with_energy, with_rate=self.with_rate
        )
        self.times.append(stats.t)
        self.energy.append(stats.energy)
        self.amplitude.append(stats.amplitude)
        self.rate_l2.append(stats.rate_l2)
        self.u_min.append(stats.u_min)
        self.u_max.append(stats.u_max)

    def as_arrays(self) -> dict[str, np.ndarray]:
        """The series as numpy arrays keyed times, energy, amplitude, rate_l2, u_min, u_max."""
        names = ("times", "energy", "amplitude", "rate_l2", "u_min", "u_max")
        return {name: np.asarray(getattr(self, name), dtype=float) for name in names}


class SteadyStateStop(TrackerBase):
    """Ends the run once ∂t u is small: absolutely (rate_l2 < ``tol``) or relative to the
    state (rate_l2 < ``rtol`` · rms(u)).

    rate_l2 = sqrt(∫(∂t u)² dω / ∫dω) is absolute (units h/τ_h); for the gradient flows of
    the sandbox rate_l2² · area = −dE/dt. rms(u) is the area-RMS of u, so rate_l2 / rms(u)
    is the fraction by which the state changes per unit time: a pattern of any amplitude
    is steady once it changes by less than ``rtol`` per τ, while a small state that grows
    or decays at a rate above ``rtol`` (near onset) is not stopped, as an absolute
    threshold above its rate_l2 would stop it. On convergence the tracker records
    ``t_stop`` and ``rate_at_stop`` and raises py-pde's
    :class:`~pde.trackers.base.FinishedSimulation` (a StopIteration): the controller ends
    the run as *successful* with ``info["stop_reason"]`` naming the criterion. ``t_stop``
    stays None if the run ends otherwise. ``times``, ``rates`` and ``relative_rates`` hold
    every check.

    Args:
        model: the PDE (``evolution_rate``).
        tol: threshold on rate_l2.
        rtol: threshold on rate_l2 / rms(u) (None: not used).
        interrupts: when to check: a number is an interval of exact times
            (:class:`~sandbox.trackers.interrupts.ScheduledInterrupts`); default 1.
    """

    def __init__(self, model, tol: float, interrupts: InterruptData = 1, rtol: float | None = None):
        for name, value in (("tol", tol), ("rtol", rtol)):
            if value is None and name == "rtol":
                continue
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                msg = f"SteadyStateStop: {name}={value!r} must be a positive number"
                raise ValueError(msg)
        super().__init__(interrupts=scheduled(interrupts))
        self.model = model
        self.tol = float(tol)
        self.rtol = None if rtol is None else float(rtol)
        self.t_stop: float | None = None
        self.rate_at_stop: float | None = None
        self.times: list[float] = []
        self.rates: list[float] = []
        self.relative_rates: list[float] = []

    @property
    def converged(self) -> bool:
        """Whether the run was ended by this tracker."""
        return self.t_stop is not None

    def handle(self, field, t: float) -> None:
        if called_early(self, t):
            return  # checks happen at their scheduled times only
        rate = rate_l2(self.model, field, t)
        size = area_rms(field.grid, field.data)
        relative = rate / size if size > 0 else math.inf
        self.times.append(float(t))
        self.rates.append(rate)
        self.relative_rates.append(relative)
        if rate < self.tol:  # NaN never converges
            criterion = f"rate_l2={rate:.3g} < tol={self.tol:g}"
        elif self.rtol is not None and relative < self.rtol:
            criterion = f"rate_l2 / rms(u)={relative:.3g} < rtol={self.rtol:g}"
        else:
            return
        self.t_stop, self.rate_at_stop = float(t), rate
        raise FinishedSimulation(f"steady state: {criterion} at t={t:.6g}")


class BlowupGuard(TrackerBase):
    """Stops a run whose state is no longer finite or exceeds ``max_amplitude``.

    Raises :class:`sandbox.solvers.NumericalBlowupError` (a RuntimeError) with a message
    naming the time t; its ``last_state`` holds the last finite state the guard saw
    (also written back into the state, as the sandbox's own solvers do), and ``t`` the
    time of detection. The sandbox's stiff solvers already check after every step; the
    guard covers py-pde's own solvers (explicit, implicit, scipy), which do not.

    Args:
        max_amplitude: bound on max |u| (units of h).
        interrupts: when to check (py-pde interrupt data; default every 1 time unit).
    """

    def __init__(self, max_amplitude: float = 1e6, interrupts: InterruptData = 1):
        super().__init__(interrupts=interrupts)
        self.max_amplitude = float(max_amplitude)
        self.last_finite: np.ndarray | None = None
        self.t_last_finite: float | None = None
        self._solver_info: dict[str, Any] = {}

    def initialize(self, field, info: InfoDict = None) -> float:
        self._solver_info = {} if info is None else (info.get("solver") or {})
        self.last_finite = None
        self.t_last_finite = None
        return super().initialize(field, info)

    def handle(self, field, t: float) -> None:
        data = np.asarray(field.data)
        with np.errstate(invalid="ignore"):
            finite = bool(np.all(np.isfinite(data)))
            peak = float(np.max(np.abs(data))) if finite else math.nan
        if finite and peak <= self.max_amplitude:
            if self.last_finite is None:
                self.last_finite = data.copy()
            else:
                self.last_finite[...] = data
            self.t_last_finite = float(t)
            return
        from sandbox.solvers import NumericalBlowupError

        reason = (
            "the solution is no longer finite"
            if not finite
            else f"max |u| = {peak:.3g} exceeds max_amplitude={self.max_amplitude:g}"
        )
        kept = (
            f"the state holds the last finite values (t={self.t_last_finite:.6g})"
            if self.t_last_finite is not None
            else "no finite state was seen"
        )
        step = self._solver_info.get("steps")
        dt = self._solver_info.get("dt")
        step = int(step) if step is not None else -1
        dt = float(dt) if dt is not None else math.nan
        msg = (
            f"numerical blow-up at t={t:.6g} (detected by BlowupGuard): {reason}; {kept}. "
            "Remedy: reduce dt, or use one of the sandbox's stiff solvers "
            "('etdrk2' with adaptive=True, or the energy-stable 'stabilized')."
        )
        if self.last_finite is not None:
            field.data[...] = self.last_finite
        raise NumericalBlowupError(msg, t=float(t), step=step, dt=dt, last_state=self.last_finite)


class PatternTracker(TrackerBase):
    """Records the pattern class (:func:`~sandbox.patterns.classify`) per frame.

    Attributes: ``times``, ``patterns`` (class names), ``reports`` (the full
    :class:`~sandbox.patterns.PatternReport` per frame, if ``keep_reports``),
    and ``regional[name]`` (class names per region, for the masks in ``regions``).

    Args:
        interrupts: when to classify (py-pde interrupt data; default every 1 time unit).
        mask: classify only this region (boolean array of the grid's shape).
        regions: further named regions, e.g. ``{"inner": K < 0, "outer": K > 0}``.
        flat_amplitude: amplitude below which a region is "flat".
        keep_reports: keep the full reports (else only the class names).
    """

    def __init__(
        self,
        interrupts: InterruptData = 1,
        *,
        mask: np.ndarray | None = None,
        regions: Mapping[str, np.ndarray] | None = None,
        flat_amplitude: float = FLAT_AMPLITUDE,
        keep_reports: bool = True,
    ):
        super().__init__(interrupts=interrupts)
        self.mask = None if mask is None else np.asarray(mask, dtype=bool)
        self.regions = {name: np.asarray(m, dtype=bool) for name, m in (regions or {}).items()}
        self.flat_amplitude = float(flat_amplitude)
        self.keep_reports = bool(keep_reports)
        self.times: list[float] = []
        self.patterns: list[str] = []
        self.reports: list[PatternReport] = []
        self.regional: dict[str, list[str]] = {name: [] for name in self.regions}

    def _classify(self, field, mask: np.ndarray | None) -> PatternReport | None:
        try:
            return classify(field.data, field.grid, mask, flat_amplitude=self.flat_amplitude)
        except ValueError:  # not finite: nothing to classify
            return None

    def handle(self, field, t: float) -> None:
        report = self._classify(field, self.mask)
        self.times.append(float(t))
        self.patterns.append(report.pattern if report is not None else "none")
        if self.keep_reports:
            self.reports.append(report)
        for name, mask in self.regions.items():
            regional = self._classify(field, mask)
            self.regional[name].append(regional.pattern if regional is not None else "none")
