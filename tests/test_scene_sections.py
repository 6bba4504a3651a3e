"""The scene's sections as typed records (sandbox.scene) and the plan built once.

Each section is a frozen dataclass with one field per key: its default is the scene's
default, its check names the key, its value is read as ``scene.time.t_end``. Checking a
scene reports every problem of every section at once, and a run builds its geometry,
grid, models and protocol once each (counted here by wrapping the constructors).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math

import pytest

import geometries
import sandbox.protocol
from sandbox.config import SCHEMA, SceneError, validate
from sandbox.experiment import run_scene
from sandbox.models import SphereWrinklingPDE
from sandbox.plan import make_plan
from sandbox.scene import (
    SECTIONS,
    GridSection,
    InitialSection,
    OutputSection,
    ResolutionWatch,
    SteadyState,
    TimeSection,
    TrackerSection,
)

K_C = math.sqrt(6.0)
BOX = 2 * (2 * math.pi / K_C)  # two pattern wavelengths (γ0 = −1, γ2 = 1/12: k_c² = 6)
PLANE = {
    "geometry": {"kind": "plane", "Lx": BOX, "Ly": BOX},
    "grid": {"shape": [16, 16]},
    "model": {"coefficients": {"gamma0": -1.0, "b": 0.5, "c": 1.0, "a": 2.0}},
    "initial": {"kind": "expression", "expression": f"0.3*cos({K_C!r}*x)"},
    "solver": {"name": "etdrk4", "dt": 0.1},
    "time": {"t_end": 2.0, "save_every": 1.0},
    "trackers": {"progress": False},
}


def scene(**sections):
    raw = copy.deepcopy(PLANE)
    raw.update(copy.deepcopy(sections))
    return raw


def problems_of(raw) -> list[str]:
    with pytest.raises(SceneError) as info:
        validate(raw, "test.yaml")
    return info.value.problems


# --- defaults ----------------------------------------------------------------------------------
def test_the_schema_is_made_of_the_section_fields_with_the_scene_defaults():
    """The YAML defaults, key order included (the stored configuration's order)."""
    assert SCHEMA["grid"] == {
        "shape": None,
        "method": "spectral",
        "nodes": "uniform",
        "resolution_check": True,
        "points_per_wavelength": None,
    }
    assert list(SCHEMA["grid"]) == [f.name for f in dataclasses.fields(GridSection)]
    assert SCHEMA["initial"] == {
        "kind": "random",
        "amplitude": 0.01,
        "seed": 0,
        "noise": 0.01,
        "expression": None,
        "path": None,
    }
    assert SCHEMA["model"] == {"equation": "eq43", "coefficients": None, "material": None}
    assert SCHEMA["time"] == {"t_end": None, "save_every": None}
    assert SCHEMA["trackers"] == {
        "progress": True,
        "steady_state": None,
        "pattern": True,
        "resolution": True,
        "defects": False,
    }
    assert SCHEMA["output"] == {"path": None}
    assert SCHEMA["geometry"] == {"kind": None}
    assert SteadyState.defaults() == {"tol": 1e-7, "rtol": None}
    assert ResolutionWatch.defaults() == {"tol": 5e-2, "patience": 3}
    assert set(SECTIONS) < set(SCHEMA)


def test_a_validated_scene_reads_its_sections_as_records():
    checked = validate(scene(trackers={"progress": False, "steady_state": {"tol": 1e-6}}))
    assert checked.time == TimeSection(t_end=2.0, save_every=1.0)
    assert checked.time.interval == 1.0
    assert checked.grid.shape == (16, 16) and checked.grid.method == "spectral"
    assert checked.geometry.kind == "plane" and checked.geometry.parameters == {
        "Lx": BOX,
        "Ly": BOX,
    }
    assert checked.model.equation == "eq43" and checked.model.coefficients["a"] == 2.0
    assert checked.model.material is None and checked.model.noise is None
    assert checked.initial.kind == "expression" and checked.initial.seed == 0
    assert checked.trackers == TrackerSection(
        progress=False,
        steady_state=SteadyState(tol=1e-6, rtol=None),
        pattern=True,
        resolution=ResolutionWatch(tol=0.05, patience=3),
        defects=False,
    )
    assert checked.output == OutputSection(path=None)
    assert checked.solver.name == "etdrk4" and checked.solver.dt == 0.1
    with pytest.raises(dataclasses.FrozenInstanceError):
        checked.time.t_end = 5.0  # type: ignore[misc]
    # resolution: false is no watch; the stored configuration keeps false
    off = validate(scene(trackers={"progress": False, "resolution": False}))
    assert off.trackers.resolution is None and off.config["trackers"]["resolution"] is False
    # time.save_every left out: frames every t_end / 20
    assert validate(scene(time={"t_end": 2.0})).time.interval == pytest.approx(0.1)


def test_the_records_do_not_change_the_stored_configuration():
    """The resolved scene (the text in every result file) is the dict it was; the
    model section as the model classes read it is that section."""
    checked = validate(scene())
    text = checked.to_yaml()
    _ = (checked.time, checked.grid, checked.trackers, checked.initial, checked.model)
    assert checked.to_yaml() == text
    assert checked.model.as_dict() == checked.config["model"]


# --- checks name the key -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("section", "key", "value", "message"),
    [
        (TimeSection, "t_end", -1, "time.t_end: -1 must be > 0"),
        (TimeSection, "t_end", None, "time.t_end: required, but missing"),
        (TimeSection, "save_every", "often", "time.save_every: 'often' is not a number"),
        (GridSection, "method", "fem", "grid.method: 'fem' is not valid; choose one of"),
        (GridSection, "shape", [3, 8], "grid.shape: [3, 8] must be two integers >= 4"),
        (GridSection, "resolution_check", "yes", "grid.resolution_check: 'yes' must be true"),
        (InitialSection, "seed", -2, "initial.seed: -2 must be an integer >= 0"),
        (InitialSection, "kind", "noise", "initial.kind: 'noise' is not valid; choose one of"),
        (InitialSection, "amplitude", -0.1, "initial.amplitude: -0.1 must be >= 0.0"),
        (TrackerSection, "progress", 1, "trackers.progress: 1 must be true or false"),
        (ResolutionWatch, "tol", 2.0, "trackers.resolution.tol: 2.0 must be < 1 (a share)"),
        (ResolutionWatch, "patience", -1, "trackers.resolution.patience: -1 must be an integer"),
        (SteadyState, "tol", 0, "trackers.steady_state.tol: 0 must be > 0"),
        (OutputSection, "path", " ", "output.path: ' ' is not a path"),
    ],
)
def test_a_bad_value_names_its_key(section, key, value, message):
    problems: list[str] = []
    assert section.check_key(key, {key: value}, problems) is None
    assert len(problems) == 1 and problems[0].startswith(message), problems


