"""One writer per result file: an exclusive lock held for the whole run.

:class:`ResultLock` takes an advisory ``flock`` on a lock file beside the result that
records who holds it (host, process id, start time, command, the file). The kernel
releases an flock when its process ends in any way, SIGKILL included, so a lock file left
behind by a dead process is stale by construction: the next run takes it over. A second
run on the same file meets a held lock and stops with :class:`LockedError`, naming the
other process.

The lock is keyed on the file, not on the spelling of its path:

- it lies beside the output's resolved real path (``os.path.realpath``: every symbolic
  link on the way followed), so ``b.nc -> a.nc``, ``dir/../a.nc`` and ``a.nc`` are one
  writer (``a.nc.lock``);
- an output written in place (a run's file) that has several names (hard links) is
  refused: another name could be written at the same time without meeting this lock,
  and every copy would change. (A sweep's combined file is replaced, never written in
  place: ``in_place=False`` allows it.)

The lock file itself is never written through a link and never truncated unless it is
a stale sandbox lock: it is created with ``O_CREAT | O_EXCL | O_NOFOLLOW``; an existing
one is opened with ``O_NOFOLLOW`` and without ``O_TRUNC``, and taken over only when it
is a regular file with one name whose content is a lock record (or empty). A symbolic
link, a directory, a FIFO, a hard link or any other file at the lock's path is left as
it is and refused with :class:`LockFileError`, which names it and the remedy.
"""

from __future__ import annotations

import datetime
import errno
import fcntl
import json
import os
import socket
import stat
import sys
from pathlib import Path

__all__ = ["LockFileError", "LockedError", "ResultLock", "lock_path_of"]

MAX_RECORD = 4096
"""Largest lock record read back (bytes); a larger file is not a lock of ours."""
RECORD_KEYS = frozenset({"host", "pid", "started", "command", "file"})
"""The keys a lock record may hold (older sandbox versions wrote the first four)."""
TRIES = 100
"""Attempts to take a lock whose file is removed and replaced under us meanwhile."""


class LockedError(RuntimeError):
    """The result file is being written by another process, or cannot be locked."""


class LockFileError(LockedError):
    """The lock cannot be taken safely: its path holds something that is not a sandbox
    lock (a link, a directory, another file), or the output has several names. Nothing
    there is written; the message names the path and the remedy."""


def lock_path_of(path: str | os.PathLike) -> Path:
    """The lock file of the output ``path``: beside its resolved real path, ``.lock``
    appended to the name."""
    real = Path(os.path.realpath(path))
    return real.with_name(real.name + ".lock")


