"""Under-resolution caught: the calibrated validation rule and the spectral-tail guard.

The known case (docs/guide/resolution.md): a Table I sphere of R = 24 h (Σe = 0.4) on a
96 × 48 spectral grid grows grid-aligned stripes of U ≈ 18 h with a spectral tail of
0.4, where 128 × 64 and 192 × 96 agree on hexagons of U ≈ 6.1 h."""

from __future__ import annotations

import copy
import re

import numpy as np
import pde
import pytest
import xarray as xr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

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


@pytest.mark.slow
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


@pytest.mark.slow
def test_the_guard_leaves_the_resolved_sphere_alone():
    guard, state = _solve_r24((128, 64))
    assert not guard.warnings and max(guard.tails) < 0.05
    assert 5.9 < float(np.ptp(state.data)) < 6.3  # hexagons of U ≈ 6.1 h


@pytest.mark.slow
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


# --- grid.shape: auto ---------------------------------------------------------------------
def _friendly(n: int) -> bool:
    for prime in (2, 3, 5):
        while n % prime == 0:
            n //= prime
    return n == 1


AUTO_CASES = [
    *({"kind": "sphere", "radius": r} for r in (20, 40, 80, 200, 400)),
    {"kind": "torus", "R1": 80, "R2": 16},
    {"kind": "torus", "R1": 30, "R2": 20},
    {"kind": "plane", "Lx": 100, "Ly": 60},
]


@pytest.mark.parametrize("geometry", AUTO_CASES, ids=lambda g: "-".join(map(str, g.values())))
@pytest.mark.parametrize("points", [None, 10.0])
def test_auto_shapes_resolve_lambda_c_with_the_fewest_friendly_points(geometry, points):
    from sandbox.models import model_class
    from sandbox.resolution import AUTO_MARGIN, coarsest_spacing, points_needed

    if geometry["kind"] == "torus":
        model = {"equation": "eq34", "coefficients": {"gamma0": -0.079, "a": 0.016, "c": 0.075}}
    elif geometry["kind"] == "plane":
        model = {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095}}
    else:
        model = {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.6}}
    grid = {"shape": "auto", "points_per_wavelength": points}
    scene = validate({"geometry": geometry, "grid": grid, "model": model, "time": {"t_end": 1}})
    shape = tuple(scene["grid"]["shape"])
    assert all(n % 2 == 0 and _friendly(n) for n in shape), shape
    cls = model_class(model["equation"])
    coefficients = cls.scene_coefficients(scene["model"], _geometry(scene), [])
    wavelength = cls.pattern_wavelength(coefficients)
    wanted = points or AUTO_MARGIN * points_needed(
        "spectral", cls.nonlinearity(coefficients, _geometry(scene))
    )
    spacing = coarsest_spacing(_geometry(scene), shape)
    assert wavelength / spacing >= wanted * (1 - 1e-12)
    if geometry["kind"] == "sphere":
        assert shape[0] == 2 * shape[1]
        smaller = max(n for n in range(4, shape[1]) if _friendly(n) and _friendly(2 * n))
        assert wavelength / coarsest_spacing(_geometry(scene), (2 * smaller, smaller)) < wanted


def _geometry(scene):
    import geometries

    parameters = {k: v for k, v in scene["geometry"].items() if k != "kind"}
    return geometries.get(scene["geometry"]["kind"], **parameters)


def test_auto_needs_a_wavelength_and_points_need_auto():
    flat = {"equation": "eq43", "coefficients": {"gamma0": 0.1, "a": 0.1}}
    with pytest.raises(SceneError, match="auto needs a pattern wavelength"):
        validate(r24(model=flat) | {"grid": {"shape": "auto"}})
    with pytest.raises(SceneError, match=r"only used with grid\.shape: auto"):
        validate(r24() | {"grid": {"shape": [128, 64], "points_per_wavelength": 8}})


