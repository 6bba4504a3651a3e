"""Can an output be written where it is asked for? The true cause where it cannot.

Every command that writes asks here before any work: ``sandbox run`` (the result file:
:func:`sandbox.experiment.check_output`), ``sandbox sweep`` (the run folder and the
combined file), ``plot -o``, ``report -o`` and ``bench -o``. The answer is a phrase that
names the path, the cause and the remedy, one of:

- a name (one part of the path) or the whole path longer than the file system allows
  (ENAMETOOLONG);
- a path that is not UTF-8 text (bytes of another encoding in a name), which the netCDF
  library cannot open;
- the path lies under a regular file (``a_file/out.nc``);
- the folder does not exist, where the command does not create folders (``plot``);
- the folder, or, where it does not exist and the command would create it with its
  parents, its nearest existing folder is not writable (permission), is on a read-only
  file system, or on a pseudo file system such as /proc or /sys, which holds no files
  (statvfs reports 0 bytes free there: that is not a full disk);
- an existing file that would be written in place is not writable.

Writability is found by a real attempt, a temporary file created and removed in the
folder, not from the permission bits alone (:func:`os.access` says yes to root on /proc,
and knows nothing of what a server refuses); ``sandbox sweep --dry-run``, which must
change nothing, asks the file system's type and flags and access(2) instead.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from pathlib import Path

NAME_MAX, PATH_MAX = 255, 4096
"""The usual limits (bytes), where the file system does not say (``os.pathconf``)."""
PSEUDO_FILE_SYSTEMS = frozenset(
    "proc sysfs cgroup cgroup2 devpts debugfs tracefs securityfs pstore bpf configfs "
    "fusectl mqueue hugetlbfs binfmt_misc efivarfs selinuxfs nsfs rpc_pipefs autofs".split()
)
"""Kernel file systems that hold no files of ours (by their type in /proc/self/mounts)."""
PROBE_PREFIX = ".sandbox-write-test-"


def output_problem(
    path: str | os.PathLike,
    *,
    creates_folders: bool = True,
    in_place: bool = True,
    probe: bool = True,
) -> str | None:
    """Why the file ``path`` cannot be created (or, existing, written), in words that name
    the path and the remedy; None where it can.

    Args:
        creates_folders: whether the writer creates the missing folders above ``path``
            (with their parents); if not, a missing folder is the problem.
        in_place: whether an existing file is written in place (opened for writing), so
            that it must be writable itself, or replaced (a new file renamed over it).
        probe: find whether the folder takes new files by creating one (removed at once;
            the folder's modification time changes); without it, from the file system's
            type and flags and access(2), which changes nothing (``--dry-run``) but misses
            what only the server knows (a root squashed by NFS).
    """
    path = Path(os.path.abspath(path))
    problem = _folder_problem(path.parent, creates_folders, path.name, probe)
    if problem is None and in_place and os.path.isfile(path) and not os.access(path, os.W_OK):
        problem = f"the file {shown(path)} is not writable (permission denied); choose another"
    return problem


def folder_problem(
    folder: str | os.PathLike, *, creates_folders: bool = True, probe: bool = True
) -> str | None:
    """Why files cannot be created in ``folder`` (created with its parents first, where
    ``creates_folders`` and it does not exist), in words; None where they can
    (``probe``: see :func:`output_problem`)."""
    return _folder_problem(Path(os.path.abspath(folder)), creates_folders, None, probe)


def _folder_problem(
    folder: Path, creates_folders: bool, name: str | None, probe: bool
) -> str | None:
    existing, missing = _nearest_existing(folder)
    if existing is None:
        return f"no part of {shown(folder)} can be looked up; choose another path"
    names = [*missing, *([name] if name else [])]
    full = folder / name if name else folder
    if len(os.fsencode(full)) >= (limit := _limit(existing, "PC_PATH_MAX", PATH_MAX)):
        return (
            f"the path is {len(os.fsencode(full))} bytes long, more than the {limit} the "
            "system allows; choose a shorter path"
        )
    limit = _limit(existing, "PC_NAME_MAX", NAME_MAX)
    for part in names:
        if len(os.fsencode(part)) > limit:
            return (
                f"the name {shown(part, 40)} is {len(os.fsencode(part))} bytes long, more than the "
                f"{limit} the file system allows (in {shown(existing)}); choose a shorter name"
            )
    try:
        os.fsencode(full).decode("utf-8")
    except UnicodeDecodeError:
        return (
            f"the path {shown(full)} is not UTF-8 text (the netCDF library, and the names "
            "stored in results and messages, take UTF-8 only); choose a UTF-8 name"
        )
    if not os.path.isdir(existing):
        kind = "a regular file" if os.path.isfile(existing) else "not a folder"
        return (
            f"{shown(existing)} is {kind}, so nothing can be created under it; choose a path "
            "in a folder"
        )
    if missing and not creates_folders:
        return (
            f"the folder {shown(folder)} does not exist, and this command does not create "
            f"folders; create it first (mkdir -p {shown(folder)}) or choose another path"
        )
    cause = _cannot_create_in(existing, probe)
    if cause is None:
        return None
    if missing:
        return (
            f"the folder {shown(folder)} does not exist and cannot be created: its nearest "
            f"existing folder {shown(existing)} {cause}"
        )
    return f"cannot write in {shown(existing)}: it {cause}"


def shown(path: str | os.PathLike, most: int = 160) -> str:
    """``path`` quoted for a message; a path longer than ``most`` characters is cut in the
    middle."""
    text = str(path)
    if len(text) > most:
        text = f"{text[: most // 2]}…{text[-most // 2 :]}"
    return repr(text)


def _nearest_existing(folder: Path) -> tuple[Path | None, list[str]]:
    """The nearest ancestor of ``folder`` (itself included) that exists, whatever it is,
    and the names below it that do not (or cannot be looked up: too long, no search
    permission)."""
    missing: list[str] = []
    while True:
        try:
            os.stat(folder)
            return folder, missing[::-1]
        except OSError:
            if folder == folder.parent:
                return None, missing[::-1]
            missing.append(folder.name)
            folder = folder.parent


def _limit(folder: Path, name: str, default: int) -> int:
    with contextlib.suppress(OSError, ValueError):
        value = os.pathconf(folder, name)
        if value and value > 0:
            return int(value)
    return default


def _cannot_create_in(folder: Path, probe: bool) -> str | None:
    """Whether a file can be created in the existing folder ``folder``: None, or the cause
    as a phrase ("is not writable (permission denied); ..."), from a real attempt
    (``probe``), or else from the file system's type and flags and access(2)."""
    if not probe:
        fstype, read_only = _file_system(folder)
        if read_only or fstype in PSEUDO_FILE_SYSTEMS or (fstype is None and _no_blocks(folder)):
            return cause_of(folder, OSError(errno.EROFS if read_only else errno.ENOENT, ""))
        if not os.access(folder, os.W_OK | os.X_OK):
            return cause_of(folder, OSError(errno.EACCES, "Permission denied"))
        return None
    try:
        handle, name = tempfile.mkstemp(prefix=PROBE_PREFIX, dir=folder)
    except OSError as err:
        return cause_of(folder, err)
    os.close(handle)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return None


def cause_of(folder: Path, err: OSError) -> str:
    """Why creating a file in the existing folder ``folder`` failed with ``err``, as a
    phrase with the remedy."""
    fstype, read_only = _file_system(folder)
    if err.errno == errno.EROFS or read_only:
        return "is on a read-only file system; choose a folder on a writable one"
    if fstype in PSEUDO_FILE_SYSTEMS or (fstype is None and _no_blocks(folder)):
        kind = f" {fstype}" if fstype else ""
        return (
            f"is on the pseudo file system{kind} (as /proc and /sys are), where no files can "
            "be created; choose a folder on a disk"
        )
    if err.errno in (errno.EACCES, errno.EPERM):
        return (
            "is not writable (permission denied); choose a folder you can write to, or "
            "change its permissions"
        )
    if err.errno in (errno.ENOSPC, errno.EDQUOT):
        return "is on a full disk (no space, inodes or quota left); free some, or choose another"
    return f"refuses new files ({err.strerror or err}); choose another folder"


def _no_blocks(folder: Path) -> bool:
    try:
        return os.statvfs(folder).f_blocks == 0
    except OSError:
        return False


def _file_system(folder: Path) -> tuple[str | None, bool]:
    """The type of the file system that holds ``folder`` and whether it is mounted
    read-only (from /proc/self/mounts, else statvfs; type None where unknown)."""
    read_only = False
    with contextlib.suppress(OSError, AttributeError):
        read_only = bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    try:
        lines = Path("/proc/self/mounts").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None, read_only
    real = os.path.realpath(folder)
    best, fstype, mounted_read_only = "", None, False
    for line in lines.splitlines():
        fields = line.split()
        if len(fields) < 4:
            continue
        point = fields[1].replace("\\040", " ").replace("\\011", "\t").replace("\\134", "\\")
        inside = real == point or real.startswith(point.rstrip("/") + "/")
        if inside and len(point) >= len(best):  # the last of equal mounts is on top
            best, fstype = point, fields[2]
            mounted_read_only = "ro" in fields[3].split(",")
    return fstype, read_only or mounted_read_only
