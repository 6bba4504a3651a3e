"""Trackers of the wrinkling sandbox: live statistics, pattern classes, guards, the writer.

All trackers are py-pde :class:`~pde.trackers.base.TrackerBase` subclasses, for
``model.solve(state, t_range=T, dt=dt, solver="etdrk2", tracker=[...])``. Their names
differ from py-pde's own trackers (``progress``, ``steady_state``) where they do
something else: :class:`ProgressLine` is a line of live statistics with an ETA, not a
tqdm bar; :class:`SteadyStateStop` ends a run on the area-RMS of ∂t u.

Modules:
    statistics: ``energy``, ``amplitude``, ``rate_l2``, ``spectral_tail``; ``FrameStatistics``
    trackers: ``ProgressLine``, ``StatisticsTracker``, ``SteadyStateStop``,
                ``BlowupGuard``, ``PatternTracker`` (classes from :mod:`sandbox.patterns`)
    resolution: ``ResolutionGuard``: the spectral-tail monitor of under-resolution
    interrupts: ``ScheduledInterrupts``: frames at exact times
    netcdf: ``NetCDFWriter`` (streaming, crash-safe result file), ``read_last_frame``
"""

from ..patterns import PATTERNS, PatternReport, classify
from .interrupts import ScheduledInterrupts
from .netcdf import NetCDFWriter, check_result_file, read_last_frame
from .resolution import ResolutionGuard, UnderResolvedError
from .statistics import FrameStatistics, amplitude, energy, rate_l2, spectral_tail
from .trackers import (
    BlowupGuard,
    PatternTracker,
    ProgressLine,
    StatisticsTracker,
    SteadyStateStop,
)

__all__ = [
    "PATTERNS",
    "BlowupGuard",
    "FrameStatistics",
    "NetCDFWriter",
    "PatternReport",
    "PatternTracker",
    "ProgressLine",
    "ResolutionGuard",
    "ScheduledInterrupts",
    "StatisticsTracker",
    "SteadyStateStop",
    "UnderResolvedError",
    "amplitude",
    "check_result_file",
    "classify",
    "energy",
    "rate_l2",
    "read_last_frame",
    "spectral_tail",
]
