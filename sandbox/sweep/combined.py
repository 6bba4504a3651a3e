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
                 one), sweep_source, sweep_identity, run_folder, created, and the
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
from typing import Any

import numpy as np
import xarray as xr

from ..config import SceneError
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
        if (record.get("t_reached") or -math.inf) >= point.scene["time"]["t_end"]:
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
                attributes = ds.ncattrs()
                stored = ds.getncattr("sweep_identity") if "sweep_identity" in attributes else None
                other = ds.getncattr("sweep_source") if "sweep_source" in attributes else "?"
        except OSError:
            stored = None
    if stored is None:
        msg = (
            f"output.path: {str(path)!r} exists and is not the combined file of a sweep; "
            "choose another output.path"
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
    with folder.replacing(sweep.output) as temporary:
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
