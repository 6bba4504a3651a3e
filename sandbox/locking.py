"""One writer per result file: an exclusive lock held for the whole run.

:class:`ResultLock` takes an advisory ``flock`` on a lock file beside the result
(``out/x.nc.lock``) that records who holds it (host, process id, start time, command).
The kernel releases an flock when its process ends in any way, SIGKILL included, so a
lock file left behind by a dead process is stale by construction: the next run takes it
over. A second run on the same file meets a held lock and stops with
:class:`LockedError`, naming the other process.
"""

from __future__ import annotations

import datetime
import fcntl
import json
import os
import socket
import sys
from pathlib import Path

__all__ = ["LockedError", "ResultLock"]


class LockedError(RuntimeError):
    """The result file is being written by another process."""


class ResultLock:
    """Exclusive lock on ``path`` for the lifetime of a run (a context manager).

    Args:
        path: the result file (the lock is ``path`` + ".lock").
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.lock_path = self.path.with_name(self.path.name + ".lock")
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the lock, or raise :class:`LockedError` naming the process that holds it."""
        self.lock_path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                msg = (
                    f"{self.path} is being written by another run ({holder}); wait for it to "
                    "finish, or choose another output with -o"
                )
                raise LockedError(msg) from None
            # the holder before us may have removed the file between our open and flock:
            # then we hold a lock on a file nobody else can see, and must try again
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.lock_path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(_holder()).encode())
        os.fsync(fd)
        self._fd = fd

    def release(self) -> None:
        """Give the lock up and remove the lock file (safe to call twice)."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            os.unlink(self.lock_path)  # while still holding it, so no one takes a stale copy
        except FileNotFoundError:
            pass
        finally:
            os.close(fd)

    def __enter__(self) -> ResultLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _holder() -> dict[str, object]:
    return {
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "command": " ".join(sys.argv),
    }


def _read_holder(fd: int) -> str:
    """Who holds the lock, in words, from what the holder wrote into the lock file."""
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        holder = json.loads(os.read(fd, 4096).decode() or "{}")
        return (
            f"process {holder['pid']} on {holder['host']}, started {holder['started']}: "
            f"{holder['command']}"
        )
    except (OSError, ValueError, KeyError, TypeError):
        return "a process that has not yet said who it is"