def test_a_resolved_auto_scene_is_planned_again_where_its_points_were_checked():
    """A sweep worker receives the resolved configuration (the shape auto chose beside
    points_per_wavelength); its plan checks it as resolved and builds the same grid."""
    from sandbox.config import Scene
    from sandbox.plan import make_plan

    scene = validate(r24() | {"grid": {"shape": "auto", "points_per_wavelength": 8}})
    plan = make_plan(Scene(scene.config, "worker"))
    assert plan.grid.shape == tuple(scene["grid"]["shape"])
    assert plan.scene.config == scene.config
    with pytest.raises(SceneError, match=r"only used with grid\.shape: auto"):
        validate(scene.config)  # a user's file with both is still told


def test_validate_prints_the_chosen_shape(tmp_path, capsys, monkeypatch):
    (tmp_path / "auto.yaml").write_text(dump_yaml(r24() | {"grid": {"shape": "auto"}}))
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "auto.yaml"]) == 0
    assert "grid.shape: [192, 96]" in capsys.readouterr().out.splitlines()


@pytest.mark.slow
def test_a_run_at_the_auto_shape_agrees_with_twice_the_resolution():
    """Table I sphere R = 40 h from one smooth start (12 waves of k_c, random directions):
    U at the auto shape within 1 % of U on a grid twice as fine in each direction."""
    from sandbox.plan import make_plan

    rng = np.random.default_rng(1)
    terms = []
    for _ in range(12):
        n = rng.normal(size=3)
        n *= 0.69 * 40 / np.linalg.norm(n)
        phase = rng.uniform(0, 2 * np.pi)
        terms.append(
            f"cos({n[0]:.4f}*sin(theta2)*cos(theta1) + {n[1]:.4f}*sin(theta2)*sin(theta1)"
            f" + {n[2]:.4f}*cos(theta2) + {phase:.4f})"
        )
    scene = r24(
        geometry={"kind": "sphere", "radius": 40},
        model={"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.6}},
        initial={"kind": "expression", "expression": "0.003*(" + " + ".join(terms) + ")"},
    )
    scene["grid"] = {"shape": "auto"}
    amplitudes = []
    for factor in (1, 2):
        resolved = validate(copy.deepcopy(scene))
        if factor == 2:
            resolved = validate(
                copy.deepcopy(scene) | {"grid": {"shape": [2 * n for n in amplitudes[0][0]]}}
            )
        built = make_plan(resolved)
        final = built.model.solve(
            built.state, 3000.0, dt=1.0, solver="etdrk2", adaptive=True, rtol=1e-3, tracker=None
        )
        amplitudes.append((resolved["grid"]["shape"], float(np.ptp(final.data))))
    (shape, coarse), (_, fine) = amplitudes
    assert shape == [192, 96]
    assert abs(coarse - fine) <= 0.01 * fine, amplitudes


# --- suggestions that satisfy their own rules (issue 24 item 5) -------------------------------
SUGGESTED = re.compile(r"e\.g\. shape: \[(\d+), (\d+)\]")


def _friendly(n: int) -> bool:
    for prime in (2, 3, 5):
        while n % prime == 0:
            n //= prime
    return n == 1


@st.composite
def under_resolved_scenes(draw):
    kind = draw(st.sampled_from(["sphere", "torus", "plane"]))
    method = draw(st.sampled_from(["spectral", "fd"]))
    if kind == "sphere":
        geometry = {"kind": "sphere", "radius": draw(st.floats(8, 60))}
    elif kind == "torus":
        r2 = draw(st.floats(4, 20))
        geometry = {"kind": "torus", "R1": r2 * draw(st.floats(1.5, 5)), "R2": r2}
    else:
        geometry = {"kind": "plane", "Lx": draw(st.floats(20, 200)), "Ly": draw(st.floats(20, 200))}
    n1 = draw(st.integers(4, 96))
    n2 = draw(st.integers(4, 96))
    if kind == "sphere" and method == "fd":
        n1 += n1 % 2  # finite volumes across the poles: even n_theta1
    scene = copy.deepcopy(R24)
    scene["geometry"] = geometry
    scene["grid"] = {"shape": [n1, n2], "method": method}
    scene["model"] = {
        "equation": "eq43",
        "material": {
            "eta": 0.329,
            "sigma_e": draw(st.floats(0.3, 1.2)),
            **({} if kind == "sphere" else {"kappa": draw(st.floats(0.0, 0.05))}),
        },
    }
    return scene


@pytest.mark.slow
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(under_resolved_scenes())
def test_a_suggested_shape_keeps_the_rules_it_states_and_validates(scene):
    try:
        validate(scene, "scene.yaml")
        return  # resolved as given
    except SceneError as error:
        found = [SUGGESTED.search(problem) for problem in error.problems]
        others = [p for p, m in zip(error.problems, found, strict=True) if m is None]
    suggestions = [m for m in found if m is not None]
    if not suggestions:
        return  # refused for another reason (memory, a model without λc), no shape offered
    assert len(suggestions) == 1
    n1, n2 = int(suggestions[0][1]), int(suggestions[0][2])
    assert n1 % 2 == 0 and n2 % 2 == 0 and _friendly(n1) and _friendly(n2)
    if scene["geometry"]["kind"] == "sphere":
        assert n1 == 2 * n2
    fixed = copy.deepcopy(scene)
    fixed["grid"]["shape"] = [n1, n2]
    if not others:
        validate(fixed, "scene.yaml")  # the suggested scene validates
    else:
        with pytest.raises(SceneError) as again:
            validate(fixed, "scene.yaml")
        assert not any("grid.shape" in problem for problem in again.value.problems)


def test_the_known_suggestion_keeps_the_rules():
    """[112, 56] on R = 24 once suggested [126, 64]: 7 | 126 and 126 ≠ 2 · 64."""
    with pytest.raises(SceneError) as error:
        validate(r24((112, 56)), "r24.yaml")
    assert "e.g. shape: [128, 64]" in str(error.value)
    validate(r24((128, 64)), "r24.yaml")
    sphere = geometries.Sphere(24)
    assert sandbox.resolution.suggested_shape((112, 56), 6.4, 6.8, sphere) == [120, 60]
    assert sandbox.resolution.suggested_shape((50, 70), 4.0, 5.0) == [64, 90]  # no poles


DID_YOU_MEAN = re.compile(r"^(\S*?)(\w+): unknown key;.*did you mean '(\w+)'\?$")


@st.composite
def misspelt_keys(draw):
    """The resolved R24 (128 × 64) with one key of a section misspelt (a letter dropped,
    doubled or swapped)."""
    scene = r24((128, 64))
    section = draw(st.sampled_from(["grid", "initial", "solver", "time", "trackers"]))
    key = draw(st.sampled_from(sorted(scene[section])))
    i = draw(st.integers(0, len(key) - 1))
    edit = draw(st.sampled_from(["drop", "double", "swap"]))
    if edit == "drop" and len(key) > 2:
        typo = key[:i] + key[i + 1 :]
    elif edit == "swap" and i < len(key) - 1:
        typo = key[:i] + key[i + 1] + key[i] + key[i + 2 :]
    else:
        typo = key[: i + 1] + key[i:]
    if typo == key:
        typo = key + key[-1]
    scene[section][typo] = scene[section].pop(key)
    return scene, section, typo


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(misspelt_keys())
def test_a_suggested_key_validates(case):
    scene, section, typo = case
    with pytest.raises(SceneError) as error:
        validate(scene, "scene.yaml")
    matches = [DID_YOU_MEAN.match(problem) for problem in error.value.problems]
    suggested = [m[3] for m in matches if m is not None and m[2] == typo]
    if not suggested:
        return  # no close name: the message lists the valid keys
    fixed = copy.deepcopy(scene)
    fixed[section][suggested[0]] = fixed[section].pop(typo)
    validate(fixed, "scene.yaml")
