"""Scene validation: every class of bad input is reported with key, value, what is valid."""

from __future__ import annotations

import copy
import os

import pytest

from sandbox.config import SceneError, load_scene, read_scene_file, validate
from sandbox.yamlio import dump_yaml, read_yaml

GOOD = {
    "geometry": {"kind": "sphere", "radius": 30},
    "grid": {"shape": [128, 64], "method": "spectral"},
    "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095}},
    "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
    "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True},
    "time": {"t_end": 100, "save_every": 10},
    "output": {"path": "out/x.nc"},
}


def scene_with(**changes):
    raw = copy.deepcopy(GOOD)
    for path, value in changes.items():
        *keys, last = path.split("__")
        target = raw
        for key in keys:
            target = target.setdefault(key, {})
        if value is DELETE:
            target.pop(last, None)
        else:
            target[last] = value
    return raw


DELETE = object()


def problems_of(raw) -> list[str]:
    with pytest.raises(SceneError) as info:
        validate(raw, "scene.yaml")
    assert str(info.value).startswith("scene.yaml:")
    return info.value.problems


def test_a_good_scene_gets_its_defaults():
    scene = validate(copy.deepcopy(GOOD), "scene.yaml")
    assert scene["model"]["coefficients"]["gamma0"] == -0.08
    assert scene["solver"]["rtol"] == 1e-4
    assert scene["trackers"]["progress"] is True
    assert read_yaml(scene.to_yaml())["grid"]["shape"] == [128, 64]
    assert scene["solver"]["stabilization"] == "auto"


@pytest.mark.parametrize("value", ["off", [2.0, 0.5], [0, 1]])
def test_valid_stabilization_values(value):
    scene = validate(scene_with(solver__stabilization=value), "scene.yaml")
    assert scene["solver"]["stabilization"] == value


@pytest.mark.parametrize(
    ("changes", "needles"),
    [
        ({"soler": {"name": "etd1"}}, ["soler", "did you mean 'solver'"]),
        ({"solver__dtt": 1.0}, ["solver.dtt", "did you mean 'dt'"]),
        ({"geometry__radiu": 3}, ["geometry.radiu", "did you mean 'radius'"]),
        ({"model__coefficients__gama0": -0.1}, ["model.coefficients.gama0", "'gamma0'"]),
    ],
)
def test_unknown_keys_get_a_did_you_mean(changes, needles):
    problems = "\n".join(problems_of(scene_with(**changes)))
    for needle in needles:
        assert needle in problems


@pytest.mark.parametrize(
    ("changes", "needles"),
    [
        ({"solver__dt": "fast"}, ["solver.dt", "'fast'", "not a number"]),
        ({"grid__shape": [128]}, ["grid.shape", "[128]", "two integers"]),
        ({"grid__shape": [128.5, 64]}, ["grid.shape", "two integers"]),
        ({"solver__adaptive": "yes"}, ["solver.adaptive", "'yes'", "true or false"]),
        ({"solver__stabilization": "maybe"}, ["solver.stabilization", "'maybe'", "auto", "off"]),
        ({"solver__stabilization": [1.0, -2.0]}, ["solver.stabilization", "s0, s1 >= 0"]),
        ({"solver__stabilization": [1.0]}, ["solver.stabilization", "[1.0]"]),
        ({"time__t_end": DELETE}, ["time.t_end", "required"]),
        ({"trackers__steady_state": {"rtol": "small"}}, ["trackers.steady_state.rtol", "'small'"]),
        ({"trackers__steady_state": {"rtl": 1e-5}}, ["trackers.steady_state.rtl", "'rtol'"]),
    ],
)
def test_wrong_types_and_missing_keys(changes, needles):
    problems = "\n".join(problems_of(scene_with(**changes)))
    for needle in needles:
        assert needle in problems


