"""The run folder of a sweep: one result file and one outcome record per run, and a marker.

``output.path: out/my_sweep.nc`` puts the runs into ``out/my_sweep/``::

    out/my_sweep/sweep.json                          the marker: which sweep owns the folder
    out/my_sweep/sigma_e=0.2_radius=40_seed=0.nc     a run's result file (sandbox run format)
    out/my_sweep/sigma_e=0.2_radius=40_seed=0.json   its outcome, written when the run ends

An outcome record is JSON, written atomically (a temporary file, then ``os.replace``) by
the worker that ran the run, so that the sweep's own process may die at any moment: the
combined file can be rebuilt from the records at any time (:func:`sandbox.sweep.combine`).
The marker holds the sweep file's text and its identity (:func:`.spec.identity`); a
folder that holds runs of a different sweep is never written into.

A run is finished (:func:`finished`; a resumed sweep leaves it alone) when its record
says blowup or error, or ok for the scene's time.t_end (or a steady state) and its result
file still verifies; every other run is run again, from the last frame of its file where
there is one.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..config import SceneError
from ..outputs import output_problem, shown
from ..trackers.netcdf import ResultFileError, check_result_file
from .measures import FINISHED
from .spec import Point, Sweep, difference

MARKER = "sweep.json"


@contextlib.contextmanager
def replacing(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; it replaces ``path`` atomically when
    the block ends without an error (and is removed when it raises)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        yield temporary
        os.replace(temporary, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def write_json(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as JSON to ``path`` atomically (synced before it replaces the file)."""
    with replacing(path) as temporary, open(temporary, "w", encoding="utf-8") as file:
        json.dump(data, file, indent=1, sort_keys=True)
        file.flush()
        os.fsync(file.fileno())


def read_json(path: Path) -> dict[str, Any] | None:
    """The JSON object in ``path``; None if it is missing or not a JSON object."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def outcome_path(point: Point) -> Path:
    """The outcome record of a run: its result file with ``.json``."""
    return point.path.with_suffix(".json")


def read_outcome(point: Point) -> dict[str, Any] | None:
    """The recorded outcome of a run (None if there is none, or it is not readable)."""
    outcome = read_json(outcome_path(point))
    return outcome if outcome is not None and outcome.get("name") == point.name else None


def _runs_in(folder: Path) -> list[Path]:
    """Result files and outcome records in ``folder``."""
    if not folder.is_dir():
        return []
    return [
        path
        for path in folder.iterdir()
        if path.suffix in (".nc", ".json") and path.name != MARKER and not path.name.startswith(".")
    ]


def check_writable(sweep: Sweep, *, run_folder: bool = True, probe: bool = True) -> None:
    """Refuse (SceneError, before any run) a run folder (``run_folder``) or combined file
    that cannot be written, naming the true cause (:func:`sandbox.outputs.output_problem`:
    the missing folders are created, so it is their nearest existing folder that must be
    writable; ``probe``: by creating a file there and removing it)."""
    problems = []
    if run_folder:
        problem = output_problem(sweep.run_folder / MARKER, creates_folders=True, probe=probe)
        if problem:
            problems.append(f"output.path: the run folder {shown(sweep.run_folder)}: {problem}")
    if not problems:  # the same folders: where the run folder can be made, so can this file
        problem = output_problem(sweep.output, creates_folders=True, in_place=False, probe=probe)
        if problem:
            problems.append(f"output.path: the combined file {shown(sweep.output)}: {problem}")
    if problems:
        raise SceneError(problems, sweep.source)


def check_claim(sweep: Sweep, *, resume: bool) -> None:
    """Whether :func:`claim` would make ``sweep`` the owner of its run folder: SceneError
    where not (see there); reads only."""
    folder = sweep.run_folder
    if folder.exists() and not folder.is_dir():
        raise SceneError([f"output.path: the run folder {str(folder)!r} is a file"], sweep.source)
    runs = _runs_in(folder)
    marker = read_json(folder / MARKER)
    if runs and marker is None:
        msg = (
            f"output.path: {str(folder)!r} holds result files but no {MARKER}: it is not the "
            "run folder of a sweep; choose another output.path"
        )
        raise SceneError([msg], sweep.source)
    if runs and marker.get("identity") != sweep.identity:
        other = marker.get("source", "another sweep")
        msg = (
            f"output.path: {str(folder)!r} holds the runs of a different sweep ({other}): "
            f"{difference(sweep.identity, str(marker.get('identity', '{}')))}; choose "
            "another output.path"
        )
        raise SceneError([msg], sweep.source)
    if runs and not resume:
        done = sum(1 for point in sweep.points if finished(point, read_outcome(point)))
        msg = (
            f"{str(folder)!r} holds runs of this sweep ({done} of {len(sweep.points)} "
            "finished); use --resume to continue it (finished runs are not recomputed, "
            "interrupted ones continue from their last frame), or choose another output.path"
        )
        raise SceneError([msg], sweep.source)


def claim(sweep: Sweep, *, resume: bool) -> None:
    """Make ``sweep`` the owner of its run folder, or refuse (SceneError, before any run).

    A folder with runs in it is written into only when its marker names the same sweep
    (:func:`.spec.identity`: values may have been added, t_end raised) and ``resume`` is
    given; without ``resume`` the message says to use it.
    """
    check_claim(sweep, resume=resume)
    folder = sweep.run_folder
    folder.mkdir(parents=True, exist_ok=True)
    write_json(
        folder / MARKER,
        {"source": sweep.source, "sweep": sweep.text, "identity": sweep.identity},
    )


def last_time(path: Path) -> float | None:
    """Time of the last verified frame of the result file ``path`` (None: no file, no
    frame, or a damaged file)."""
    try:
        info = check_result_file(path, allow_empty=True)
    except ResultFileError:
        return None
    return float(info["times"][-1]) if info["frames"] else None


def finished(point: Point, outcome: dict[str, Any] | None) -> bool:
    """Whether ``point`` needs no more work: a blowup recorded, or ok for the scene's t_end
    (or at a steady state) with its result file still verifying. An error (an exception:
    the code's or the machine's fault, not a result) is run again by ``--resume``."""
    if outcome is None or outcome.get("status") not in FINISHED or outcome["status"] == "error":
        return False
    if outcome["status"] != "ok":
        return True
    t_end = float(point.scene.time.t_end)
    if not outcome.get("steady") and float(outcome.get("t_end", 0.0)) < t_end:
        return False  # time.t_end was raised since: the run continues
    return last_time(point.path) is not None


def plan(sweep: Sweep) -> tuple[dict[str, dict[str, Any]], list[Point]]:
    """The recorded outcomes of the finished runs (by name), and the points left to run."""
    done, todo = {}, []
    for point in sweep.points:
        outcome = read_outcome(point)
        if finished(point, outcome):
            done[point.name] = outcome
        else:
            todo.append(point)
    return done, todo
