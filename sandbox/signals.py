"""How a run reacts to signals: SIGINT, SIGTERM and SIGHUP end it cleanly, SIGXFSZ does not
kill it.

Inside :class:`RunSignals` the first SIGINT, SIGTERM or SIGHUP (a dropped ssh session)
only records a request to stop; the solver polls :meth:`RunSignals.requested` after
every step, so the run ends between two steps, the runner saves that state and closes
the result file, and the command exits 130, 143 or 129 (128 + the signal's number) with
a message that says how to resume. A second signal of the same kind acts at
once, as it would outside. SIGXFSZ (a file size limit reached) is ignored, so the write
that hits the limit fails with an error the writer reports, instead of the kernel
ending the process.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType

__all__ = ["RunSignals"]

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class RunSignals:
    """A context manager that turns SIGINT/SIGTERM/SIGHUP into a stop request (main thread only;
    elsewhere, as in a worker thread, it changes nothing)."""

    def __init__(self):
        self.received: int | None = None
        self._previous: dict[int, object] = {}

    def requested(self) -> bool:
        """Whether a stop was asked for."""
        return self.received is not None

    @property
    def exit_status(self) -> int:
        """128 + the signal's number (130 for SIGINT, 143 for SIGTERM, 129 for SIGHUP)."""
        return 128 + int(self.received or 0)

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        self.received = signum
        signal.signal(signum, self._previous.get(signum, signal.SIG_DFL))  # a second one acts

    def __enter__(self) -> RunSignals:
        if threading.current_thread() is threading.main_thread():
            for signum in STOP_SIGNALS:
                self._previous[signum] = signal.signal(signum, self._handle)
            if hasattr(signal, "SIGXFSZ"):
                self._previous[signal.SIGXFSZ] = signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
