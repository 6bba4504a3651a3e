"""Analysis of saved trajectories: functions that take an ``xarray.Dataset``.

A result file (``sandbox run``) opens with ``xarray.open_dataset(path)``; its ``config``
attribute holds the resolved scene, from which :func:`grid_of` rebuilds the geometry and
grid, so every function here works from the file alone::

    ds = xarray.open_dataset("out/fig_s1.nc")
    wavelength(ds)                   # per saved time, in units of h
    pattern(ds)                      # class and measures of the last frame
    regional_statistics(ds)          # torus: inner (K < 0) against outer (K > 0)
    dominant_degree(ds)              # sphere: the spherical-harmonic degree of most power
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .patterns import classify, pattern_wavelength
from .received import check_grid_matches, check_grid_state, parse_json, read_config
from .trackers.netcdf import ResultFileError, check_result_file


def open_result(path: str | Path, frames: str = "all") -> xr.Dataset:
    """``xarray.open_dataset`` of a result file, after :func:`check_result_file` has
    verified it (``frames``: "all" or "last" checked against their checksums).

    Raises:
        ResultFileError: the file is not a readable, complete sandbox result.
    """
    check_result_file(path, frames=frames)
    # "all": the cell bounds (theta1_bnds, latitude_bnds, ...) are coordinates too
    return xr.open_dataset(path, decode_coords="all")


def _source(ds: xr.Dataset) -> str:
    return str(ds.encoding.get("source", "<dataset>"))


def scene_of(ds: xr.Dataset) -> dict[str, Any]:
    """The resolved scene stored in the file's ``config`` attribute (read as data: within
    limits and type-checked, :func:`sandbox.received.read_config`)."""
    if "config" not in ds.attrs:
        raise ResultFileError(f"{_source(ds)}: no config attribute (not a sandbox result)")
    return read_config(ds.attrs["config"], _source(ds))


def grid_of(ds: xr.Dataset):
    """The py-pde grid the data were computed on (from the file's ``grid`` attribute, or
    the geometry and grid sections of its config), refused where it contradicts the
    data (:func:`sandbox.received.check_grid_matches`: axes, shape, coordinates,
    curvature) or the config's geometry."""
    from geometries import SurfaceGrid  # the package's name: its registry rebuilds geometries

    where = _source(ds)
    config = scene_of(ds) if "config" in ds.attrs else None
    try:
        if "grid" in ds.attrs:
            state = check_grid_state(parse_json(ds.attrs["grid"], "grid", where), where)
        else:
            scene = config if config is not None else scene_of(ds)
            state = {"geometry": scene["geometry"], **scene["grid"]}
        if "u" in ds and list(state["shape"]) != list(ds["u"].shape[1:]):
            msg = f"{where}: the grid {state['shape']} is not the shape of u"
            raise ResultFileError(msg)
        if state.get("method") == "fem":  # a mesh: its vertices are the grid
            from geometries import get

            grid = get(**state["geometry"]).make_grid()
        else:
            grid = SurfaceGrid.from_state(state)
    except ResultFileError:
        raise
    except Exception as err:  # a geometry (a plugin: code) refuses what it was given
        msg = f"{where}: the grid cannot be rebuilt from the file: {type(err).__name__}: {err}"
        raise ResultFileError(msg) from None
    if config is not None and isinstance(config.get("geometry"), dict):
        _same_geometry(config["geometry"], grid, where)
    check_grid_matches(ds, grid, where)
    return grid


def _same_geometry(section: dict[str, Any], grid, where: str) -> None:
    """Refuse a config whose geometry is not the grid attribute's."""
    import geometries

    try:
        stored = geometries.get(**section).description
    except Exception as err:  # a geometry (a plugin: code) refuses what it was given
        msg = f"{where}: the config's geometry {section!r} cannot be built: {err}"
        raise ResultFileError(msg) from None
    if json.loads(json.dumps(stored)) != json.loads(json.dumps(grid.geometry.description)):
        msg = (
            f"{where}: the config's geometry {stored} is not that of the grid attribute "
            f"{grid.geometry.description}; the header contradicts itself"
        )
        raise ResultFileError(msg)


def _frames(ds: xr.Dataset, time: Any) -> xr.DataArray:
    return ds["u"] if time is None else ds["u"].sel(time=time, method="nearest")


