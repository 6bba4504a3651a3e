"""The Python way in: :func:`run` a scene and get its result as an ``xarray.Dataset``.

::

    import sandbox
    ds = sandbox.run("experiments/quickstart.yaml")                  # in memory
    ds = sandbox.run(scene_dict, callback=lambda state, t: print(t, state.data.max()))
    ds = sandbox.run(scene, output="out/q.nc")                       # as ``sandbox run``
    ds = sandbox.open("out/q.nc")                                    # a verified file
    ds = sandbox.to_xarray(storage)                                  # a py-pde storage

:func:`run` is a thin layer on what ``sandbox run`` does: the scene is read and checked
by :mod:`sandbox.config` (every problem in one :class:`~sandbox.config.SceneError`), its
plan built by :func:`sandbox.plan.make_plan` and run by :func:`sandbox.experiment.run`
with the scene's trackers, the caller's ``trackers`` and ``callback`` beside them. The
result is always the result file of that run, written by the same
:class:`~sandbox.trackers.NetCDFWriter`:

- with ``output`` (a path) it is that file, written as the command line writes it (an
  existing file is refused without ``resume`` or ``overwrite``, one writer per file);
- without, the file goes to a temporary folder, is read into memory and removed. The
  one writer makes the dataset the same, variable for variable and attribute for
  attribute (checksums and the scene's YAML included), as the command line's file
  (``ds.to_netcdf`` writes it back); a second in-memory writer would be a second layout
  to keep equal. The cost is writing the frames to the temporary folder once (its free
  space is checked first, as for any output).

Where the run fails after frames were saved (a numerical blow-up, a stop by SIGINT, a
time error above ``solver.accuracy.tol`` with ``action: error``), the exception carries
them: ``error.dataset`` (in memory; with ``output`` the file keeps them, as ever).
"""

from __future__ import annotations

import copy
import os
import sys
import tempfile
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .config import Scene, SceneError, apply_overrides, load_scene, validate

__all__ = ["open", "run", "to_xarray"]

SceneLike = Scene | Mapping[str, Any] | str | os.PathLike
"""What :func:`run` takes as a scene: a :class:`~sandbox.config.Scene`, the scene's
mapping of sections (as a scene file holds them), or the path of a scene file."""


def scene_from(
    scene: SceneLike, overrides: Iterable[str] = (), *, progress: bool | None = None
) -> Scene:
    """The checked :class:`~sandbox.config.Scene` of ``scene`` (a Scene, a mapping, a
    path) with ``overrides`` (``"key.sub=value"``, as ``--set``) applied and
    ``trackers.progress`` set to ``progress`` (None: the scene's).

    Raises:
        SceneError: every problem of the scene.
        TypeError: ``scene`` is none of those.
    """
    overrides = list(overrides)
    if isinstance(scene, Scene):
        if not overrides and (progress is None or scene.trackers.progress == progress):
            return scene
        raw, source = copy.deepcopy(scene.config), scene.source
    elif isinstance(scene, Mapping):
        raw, source = copy.deepcopy(dict(scene)), "<scene>"
    elif isinstance(scene, str | os.PathLike):
        if progress is None:
            return load_scene(scene, overrides)
        overrides.append(f"trackers.progress={'true' if progress else 'false'}")
        return load_scene(scene, overrides)
    else:
        msg = (
            f"scene: {type(scene).__name__} is not a scene; give a sandbox.config.Scene, "
            "a mapping of sections (geometry, grid, model, ...) or a scene file's path"
        )
        raise TypeError(msg)
    apply_overrides(raw, overrides, source)
    if progress is not None:
        trackers = raw.setdefault("trackers", {})
        if isinstance(trackers, dict):  # else validation names the section
            trackers["progress"] = bool(progress)
    resolved = isinstance(scene, Scene)  # a Scene's grid.shape: auto is already chosen
    return validate(raw, source, resolved=resolved)


