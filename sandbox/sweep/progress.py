"""Live progress of a sweep on a stream (stderr): counts, the run that ended, and an ETA.

One line per change, never more than one a second unless runs finished (their line
names them)::

    sweep out/s.nc: 16 runs on 2 workers (process pool): 4 finished before, 12 to run
    sweep out/s.nc: 4/16 done, 2 running, 0 failed
    sweep out/s.nc: 5/16 done, 2 running, 0 failed; ETA 1 min 10 s | radius=40_seed=0: ok (12.3 s)

The ETA is the mean time of the runs finished so far times the runs left, over the
workers.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import IO, Any


def duration(seconds: float) -> str:
    """``45 s``, ``3 min 20 s``, ``2 h 05 min``."""
    seconds = max(0.0, seconds)
    if seconds < 60:
        return f"{seconds:.0f} s" if seconds >= 10 else f"{seconds:.1f} s"
    minutes, secs = divmod(round(seconds), 60)
    if minutes < 60:
        return f"{minutes} min {secs:02d} s"
    hours, minutes = divmod(minutes, 60)
    return f"{hours} h {minutes:02d} min"


class Progress:
    """Counts of a sweep's runs, printed as they change.

    Args:
        stream: where the lines go.
        label: names the sweep in each line (its combined file).
        total: runs in the sweep.
        workers: runs at a time (for the ETA).
        interval: fewest seconds between two lines that no finished run asks for.
    """

    def __init__(
        self,
        stream: IO[str],
        label: str,
        total: int,
        workers: int,
        *,
        interval: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
    ):
        self.stream = stream
        self.label = label
        self.total = total
        self.workers = workers
        self.interval = interval
        self.clock = clock
        self.done = self.failed = self.running = self.queued = 0
        self._times: list[float] = []
        self._last = -float("inf")
        self._dirty = False
        self._events: list[str] = []

    def begin(self, done: int, failed: int, to_run: int, executor: str) -> None:
        """The plan: runs finished before (``failed`` of them blew up or failed) and to run."""
        self.done, self.failed, self.queued = done, failed, to_run
        self._print(
            f"{self.total} runs on {self.workers} worker(s) ({executor}): "
            f"{done} finished before, {to_run} to run"
        )

    def started(self) -> None:
        """A run was handed to the executor."""
        self.queued -= 1
        self.running += 1
        self._dirty = True

    def finished(self, name: str, outcome: dict[str, Any]) -> None:
        """A run came back with ``outcome`` (status, elapsed); its line comes at the next
        :meth:`flush`, which shows the counts after the free workers got new runs."""
        self.running -= 1
        status = outcome.get("status", "pending")
        if status in ("ok", "blowup", "error"):
            self.done += 1
            self.failed += status != "ok"
        elapsed = outcome.get("elapsed")
        if isinstance(elapsed, int | float):
            self._times.append(float(elapsed))
        took = f" ({duration(elapsed)})" if isinstance(elapsed, int | float) else ""
        self._events.append(f"{name}: {status}{took}")

    def abandoned(self, runs: int) -> None:
        """``runs`` left without a result (the sweep stopped or the executor failed)."""
        self.running -= runs
        self._dirty = True

    def flush(self) -> None:
        """A line naming the runs finished since the last flush; else the counts, if they
        changed and the last line is ``interval`` old."""
        if self._events:
            self._emit(" | " + ", ".join(self._events))
        elif self._dirty and self.clock() - self._last >= self.interval:
            self._emit("")
        self._events.clear()

    def say(self, text: str) -> None:
        """A line about the sweep (it stops, it is written)."""
        self._print(text)

    def eta(self) -> str:
        """Time left, from the mean run time so far ("" before the first run ends)."""
        left = self.queued + self.running
        if not self._times or not left:
            return ""
        mean = sum(self._times) / len(self._times)
        return f"; ETA {duration(mean * left / max(1, min(self.workers, left)))}"

    def _emit(self, event: str) -> None:
        counts = f"{self.done}/{self.total} done, {self.running} running, {self.failed} failed"
        self._print(f"{counts}{self.eta()}{event}")
        self._dirty = False

    def _print(self, text: str) -> None:
        self._last = self.clock()
        print(f"sweep {self.label}: {text}", file=self.stream, flush=True)
