"""Result files are CF-clean: every ``units`` parses in UDUNITS (cf-units), cf-xarray
finds the axes, the bounds, latitude and longitude on spheres and the pattern flags; a
map draws north-up; files of the layout before still open and resume."""

from __future__ import annotations

import copy

import netCDF4
import numpy as np
import pytest
import xarray as xr

import geometries
import sandbox
from sandbox.models import SphereWrinklingPDE
from sandbox.plan import initial_state
from sandbox.trackers import NetCDFWriter
from sandbox.trackers.netcdf import StageAxis, check_result_file, sandbox_units

cf_units = pytest.importorskip("cf_units")
cf_xarray = pytest.importorskip("cf_xarray")

SPHERE = {
    "geometry": {"kind": "sphere", "radius": 5},
    "grid": {"shape": [64, 32], "method": "spectral"},
    "model": {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.6}},
    "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
    "solver": {"name": "etdrk2", "dt": 0.5, "accuracy": {"action": "off"}},
    "time": {"t_end": 4, "save_every": 2},
    "trackers": {"progress": False, "resolution": False},
}
MODEL = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "c": 0.0095}


@pytest.fixture(scope="module")
def sphere_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("cf") / "sphere.nc"
    scene = copy.deepcopy(SPHERE)
    scene["grid"]["resolution_check"] = False
    sandbox.run(scene, output=path, progress=False).close()
    return path


def writer_file(path, geometry, shape, **layout):
    """A file of NetCDFWriter on a small grid (regions, stages as given)."""
    grid = geometry.make_grid(shape)
    model = SphereWrinklingPDE(**MODEL)
    state = initial_state({"kind": "random", "amplitude": 0.01, "seed": 1}, grid)
    writer = NetCDFWriter(path, model, "geometry: {}\n", interrupts=1, **layout)
    writer.open(grid)
    model.solve(state, t_range=1, dt=0.5, solver="etdrk2", tracker=[writer])
    if "stages" in layout:
        writer.write_stage(0, state, 1.0, steady=False)
    writer.close()
    return path


def assert_cf_clean(ds: xr.Dataset) -> None:
    for name, var in ds.variables.items():
        units = var.attrs.get("units")
        if units is not None:
            cf_units.Unit(units)  # raises for a unit UDUNITS does not know
            assert units not in ("h", "1/h", "1/h^2", "tau_h"), name  # hours, not h
        if "flag_meanings" in var.attrs:
            assert "flag_values" in var.attrs, name
            assert len(var.attrs["flag_values"]) == len(var.attrs["flag_meanings"].split())
    axes = ds.cf.axes
    if "time" in ds.dims:
        assert axes["T"] == ["time"]
    assert len(axes["X"]) == 1 and len(axes["Y"]) == 1
    for axis in (*axes["X"], *axes["Y"]):
        bounds = ds.cf.get_bounds(axis)
        assert bounds.shape == (ds.sizes[axis], 2)
        np.testing.assert_allclose(bounds[1:, 0], bounds[:-1, 1])  # contiguous cells
        assert np.all((bounds[:, 0] <= ds[axis]) & (ds[axis] <= bounds[:, 1]))


def test_a_sphere_run_file_is_cf_clean_and_maps_north_up(sphere_file):
    import matplotlib.pyplot as plt

    with sandbox.open(sphere_file) as ds:
        assert_cf_clean(ds)
        assert ds.cf["latitude"].name == "latitude" and ds.cf["longitude"].name == "longitude"
        assert ds["u"].attrs["units"] == "1"
        assert "in units of the film thickness h" in ds["u"].attrs["long_name"]
        assert sandbox_units(ds["u"].attrs) == "h" and sandbox_units(ds["K"].attrs) == "1/h^2"
        assert sandbox_units(ds["time"].attrs) == "tau_h"
        assert {"latitude", "longitude"} <= set(ds["u"].coords)
        codes = ds["pattern_flag"].attrs["flag_meanings"].split()
        assert [codes[k] for k in ds["pattern_flag"].values] == list(ds["pattern"].values)
        np.testing.assert_array_equal(
            ds["pattern_flag"].cf == "flat", ds["pattern"].values == "flat"
        )
        _, ax = plt.subplots()
        ds["u"].isel(time=-1).plot(x="longitude", y="latitude", ax=ax)
        low, high = ax.get_ylim()
        assert high > 80 and low < -80  # the north pole at the top
        plt.close("all")
        np.testing.assert_allclose(ds["latitude"], 90 - np.degrees(ds["theta2"]))
        np.testing.assert_allclose(ds["latitude_bnds"][0], [90, 90 - 180 / 32])


