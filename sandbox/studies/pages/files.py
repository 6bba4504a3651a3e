"""The files a report writes: never onto one of its inputs, never half written, and
received data a study cannot read named as such (a :class:`ReportError`, not a traceback)."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from ...trackers.netcdf import ResultFileError
from .. import ReportError


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def guard_outputs(
    outputs: Iterable[str | os.PathLike], inputs: Iterable[str | os.PathLike]
) -> None:
    """Refuse (ReportError) writing ``outputs`` where one would replace one of the
    ``inputs`` (the file itself, through a symbolic link, or as another name of it: a
    hard link), or where one is a dangling link or not a regular file."""

    sources = [Path(p) for p in inputs if str(p) and os.path.exists(p)]
    for output in (Path(p) for p in outputs):
        if not os.path.lexists(output):
            continue
        if os.path.islink(output) and not os.path.exists(output):
            target = os.readlink(output)
            msg = f"the report file {str(output)!r} is a dangling symbolic link (to {target!r})"
            raise ReportError(f"{msg}; remove it or choose another folder")
        for source in sources:
            if _same_file(output, source):
                real = os.path.realpath(output)
                link = f" (a link to {real!r})" if os.path.islink(output) else ""
                msg = (
                    f"the report file {str(output)!r}{link} is the input {str(source)!r}: "
                    "writing it would replace the input; remove the link or choose another "
                    "folder (-o)"
                )
                raise ReportError(msg)
        if not os.path.isfile(output):
            msg = f"the report file {str(output)!r} is not a regular file"
            raise ReportError(f"{msg}; remove it or choose another folder (-o)")


def replace_file(target: Path, write: Callable[[Path], Any]) -> None:
    """``write(temporary)`` to a new file beside ``target`` (same suffix), which then
    replaces ``target``: a link there is replaced itself, never written through, and no
    reader sees half a file."""
    temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp{target.suffix}")
    try:
        write(temporary)
        os.replace(temporary, target)
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def study_data(name: str, compute: Callable[[], Any]) -> Any:
    """``compute()`` of the study ``name`` on received files: data of another layout than
    the study reads (a missing variable, text where numbers belong) become a ReportError
    that names what failed, not a traceback."""

    try:
        return compute()
    except (ReportError, ResultFileError):
        raise
    except (KeyError, IndexError, TypeError, ValueError, OverflowError, ZeroDivisionError) as err:
        msg = (
            f"the {name} study cannot read this file's data ({type(err).__name__}: {err}): "
            "it is not a combined file of this study as the sandbox writes it (if it is, "
            "report this as a bug)"
        )
        raise ReportError(msg) from None