def test_good_values_pass_their_checks_unchanged_or_as_records_need_them():
    problems: list[str] = []
    assert GridSection.check_key("shape", {"shape": [64, 32]}, problems) == (64, 32)
    assert GridSection.check_key("shape", {"shape": "auto"}, problems) == "auto"
    assert TimeSection.check({"t_end": 10, "save_every": 2}, problems) == (10.0, 2.0)
    assert InitialSection.check({**SCHEMA["initial"], "kind": "stripes"}, problems) == "stripes"
    assert problems == []


def test_save_every_longer_than_t_end_is_one_problem_with_both_values():
    problems: list[str] = []
    assert TimeSection.check({"t_end": 5, "save_every": 10}, problems) == (5.0, 10.0)
    assert problems == ["time.save_every: 10.0 is longer than time.t_end=5.0"]


def test_every_problem_of_every_section_is_reported_at_once():
    raw = scene(
        grid={"shape": [16, 16], "method": "fem"},
        initial={"kind": "random", "seed": -1},
        time={"t_end": -2},
        trackers={"progress": "yes", "resolution": {"tol": 3}},
        output={"path": ""},
        solver={"name": "etdrk4", "dt": 0},
    )
    problems = problems_of(raw)
    expected = [
        "grid.method: 'fem' is not valid",
        "initial.seed: -1 must be an integer",
        "solver.dt: 0 must be > 0",
        "time.t_end: -2 must be > 0",
        "trackers.progress: 'yes' must be true or false",
        "trackers.resolution.tol: 3.0 must be < 1",
        "output.path: '' is not a path",
    ]
    assert len(problems) == len(expected), problems
    for problem, start in zip(problems, expected, strict=True):
        assert problem.startswith(start), (problem, start)


# --- one construction per run ------------------------------------------------------------------
@pytest.fixture
def counts(monkeypatch):
    """Calls of the geometry's and model's constructors, make_grid and protocol_of."""
    found = {"geometry": 0, "grid": 0, "model": 0, "protocol_of": 0}

    def counting(name, function):
        @functools.wraps(function)  # the geometry's parameters are read off its signature
        def wrapped(*args, **kwargs):
            found[name] += 1
            return function(*args, **kwargs)

        return wrapped

    plane = geometries.geometry_class("plane")
    monkeypatch.setattr(plane, "__init__", counting("geometry", plane.__init__))
    monkeypatch.setattr(plane, "make_grid", counting("grid", plane.make_grid))
    monkeypatch.setattr(
        SphereWrinklingPDE, "__init__", counting("model", SphereWrinklingPDE.__init__)
    )
    monkeypatch.setattr(
        sandbox.protocol, "protocol_of", counting("protocol_of", sandbox.protocol.protocol_of)
    )
    return found


def test_a_run_builds_its_geometry_grid_and_model_once(counts, tmp_path):
    summary = run_scene(validate(scene(), "test.yaml"), tmp_path / "run.nc")
    assert summary["t"] == pytest.approx(2.0)
    assert counts == {"geometry": 1, "grid": 1, "model": 1, "protocol_of": 0}


def test_a_continuation_builds_one_model_per_stage_and_reads_its_protocol_once(counts, tmp_path):
    protocol = {
        "continuation": {
            "key": "model.coefficients.a",
            "values": [2.0, 2.5],
            "until": "time",
            "t_max": 1.0,
        }
    }
    run_scene(validate(scene(protocol=protocol), "test.yaml"), tmp_path / "c.nc")
    assert counts == {"geometry": 1, "grid": 1, "model": 2, "protocol_of": 1}


def test_a_ramp_plan_builds_its_two_ends_once_each(counts):
    ramp = {"ramp": {"key": "model.coefficients.a", "from": 2.0, "to": 2.5, "duration": 2.0}}
    plan = make_plan(validate(scene(protocol=ramp), "test.yaml"))
    assert plan.model.ramp.start == 2.0 and plan.model.ramp.end == 2.5
    assert counts == {"geometry": 1, "grid": 1, "model": 2, "protocol_of": 1}


def test_a_plan_of_an_unchecked_configuration_checks_it_once(counts):
    """A sweep worker's point: a resolved configuration, checked by its plan."""
    from sandbox.scene import Scene

    resolved = validate(scene(), "test.yaml").config
    before = dict(counts)
    plan = make_plan(Scene(resolved, "point"))
    assert plan.time.t_end == 2.0 and plan.trackers.progress is False
    assert {k: counts[k] - before[k] for k in counts} == {
        "geometry": 1,
        "grid": 1,
        "model": 1,
        "protocol_of": 0,
    }
