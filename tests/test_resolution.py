"""Under-resolution caught: the calibrated validation rule and the spectral-tail guard.

The known case (README, 'Resolution'): a Table I sphere of R = 24 h (Σe = 0.4) on a
96 × 48 spectral grid grows grid-aligned stripes of U ≈ 18 h with a spectral tail of
0.4, where 128 × 64 and 192 × 96 agree on hexagons of U ≈ 6.1 h."""

from __future__ import annotations

import copy

import numpy as np
import pde
import pytest
import xarray as xr

import geometries
import sandbox.resolution
from sandbox.cli import main
from sandbox.config import SceneError, load_scene, validate
from sandbox.models import SphereWrinklingPDE, TableI
from sandbox.trackers import NetCDFWriter, ResolutionGuard, UnderResolvedError, spectral_tail
from sandbox.yamlio import dump_yaml

R24 = {
    "geometry": {"kind": "sphere", "radius": 24},
    "grid": {"shape": [96, 48], "method": "spectral"},
    "model": {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.4}},
    "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
    "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
    "time": {"t_end": 3000, "save_every": 150},
    "trackers": {"progress": False},
}


def r24(shape=None, method="spectral", **changes):
    scene = copy.deepcopy(R24)
    if shape:
        scene["grid"] = {"shape": list(shape), "method": method}
    scene.update(changes)
    return scene


# --- the spectral tail ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("geometry", "shape", "method"),
    [
        (geometries.Sphere(10.0), (64, 32), "spectral"),
        (geometries.Plane(30.0, 20.0), (48, 32), "spectral"),
        (geometries.Torus(6.0, 2.0), (64, 32), "spectral"),
        (geometries.Sphere(10.0), (64, 32), "fd"),
    ],
)
def test_the_tail_of_smooth_fields_is_nil_and_of_noise_is_its_share_of_modes(
    geometry, shape, method
):
    grid = geometry.make_grid(shape, method=method)
    t1, t2 = grid.coordinate_arrays
    smooth = pde.ScalarField(grid, np.cos(t2) + 0.3 * np.sin(t2) * np.cos(t1))
    if geometry.kind == "plane":
        smooth = pde.ScalarField(grid, np.cos(2 * np.pi * t1 / 30) + np.sin(2 * np.pi * t2 / 20))
    assert spectral_tail(smooth) < 1e-12
    noise = pde.ScalarField(grid, np.random.default_rng(1).standard_normal(shape))
    tail = spectral_tail(noise)
    if method == "spectral":
        # white noise spreads over all modes: k > 2/3 k_max holds 1 − 4/9 of a sphere's,
        # less of a rectangle of wavenumbers (the plane, the torus)
        assert 0.15 < tail < 0.75, tail
    else:  # fd pole grids: k_max is that of the small pole cells; few modes reach it
        assert 0 < tail < 0.05, tail


# --- the validation rule --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("scene", "accepted"),
    [
        (r24(), False),  # 5.5 points per λc; B = 1.14 needs 6.8
        (r24((128, 64)), True),
        (r24((192, 96), "fd"), False),  # fd: 11 points; B = 1.14 needs 18
        (r24((384, 192), "fd"), True),
    ],
)
def test_the_rule_refuses_the_known_under_resolved_sphere(scene, accepted):
    if accepted:
        validate(scene, "r24.yaml")
        return
    with pytest.raises(SceneError) as info:
        validate(scene, "r24.yaml")
    text = str(info.value)
    assert "grid.shape" in text and "normal-form B = 1.14" in text and "e.g. shape:" in text


@pytest.mark.parametrize(
    ("path", "shape", "accepted"),
    [
        ("fig_s1_sphere_hexagons.yaml", None, True),  # 4.6 points, B = 0.34: the floor 4.4
        ("fig_s2_torus_a.yaml", None, True),  # 7.7 points
        ("fig_s2_torus_a.yaml", "[256, 64]", False),  # 3.9 points: 5.7 % off in the study
        ("quickstart.yaml", None, True),
    ],
)
def test_the_seeds_scenes_pass_and_their_coarsened_torus_does_not(path, shape, accepted):
    from tests.test_cli import EXPERIMENTS

    overrides = [f"grid.shape={shape}"] if shape else []
    if accepted:
        load_scene(EXPERIMENTS / path, overrides)
    else:
        with pytest.raises(SceneError, match="points per pattern wavelength"):
            load_scene(EXPERIMENTS / path, overrides)


def test_the_rule_is_the_calibrated_one():
    rule = sandbox.resolution.points_needed
    assert rule("spectral", 0.34) == 4.4  # Fig. S1: the floor
    assert 6.59 < rule("spectral", 1.144) <= 7.15  # R = 24: between failing and passing
    assert 7.98 < rule("spectral", 1.369) <= 9.97  # R = 20
    assert 5.20 < rule("spectral", 0.916) <= 5.57  # R = 30
    assert 16.0 < rule("fd", 1.144) <= 20.0 and 10.0 < rule("fd", 0.687) <= 12.0


# --- the guard --------------------------------------------------------------------------------
def _solve_r24(shape, tmp_path=None):
    coefficients = TableI(kappa=1 / 24, eta=0.329, sigma_e=0.4).coefficients()
    model = SphereWrinklingPDE(**coefficients)
    grid = geometries.Sphere(24.0).make_grid(shape)
    state = pde.ScalarField(grid, 0.01 * np.random.default_rng(1).standard_normal(grid.shape))
    guard = ResolutionGuard(interrupts=150)
    trackers = [guard]
    if tmp_path is not None:
        trackers.insert(0, NetCDFWriter(tmp_path / "r24.nc", model, interrupts=150))
    final = model.solve(
        state, 3000.0, dt=1.0, solver="etdrk2", adaptive=True, rtol=1e-3, tracker=trackers
    )
    return guard, final


def test_the_guard_stops_the_under_resolved_sphere(tmp_path):
    with pytest.raises(UnderResolvedError) as info:
        _solve_r24((96, 48), tmp_path)
    error = info.value
    assert 1500 < error.t <= 3000
    assert all(tail > 0.05 for _, tail in error.tails) and error.tails[-1][1] > error.tails[0][1]
    assert "finer grid.shape" in str(error)
    with xr.open_dataset(tmp_path / "r24.nc") as ds:
        assert ds["spectral_tail"].attrs["warning_above"] == 0.05
        assert float(ds["spectral_tail"].max()) > 0.05
        assert float(ds["time"][-1]) == error.t  # every frame to the stop is kept


def test_the_guard_leaves_the_resolved_sphere_alone():
    guard, state = _solve_r24((128, 64))
    assert not guard.warnings and max(guard.tails) < 0.05
    assert 5.9 < float(np.ptp(state.data)) < 6.3  # hexagons of U ≈ 6.1 h


def test_an_under_resolved_run_exits_3_with_the_frames(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(
        sandbox.resolution, "RULE", dict.fromkeys(("spectral", "fd"), (1.0, 0.0, 0.0))
    )
    (tmp_path / "r24.yaml").write_text(dump_yaml(r24()))
    monkeypatch.chdir(tmp_path)
    status = main(["run", "r24.yaml", "-o", "r24.nc"])
    err = capsys.readouterr().err
    assert status == 3, err
    assert "warning: under-resolved?" in err and "under-resolved: the spectral tail" in err
    with xr.open_dataset(tmp_path / "r24.nc") as ds:
        assert ds.sizes["time"] >= 10