def wavelength(ds: xr.Dataset, time: Any = None) -> xr.DataArray:
    """Pattern wavelength 2π/k from the mean-square wavenumber k² = ∫(∇u)²/∫u² (in h).

    The Rayleigh quotient of the surface gradient needs no basis, so it works on every
    geometry; for a single-wavelength pattern it is that wavelength exactly.
    """
    grid = grid_of(ds)
    frames = _frames(ds, time)
    values = np.atleast_3d(frames.values) if frames.ndim == 2 else frames.values
    result = [pattern_wavelength(u, grid) for u in values.reshape(-1, *grid.shape)]
    if frames.ndim == 2:
        return xr.DataArray(result[0], name="wavelength", attrs={"units": "h"})
    return xr.DataArray(
        result,
        coords={"time": frames["time"]},
        dims="time",
        name="wavelength",
        attrs={"units": "h"},
    )


def degree_power(ds: xr.Dataset, time: Any = -1) -> xr.DataArray:
    """Power of one frame per spherical-harmonic degree l on a spectral sphere:
    P_l = Σ_m |a_lm|² (m > 0 twice: u is real), so that Σ_l P_l = ∫u² dω / R² exactly.

    ``time``: a saved time (nearest frame) or, as an integer, a frame index (-1: last).

    Raises:
        ValueError: the file's grid has no spherical-harmonic basis (not a spectral sphere).
    """
    grid = grid_of(ds)
    degrees = getattr(grid.operators, "degree", None)
    if grid.method != "spectral" or degrees is None:
        msg = f"{_source(ds)}: degree_power needs a spectral sphere, not {grid!r}"
        raise ValueError(msg)
    u = ds["u"].isel(time=time) if isinstance(time, int) else _frames(ds, time)
    coefficients = grid.operators.analysis(np.asarray(u.values, dtype=float))
    orders = np.concatenate(
        [np.full(grid.operators.lmax + 1 - m, m) for m in range(grid.operators.lmax + 1)]
    )
    weights = np.where(orders == 0, 1.0, 2.0)
    power = np.bincount(degrees, weights=weights * np.abs(coefficients) ** 2)
    return xr.DataArray(
        power,
        coords={"degree": np.arange(power.size)},
        dims="degree",
        name="degree_power",
        attrs={"long_name": "power per spherical-harmonic degree", "time": float(u["time"])},
    )


def dominant_degree(ds: xr.Dataset, time: Any = -1) -> int:
    """The degree l ≥ 1 of largest power (:func:`degree_power`): the pattern's scale on a
    sphere, 2πR/√(l(l+1)) (the mean, l = 0, carries none)."""
    power = degree_power(ds, time)
    return int(power["degree"][1:][int(np.argmax(power.values[1:]))])


def curvature_regions(ds: xr.Dataset) -> dict[str, np.ndarray]:
    """Masks of the regions of positive and negative Gaussian curvature (from ``K``)."""
    if "K" not in ds:
        grid = grid_of(ds)
        ones = np.ones(grid.shape, dtype=bool)
        return {"all": ones}
    K = ds["K"].values
    return {"outer (K > 0)": K > 0, "inner (K < 0)": K < 0}


def regional_statistics(ds: xr.Dataset, time: Any = -1) -> dict[str, dict[str, Any]]:
    """Per curvature region: area, amplitude (max − min), RMS of u, and pattern measures.

    ``time`` is a saved time, or an index (default −1: the last frame).
    """
    grid = grid_of(ds)
    frame = (
        ds["u"].isel(time=time)
        if isinstance(time, int)
        else ds["u"].sel(time=time, method="nearest")
    )
    u = frame.values
    volumes = grid.cell_volumes
    result: dict[str, dict[str, Any]] = {}
    for name, mask in curvature_regions(ds).items():
        area = float(np.sum(volumes[mask]))
        values = u[mask]
        report = classify(u, grid, mask=mask)
        result[name] = {
            "area": area,
            "amplitude": float(values.max() - values.min()),
            "rms": float(np.sqrt(np.sum(volumes[mask] * values**2) / area)),
            "pattern": report.pattern,
            "report": report,
        }
    return result


def pattern(ds: xr.Dataset, time: Any = -1):
    """Pattern class and measures (a ``PatternReport``) of one frame (default: the last)."""
    grid = grid_of(ds)
    frame = (
        ds["u"].isel(time=time)
        if isinstance(time, int)
        else ds["u"].sel(time=time, method="nearest")
    )
    return classify(frame.values, grid)
