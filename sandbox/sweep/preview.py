"""A sweep before it runs: ``sandbox validate SWEEP`` and ``sandbox sweep SWEEP --dry-run``.

:func:`check_points` builds every point's scene as ``sandbox validate`` builds a scene
(geometry, grid, model, initial state: what only building reveals), on top of the
validation of :func:`.spec.load`; :func:`summary` is the run count and the estimates;
:func:`listing` the runs, one line each. Nothing here writes a file or starts a run.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterable
from typing import Any

from ..config import SceneError
from ..resources import (
    file_estimate,
    free_disk,
    gib,
    machine_memory,
    memory_estimate,
    seconds_estimate,
    steps_estimate,
)
from . import folder
from .combined import check_owner
from .spec import SEED_DIM, SEED_KEY, Point, Sweep, _label, describe_value

SEEDED = ("random", "hexagons", "stripes")
"""initial.kind values whose state depends on initial.seed."""


def check_points(sweep: Sweep, points: Iterable[Point] | None = None) -> int:
    """Build the scene of every point (or of ``points``) as ``sandbox validate`` does for a
    scene; points that differ only in their seed are built once (a seed cannot make a
    valid scene invalid). Returns the number of scenes built.

    Raises:
        SceneError: every problem, each naming its point (``point {sigma_e: 0.2}: ...``).
    """
    from ..plan import make_plan

    problems: list[str] = []
    built: set[str] = set()
    for point in sweep.points if points is None else points:
        varied = {key: value for key, value in point.values.items() if key != SEED_KEY}
        signature = json.dumps(varied, sort_keys=True, default=str)
        if signature in built:
            continue
        built.add(signature)
        label = _label({n: v for n, v in point.coords.items() if n != SEED_DIM})
        try:
            make_plan(point.scene)
        except SceneError as err:
            problems.extend(f"point {label}: {problem}" for problem in err.problems)
        except MemoryError:
            problems.append(f"point {label}: out of memory while building; choose a smaller grid")
    if problems:
        raise SceneError(problems, sweep.source)
    return len(built)


def dimensions(sweep: Sweep) -> str:
    """The shape of the sweep in words: ``sigma_e 3 × radius 2 (with shape) × seed 2``."""
    parts = []
    for dim, size in sweep.dims.items():
        along = [c.name for c in sweep.coords.values() if c.dim == dim and c.name != dim]
        parts.append(f"{dim} {size}" + (f" (with {', '.join(along)})" if along else ""))
    return " × ".join(parts)


def _span(values: list[Any], show=str) -> str:
    """``a`` where all are equal, else ``a to b`` (smallest, largest)."""
    low, high = min(values), max(values)
    return show(low) if low == high else f"{show(low)} to {show(high)}"


def summary(sweep: Sweep, built: int | None = None) -> list[str]:
    """The lines of ``sandbox validate SWEEP``: the run count, the outputs, the grids and
    the estimates per run and in all."""
    from ..plan import saved_frames

    points = sweep.points
    checked = f"; {built} distinct scene(s) built" if built is not None else ""
    lines = [f"{sweep.source}: ok — a sweep of {_runs(len(points))}: {dimensions(sweep)}{checked}"]
    if sweep.study:
        lines.append(f"study: {sweep.study} (sandbox report draws it from the combined file)")
    lines.append(f"output: {sweep.output} (the combined file); the runs in {sweep.run_folder}/")
    shapes = Counter(p.scene.grid.shape for p in points)
    ordered = sorted(shapes, key=lambda shape: (shape[0] * shape[1], shape))
    if len(ordered) <= 4:
        lines.append(
            "grid.shape: "
            + ", ".join(f"{list(shape)} ({_runs(shapes[shape])})" for shape in ordered)
        )
    else:
        lines.append(
            f"grid.shape: {len(ordered)} shapes, {list(ordered[0])} to {list(ordered[-1])}"
        )
    frames, files, memory = [], [], []
    for point in points:
        scene = point.scene
        shape = scene.grid.shape
        frames.append(saved_frames(scene))
        files.append(file_estimate(shape, frames[-1]))
        memory.append(memory_estimate(shape, scene.grid.method, scene.geometry.kind))
    lines.append(
        f"estimates per run: memory about {_span(memory, gib)} (of {gib(machine_memory())}), "
        f"{_span(frames)} frames, result file about {_span(files, gib)}"
    )
    lines.append(
        f"estimates in all: {_runs(len(points))}, {sum(frames)} frames, result files about "
        f"{gib(sum(files))}"
    )
    return lines


def _runs(n: int) -> str:
    return f"{n} run" if n == 1 else f"{n} runs"


def _value(value: Any, most: int = 6) -> str:
    """A varied value for a listing: a long list shortened to its ends and its length."""
    if isinstance(value, list | tuple) and len(value) > most:
        ends = [describe_value(v) for v in (value[0], value[1], value[-1])]
        return f"[{ends[0]}, {ends[1]}, …, {ends[2]}] ({len(value)} values)"
    return describe_value(value)


def listing(sweep: Sweep) -> list[str]:
    """One line per run: its index, the varied values, the seed, the result file (and, for
    a run folder that holds runs, where each stands)."""
    rows = []
    existing = sweep.run_folder.is_dir()
    for number, point in enumerate(sweep.points):
        values = " ".join(
            f"{name}={_value(value)}" for name, value in point.coords.items() if name != SEED_DIM
        )
        initial = point.scene.initial
        seed = f"seed={initial.seed}" if initial.kind in SEEDED else "seed=-"
        state = ""
        if existing:
            outcome = folder.read_outcome(point)
            if folder.finished(point, outcome):
                state = f"  [finished: {outcome['status']}]"
            elif (reached := folder.last_time(point.path)) is not None:
                state = f"  [continues from t={reached:g}]"
        rows.append((str(number), values, seed, f"{point.path}{state}"))
    widths = [max(len(row[column]) for row in rows) for column in range(3)]
    return [
        f"{row[0]:>{widths[0]}}  {row[1]:<{widths[1]}}  {row[2]:<{widths[2]}}  {row[3]}"
        for row in rows
    ]


def dry_run(sweep: Sweep, *, resume: bool = False) -> list[str]:
    """What ``sandbox sweep SWEEP`` would run, as lines; nothing is written or started.

    Raises:
        SceneError: what the sweep itself would refuse before any run: an output that
            cannot be written, another sweep's run folder or combined file, runs in the
            run folder without ``resume``.
    """
    folder.check_writable(sweep, probe=False)  # changes nothing, not even a folder's mtime
    check_owner(sweep)
    folder.check_claim(sweep, resume=resume)
    finished = 0
    if sweep.run_folder.is_dir():
        finished = sum(
            1 for point in sweep.points if folder.finished(point, folder.read_outcome(point))
        )
    lines = listing(sweep)
    left = f", {finished} finished, {len(sweep.points) - finished} to run" if finished else ""
    lines.append(
        f"{_runs(len(sweep.points))} ({dimensions(sweep)}){left}; combined file {sweep.output}, "
        f"runs in {sweep.run_folder}/; nothing was run or written (--dry-run)"
    )
    return lines


def estimates(sweep: Sweep, points: Iterable[Point] | None = None) -> dict[str, Any]:
    """What the runs of ``sweep`` (or ``points``) need: ``runs``, ``seconds`` (one core,
    the runs whose steps can be estimated), ``unestimated`` (runs with unbounded adaptive
    steps), ``disk`` (bytes of their result files), ``memory`` (the largest run's bytes)."""
    from ..plan import saved_frames

    seconds, disk, memory, unestimated, runs = 0.0, 0, 0, 0, 0
    for point in sweep.points if points is None else points:
        scene = point.scene
        shape = scene.grid.shape
        runs += 1
        disk += file_estimate(shape, saved_frames(scene))
        memory = max(memory, memory_estimate(shape, scene.grid.method, scene.geometry.kind))
        steps = steps_estimate(scene)
        if steps is None:
            unestimated += 1
        else:
            seconds += seconds_estimate(shape, steps)
    return {
        "runs": runs,
        "seconds": seconds,
        "unestimated": unestimated,
        "disk": disk,
        "memory": memory,
    }


def announce(sweep: Sweep, todo: Iterable[Point], workers: int) -> str:
    """The line a sweep prints before it starts: its runs, the estimated time on
    ``workers`` and the disk its result files take."""
    from .progress import duration

    todo = list(todo)
    found = estimates(sweep, todo)
    wall = found["seconds"] / max(1, min(workers, max(1, len(todo))))
    rough = (
        ""
        if not found["unestimated"]
        else (f" (not counting {found['unestimated']} run(s) with unbounded adaptive steps)")
    )
    return (
        f"{_runs(len(sweep.points))} ({dimensions(sweep)}), {len(todo)} to run: about "
        f"{duration(wall)} on {workers} worker(s){rough}, result files about "
        f"{gib(found['disk'])}"
    )


def check_disk(sweep: Sweep, todo: Iterable[Point]) -> None:
    """Refuse (SceneError) runs whose result files cannot fit on the disk of the run
    folder."""
    found = estimates(sweep, todo)
    free = free_disk(sweep.run_folder)
    if found["disk"] > free:
        raise SceneError(
            [
                f"output.path: the {_runs(found['runs'])} to run need about "
                f"{gib(found['disk'])} of result files; the disk of {str(sweep.run_folder)!r} "
                f"has {gib(free)} free (raise time.save_every, run fewer points, or choose "
                "an output.path on a larger disk)"
            ],
            sweep.source,
        )
