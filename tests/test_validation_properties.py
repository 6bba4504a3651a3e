"""Property-based tests of the scene validator: no input makes it raise anything but the
documented SceneError, and none runs code (the expression parser has its own, in
tests/test_expressions.py)."""

from __future__ import annotations

import copy
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sandbox.config import SCHEMA, SceneError, load_scene, parse_override, validate
from sandbox.yamlio import dump_yaml

GOOD = {
    "geometry": {"kind": "sphere", "radius": 12},
    "grid": {"shape": [64, 32], "method": "spectral"},
    "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095}},
    "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
    "solver": {"name": "etdrk2", "dt": 1.0},
    "time": {"t_end": 100, "save_every": 10},
}

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
    st.sampled_from(["auto", "off", "sphere", "torus", "plane", "fd", "spectral", "eq34"]),
    st.sampled_from(["surface_of_revolution", "normal-form", "etd1", "file", "expression"]),
    st.sampled_from(["sin(theta2)", "__import__('os')", "9**9**9**9", "x*", "1e999", "theta1"]),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=8,
)
KEYS = [(section, key) for section, keys in SCHEMA.items() for key in keys] + [
    ("geometry", "radius"),
    ("geometry", "R1"),
    ("geometry", "r"),
    ("geometry", "constants"),
    ("model", "coefficients"),
    ("initial", "expression"),
    ("trackers", "steady_state"),
    ("junk", "key"),
]


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(changes=st.lists(st.tuples(st.sampled_from(KEYS), values), min_size=1, max_size=4))
def test_any_values_give_a_scene_or_a_scene_error(changes):
    raw = copy.deepcopy(GOOD)
    for (section, key), value in changes:
        target = raw.setdefault(section, {})
        if isinstance(target, dict):
            target[key] = value
        else:
            raw[section] = value
    try:
        scene = validate(raw, "scene.yaml")
    except SceneError as error:
        assert error.problems and all(isinstance(p, str) for p in error.problems)
        assert str(error).startswith("scene.yaml:")
    else:
        assert isinstance(scene.to_yaml(), str)


@pytest.mark.slow
@settings(max_examples=100, deadline=None)
@given(section=st.sampled_from(sorted(SCHEMA)), value=values)
def test_a_section_of_any_type_is_a_scene_error_or_valid(section, value):
    raw = copy.deepcopy(GOOD)
    raw[section] = value
    try:
        validate(raw, "scene.yaml")
    except SceneError:
        pass


@settings(max_examples=150, deadline=None)
@given(text=st.text(max_size=300))
def test_any_file_text_gives_a_scene_or_a_scene_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("scene") / "scene.yaml"
    path.write_text(text)
    try:
        load_scene(path)
    except SceneError as error:
        assert error.problems


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=60))
def test_any_override_parses_or_is_a_scene_error(text):
    try:
        keys, _ = parse_override(text)
    except SceneError:
        return
    assert keys and all(k.isidentifier() for k in keys)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(
    radius=st.floats(min_value=1e-3, max_value=1e6),
    n=st.integers(min_value=4, max_value=256),
    t_end=st.floats(min_value=1e-6, max_value=1e9),
)
def test_valid_numbers_round_trip_through_the_stored_yaml(radius, n, t_end):
    from sandbox.yamlio import read_yaml

    raw = copy.deepcopy(GOOD)
    raw["geometry"]["radius"] = radius
    raw["grid"]["shape"] = [2 * n, n]
    raw["time"] = {"t_end": t_end}
    try:
        scene = validate(raw, "scene.yaml")
    except SceneError:
        return
    again = read_yaml(scene.to_yaml())
    assert again == read_yaml(dump_yaml(scene.config))
    assert again["geometry"]["radius"] == radius and math.isfinite(again["time"]["t_end"])