def run(
    scene: SceneLike,
    *,
    trackers: Iterable[Any] = (),
    callback: Callable[..., Any] | None = None,
    progress: bool = True,
    output: str | os.PathLike | bool | None = None,
    overrides: Iterable[str] = (),
    resume: bool = False,
    overwrite: bool = False,
) -> xr.Dataset:
    """Run a scene and return its result as an ``xarray.Dataset`` (the layout of result
    files: ``u(time, theta1, theta2)``, ``energy``, ``amplitude``, ``pattern``, …).

    Args:
        scene: a :class:`~sandbox.config.Scene`, the scene's sections as a mapping, or
            a scene file's path; checked as ``sandbox run`` checks it.
        trackers: further py-pde trackers (``pde.PlotTracker()``, a ``MemoryStorage``'s
            ``tracker()``, …), run beside the scene's.
        callback: ``callback(state, t)`` (or ``callback(state)``), called at every saved
            frame's time with a copy of the state, as py-pde's CallbackTracker calls it;
            raising StopIteration there ends the run (its frames are kept).
        progress: the progress line on stderr (replaces ``trackers.progress``).
        output: None (default): in memory, nothing left on disk; a path: the result file
            there, as ``sandbox run -o PATH`` writes it; True: the scene's
            ``output.path`` (else ``<scene>.nc``), as ``sandbox run`` without ``-o``.
        overrides: ``"key.sub=value"`` strings, as ``--set`` gives them.
        resume, overwrite: as ``--resume`` and ``--overwrite`` (with ``output``).

    Returns:
        The dataset, loaded into memory (without ``output``) or opened from the file
        (verified: :func:`open`).

    Raises:
        SceneError: every problem of the scene, or of the output, before any work.
        LockedError: another process writes the same file.
        NumericalBlowupError, Stopped, UnderResolvedError, TimeErrorTooLarge: as from
            ``sandbox run``; ``error.dataset`` holds the frames saved before.
    """
    from .experiment import output_path, run_scene

    checked = scene_from(scene, overrides, progress=progress)
    trackers = list(trackers)
    if output is None or output is False:
        if resume or overwrite:
            msg = "resume and overwrite need an output file (output=PATH)"
            raise SceneError([msg], checked.source)
        with tempfile.TemporaryDirectory(prefix="sandbox-run-") as folder:
            path = Path(folder) / (Path(checked.source).stem.strip("<>") or "scene")
            path = path.with_suffix(".nc")
            stream = _Renaming(sys.stderr, str(path), "the dataset")
            try:
                run_scene(checked, path, trackers=trackers, callback=callback, stream=stream)
            except Exception as error:
                _attach_frames(error, path, in_memory=True)
                _in_memory_message(error, path)
                raise
            return _load(path)
    path = output_path(checked, None if output is True else output)
    try:
        run_scene(
            checked,
            path,
            resume=resume,
            overwrite=overwrite,
            trackers=trackers,
            callback=callback,
        )
    except Exception as error:
        _attach_frames(error, path, in_memory=False)
        raise
    return open(path)


class _Renaming:
    """A text stream that writes ``old`` as ``new`` (the temporary file's path as what
    the caller gets), the rest as the stream it wraps."""

    def __init__(self, stream: Any, old: str, new: str):
        self._stream, self._old, self._new = stream, old, new

    def write(self, text: str) -> int:
        return self._stream.write(text.replace(self._old, self._new))

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def _load(path: Path) -> xr.Dataset:
    with open(path) as ds:
        return ds.load()


def _attach_frames(error: Exception, path: Path, *, in_memory: bool) -> None:
    """``error.dataset``: the frames a failed run saved (where the file has any)."""
    from .config import SceneError
    from .locking import LockedError

    if isinstance(error, SceneError | LockedError) or not path.is_file():
        return  # refused before any work: nothing was written
    try:
        dataset = _load(path) if in_memory else open(path, frames="last")
    except Exception:  # no frame saved (or unreadable): nothing to attach
        return
    try:
        error.dataset = dataset  # type: ignore[attr-defined]
    except AttributeError:  # an exception that takes no attributes
        pass


def _in_memory_message(error: Exception, path: Path) -> None:
    """A stop's message without the temporary file (gone when the run returns): the
    frames are in ``error.dataset``."""
    from .experiment import Stopped

    if isinstance(error, Stopped):
        text = str(error).split("; continue with")[0].replace(str(path), "the result")
        error.args = (
            f"{text}; its frames are in error.dataset (run with output=PATH for a file that "
            "resume=True continues)",
        )


