"""Known starts of a scene (initial.kind: hexagons, stripes): what they lay out, their
validation, and that a sphere relaxed from them keeps or leaves them as Eq. (76) says."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from sandbox.config import SceneError, validate
from sandbox.patterns import classify, synthetic
from sandbox.plan import make_plan

SPHERE = {
    "geometry": {"kind": "sphere", "radius": 24},
    "grid": {"shape": "auto", "nodes": "gauss_legendre"},
    "model": {"material": {"eta": 0.329, "nu": 0.5, "c1": 0.0188, "sigma_e": 1.0}},
    "initial": {"kind": "hexagons", "amplitude": 1.0, "noise": 0.0},
    "time": {"t_end": 10},
    "trackers": {"progress": False},
}


def scene(**changes):
    raw = copy.deepcopy(SPHERE)
    for key, value in changes.items():
        section, name = key.split("__")
        raw[section][name] = value
    return validate(raw, "test.yaml")


def test_hexagons_on_a_sphere_are_the_geodesic_lattice_at_the_model_wavelength():
    built = make_plan(scene())
    cls = type(built.model)
    k_c = 2 * math.pi / cls.pattern_wavelength(built.model.coefficients)
    expected = synthetic.sphere_hexagons(built.grid, k_c, 1.0)
    np.testing.assert_array_equal(built.state.data, expected)
    assert built.state.data.min() == pytest.approx(-1.0, abs=0.05)  # dimples of depth 1
    assert classify(built.state.data, built.grid).pattern == "hexagons"


def test_stripes_on_a_sphere_are_rings_and_noise_is_seeded():
    first = make_plan(scene(initial__kind="stripes", initial__noise=0.01, initial__seed=3)).state
    again = make_plan(scene(initial__kind="stripes", initial__noise=0.01, initial__seed=3)).state
    other = make_plan(scene(initial__kind="stripes", initial__noise=0.01, initial__seed=4)).state
    clean = make_plan(scene(initial__kind="stripes")).state
    np.testing.assert_array_equal(first.data, again.data)
    assert not np.array_equal(first.data, other.data)
    noise = first.data - clean.data
    assert 0.005 < noise.std() < 0.02  # noise × standard normal
    # without noise the rings do not depend on θ1
    assert np.ptp(clean.data, axis=0).max() < 1e-12
    assert classify(clean.data, clean.grid).pattern == "labyrinths"


def test_hexagons_on_a_torus_are_the_closed_triad():
    raw = copy.deepcopy(SPHERE)
    raw["geometry"] = {"kind": "torus", "R1": 60, "R2": 20}
    raw["grid"] = {"shape": [384, 128]}
    raw["model"] = {"coefficients": {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.015, "b": 0.01}}
    built = make_plan(validate(raw, "test.yaml"))
    k_c = math.sqrt(0.08 / (2 / 12))
    np.testing.assert_array_equal(built.state.data, synthetic.triad_hexagons(built.grid, k_c, 1.0))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"initial__noise": -0.1}, "initial.noise: -0.1 must be >= 0.0"),
        ({"initial__amplitude": "big"}, "initial.amplitude: 'big' is not a number"),
        ({"initial__kind": "squares"}, "initial.kind: 'squares' is not valid; choose one of"),
    ],
)
def test_bad_known_starts_name_the_key(changes, message):
    with pytest.raises(SceneError, match=message):
        scene(**changes)


def test_hexagons_need_a_surface_that_carries_them_and_a_wavelength():
    raw = copy.deepcopy(SPHERE)
    raw["geometry"] = {
        "kind": "surface_of_revolution",
        "r": "20*sin(theta2)",
        "z": "30*cos(theta2)",
    }
    raw["grid"] = {"shape": [64, 32], "method": "fd"}
    with pytest.raises(SceneError, match="'hexagons' needs a sphere or a doubly periodic"):
        validate(raw, "test.yaml")
    raw = copy.deepcopy(SPHERE)
    raw["grid"] = {"shape": [64, 32]}
    raw["model"] = {"coefficients": {"gamma0": 0.5, "a": 0.1}}
    with pytest.raises(SceneError, match="needs the model's pattern wavelength"):
        validate(raw, "test.yaml")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kind", "sigma_e", "expected"),
    [
        ("stripes", 0.6, "hexagons"),  # Σe = 0.35 ρκ² (R = 40): stripes are unstable
        ("hexagons", 4.0, "hexagons"),  # 2.3 ρκ²: bistable, the hexagons stay
        ("stripes", 4.0, "labyrinths"),  # and so do the stripes
    ],
)
def test_a_sphere_keeps_or_leaves_its_start_as_eq76_says(tmp_path, kind, sigma_e, expected):
    from sandbox.experiment import run_scene

    raw = copy.deepcopy(SPHERE)
    raw["geometry"]["radius"] = 40
    raw["model"]["material"]["sigma_e"] = sigma_e
    raw["initial"] = {"kind": kind, "amplitude": 1.0}
    raw["solver"] = {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3}
    raw["time"] = {"t_end": 2000, "save_every": 1000}
    path = tmp_path / "run.nc"
    run_scene(validate(raw, "test.yaml"), path)
    import xarray as xr

    with xr.open_dataset(path) as ds:
        assert str(ds.pattern.values[-1]) == expected
