"""The combined dataset of a sweep: one value per run of every measure, on the sweep's
dimensions, built from the run folder at any time (a partial sweep's unfinished runs are
"pending").

Layout (``xarray.open_dataset(output.path)`` opens it as it is)::

    dimensions   one per varied key, named after its last part (sigma_e, radius), or per
                 zip group (named after its first key), then seed (with repeat)
    coordinates  each varied key (attribute ``key``: the dotted scene key), zipped keys
                 along their group's dimension, seed (key initial.seed)
    variables    status, message, pattern (+ pattern_outer, pattern_inner on surfaces
                 with curvature regions), path (text); amplitude, energy, wavelength,
                 degree (spectral spheres), sixfold_fraction, defect_charge, t_reached,
                 wall_time (NaN where a run has none: the pattern measures are those of
                 ok runs)
    attributes   sweep (the sweep file's text), study (its ``study``, where it names
                 one), sweep_source, sweep_identity, run_folder, header_checksum (of
                 those five: :mod:`sandbox.received`), created, and the
                 versions as the result files have them
                 (``<package>_version``, ``platform``)

The file is netCDF-4 (variable-length strings, which xarray reads back as ``str``), written
to a temporary file in the same folder and then renamed over ``output.path``, so a reader
never sees half a file. The combined file of another sweep is never replaced; that of the
same sweep is derived data and is rewritten.
"""

from __future__ import annotations

import datetime
import math
import os
import shlex
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ..config import SceneError
from ..received import (
    COMBINED_HEADER,
    MAX_DEGREE,
    MAX_MAGNITUDE,
    NUMERIC_KEYS,
    NUMERIC_NAMES,
    file_error,
    shown,
    stamp_attributes,
    verify_header,
)
from ..trackers.netcdf import ResultFileError
from . import folder
from .measures import FLOATS, REGION_PREFIX, STATUSES, STRINGS, measure
from .spec import Point, Sweep, describe_value, difference

FORMAT = "NETCDF4"


def _record(point: Point) -> dict[str, Any]:
    """The values of one run: its recorded outcome if it finished, else "pending" with the
    state its result file reached (if any)."""
    outcome = folder.read_outcome(point)
    if folder.finished(point, outcome):
        record = dict(outcome)
    else:
        if outcome is not None and outcome.get("status") == "pending":
            message = outcome.get("message", "")
        elif outcome is not None:  # finished for a shorter t_end
            message = f"reached t={outcome.get('t_reached')}; --resume continues it"
        elif point.path.exists():
            message = "cut off; --resume continues it from its last frame"
        else:
            message = "not run yet"
        record = {"status": "pending", "message": message, **measure(point.path, classify=False)}
        if (record.get("t_reached") or -math.inf) >= point.scene.time.t_end:
            record["message"] = "reached t_end, but its outcome was not recorded: --resume does"
    record["path"] = str(point.path)
    return record


def _coordinate(values: tuple[Any, ...]) -> np.ndarray:
    """A coordinate's values as an array: integers, numbers, booleans, or else text."""
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=float)
    return np.array([describe_value(v) for v in values], dtype=object)