def open(path: str | os.PathLike, frames: str = "all") -> xr.Dataset:
    """A result file as an ``xarray.Dataset``, verified first
    (:func:`sandbox.analysis.open_result`: a sandbox result, complete, its ``frames``
    "all" or "last" matching their checksums). Files of every earlier version open.

    Raises:
        ResultFileError: the file is not a readable, complete sandbox result.
    """
    from .analysis import open_result

    return open_result(path, frames=frames)


def to_xarray(storage: Any, name: str | None = None) -> xr.Dataset:
    """A py-pde storage (``MemoryStorage``, ``FileStorage``, …) as an ``xarray.Dataset``
    laid out as the result files: a variable per field (``u`` for an unnamed scalar
    field, else its label; ``name`` overrides a single field's) over ``time`` and the
    grid's axes, vector and tensor components as leading dimensions ``component``,
    ``component2``; the axes' coordinates with the result files' attributes, and on
    spheres ``latitude``, ``longitude`` in degrees.

    Raises:
        ValueError: the storage holds no field.
    """
    from pde import FieldCollection

    if len(storage) == 0:
        raise ValueError("the storage holds no field (nothing was saved into it)")
    times = np.asarray(storage.times, dtype=float)
    grid = storage.grid
    first = storage[0]
    fields = list(first) if isinstance(first, FieldCollection) else [first]
    names = [_field_name(f, k, name if len(fields) == 1 else None) for k, f in enumerate(fields)]
    data: dict[str, list[np.ndarray]] = {n: [] for n in names}
    for _, state in storage.items():
        parts = list(state) if isinstance(state, FieldCollection) else [state]
        for n, part in zip(names, parts, strict=True):
            data[n].append(np.array(part.data))
    axes = list(grid.axes)
    coords = _coordinates(grid, times)
    variables = {}
    for n, field in zip(names, fields, strict=True):
        values = np.stack(data[n])
        components = ["component", "component2"][: field.rank]
        variables[n] = (["time", *components, *axes], values, _field_attributes(grid, n))
    return xr.Dataset(variables, coords=coords, attrs={"source": "py-pde storage"})


def _field_name(field: Any, index: int, name: str | None) -> str:
    if name:
        return name
    label = getattr(field, "label", None)
    if label and str(label).isidentifier():
        return str(label)
    return "u" if index == 0 else f"field{index}"


def _field_attributes(grid: Any, name: str) -> dict[str, str]:
    from .trackers.netcdf import auxiliary_coordinates, unit_attributes

    if name != "u" or not hasattr(grid, "geometry"):
        return {}
    attributes = unit_attributes("h", "normal displacement u of the film")
    if auxiliary_coordinates(grid):
        attributes["coordinates"] = auxiliary_coordinates(grid)
    return attributes


def _coordinates(grid: Any, times: np.ndarray) -> dict[str, Any]:
    """Time, the axes (with the result files' attributes on surface grids) and, on
    spheres, latitude and longitude."""
    from .trackers.netcdf import _axis_attributes, has_latitude, unit_attributes

    time_attributes = {**unit_attributes("tau_h", "time t"), "axis": "T"}
    coords: dict[str, Any] = {"time": ("time", times, time_attributes)}
    geometry = getattr(grid, "geometry", None)
    for index, (axis, values) in enumerate(zip(grid.axes, grid.axes_coords, strict=True)):
        attributes = _axis_attributes(geometry, axis) if geometry is not None else {}
        if len(grid.axes) <= 3:
            attributes = {**attributes, "axis": "XYZ"[index]}
        coords[axis] = (axis, np.asarray(values, dtype=float), attributes)
    if has_latitude(geometry):
        ax1, ax2 = grid.axes
        latitude = 90.0 - np.degrees(grid.axes_coords[1])
        longitude = np.degrees(grid.axes_coords[0])
        coords["latitude"] = (
            ax2,
            latitude,
            {"units": "degrees_north", "standard_name": "latitude"},
        )
        coords["longitude"] = (
            ax1,
            longitude,
            {"units": "degrees_east", "standard_name": "longitude"},
        )
    return coords
