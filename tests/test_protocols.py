"""Protocols: continuation stages carry the state, slow ramps approach them, the schemes keep
their orders with time-dependent coefficients, bad protocol keys exit 2, the stage layout.

The runs are a box of two pattern wavelengths on the plane with fast coefficients
(γ0 = −1, γ2 = 1/12: k_c² = 6, σ_max = γ0²/(4γ2) − a = 3 − a), so that a stripe relaxes
in a few time units on a 16 × 16 grid.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import netCDF4
import numpy as np
import pde
import pytest
import xarray as xr

import geometries
from geometries.fields import SurfaceScalarField
from sandbox.analysis import open_result
from sandbox.cli import main
from sandbox.config import validate
from sandbox.experiment import Stopped, run_scene
from sandbox.models import LinearRamp, RampedPDE, SphereWrinklingPDE
from sandbox.solvers.base import StiffSolver
from sandbox.trackers.netcdf import finished_stages
from sandbox.yamlio import dump_yaml

K_C = math.sqrt(6.0)
BOX = 2 * (2 * math.pi / K_C)  # two wavelengths
STRIPES = {
    "geometry": {"kind": "plane", "Lx": BOX, "Ly": BOX},
    "grid": {"shape": [16, 16]},
    "model": {"coefficients": {"gamma0": -1.0, "b": 0.5, "c": 1.0}},
    "initial": {"kind": "expression", "expression": f"0.3*cos({K_C!r}*x)"},
    "solver": {"name": "etdrk4", "dt": 0.1},
    "time": {"save_every": 1.0},
    "trackers": {"progress": False},
}
KEY = "model.coefficients.a"


def scene(protocol=None, **sections):
    raw = copy.deepcopy(STRIPES)
    raw.update(copy.deepcopy(sections))
    if protocol is not None:
        raw["protocol"] = protocol
    return raw


def continuation(values, until="time", t_max=20.0, **extra):
    return {"continuation": {"key": KEY, "values": values, "until": until, "t_max": t_max, **extra}}


def run(raw, path: Path, **options):
    return run_scene(validate(raw, "test.yaml"), path, **options)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """c2.nc: stages a = 2.0, 2.5 (20 τ each); c1.nc: the first stage alone."""
    folder = tmp_path_factory.mktemp("protocols")
    run(scene(continuation([2.0, 2.5])), folder / "c2.nc")
    run(scene(continuation([2.0])), folder / "c1.nc")
    return folder


# --- continuation --------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_stage_continues_bitwise_as_a_plain_run_from_the_previous_final_state(runs):
    with xr.open_dataset(runs / "c2.nc") as both, xr.open_dataset(runs / "c1.nc") as first:
        assert np.array_equal(both.u_stage[0].values, first.u_stage[0].values)
        assert np.array_equal(first.u[-1].values, first.u_stage[0].values)
        stage1 = both.u_stage[1].values
        assert both.t_stage.values.tolist() == [20.0, 40.0]
    # a plain run of the second stage's model from the first stage's final state (a file)
    coefficients = {**STRIPES["model"]["coefficients"], "a": 2.5}
    plain = scene(
        model={"coefficients": coefficients},
        initial={"kind": "file", "path": str(runs / "c1.nc")},
        time={"t_end": 20.0, "save_every": 1.0},
    )
    run(plain, runs / "plain.nc")
    with xr.open_dataset(runs / "plain.nc") as ds:
        assert np.array_equal(ds.u[-1].values, stage1)  # bit for bit
        assert float(ds.energy[-1]) == float(both_energy(runs / "c2.nc", 1))
    # and from the array itself, through the model and solver directly
    model = SphereWrinklingPDE(gamma2=1 / 12, **coefficients)
    grid = geometries.Plane(BOX, BOX).make_grid((16, 16))
    with xr.open_dataset(runs / "c1.nc") as ds:
        state = pde.ScalarField(grid, ds.u_stage[0].values)
    final = model.solve(state, t_range=(0, 20.0), dt=0.1, solver="etdrk4", tracker=None)
    assert np.abs(final.data - stage1).max() <= 1e-12


def both_energy(path: Path, stage: int) -> float:
    with xr.open_dataset(path) as ds:
        return float(ds.energy_stage[stage])


def test_the_stage_layout_opens_with_xarray(runs):
    ds = open_result(runs / "c2.nc")
    with ds:
        assert ds.sizes["stage"] == 2
        assert "a" in ds.coords and ds["a"].dims == ("stage",)
        assert ds["a"].attrs["key"] == KEY
        assert ds["a"].values.tolist() == [2.0, 2.5]
        assert ds["stage"].values.tolist() == [0, 1]
        assert ds.u_stage.dims == ("stage", "x", "y")
        for name in ("amplitude_stage", "energy_stage", "pattern_stage", "t_stage"):
            assert ds[name].dims == ("stage",), name
            assert "a" in ds[name].coords
        assert ds.pattern_stage.values.tolist() == ["labyrinths", "labyrinths"]  # stripes
        assert ds.steady_stage.values.tolist() == [0, 0]  # until: time
        # frames continue across stages, each with its stage
        assert ds.time.values[0] == 0.0 and ds.time.values[-1] == 40.0
        assert np.all(np.diff(ds.time.values) > 0)
        stages = ds.frame_stage.values
        assert stages.tolist() == [0] * 21 + [1] * 20
        # stripe amplitude 2A with A² = 4σ/(3c) (σ = 3 − a), to the quadratic term's shift
        expected = 2 * np.sqrt(4 * (3 - ds["a"].values) / 3)
        assert np.allclose(ds.amplitude_stage.values, expected, rtol=0.05)
    assert finished_stages(runs / "c2.nc") == 2


@pytest.mark.slow
def test_until_steady_ends_stages_at_the_steady_state_and_goes_back_down(tmp_path):
    path = tmp_path / "loop.nc"
    summary = run(scene(continuation([2.0, 2.6, 2.0], until="steady", t_max=60.0, tol=1e-6)), path)
    assert summary["stopped"] == "3 stage(s), 3 ended at the steady state"
    with xr.open_dataset(path) as ds:
        assert ds.steady_stage.values.tolist() == [1, 1, 1]
        assert np.all(ds.rate_l2_stage.values < 1e-6)
        t = ds.t_stage.values
        assert 0 < t[0] < t[1] < t[2] < 180.0
        # back at a = 2.0 the stripes return to the first stage's state
        assert np.abs(ds.u_stage[2].values - ds.u_stage[0].values).max() < 1e-5


def test_until_steady_with_rtol_ends_stages_relative_to_the_state(tmp_path):
    """rtol (from trackers.steady_state unless the protocol gives one): each stage ends once
    rate_l2 < rtol · rms u, at a time the absolute tol alone would not have stopped it."""
    raw = scene(continuation([2.0, 2.6], until="steady", t_max=60.0, tol=1e-12))
    raw["trackers"]["steady_state"] = {"rtol": 1e-3}
    resolved = validate(raw, "test.yaml")
    assert resolved["protocol"]["continuation"]["rtol"] == 1e-3
    path = tmp_path / "relative.nc"
    summary = run_scene(resolved, path)
    assert summary["stopped"] == "2 stage(s), 2 ended at the steady state"
    with xr.open_dataset(path) as ds:
        size = ds.amplitude_stage.values / (2 * math.sqrt(2))  # rms of a stripe, 2A peak to peak
        assert np.all(ds.rate_l2_stage.values < 1e-3 * size * 1.05)
        assert np.all(ds.rate_l2_stage.values > 1e-12)  # the absolute tol did not stop them
        assert np.all(ds.t_stage.values[:1] < 60.0)


@pytest.mark.slow
def test_resume_repeats_the_interrupted_stage_from_the_last_finished_one(
    runs, tmp_path, monkeypatch
):
    import signal

    from sandbox.signals import RunSignals

    raw = scene(continuation([2.0, 2.5]))
    calls = {"n": 0}

    def requested(self) -> bool:  # SIGINT after 300 steps (in the second stage)
        calls["n"] += 1
        if calls["n"] >= 300:
            self.received = signal.SIGINT
        return self.received is not None

    with monkeypatch.context() as patch:
        patch.setattr(RunSignals, "requested", requested)
        with pytest.raises(Stopped) as stop:
            run(raw, tmp_path / "cut.nc")
    assert stop.value.exit_status == 130 and "--resume" in str(stop.value)
    assert finished_stages(tmp_path / "cut.nc") == 1
    summary = run(raw, tmp_path / "cut.nc", resume=True)
    assert summary["stages"] == 1  # only the unfinished one was run
    with xr.open_dataset(tmp_path / "cut.nc") as cut, xr.open_dataset(runs / "c2.nc") as full:
        assert np.array_equal(cut.u_stage.values, full.u_stage.values)
        assert np.array_equal(cut.t_stage.values, full.t_stage.values)
        assert np.all(np.diff(cut.time.values) > 0)  # no frame twice
        assert set(full.time.values) <= set(cut.time.values)
    again = run(raw, tmp_path / "cut.nc", resume=True)
    assert again["stopped"] == "already complete"


def test_a_killed_stage_end_counts_as_unfinished(runs, tmp_path):
    damaged = tmp_path / "damaged.nc"
    damaged.write_bytes((runs / "c2.nc").read_bytes())
    with netCDF4.Dataset(damaged, "a") as ds:
        ds["u_stage"][1, 0, 0] = 99.0  # as if the record of stage 1 were cut off
    assert finished_stages(damaged) == 1


# --- ramps ---------------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_slow_ramp_approaches_the_continuation(runs, tmp_path):
    """From the steady stripes at a = 2.0, a ramp to 2.5 over a duration D ends a lag
    behind the steady state at 2.5 that shrinks as 1/D: the adiabatic lag of the stripe
    amplitude A (A² = 4(3 − a)/3, relaxing at the rate 2σ = 1 at a = 2.5) is
    |dA/da| · (da/dt) / (2σ) = 0.816 · 0.5 / D."""
    steady = tmp_path / "steady.nc"
    until = {"until": "steady", "t_max": 100.0, "tol": 1e-10}
    run(scene(continuation([2.0, 2.5], **until)), steady)
    run(scene(continuation([2.0], **until)), tmp_path / "start.nc")
    with xr.open_dataset(steady) as ds:
        target = ds.u_stage[1].values
    distances = {}
    coefficients = {k: v for k, v in STRIPES["model"]["coefficients"].items()}
    for duration in (10.0, 20.0, 40.0):
        ramp = {"ramp": {"key": KEY, "from": 2.0, "to": 2.5, "duration": duration}}
        raw = scene(
            ramp,
            model={"coefficients": coefficients},
            initial={"kind": "file", "path": str(tmp_path / "start.nc")},
            time={"save_every": duration / 10},
        )
        path = tmp_path / f"ramp{duration:g}.nc"
        run(raw, path)
        with xr.open_dataset(path) as ds:
            assert ds["a"].attrs["key"] == KEY
            assert np.allclose(ds["a"].values, 2.0 + 0.5 * ds.time.values / duration)
            distances[duration] = float(np.abs(ds.u[-1].values - target).max())
    lag = {d: distance * d for d, distance in distances.items()}
    amplitude = math.sqrt(4 / 3 * 0.5)  # A at a = 2.5 (σ = 0.5)
    predicted = (4 / 3) / (2 * amplitude) * 0.5  # |dA/da| · Δa / (2σ), times D
    assert distances[10.0] > distances[20.0] > distances[40.0]
    for duration, value in lag.items():
        assert value == pytest.approx(predicted, rel=0.2), (duration, distances)
    assert distances[40.0] < 0.012


SH = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.05, "c": 0.0095, "Gamma1": 0.02}
T_RAMP = 8.0


def ramped(key: str, end: float) -> RampedPDE:
    return RampedPDE(
        lambda value: SphereWrinklingPDE(**{**SH, key: value}),
        LinearRamp(SH[key], end, T_RAMP, name=key),
    )


def smooth_state():
    grid = geometries.Plane(40.0, 40.0).make_grid((32, 32))
    return SurfaceScalarField.random_normal(grid, std=0.3, rng=np.random.default_rng(0)).smooth(2.0)


def measured_orders(model, solver: str, dts: list[float]) -> tuple[list[float], np.ndarray]:
    state = smooth_state()

    def final(name: str, dt: float) -> np.ndarray:
        result = model.solve(state.copy(), t_range=T_RAMP, dt=dt, solver=name, tracker=None)
        return result.data

    reference = final("etdrk4", 1e-2)
    errors = [float(np.abs(final(solver, dt) - reference).max()) for dt in dts]
    return errors, np.log2(np.array(errors[:-1]) / np.array(errors[1:]))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("solver", "order", "dts"),
    [
        ("etd1", 1, [0.4, 0.2, 0.1]),
        ("etdrk2", 2, [0.4, 0.2, 0.1]),
        ("etdrk4", 4, [1.0, 0.5, 0.25]),
        ("sbdf2", 2, [0.4, 0.2, 0.1]),
    ],
)
def test_the_schemes_keep_their_order_with_a_time_dependent_coefficient(solver, order, dts):
    """a ramped from 0.0151 to −0.05 over the run (32 × 32 box of test_solvers; measured
    0.99, 2.02, 3.83/3.92, 1.97), against etdrk4 at dt = 0.01."""
    errors, orders = measured_orders(ramped("a", -0.05), solver, dts)
    assert np.all(orders > order - 0.3), (errors, orders)


@pytest.mark.slow
def test_stages_at_the_step_start_would_cost_the_order(monkeypatch):
    """The order test sees the stage times: with every stage's N at the step's start, etdrk4
    drops to first order."""
    original = StiffSolver.nonlinear
    model = ramped("a", -0.05)
    state = smooth_state()
    reference = model.solve(state.copy(), t_range=T_RAMP, dt=1e-2, solver="etdrk4", tracker=None)
    monkeypatch.setattr(StiffSolver, "nonlinear", lambda self, c, at=0.0: original(self, c))
    errors = [
        float(
            np.abs(
                model.solve(state.copy(), t_range=T_RAMP, dt=dt, solver="etdrk4").data
                - reference.data
            ).max()
        )
        for dt in (1.0, 0.5)
    ]
    assert 0.7 < math.log2(errors[0] / errors[1]) < 1.5, errors


@pytest.mark.parametrize(("key", "end"), [("a", -0.05), ("gamma0", -0.2), ("Gamma1", 0.0)])
def test_the_split_is_the_model_of_the_moment(key, end):
    """L_0 u + N(u, t) is the rate of the model at p(t), to rounding."""
    model, state = ramped(key, end), smooth_state()
    grid = state.grid
    for t in (0.0, 3.0, T_RAMP, 2 * T_RAMP):
        value = SH[key] + (end - SH[key]) * min(t / T_RAMP, 1.0)
        expected = SphereWrinklingPDE(**{**SH, key: value}).evolution_rate(state).data
        split = model.linear_rate(state.data, grid) + model.nonlinear_rate(state.data, grid, t=t)
        split = grid.operators.project(split)
        assert np.abs(split - expected).max() <= 1e-12 * np.abs(expected).max()
        assert np.allclose(model.evolution_rate(state, t).data, expected, rtol=1e-12, atol=0)


def test_a_ramp_of_gamma2_or_with_the_energy_stable_scheme_is_refused():
    with pytest.raises(ValueError, match="γ2"):
        ramped("gamma2", 0.1)
    with pytest.raises(ValueError, match="time-dependent"):
        ramped("a", 0.0).solve(smooth_state(), t_range=1.0, dt=0.5, solver="stabilized")


def test_table1_coefficients_follow_the_controlled_material_key():
    """Σe ramped or stepped on a sphere: the model of each moment or stage has Table I's
    coefficients at that Σe (only a moves with Σe; γ2 = 1/12 stays)."""
    from sandbox.models import TableI
    from sandbox.plan import make_model, make_plan
    from sandbox.protocol import model_section_at

    material = {"eta": 0.329, "nu": 0.5, "c1": 0.0188}
    raw = {
        "geometry": {"kind": "sphere", "radius": 40},
        "grid": {"shape": [192, 96]},
        "model": {"material": material},
        "protocol": {
            "ramp": {"key": "model.material.sigma_e", "from": 0.2, "to": 2.0, "duration": 100}
        },
    }
    scene_ = validate(raw, "sphere.yaml")
    built = make_plan(scene_)
    model = built.model
    assert isinstance(model, RampedPDE) and scene_["time"]["t_end"] == 100
    for t, sigma_e in ((0.0, 0.2), (50.0, 1.1), (100.0, 2.0), (150.0, 2.0)):
        table = TableI(kappa=1 / 40, sigma_e=sigma_e, **material).coefficients()
        now = model.model_at_time(t).coefficients.as_dict()
        assert now == pytest.approx(table, rel=1e-12, abs=1e-15), t
        assert model.deviation(t)[1] == 0.0
    for sigma_e in (0.4, 3.0):
        section = model_section_at(scene_["model"], {"model.material.sigma_e": sigma_e})
        stage = make_model(section, built.geometry).coefficients.as_dict()
        table = TableI(kappa=1 / 40, sigma_e=sigma_e, **material).coefficients()
        assert stage == pytest.approx(table, rel=1e-12, abs=1e-15)


# --- bad protocols -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("protocol", "changes", "needles"),
    [
        (
            continuation([2.0], until="forever"),
            {},
            ["protocol.continuation.until", "'forever'", "'steady'", "'time'"],
        ),
        (
            {"continuation": {"key": KEY, "values": [2.0], "t_mx": 5}},
            {},
            ["protocol.continuation.t_mx", "did you mean 't_max'"],
        ),
        (
            {"continuation": {"key": "geometry.Lx", "values": [5.0], "t_max": 5}},
            {},
            ["protocol.continuation.key", "'geometry.Lx'", "model.material.<name>"],
        ),
        (
            {"continuation": {"key": "model.coefficients.gama0", "values": [-1.0], "t_max": 5}},
            {},
            ["model.coefficients.gama0", "did you mean 'gamma0'"],
        ),
        (
            continuation([2.0], until="steady", rtol=0),
            {},
            ["protocol.continuation.rtol", "must be"],
        ),
        (
            continuation([2.0, "high"]),
            {},
            ["protocol.continuation.values", "'high'", "not a finite number"],
        ),
        (
            continuation({"linspace": [2, 3]}),
            {},
            ["protocol.continuation.values", "{linspace: [a, b, n]}"],
        ),
        (
            {
                "continuation": {
                    "key": "model.coefficients.gamma2",
                    "values": [0.1, -0.1],
                    "t_max": 5,
                }
            },
            {"model": {"coefficients": {"gamma0": -1.0, "a": 2.0}}},
            ["gamma2=-0.1", "model.coefficients.gamma2", "must be > 0"],
        ),
        (
            {"continuation": {"key": "model.material.sigma_e", "values": [0.3], "t_max": 5}},
            {},
            ["model.material.sigma_e", "model.coefficients"],
        ),
        (
            continuation([2.0]),
            {"model": {"coefficients": {"gamma0": -1.0, "a": 2.5}}},
            ["model.coefficients.a", "2.5", "differs from the first value 2.0"],
        ),
        (
            {"ramp": {"key": KEY, "from": 2.0, "to": 2.5, "duration": 0}},
            {},
            ["protocol.ramp.duration", "must be a number > 0"],
        ),
        (
            {"ramp": {"key": KEY, "from": 2.0, "to": 2.5, "duration": 5}},
            {"solver": {"name": "stabilized", "dt": 0.1}},
            ["solver.name", "'stabilized'", "protocol.ramp", "etdrk4"],
        ),
        ({"ramp": {"key": KEY, "from": 2.0, "duration": 5}}, {}, ["protocol.ramp.to", "required"]),
        (
            continuation([2.0], kick={"amplitude": 0}),
            {},
            ["protocol.continuation.kick.amplitude", "0", "(0, 0.1]"],
        ),
        (
            continuation([2.0], kick={"amplitude": 0.5, "seed": 1}),
            {},
            ["protocol.continuation.kick.amplitude", "0.5", "(0, 0.1]"],
        ),
        (
            continuation([2.0], kick={"amplitude": 1e-3, "seed": -1}),
            {},
            ["protocol.continuation.kick.seed", "-1", "integer >= 0"],
        ),
        (
            continuation([2.0], kick={"amplitud": 1e-3}),
            {},
            ["protocol.continuation.kick.amplitud", "did you mean 'amplitude'"],
        ),
        (
            continuation([2.0], kick="loud"),
            {},
            ["protocol.continuation.kick", "'loud'", "0 < A <= 0.1"],
        ),
        (
            {
                "ramp": {"key": KEY, "from": 2.0, "to": 2.5, "duration": 5},
                "continuation": {"key": KEY, "values": [2.0], "t_max": 5},
            },
            {},
            ["protocol", "not both"],
        ),
    ],
)
def test_bad_protocol_keys_exit_2_naming_key_value_and_what_is_valid(
    tmp_path, capsys, monkeypatch, protocol, changes, needles
):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "bad.yaml"
    path.write_text(dump_yaml(scene(protocol, **changes)))
    for command in ("validate", "run"):
        status = main([command, str(path)])
        err = capsys.readouterr().err
        assert status == 2, err
        assert "Traceback" not in err and "bad.yaml" in err
        for needle in needles:
            assert needle in err, (needle, err)
    assert not (tmp_path / "bad.nc").exists()


def test_a_valid_protocol_resolves_its_keys(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    raw = scene(
        {
            "continuation": {
                "values": {KEY: {"linspace": [2.0, 2.4, 3]}, "model.coefficients.c": [1, 2, 3]},
                "t_max": 5,
            }
        }
    )
    resolved = validate(raw, "ok.yaml")
    body = resolved["protocol"]["continuation"]
    assert body["values"] == {KEY: [2.0, 2.2, 2.4], "model.coefficients.c": [1.0, 2.0, 3.0]}
    assert body["until"] == "steady" and body["tol"] == 1e-7
    assert resolved["time"]["t_end"] == 15.0 and resolved["time"]["save_every"] == 1.0
    assert resolved["model"]["coefficients"]["a"] == 2.0
    assert resolved["model"]["coefficients"]["c"] == 1.0
    (tmp_path / "ok.yaml").write_text(dump_yaml(raw))
    assert main(["validate", str(tmp_path / "ok.yaml")]) == 0, capsys.readouterr().err


def test_coordinate_names_are_the_last_part_unless_shared_or_reserved():
    from sandbox.protocol import coordinate_names

    keys = ["model.material.sigma_e", "model.material.nu", "model.coefficients.nu"]
    assert coordinate_names(keys) == {
        "model.material.sigma_e": "sigma_e",
        "model.material.nu": "model_material_nu",
        "model.coefficients.nu": "model_coefficients_nu",
    }
    assert coordinate_names(["model.coefficients.energy"]) == {
        "model.coefficients.energy": "model_coefficients_energy"
    }


# --- kicks (protocol.continuation.kick) -----------------------------------------------------------
def test_without_a_kick_the_continuation_resolves_and_starts_its_stages_as_before():
    from sandbox.protocol import protocol_of

    resolved = validate(scene(continuation([2.0, 2.5])), "plain.yaml")
    assert "kick" not in resolved["protocol"]["continuation"]  # the stored config is unchanged
    protocol = protocol_of(resolved.config)
    assert protocol.kick is None
    data = np.ones((4, 4))
    assert protocol.stage_start(1, data) is data  # the same array: nothing is added


def test_a_kick_is_seeded_noise_per_stage_recorded_in_the_configuration():
    from sandbox.protocol import Kick, describe_protocol, protocol_of

    resolved = validate(scene(continuation([2.0, 2.5, 2.0], kick={"amplitude": 1e-3})), "k.yaml")
    assert resolved["protocol"]["continuation"]["kick"] == {"amplitude": 1e-3, "seed": 0}
    protocol = protocol_of(resolved.config)
    assert protocol.kick == Kick(1e-3, 0)
    assert "kicks 0.001 (seed 0)" in describe_protocol(protocol)
    data = np.zeros((16, 16))
    assert protocol.stage_start(0, data) is data  # stage 0 starts from the initial state
    expected = 1e-3 * np.random.default_rng([0, 1]).standard_normal((16, 16))
    assert np.array_equal(protocol.stage_start(1, data), expected)  # bit for bit
    assert np.array_equal(protocol.stage_start(1, data), protocol.stage_start(1, data))
    assert not np.array_equal(protocol.stage_start(2, data), expected)  # one draw per stage
    assert not np.array_equal(Kick(1e-3, 1).applied(1, data), expected)  # and per seed
    assert np.std(expected) == pytest.approx(1e-3, rel=0.2)


@pytest.mark.slow
def test_a_kicked_continuation_is_reproducible_and_resumes_bit_for_bit(tmp_path, monkeypatch):
    import signal

    from sandbox.signals import RunSignals

    raw = scene(continuation([2.0, 2.5, 2.0], kick={"amplitude": 1e-3, "seed": 3}))
    run(raw, tmp_path / "a.nc")
    run(raw, tmp_path / "b.nc")
    run(scene(continuation([2.0, 2.5, 2.0])), tmp_path / "plain.nc")
    calls = {"n": 0}

    def requested(self) -> bool:  # SIGINT in the second stage
        calls["n"] += 1
        if calls["n"] >= 300:
            self.received = signal.SIGINT
        return self.received is not None

    with monkeypatch.context() as patch:
        patch.setattr(RunSignals, "requested", requested)
        with pytest.raises(Stopped):
            run(raw, tmp_path / "cut.nc")
    run(raw, tmp_path / "cut.nc", resume=True)
    with (
        xr.open_dataset(tmp_path / "a.nc") as a,
        xr.open_dataset(tmp_path / "b.nc") as b,
        xr.open_dataset(tmp_path / "cut.nc") as cut,
        xr.open_dataset(tmp_path / "plain.nc") as plain,
    ):
        assert np.array_equal(a.u_stage.values, b.u_stage.values)
        assert np.array_equal(a.u_stage.values, cut.u_stage.values)
        assert np.array_equal(a.u_stage[0].values, plain.u_stage[0].values)  # no kick at 0
        assert not np.array_equal(a.u_stage[1].values, plain.u_stage[1].values)
        assert "seed: 3" in a.attrs["config"] and "kick" not in plain.attrs["config"]


@pytest.mark.slow
def test_a_kick_lets_the_flat_state_return_where_it_is_unstable(tmp_path):
    # a = 4.5: σ_max = 3 − a = −1.5, the stripe decays over 100 τ to ~1e-66; a = 2.8:
    # σ_max = 0.2, 100 τ grow a state by e^20 only: from 1e-66 it stays flat, from a kick
    # of 1e-3 it saturates
    values, solver = [4.5, 2.8], {"name": "etdrk4", "dt": 0.5}
    plain = run(scene(continuation(values, t_max=100.0), solver=solver), tmp_path / "plain.nc")
    kicked = continuation(values, t_max=100.0, kick={"amplitude": 1e-3})
    kicked = run(scene(kicked, solver=solver), tmp_path / "kicked.nc")
    with xr.open_dataset(plain["path"]) as p, xr.open_dataset(kicked["path"]) as k:
        assert p.amplitude_stage.values[0] < 1e-40 and k.amplitude_stage.values[0] < 1e-40
        assert p.amplitude_stage.values[1] < 1e-30  # a noise-free flat state stays flat
        assert k.amplitude_stage.values[1] > 0.1  # the kicked one grows back a pattern