def dataset(sweep: Sweep) -> xr.Dataset:
    """The combined dataset of ``sweep`` from its run folder (in memory; nothing written)."""
    from ..trackers.netcdf import versions

    records = {point.name: _record(point) for point in sweep.points}
    regions = sorted(
        {key for record in records.values() for key in record if key.startswith(REGION_PREFIX)}
    )
    dims, shape = tuple(sweep.dims), tuple(sweep.dims.values())
    texts = {name: np.full(shape, "", dtype=object) for name in (*STRINGS, *regions)}
    texts["status"][...] = "pending"
    numbers = {name: np.full(shape, np.nan) for name in FLOATS}
    for point in sweep.points:
        record = records[point.name]
        for name, array in texts.items():
            array[point.index] = str(record.get(name) or array[point.index])
        for name, array in numbers.items():
            value = record.get(name)
            array[point.index] = float(value) if isinstance(value, int | float) else math.nan

    variables: dict[str, Any] = {}
    for name, array in texts.items():
        long_name = STRINGS.get(name, f"pattern class in region {name[len(REGION_PREFIX) :]}")
        attrs = {"long_name": long_name}
        if name == "status":
            attrs["flag_meanings"] = " ".join(STATUSES)
        variables[name] = (dims, array, attrs)
    for name, array in numbers.items():
        units, long_name = FLOATS[name]
        variables[name] = (dims, array, {"units": units, "long_name": long_name})
    coords = {
        c.name: ((c.dim,), _coordinate(c.values), {"key": c.key}) for c in sweep.coords.values()
    }
    attrs = {
        "title": "wrinkling sandbox sweep",
        "Conventions": "CF-1.8",
        "sweep": sweep.text,
        "sweep_source": sweep.source,
        "sweep_identity": sweep.identity,
        "run_folder": str(sweep.run_folder),
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    if sweep.study is not None:
        attrs["study"] = sweep.study
    for name, version in versions().items():
        attrs[name if name == "platform" else f"{name.replace('-', '_')}_version"] = version
    stamp_attributes(attrs, COMBINED_HEADER)  # the header the readers use (sandbox.received)
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def check_owner(sweep: Sweep) -> None:
    """Refuse (SceneError) an ``output.path`` that holds anything but this sweep's
    combined file: another sweep's, a result file, any other file."""
    import netCDF4

    path = sweep.output
    if not path.exists():
        return
    stored = None
    if path.is_file():
        try:
            with netCDF4.Dataset(path) as ds:
                attributes = {name: ds.getncattr(name) for name in ds.ncattrs()}
        except OSError:
            attributes = {}
        stored = attributes.get("sweep_identity")
        other = attributes.get("sweep_source", "?")
        if stored is not None:
            try:
                verify_header(attributes, COMBINED_HEADER, str(path))
            except ResultFileError as err:
                msg = (
                    f"output.path: {err}; it is derived data: delete it, and the sweep "
                    "rebuilds it from its run folder"
                )
                raise SceneError([msg], sweep.source) from None
        if not isinstance(stored, str):
            stored = None
    if stored is None:
        msg = (
            f"output.path: {str(path)!r} exists and is not the combined file of a sweep; "
            "choose another output.path"
        )
        marker = folder.read_json(sweep.run_folder / folder.MARKER)
        if path.is_file() and marker is not None and marker.get("identity") == sweep.identity:
            # this sweep's run folder: the file is its combined file, damaged or cut off
            msg = (
                f"output.path: {str(path)!r} cannot be read as a combined file (damaged or "
                f"cut off), but the run folder {str(sweep.run_folder)!r} is this sweep's: the "
                f"combined file is derived data; delete it (rm {shlex.quote(str(path))}) and "
                f"run sandbox sweep {shlex.quote(sweep.source)} --resume: it is rebuilt from "
                "the run folder, and nothing finished is recomputed"
            )
        raise SceneError([msg], sweep.source)
    if stored != sweep.identity:
        msg = (
            f"output.path: {str(path)!r} is the combined file of a different sweep ({other}): "
            f"{difference(sweep.identity, str(stored))}; choose another output.path"
        )
        raise SceneError([msg], sweep.source)


def write(ds: xr.Dataset, sweep: Sweep) -> None:
    """Write ``ds`` to ``sweep.output`` atomically (after :func:`check_owner`)."""
    check_owner(sweep)
    # the real path: an output.path that is a symbolic link is written where it points
    # (where its lock is), not replaced by a file
    with folder.replacing(Path(os.path.realpath(sweep.output))) as temporary:
        ds.to_netcdf(temporary, format=FORMAT, engine="netcdf4")


def rebuild(sweep: Sweep, *, write_file: bool = True) -> xr.Dataset:
    """The combined dataset of ``sweep`` rebuilt from its run folder; written to
    ``output.path`` (``write_file``) and returned as read back (in memory, file closed)."""
    ds = dataset(sweep)
    if not write_file:
        return ds
    write(ds, sweep)
    with xr.open_dataset(sweep.output, engine="netcdf4") as stored:
        return stored.load()


# --- reading a received combined file as data ---------------------------------------------
def check_combined(ds: Any, where: str | None = None, *, layout: bool = True) -> bool:
    """Check a sweep's combined dataset (xarray) as data before a report reads it: its
    header checksum (legacy files have none: False is returned), the ``study`` attribute
    is text, the text variables ``status``, ``pattern``, ``path`` are there and text,
    the number variables (:data:`~sandbox.sweep.measures.FLOATS`) are finite numbers (or
    NaN), ``degree`` integers from 0 to :data:`MAX_DEGREE`, and every dimension of them
    has a coordinate of finite numbers or text (numbers where the studies read numbers:
    :data:`NUMERIC_KEYS`, :data:`NUMERIC_NAMES`), as have the coordinates along it. A
    dataset without a ``study`` is left to :func:`sandbox.studies.study_of` after the
    header; ``layout=False`` checks only the header and the study attribute.

    Raises:
        ResultFileError: naming the attribute or variable, the value and the remedy.
    """
    where = where or str(ds.encoding.get("source", "<dataset>"))
    verified = verify_header(ds.attrs, COMBINED_HEADER, where)
    study = ds.attrs.get("study")
    if study is not None and not isinstance(study, str):
        msg = f"{where}: the study attribute is {shown(study)}, not the name of a study"
        raise file_error(msg)
    if study is None or not layout:
        return verified  # no study: the report says so (sandbox.studies.study_of)
    remedy = "rebuild it from its run folder (delete it and run the sweep with --resume)"
    problems: list[str] = []
    for name in ("status", "pattern", "path"):
        if name not in ds.variables:
            problems.append(f"the variable {name!r} is missing")
        elif ds[name].dtype.kind not in "OUS":
            problems.append(f"the variable {name!r} holds {ds[name].dtype}, not text")
    for name in FLOATS:
        if name not in ds.variables:
            continue
        if ds[name].dtype.kind not in "fiu":
            problems.append(f"the variable {name!r} holds {ds[name].dtype}, not numbers")
            continue
        values = np.asarray(ds[name].values, dtype=float)
        finite = values[~np.isnan(values)]
        bad = finite[~np.isfinite(finite) | (np.abs(finite) > MAX_MAGNITUDE)]
        if name == "degree":
            bad = finite[(finite != np.round(finite)) | (finite < 0) | (finite > MAX_DEGREE)]
        if bad.size:
            what = (
                f"integers from 0 to {MAX_DEGREE}"
                if name == "degree"
                else f"finite numbers of magnitude at most {MAX_MAGNITUDE:g}"
            )
            first = float(bad.flat[0])
            problems.append(f"the variable {name!r} holds {first!r}, not {what} (or NaN)")
    dims = {d for name in (*STRINGS, *FLOATS) if name in ds.variables for d in ds[name].dims}
    for dim in sorted(dims):
        if dim not in ds.coords:
            problems.append(f"the dimension {dim!r} has no coordinate")
            continue
        for name in (dim, *(c for c in ds.coords if ds[c].dims == (dim,) and c != dim)):
            problem = _coordinate_problem(ds[name])
            if problem:
                problems.append(f"the coordinate {name!r} {problem}")
    if problems:
        raise file_error(
            f"{where}: {'; '.join(problems)}: not a combined file of a sweep; {remedy}"
        )
    return verified


def _numeric_key(name: str, key: Any) -> bool:
    """Whether a combined file's coordinate ``name`` (scene key ``key``) holds numbers."""
    if isinstance(key, str) and (
        key in NUMERIC_KEYS or key.startswith(("model.material.", "model.coefficients.", "time."))
    ):
        return True
    return name in NUMERIC_NAMES


def _coordinate_problem(coordinate: Any) -> str | None:
    key = coordinate.attrs.get("key")
    if key is not None and not isinstance(key, str):
        return f"has a key attribute {shown(key)}, not text"
    kind = coordinate.dtype.kind
    if kind in "fiu":
        values = np.asarray(coordinate.values, dtype=float)
        if not np.all(np.isfinite(values)) or np.any(np.abs(values) > MAX_MAGNITUDE):
            return f"holds numbers that are not finite (or above {MAX_MAGNITUDE:g})"
        return None
    if kind not in "OUSb":
        return f"holds {coordinate.dtype}"
    if _numeric_key(str(coordinate.name), key):
        values = np.asarray(coordinate.values).ravel().tolist()
        return f"({key or 'a number'}) holds {shown(values)}, not numbers"
    return None