@pytest.mark.parametrize(
    ("changes", "needles"),
    [
        ({"geometry__radius": -5}, ["geometry.radius", "-5", "> 0"]),
        ({"geometry": {"kind": "torus", "R1": 16, "R2": 80}}, ["geometry.R2", "80", "smaller"]),
        ({"geometry__kind": "shpere"}, ["geometry.kind", "'shpere'", "sphere"]),
        ({"grid__shape": [32, 16]}, ["grid.shape", "points per pattern wavelength", "shape: ["]),
        ({"solver__name": "rk45"}, ["solver.name", "'rk45'", "etdrk4"]),
        ({"solver__name": "etdrk4", "solver__adaptive": True}, ["solver.adaptive", "etdrk2"]),
        ({"time__save_every": 1000}, ["time.save_every", "longer"]),
        ({"model__coefficients__gamma2": 0.0}, ["model.coefficients.gamma2", "> 0"]),
        ({"model__equation": "eq33"}, ["model.equation", "'eq33'", "eq34"]),
        ({"grid__method": "fd", "grid__shape": [127, 64]}, ["n_theta1=127", "even"]),
        (
            {
                "geometry": {
                    "kind": "surface_of_revolution",
                    "r": "2*sin(theta2)",
                    "z": "3*cos(theta2)",
                }
            },
            ["grid.method", "'fd'"],
        ),
    ],
)
def test_out_of_range_and_impossible_values(changes, needles):
    problems = "\n".join(problems_of(scene_with(**changes)))
    for needle in needles:
        assert needle in problems


def test_material_and_coefficients_are_exclusive_and_kappa_matches_the_sphere():
    both = scene_with(model__material={"kappa": 1 / 30, "eta": 0.329, "sigma_e": 0.6})
    assert any("exactly one" in p for p in problems_of(both))
    material = scene_with(
        model__coefficients=DELETE, model__material={"kappa": 0.05, "eta": 0.329, "sigma_e": 0.6}
    )
    assert any("model.material.kappa" in p and "h/R" in p for p in problems_of(material))


def test_all_problems_are_reported_together():
    """In two rounds (sandbox.plan.check_scene): each section alone (no py-pde), then,
    where that finds nothing, the plugins' parameters and the sections together."""
    raw = scene_with(solver__dt=-1, geometry__radius=0, solver__name="nope", time__t_end=DELETE)
    assert [p.split(":")[0] for p in problems_of(raw)] == ["solver.dt", "time.t_end"]
    fixed = scene_with(geometry__radius=0, solver__name="nope")
    assert [p.split(":")[0] for p in problems_of(fixed)] == ["geometry.radius", "solver.name"]


def test_file_errors_and_overrides(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(dump_yaml(GOOD))
    scene = load_scene(path, ["solver.dt=0.25", "geometry.radius=40", "trackers.progress=false"])
    assert scene["solver"]["dt"] == 0.25 and scene["geometry"]["radius"] == 40
    assert scene["trackers"]["progress"] is False
    with pytest.raises(SceneError, match=r"key\.sub=value"):
        load_scene(path, ["solver.dt"])
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.yaml")
    (tmp_path / "bad.yaml").write_text("geometry: [unclosed")
    with pytest.raises(SceneError, match="not valid YAML"):
        load_scene(tmp_path / "bad.yaml")


@pytest.mark.slow  # over 4 s in the quick tier
def test_the_shipped_experiments_validate():
    import glob

    # sweep files (names with "sweep") are checked by tests/test_sweep.py
    files = sorted(f for f in glob.glob("experiments/*.yaml") if "sweep" not in f)
    assert len(files) >= 7
    raws = {path: read_scene_file(path) for path in files}
    # a study file (study: bifurcation) names branch files for sandbox report, no scene:
    # tests/test_bifurcation_study.py checks it
    raws = {path: raw for path, raw in raws.items() if "study" not in raw}
    written = {raw.get("output", {}).get("path") for raw in raws.values()}
    for path, raw in raws.items():  # a branch scene (a continuation section) is a steady
        # one, as is a scene without time (for sandbox steady only)
        initial = raw.get("initial", {})
        try:
            load_scene(path, steady="continuation" in raw or "time" not in raw)
        except SceneError as err:
            # a scene started from another shipped scene's result (run that one first):
            # valid but for the missing file, which the other scene writes
            assert initial.get("kind") == "file" and initial["path"] in written, err
            assert os.path.exists(initial["path"]) is False
            assert err.problems == [
                f"initial.path: {initial['path']!r} is not an existing result file"
            ]
