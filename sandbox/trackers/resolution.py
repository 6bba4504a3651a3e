"""Under-resolution caught while a run goes on: the spectral-tail guard.

An under-resolved grid does not blow up at once; it aliases. Energy piles up in the
modes the grid can barely represent, and the pattern turns into grid-aligned stripes of
the wrong amplitude (a sphere of R = 24 h on a 96 × 48 grid reaches U = 18 h where finer
grids agree on hexagons of U = 6.1 h). :class:`ResolutionGuard` measures at every saved
frame the share of ∫u² dω in the top third of the resolved modes
(:func:`~sandbox.trackers.statistics.spectral_tail`; the result file stores it per frame
as ``spectral_tail``, with ``tol`` as its ``warning_above`` attribute). Above ``tol`` it
warns on the stream; if the tail stays above ``tol`` for ``patience`` frames in a row and
has grown over them, it stops the run with :class:`UnderResolvedError`. The default
``tol`` comes from ``benchmarks/resolution_calibration.py``: resolved final states on
spectral spheres keep the tail below 2.6e-2 (0 of 85 above 0.03), and 75 of the 76 grids
whose amplitude is more than 10 % off reach 0.21 or more. The tail measures aliasing: it
stays small where an error is not aliasing — finite volumes (8 % off at a tail of 5e-4),
and the torus, whose top modes are set by the fine inner equator while the outer one is
the under-resolved part — so there the validation rule (:mod:`sandbox.resolution`) is
the safeguard.
"""

from __future__ import annotations

import math
import sys
from typing import IO

from pde.trackers.base import TrackerBase
from pde.trackers.interrupts import InterruptData

from .interrupts import called_early, scheduled
from .statistics import spectral_tail

__all__ = ["TAIL_TOLERANCE", "ResolutionGuard", "UnderResolvedError"]

TAIL_TOLERANCE = 5e-2
"""Spectral tail above which a frame counts as under-resolved (see the module docstring)."""


class UnderResolvedError(RuntimeError):
    """The spectral tail kept growing above its tolerance: the grid is too coarse.

    ``t``: the time of the last frame checked; ``tails``: (t, tail) of the frames that
    led to the stop."""

    def __init__(self, message: str, *, t: float, tails: list[tuple[float, float]]):
        super().__init__(message)
        self.t = t
        self.tails = tails


class ResolutionGuard(TrackerBase):
    """Warns when the spectral tail of the state exceeds ``tol``; stops once it keeps
    growing there.

    Args:
        tol: tolerance on the share of ∫u² dω in the top third of the resolved modes.
        patience: frames in a row above ``tol``, the last with a larger tail than the
            first, after which the run stops (0: never stop, only warn).
        interrupts: when to check (a number: exact times, as the writer's frames).
        stream: where warnings go (default ``sys.stderr``).

    Attributes:
        times, tails: every check; ``warnings``: the warning texts issued.
    """

    def __init__(
        self,
        tol: float = TAIL_TOLERANCE,
        patience: int = 3,
        interrupts: InterruptData = 1,
        *,
        stream: IO[str] | None = None,
    ):
        if not (math.isfinite(tol) and 0 < tol < 1):
            raise ValueError(f"ResolutionGuard: tol={tol!r} must lie in (0, 1)")
        super().__init__(interrupts=scheduled(interrupts))
        self.tol = float(tol)
        self.patience = int(patience)
        self._stream = stream
        self.times: list[float] = []
        self.tails: list[float] = []
        self.warnings: list[str] = []
        self._above = 0  # frames in a row above tol
        self._t_first: float | None = None  # the initial frame, which is not checked

    def initialize(self, field, info=None) -> float:
        self._t_first, self._above = None, 0
        return super().initialize(field, info)

    def handle(self, field, t: float) -> None:
        if called_early(self, t):
            return
        if self._t_first is None:  # the initial state (random data: all modes) is no pattern
            self._t_first = float(t)
            return
        tail = spectral_tail(field)
        self.times.append(float(t))
        self.tails.append(tail)
        if not tail > self.tol:  # NaN (no eigenbasis) is not a warning
            self._above = 0
            return
        self._above += 1
        if not self.warnings:
            self._warn(
                f"under-resolved? at t={t:.6g} the top third of the resolved modes holds "
                f"{tail:.2g} of ∫u² (tolerance {self.tol:g}): refine grid.shape"
            )
        recent = list(zip(self.times, self.tails, strict=True))[-self.patience :]
        if self.patience and self._above >= self.patience and recent[-1][1] > recent[0][1]:
            history = ", ".join(f"{value:.2g} at t={time:.6g}" for time, value in recent)
            msg = (
                f"under-resolved: the spectral tail stayed above {self.tol:g} and grew over "
                f"{self.patience} frames ({history}). Remedy: a finer grid.shape (about "
                "1.5× the points along each axis; docs/guide/resolution.md); the result file "
                "keeps every frame."
            )
            raise UnderResolvedError(msg, t=float(t), tails=recent)

    def _warn(self, text: str) -> None:
        self.warnings.append(text)
        stream = self._stream if self._stream is not None else sys.stderr
        stream.write(f"warning: {text}\n")
        stream.flush()
