"""Trackers of the wrinkling sandbox: live statistics, classifier, guards and the writer.

All trackers are py-pde :class:`~pde.trackers.base.TrackerBase` subclasses, for
``model.solve(state, t_range=T, dt=dt, solver="etdrk2", tracker=[...])``.

Modules:
    statistics  ``energy``, ``amplitude``, ``rate_l2`` on (model, field); ``FrameStatistics``
    trackers    ``ProgressTracker``, ``StatisticsTracker`` (= ``EnergyTracker``),
                ``SteadyStateTracker``, ``BlowupGuard``, ``PatternTracker``
    classifier  ``classify(u, grid, mask=None) -> PatternReport``: "flat", "hexagons",
                "labyrinths" or "mixed"
    netcdf      ``NetCDFWriter`` (streaming, crash-safe result file), ``read_last_frame``
"""

from .classifier import PATTERNS, PatternReport, classify
from .netcdf import NetCDFWriter, read_last_frame
from .statistics import FrameStatistics, amplitude, energy, rate_l2
from .trackers import (
    BlowupGuard,
    EnergyTracker,
    PatternTracker,
    ProgressTracker,
    StatisticsTracker,
    SteadyStateTracker,
)

__all__ = [
    "PATTERNS",
    "BlowupGuard",
    "EnergyTracker",
    "FrameStatistics",
    "NetCDFWriter",
    "PatternReport",
    "PatternTracker",
    "ProgressTracker",
    "StatisticsTracker",
    "SteadyStateTracker",
    "amplitude",
    "classify",
    "energy",
    "rate_l2",
    "read_last_frame",
]
