"""sandbox.analysis on result files: wavelength, pattern, regional statistics."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from sandbox import analysis
from sandbox.config import validate
from sandbox.experiment import run_scene


def run(tmp_path, scene: dict, name: str) -> xr.Dataset:
    path = tmp_path / name
    run_scene(validate(scene, name), path)
    return xr.open_dataset(path)


def test_wavelength_of_a_single_mode_and_the_grid_from_the_file(tmp_path):
    k = 2 * np.pi * 5 / 60.0
    scene = {
        "geometry": {"kind": "plane", "Lx": 60.0, "Ly": 60.0},
        "grid": {"shape": [64, 64]},
        "model": {"equation": "eq43", "coefficients": {"gamma0": 0.0, "a": 0.0}},
        "initial": {"kind": "expression", "expression": f"0.3*cos({k}*x)"},
        "solver": {"name": "etd1", "dt": 0.1},
        "time": {"t_end": 0.2, "save_every": 0.1},
        "trackers": {"progress": False},
    }
    with run(tmp_path, scene, "mode.nc") as ds:
        grid = analysis.grid_of(ds)
        assert grid.shape == (64, 64) and grid.geometry.kind == "plane"
        lengths = analysis.wavelength(ds)
        assert lengths.dims == ("time",)
        np.testing.assert_allclose(lengths.values, 12.0, rtol=1e-10)  # 60/5
        report = analysis.pattern(ds)
        assert report.pattern == "labyrinths"  # stripes
        assert report.wavelength == lengths.values[-1]  # one wavelength routine for both


def test_regional_statistics_split_the_torus_by_gaussian_curvature(tmp_path):
    scene = {
        "geometry": {"kind": "torus", "R1": 20.0, "R2": 8.0},
        "grid": {"shape": [160, 64]},  # B = 1.19 at κ = 1/8: 7.1 points per λc
        "model": {
            "equation": "eq34",
            "coefficients": {"gamma0": -0.079, "a": 0.007, "c": 0.075, "nu": 0.5},
        },
        "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
        "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
        "time": {"t_end": 300.0, "save_every": 100.0},
        "trackers": {"progress": False},
    }
    with run(tmp_path, scene, "torus.nc") as ds:
        assert {"pattern_outer", "pattern_inner"} <= set(ds.data_vars)
        regions = analysis.regional_statistics(ds)
        assert set(regions) == {"outer (K > 0)", "inner (K < 0)"}
        total = sum(r["area"] for r in regions.values())
        assert total == pytest.approx(4 * np.pi**2 * 20.0 * 8.0, rel=1e-12)
        outer = regions["outer (K > 0)"]
        assert outer["area"] > regions["inner (K < 0)"]["area"]  # the outer half is larger
        assert outer["pattern"] in ("flat", "hexagons", "labyrinths", "mixed")
        assert outer["amplitude"] > 0
