"""Runs you can believe: every accepted step checked before it is used or saved, a
time-step error on every result (sandbox.solvers.accuracy), and an adaptive step that
keeps the slow dynamics of a saddle (sandbox.solvers.sequence.NONLINEAR_STEP)."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pde
import pytest
import xarray as xr
from conftest import run_cli
from test_solvers import SH  # the SH coefficients with every nonlinear term

import geometries
import sandbox.solvers  # also registers the solvers with py-pde
from geometries.fields import SurfaceScalarField
from sandbox.config import SceneError, load_scene
from sandbox.models import SphereWrinklingPDE
from sandbox.patterns import classify
from sandbox.plan import make_plan
from sandbox.solvers import NumericalBlowupError, registered
from sandbox.solvers.accuracy import SHADOW_STEPS, WINDOW_STRIDE, TimeErrorEstimate
from sandbox.solvers.sequence import StepLadder

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
QUICKSTART = str(EXPERIMENTS / "quickstart.yaml")


def sets(**values) -> list[str]:
    return [arg for key, value in values.items() for arg in ("--set", f"{key}={value}")]


# --- every step checked ---------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("t_end", [2000, 2500])
def test_a_blown_up_step_is_never_saved_classified_or_called_within_bounds(tmp_path, t_end):
    """etdrk4 at dt = 500 without the shift: step 4 (1500 → 2000) reaches max|u| = 2.6e15.
    Before, t_end = 2000 exited 0 with that state as its last, classified frame, and
    t_end = 2500 called it 'the last state within bounds'."""
    out = tmp_path / "blowup.nc"
    overrides = sets(
        **{
            "time.t_end": t_end,
            "solver.name": "etdrk4",
            "solver.dt": 500.0,
            "solver.adaptive": "false",
            "solver.stabilization": "off",
            "trackers.progress": "false",
        }
    )
    result = run_cli("run", QUICKSTART, "-o", str(out), *overrides, cwd=tmp_path)
    assert result.returncode == 3, result.stderr
    message = result.stderr
    assert "numerical blow-up in step 4 from t=1500" in message
    assert "dt=500" in message and "max |u| = 2.62e+15" in message
    assert "The last state within bounds is that of step 3 at t=1500" in message
    with xr.open_dataset(out) as ds:
        largest = np.abs(ds["u"]).max(("theta1", "theta2")).values
        assert np.all(np.isfinite(largest)) and np.all(largest <= 1e6)
        assert float(ds["time"][-1]) < 2000  # the state of t = 2000 is nowhere
        assert 1500.0 in ds["time"].values  # the last state within bounds is saved


def _recording(max_amplitude: float):
    """A tracker that records max|u| of every state a solver hands out."""
    seen: list[float] = []

    def record(state, t):
        seen.append(float(np.max(np.abs(state.data))))

    return pde.trackers.CallbackTracker(record, interrupts=0.05), seen


@pytest.mark.parametrize(
    ("solver", "options"),
    [
        ("etd1", {}),
        ("etdrk2", {}),
        ("etdrk2", {"adaptive": True, "dt_min": 1e-4}),
        ("etdrk4", {}),
        ("sbdf2", {}),
        ("stabilized", {}),
    ],
)
def test_every_solver_hands_out_only_states_within_bounds(solver, options):
    """c < 0: u³ drives a blow-up in finite time; no state above max_amplitude reaches a
    tracker, and the state kept is finite and within bounds."""
    grid = geometries.Plane(20.0, 20.0).make_grid((16, 16))
    model = SphereWrinklingPDE(-0.5, 1 / 12, -1.0, c=-1.0)
    state = pde.ScalarField.random_normal(grid, std=1.0, rng=np.random.default_rng(3))
    tracker, seen = _recording(100.0)
    with pytest.raises(NumericalBlowupError) as info:
        model.solve(
            state,
            t_range=100.0,
            dt=0.1,
            solver=solver,
            tracker=tracker,
            max_amplitude=100.0,
            stabilization="off" if solver != "stabilized" else "auto",
            **options,
        )
    error = info.value
    assert seen and max(seen) <= 100.0
    assert np.all(np.isfinite(error.last_state)) and np.max(np.abs(error.last_state)) <= 100.0
    assert error.step > 0 and error.last_step == error.step - 1
    for needle in ("t=", "dt=", "Remedy"):
        assert needle in str(error)


# --- the time error -------------------------------------------------------------------------
@pytest.mark.slow
def test_a_step_too_large_for_the_dynamics_is_flagged(tmp_path):
    """Stable at any dt is not accurate at any dt: etd1 at dt = 200 and the stabilised
    scheme at dt = 1000 exit 0, but their time error is estimated above tol and named
    with dt and a remedy; with action: error the run exits 3 and keeps its file."""
    for name, dt in (("etd1", 200.0), ("stabilized", 1000.0)):
        out = tmp_path / f"{name}.nc"
        overrides = sets(
            **{"solver.name": name, "solver.dt": dt, "solver.adaptive": "false"},
            **{"trackers.progress": "false", "trackers.steady_state": "null"},
            **{"solver.accuracy.tol": 1e-3},  # the default (the quickstart's own is 5 %)
        )
        result = run_cli("run", QUICKSTART, "-o", str(out), *overrides, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        warning = [line for line in result.stderr.splitlines() if "time error" in line]
        assert len(warning) == 1, result.stderr
        assert "exceeds solver.accuracy.tol=0.001" in warning[0]
        assert f"dt={dt:.3g}" in warning[0] and "reduce solver.dt" in warning[0]
        assert "time error ≈" in result.stdout
        with xr.open_dataset(out) as ds:
            assert ds.attrs["time_error_estimate"] > 1e-2
            assert ds["time_error"].dims == ("time",)
            frames = len(ds["time"])
        strict = run_cli(
            "run",
            QUICKSTART,
            "-o",
            str(out),
            "--overwrite",
            *overrides,
            *sets(**{"solver.accuracy.action": "error"}),
            cwd=tmp_path,
        )
        assert strict.returncode == 3
        assert "time error ≈" in strict.stderr and "Traceback" not in strict.stderr
        with xr.open_dataset(out) as ds:
            assert len(ds["time"]) == frames  # the file is complete


@pytest.mark.slow
def test_a_converged_run_reports_a_small_time_error_and_no_warning(tmp_path):
    out = tmp_path / "converged.nc"
    overrides = sets(
        **{"solver.name": "etdrk4", "solver.dt": 1.0, "solver.adaptive": "false"},
        **{"time.t_end": 1000, "trackers.progress": "false"},
    )
    result = run_cli("run", QUICKSTART, "-o", str(out), *overrides, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "time error" not in result.stderr
    with xr.open_dataset(out) as ds:
        assert 0 < ds.attrs["time_error_estimate"] <= 1e-4
        assert np.all(ds["time_error"].values[1:] <= 1e-4)


def _rms(grid, data: np.ndarray) -> float:
    volumes = grid.cell_volumes
    return math.sqrt(float(np.sum(volumes * data * data)) / float(volumes.sum()))


def _scene(kind: str):
    """(model, initial state) of the three reference scenes: smoothed random data on a
    plane and a sphere (the pattern grows out of it), a formed pattern on a torus."""
    model = SphereWrinklingPDE(**SH)
    geometry, shape = {
        "plane": (geometries.Plane(40.0, 40.0), (32, 32)),
        "sphere": (geometries.Sphere(10.0), (64, 32)),
        "torus": (geometries.Torus(20.0, 8.0), (96, 32)),
    }[kind]
    grid = geometry.make_grid(shape)
    noise = SurfaceScalarField.random_normal(grid, std=0.3, rng=np.random.default_rng(0))
    state = noise.smooth(2.0)
    if kind == "torus":  # from random data the torus amplifies errors: see accuracy.py
        state = model.solve(state, t_range=300.0, dt=0.25, solver="etdrk4", tracker=None)
    return model, state


@functools.cache
def _reference(kind: str, t_end: float) -> np.ndarray:
    model, state = _scene(kind)
    return model.solve(state, t_range=t_end, dt=0.125, solver="etdrk4", tracker=None).data


def _true_and_estimated(kind: str, solver: str, dt: float, t_end: float) -> tuple[float, float]:
    model, state = _scene(kind)
    result, info = model.solve(
        state, t_range=t_end, dt=dt, solver=solver, tracker=None, ret_info=True
    )
    reference = _reference(kind, t_end)
    true = _rms(state.grid, result.data - reference) / _rms(state.grid, reference)
    return true, info["solver"]["time_error_estimate"]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("kind", "solver", "dt", "t_end"),
    [
        ("plane", "etdrk2", 2.0, 400.0),
        ("plane", "etd1", 1.0, 400.0),
        ("sphere", "etdrk2", 2.0, 400.0),
        ("sphere", "etd1", 1.0, 400.0),
        ("torus", "etd1", 1.0, 200.0),
        ("torus", "etd1", 0.5, 200.0),
        ("torus", "etdrk2", 2.0, 200.0),
    ],
)
def test_the_estimate_is_within_a_factor_3_of_the_true_error(kind, solver, dt, t_end):
    """Measured: 1.09, 2.86, 1.84, 2.05, 1.10, 1.08, 0.66 × the true error."""
    true, estimate = _true_and_estimated(kind, solver, dt, t_end)
    assert true > 1e-3  # an error the comparison resolves
    assert true / 3 <= estimate <= 3 * true, (true, estimate)


@pytest.mark.slow
def test_where_the_flow_forgets_errors_the_estimate_stays_above_them():
    """The plane's pattern saturates early; the sum of the windows' errors does not let
    them decay, and at etd1 dt = 0.5 it is 5.5× the true error (accuracy.py): an upper
    bound, not a factor 3."""
    true, estimate = _true_and_estimated("plane", "etd1", 0.5, 400.0)
    assert true > 1e-3
    assert 3 * true < estimate < 10 * true, (true, estimate)


@pytest.mark.parametrize("solver", ["etd1", "etdrk2", "etdrk4", "sbdf2", "stabilized"])
def test_the_estimate_never_changes_what_is_computed(solver):
    """The shadow steps run on a copy: the run is bitwise the same without them, and
    they cost at most m / stride of the steps."""
    model, state = _scene("plane")
    kwargs = {"t_range": 200.0, "dt": 0.5, "solver": solver, "tracker": None}
    without = model.solve(state.copy(), time_error=False, **kwargs)
    counted = registered()[solver]
    calls = {"n": 0}
    original = counted.step

    def step(self, *args):
        calls["n"] += 1
        return original(self, *args)

    counted.step = step
    try:
        estimate = TimeErrorEstimate()
        with_estimate = model.solve(state.copy(), time_error=estimate, **kwargs)
    finally:
        counted.step = original
    assert np.array_equal(without.data, with_estimate.data)
    main_steps = 400
    assert len(estimate.windows) == math.ceil(main_steps / WINDOW_STRIDE)
    assert calls["n"] - main_steps <= SHADOW_STEPS * len(estimate.windows)
    assert estimate.current > 0


def test_an_exact_run_has_no_time_error():
    """N = 0: the exponential schemes are exact at any dt, so every window agrees."""
    grid = geometries.Sphere(10.0).make_grid((64, 32))
    model = SphereWrinklingPDE(-0.08, 1 / 12, 0.0151)
    state = pde.ScalarField.random_normal(grid, std=0.1, rng=np.random.default_rng(1))
    _, info = model.solve(
        state, t_range=100.0, dt=1.0, solver="etdrk4", tracker=None, ret_info=True
    )
    assert info["solver"]["time_error_estimate"] <= 1e-12


def test_solver_accuracy_is_validated_with_key_value_and_choices(tmp_path):
    for override, needle in (
        ("solver.accuracy.action=loud", "solver.accuracy.action: 'loud' is not valid"),
        ("solver.accuracy.tol=-1", "solver.accuracy.tol"),
        ("solver.accuracy.tolerance=1", "solver.accuracy.tolerance"),
        ("solver.accuracy=warn", "solver.accuracy: 'warn' must be a mapping"),
    ):
        with pytest.raises(SceneError) as info:
            load_scene(QUICKSTART, [override])
        assert needle in str(info.value)
    scene = load_scene(QUICKSTART, ["solver.accuracy.action=off"])
    assert scene["solver"]["accuracy"] == {"tol": 0.05, "action": "off"}  # the file's tol
    scene = load_scene(QUICKSTART, ["solver.accuracy=null"])
    assert scene["solver"]["accuracy"] == {"tol": 1e-3, "action": "warn"}  # the defaults


# --- an adaptive step that keeps the dynamics -------------------------------------------------
def test_the_step_ladder_is_capped_at_a_rung_below_the_limit():
    ladder = StepLadder(1.0, 1e-3, math.inf, error_order=1)
    ladder.propose(1.0, 0.0)
    assert ladder.next == 2.0
    assert ladder.cap(1.5) == pytest.approx(2 ** (2 / 4))  # the highest rung ≤ 1.5
    assert ladder.cap(math.inf) == pytest.approx(2 ** (2 / 4))
    assert ladder.cap(1e-9) == 1e-3  # never below dt_min


@pytest.mark.slow
def test_adaptive_steps_at_a_loose_tolerance_keep_a_saddle_unstable(tmp_path):
    """R = 80 h, Σe = 0.5 ρκ² (Table I material), a stripes start on the phase study's
    384 × 192 grid: it turns into hexagons by t = 10⁴ with rtol = 1e-4, 1e-5 and fixed
    dt = 2.5. At rtol = 1e-3 the controller grew dt to 2900 (dt·σ ≈ 70) and the
    labyrinth stayed; bounded by dt·σ ≤ NONLINEAR_STEP, it becomes hexagons too."""
    scene = tmp_path / "saddle.yaml"
    scene.write_text(
        "geometry: {kind: sphere, radius: 80}\n"
        "grid: {shape: [384, 192], method: spectral}\n"
        "model: {equation: eq43, material: {eta: 0.329, nu: 0.5, c1: 0.0188, "
        "sigma_e: 0.221042}}\n"
        "initial: {kind: stripes, amplitude: 1.0, seed: 0, noise: 0.01}\n"
        "solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}\n"
        "time: {t_end: 10000}\n"
    )
    built = make_plan(load_scene(str(scene)))
    classes = {}
    for bound in (math.inf, sandbox.solvers.sequence.NONLINEAR_STEP):
        final, info = built.model.solve(
            built.state.copy(),
            t_range=10000.0,
            dt=1.0,
            solver="etdrk2",
            adaptive=True,
            rtol=1e-3,
            nonlinear_step=bound,
            time_error=False,
            tracker=None,
            ret_info=True,
        )
        classes[bound] = (classify(final).pattern, info["solver"]["steps"])
    unbounded, bounded = classes[math.inf], classes[sandbox.solvers.sequence.NONLINEAR_STEP]
    assert unbounded[0] == "labyrinths"  # the failure the bound removes
    assert bounded[0] == "hexagons"
    assert bounded[1] < 650  # rtol = 1e-4 takes 574 steps and 50 rejected