class ResultLock:
    """Exclusive lock on ``path`` for the lifetime of a run (a context manager).

    Args:
        path: the result file (the lock is :func:`lock_path_of` it).
        what: who writes, in messages ("run", "sweep").
        in_place: the file is written in place (opened for writing): refuse it where it
            has several names (hard links). False for a file that is replaced by a new
            one (renamed over it).
    """

    def __init__(self, path: str | os.PathLike, *, what: str = "run", in_place: bool = True):
        self.path = Path(path)
        self.lock_path = lock_path_of(self.path)
        self.what = what
        self.in_place = in_place
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the lock, or raise :class:`LockedError` naming the process that holds it
        (:class:`LockFileError` where the lock's path is not a lock of ours)."""
        self.lock_path = lock_path_of(self.path)  # again: a link may have been planted
        try:
            self.lock_path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise self._cannot(err) from None
        for _ in range(TRIES):
            opened = self._open()
            if opened is None:
                continue  # removed between two looks: try again
            fd, created = opened
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise LockedError(self._held_message(holder)) from None
            except OSError as err:  # a file system without locks
                os.close(fd)
                raise self._cannot(err) from None
            # the holder before us may have removed the file between our open and flock:
            # then we hold a lock on a file nobody else can see, and must try again
            if not _still_at(fd, self.lock_path):
                os.close(fd)
                continue
            if not created and not _is_record(fd):
                os.close(fd)
                msg = (
                    f"the lock file {str(self.lock_path)!r} exists and is not a sandbox lock "
                    "(its content is no lock record); it was left as it is: remove it or "
                    "choose another output"
                )
                raise LockFileError(msg)
            break
        else:
            msg = f"cannot take the lock {str(self.lock_path)!r}: it keeps being replaced"
            raise LockedError(msg)
        try:
            record = json.dumps({**_holder(), "file": os.path.realpath(self.path)}).encode()
            os.ftruncate(fd, 0)
            os.pwrite(fd, record, 0)
            os.fsync(fd)
        except OSError as err:
            self._fd = fd
            self.release()
            raise self._cannot(err) from None
        self._fd = fd
        problem = self._names_problem()
        if problem:
            self.release()
            raise LockFileError(problem)

    def _open(self) -> tuple[int, bool] | None:
        """(fd, created) of the lock file, read-write and never through a link; None
        where it vanished between two looks."""
        flags = os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
        try:
            return os.open(self.lock_path, flags | os.O_CREAT | os.O_EXCL, 0o644), True
        except FileExistsError:
            pass  # (a symbolic link, even a dangling one, is "existing" here: never followed)
        except OSError as err:
            raise self._cannot(err) from None
        try:
            fd = os.open(self.lock_path, flags)
        except FileNotFoundError:
            return None
        except OSError as err:
            if err.errno in (errno.EACCES, errno.EPERM):
                self._refuse_unwritable()
            raise self._not_a_lock(err) from None
        problem = _not_plain(os.fstat(fd))
        if problem:
            os.close(fd)
            raise self._not_a_lock(None, problem)
        return fd, False

    def _refuse_unwritable(self) -> None:
        """An existing lock file we may not write: held (LockedError) or a stale one of
        another user (LockFileError); never returns."""
        try:
            fd = os.open(self.lock_path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
        except OSError as err:
            raise self._not_a_lock(err) from None
        try:
            if _not_plain(os.fstat(fd)) is None:
                try:
                    fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
                except BlockingIOError:
                    raise LockedError(self._held_message(_read_holder(fd))) from None
        finally:
            os.close(fd)
        msg = (
            f"the lock file {str(self.lock_path)!r} is not writable (permission denied): a "
            "stale lock of another user; remove it, or choose another output"
        )
        raise LockFileError(msg)

    def _not_a_lock(self, err: OSError | None, problem: str = "") -> LockFileError:
        lock = str(self.lock_path)
        if (err is not None and err.errno == errno.ELOOP) or os.path.islink(lock):
            try:
                target = f" (to {os.readlink(lock)!r})"
            except OSError:
                target = ""
            problem = f"is a symbolic link{target}"
        elif (err is not None and err.errno == errno.EISDIR) or os.path.isdir(lock):
            problem = "is a directory"
        elif err is not None and not problem:
            return self._cannot(err)
        msg = (
            f"the lock file {lock!r} {problem}: a lock is never written through it; it was "
            f"left as it is: remove it (it is not a sandbox lock), or choose another output"
        )
        return LockFileError(msg)

    def _cannot(self, err: OSError) -> LockFileError:
        reason = err.strerror or str(err)
        return LockFileError(
            f"cannot create the lock file {str(self.lock_path)!r} beside {str(self.path)!r}: "
            f"{reason}; choose another output"
        )

    def _held_message(self, holder: str) -> str:
        real = os.path.realpath(self.path)
        same = "" if os.path.abspath(self.path) == real else f" (the same file as {real!r})"
        return (
            f"{self.path}{same} is being written by another {self.what} ({holder}); wait "
            f"for it to finish, or choose another output"
            + (" with -o" if self.what == "run" else "")
        )

    def _names_problem(self) -> str | None:
        """Why the output may not be written in place: several names (hard links)."""
        if not self.in_place:
            return None
        try:
            found = os.stat(self.path)
        except OSError:
            return None  # not there yet: this run creates it
        if stat.S_ISREG(found.st_mode) and found.st_nlink > 1:
            return (
                f"{self.path} has {found.st_nlink} names (hard links): another name could be "
                "written at the same time without meeting this lock, and writing it "
                f"changes every copy; break the link first (cp {self.path} {self.path}.copy "
                f"&& mv {self.path}.copy {self.path}) or choose another output"
            )
        return None

    def release(self) -> None:
        """Give the lock up and remove the lock file (safe to call twice)."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        try:
            if _still_at(fd, self.lock_path):  # ours: removed while still held
                os.unlink(self.lock_path)
        except OSError:
            pass
        finally:
            os.close(fd)

    def __enter__(self) -> ResultLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _not_plain(found: os.stat_result) -> str | None:
    """Why a file is not a lock file of ours (not regular, several names); None if it
    may be."""
    if not stat.S_ISREG(found.st_mode):
        return "is not a regular file"
    if found.st_nlink != 1:
        return f"has {found.st_nlink} names (hard links): it may be another file"
    return None


def _still_at(fd: int, path: Path) -> bool:
    """Whether the open file ``fd`` is still the one at ``path`` (not followed)."""
    try:
        return os.path.samestat(os.fstat(fd), os.lstat(path))
    except OSError:
        return False


def _is_record(fd: int) -> bool:
    """Whether the file holds a lock record (JSON with the holder's keys) or nothing."""
    try:
        data = os.pread(fd, MAX_RECORD + 1, 0)
    except OSError:
        return False
    if not data.strip():
        return True  # created by a process that died before it wrote who it was
    if len(data) > MAX_RECORD:
        return False
    try:
        record = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        return False
    return isinstance(record, dict) and "pid" in record and set(record) <= RECORD_KEYS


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
        holder = json.loads(os.pread(fd, MAX_RECORD, 0).decode() or "{}")
        return (
            f"process {holder['pid']} on {holder['host']}, started {holder['started']}: "
            f"{holder['command']}"
        )
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return "a process that has not yet said who it is"
