"""The command line's own streams: a closed or full stdout/stderr never ends a command in a
traceback, and an OSError of a file becomes one line, "cannot write PATH: reason".

:func:`guarded_streams` wraps ``sys.stdout`` and ``sys.stderr`` for the duration of a
command (:func:`sandbox.cli.main`):

- a standard descriptor (0, 1, 2) that is closed when the command starts (``>&-``,
  ``2>&-``) is opened on /dev/null first, so that no file the command opens later gets
  its number and receives what is printed (a result file would be corrupted by a line);
- the first write to a stream that fails (a reader that went away: EPIPE; /dev/full:
  ENOSPC; a terminal that is gone: EIO) is remembered and every later write is dropped,
  so the command finishes its work (the files it writes are complete) instead of
  stopping at a print; :attr:`GuardedStream.error` then says what happened, and the
  command's exit status is 141 (128 + SIGPIPE, as a shell tool cut off by a pipe) where
  it would have been 0;
- a line that the stream's encoding cannot represent (a file name that is not UTF-8) is
  written with backslash escapes instead of raising UnicodeEncodeError.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import sys
from collections.abc import Iterator
from typing import Any

WRITE_ERRNOS = frozenset(
    {
        errno.EROFS,
        errno.ENOSPC,
        errno.EDQUOT,
        errno.EFBIG,
        errno.EISDIR,
        errno.EEXIST,
        errno.ENAMETOOLONG,
        errno.ELOOP,
        errno.EXDEV,
        errno.ENOTDIR,
        errno.EACCES,
        errno.EPERM,
        errno.ENOENT,
    }
)
"""Errors that opening or writing an output gives (a read of an input gives some of them
too; a path that exists and is a readable file is then said to be "used", not written)."""


class GuardedStream(io.TextIOBase):
    """A text stream that forwards to ``stream`` until a write fails, then drops
    everything (``error`` holds the first failure; ``closed_at_start`` marks a stream
    that was closed before the command began)."""

    def __init__(self, stream: Any, name: str):
        super().__init__()
        self.stream = stream
        self.name = name
        self.error: OSError | None = None
        if stream is None:
            self.error = OSError(errno.EBADF, "closed")

    def write(self, text: str) -> int:
        if self.error is None:
            try:
                try:
                    self.stream.write(text)
                except UnicodeEncodeError:
                    encoding = getattr(self.stream, "encoding", None) or "utf-8"
                    safe = text.encode(encoding, "backslashreplace").decode(encoding)
                    self.stream.write(safe)
            except OSError as err:  # BrokenPipeError included
                self.error = err
            except ValueError as err:  # "I/O operation on closed file"
                self.error = OSError(errno.EBADF, str(err))
        return len(text)

    def flush(self) -> None:
        if self.error is None:
            try:
                self.stream.flush()
            except OSError as err:
                self.error = err
            except ValueError as err:
                self.error = OSError(errno.EBADF, str(err))

    def writable(self) -> bool:
        return True

    def isatty(self) -> bool:
        if self.error is not None:
            return False
        try:
            return bool(self.stream.isatty())
        except (OSError, ValueError, AttributeError):
            return False

    def fileno(self) -> int:
        if self.stream is None:
            raise io.UnsupportedOperation(f"{self.name} is closed")
        return self.stream.fileno()

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return getattr(self.stream, "encoding", None) or "utf-8"

    @property
    def errors(self) -> str:  # type: ignore[override]
        return "backslashreplace"

    def reason(self) -> str:
        """The failure in words ("is closed", "failed: No space left on device"), ""
        where there was none."""
        if self.error is None:
            return ""
        if self.error.errno == errno.EBADF:
            return "is closed"
        return f"failed: {self.error.strerror or self.error or type(self.error).__name__}"


def open_closed_descriptors() -> None:
    """Open /dev/null on each of the descriptors 0, 1, 2 that is closed, so that a file
    opened later cannot take its number."""
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            with contextlib.suppress(OSError):
                null = os.open(os.devnull, os.O_RDWR)
                if null != fd:
                    os.dup2(null, fd)
                    os.close(null)


@contextlib.contextmanager
def guarded_streams() -> Iterator[tuple[GuardedStream, GuardedStream]]:
    """``sys.stdout`` and ``sys.stderr`` as :class:`GuardedStream` inside the block (the
    originals restored after it); yields (stdout, stderr)."""
    open_closed_descriptors()
    original = sys.stdout, sys.stderr
    out, err = GuardedStream(sys.stdout, "stdout"), GuardedStream(sys.stderr, "stderr")
    sys.stdout, sys.stderr = out, err
    try:
        yield out, err
    finally:
        out.flush()
        err.flush()
        sys.stdout, sys.stderr = original


def os_error_message(error: OSError) -> str:
    """An OSError of a file as one line: ``cannot write 'PATH': reason`` (``cannot use``
    where the path is an existing regular file that the error may have been reading), or
    the reason alone where the error names no file."""
    from .outputs import shown

    reason = error.strerror or str(error) or type(error).__name__
    if error.filename is None:
        return f"cannot write: {reason}"
    path = os.fsdecode(error.filename)
    if error.filename2 is not None:
        path = f"{path} -> {os.fsdecode(error.filename2)}"
    verb = "write"
    if error.errno not in WRITE_ERRNOS or (
        error.errno in (errno.EACCES, errno.EPERM, errno.ENOENT) and os.path.isfile(path)
    ):
        verb = "use"
    return f"cannot {verb} {shown(path)}: {reason}"