@pytest.mark.parametrize(
    ("geometry", "shape", "layout"),
    [
        (geometries.Plane(20.0, 20.0), (16, 16), {}),
        (
            geometries.Torus(3.0, 1.0),
            (16, 8),
            {"regions": {"outer": np.ones((16, 8), bool)}},
        ),
        (
            geometries.Sphere(5.0),
            (16, 8),
            {"stages": StageAxis({"sigma_e": ("model.material.sigma_e", [0.5, 0.6])})},
        ),
    ],
)
def test_every_layout_is_cf_clean(tmp_path, geometry, shape, layout):
    path = writer_file(tmp_path / "run.nc", geometry, shape, **layout)
    with xr.open_dataset(path, decode_coords="all") as ds:
        assert_cf_clean(ds)
        if "regions" in layout:
            assert "flag_values" in ds["pattern_outer_flag"].attrs
        if "stages" in layout:
            assert list((ds["pattern_stage_flag"].cf == "none").values) == [False, True]
            assert {"latitude", "longitude", "sigma_e"} <= set(ds["u_stage"].coords)


# --- files of the layout before ---------------------------------------------------------------
def legacy_copy(source, target):
    """``source`` as the writer wrote it before CF cleanliness: the scale in ``units``
    ("h", "tau_h", …), flag_meanings on the text pattern, no axis, bounds, latitude,
    longitude or pattern_flag (the header and the frames' checksums are unchanged)."""
    dropped = {"nv", "latitude", "longitude"}
    with netCDF4.Dataset(source) as old, netCDF4.Dataset(target, "w", format=old.data_model) as new:
        old.set_auto_maskandscale(False)
        old.set_auto_chartostring(False)
        new.set_fill_off()
        for name, dim in old.dimensions.items():
            if name not in dropped:
                new.createDimension(name, None if dim.isunlimited() else len(dim))
        for name, var in old.variables.items():
            if name in dropped or name.endswith(("_bnds", "_flag")):
                continue
            copy_ = new.createVariable(name, var.dtype, var.dimensions)
            copy_.set_auto_chartostring(False)
            attributes = {k: var.getncattr(k) for k in var.ncattrs()}
            for key in ("axis", "bounds", "comment", "sandbox_units"):
                attributes.pop(key, None)
            if "sandbox_units" in var.ncattrs():
                attributes["units"] = var.getncattr("sandbox_units")
                attributes["long_name"] = attributes["long_name"].split(", in units of")[0]
            if name.startswith("pattern"):
                attributes["flag_meanings"] = "flat hexagons labyrinths mixed none"
            coordinates = attributes.pop("coordinates", "").replace("latitude longitude", "")
            if coordinates.strip():
                attributes["coordinates"] = coordinates.strip()
            copy_.setncatts(attributes)
            copy_[:] = var[:]
        new.setncatts({k: old.getncattr(k) for k in old.ncattrs()})


def test_files_of_the_layout_before_open_and_resume(sphere_file, tmp_path):
    old = tmp_path / "old.nc"
    legacy_copy(sphere_file, old)
    assert check_result_file(old, frames="all")["frames"] == 3
    with sandbox.open(old) as ds:
        assert ds["u"].attrs["units"] == "h" and "latitude" not in ds.variables
        assert sandbox_units(ds["u"].attrs) == "h"
        np.testing.assert_array_equal(ds["pattern"].values, ["flat"] * 3)
        before = ds["u"].values
    scene = copy.deepcopy(SPHERE)
    scene["grid"]["resolution_check"] = False
    scene["time"]["t_end"] = 8
    with sandbox.run(scene, output=old, resume=True, progress=False) as ds:
        np.testing.assert_allclose(ds["time"], [0, 2, 4, 6, 8])
        np.testing.assert_array_equal(ds["u"].values[:3], before)
        assert "pattern_flag" not in ds.variables  # the old layout stays the old layout
        assert len(ds["pattern"].values) == 5
    assert check_result_file(old, frames="all")["frames"] == 5
