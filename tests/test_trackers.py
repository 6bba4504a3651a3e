"""Trackers, statistics and the streaming netCDF writer in short real runs."""

from __future__ import annotations

import datetime
import io
import math
import os
import signal
import subprocess
import sys
import textwrap
import time

import netCDF4
import numpy as np
import pde
import pytest
import xarray as xr

import geometries
import sandbox
import sandbox.solvers  # registers the solvers
from sandbox.models import SphereWrinklingPDE
from sandbox.solvers import NumericalBlowupError
from sandbox.trackers import (
    PATTERNS,
    BlowupGuard,
    FrameStatistics,
    NetCDFWriter,
    PatternTracker,
    ProgressLine,
    StatisticsTracker,
    SteadyStateStop,
    amplitude,
    energy,
    rate_l2,
    read_last_frame,
)
from sandbox.trackers.netcdf import (
    ResultFileError,
)

COEFFICIENTS = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.01, "c": 0.0095}


@pytest.fixture(scope="module")
def grid():
    return geometries.Plane(40.0, 40.0).make_grid((32, 32), "spectral")


@pytest.fixture(scope="module")
def model():
    return SphereWrinklingPDE(**COEFFICIENTS)


def random_state(grid, seed: int = 1, scale: float = 0.1) -> pde.ScalarField:
    return pde.ScalarField.random_normal(grid, 0, scale, rng=np.random.default_rng(seed))


# ----------------------------------------------------------------------------- statistics
def test_statistics_functions(grid, model):
    x, y = grid.coordinate_arrays
    field = pde.ScalarField(grid, 0.5 * np.cos(2 * np.pi * 5 * x / 40) * np.cos(0 * y) + 0.2)
    assert amplitude(model, field) == np.ptp(field.data)
    assert amplitude(model, field) == pytest.approx(1.0, abs=0.01)  # cell centres: ≈ 1
    assert amplitude(None, field) == amplitude(model, field)
    assert energy(model, field) == pytest.approx(model.energy(field))
    rate = model.evolution_rate(field).data
    expected = np.sqrt(np.sum(grid.cell_volumes * rate**2) / grid.volume)
    assert rate_l2(model, field) == pytest.approx(expected, rel=1e-12)
    stats = FrameStatistics.compute(model, field, t=3.0)
    assert stats.t == 3.0 and stats.finite
    assert stats.energy == pytest.approx(energy(model, field))
    assert stats.rate_l2 == pytest.approx(expected, rel=1e-12)
    assert stats.amplitude == pytest.approx(stats.u_max - stats.u_min)
    assert set(stats.as_dict()) >= {"t", "energy", "amplitude", "rate_l2"}
    field.data[0, 0] = np.nan
    bad = FrameStatistics.compute(model, field)
    assert not bad.finite and math.isnan(bad.energy) and math.isnan(bad.rate_l2)
    assert math.isnan(energy(model, field)) and math.isnan(rate_l2(model, field))


# ----------------------------------------------------------------------------- trackers
def test_statistics_tracker_time_series(grid, model):
    tracker = StatisticsTracker(model, interrupts=0.5)
    result = model.solve(
        random_state(grid), t_range=60, dt=0.5, solver="etdrk2", adaptive=True, tracker=[tracker]
    )
    series = tracker.as_arrays()
    np.testing.assert_allclose(series["times"], np.arange(0, 60.5, 0.5))
    assert len(tracker.energy) == len(tracker.amplitude) == len(tracker.rate_l2) == 121
    # a gradient flow: E never increases and dE/dt = −∫(∂t u)² dω = −area · rate_l2²
    assert np.all(np.diff(series["energy"]) <= 1e-12)
    late = series["times"] >= 20
    t, e, r = series["times"][late], series["energy"][late], series["rate_l2"][late]
    dissipated = grid.volume * np.trapezoid(r**2, t)
    assert e[0] - e[-1] == pytest.approx(dissipated, rel=0.02)
    assert tracker.amplitude[-1] == pytest.approx(np.ptp(result.data))
    assert tracker.energy[-1] == pytest.approx(model.energy(result))


def test_progress_tracker_line(grid, model):
    stream = io.StringIO()
    progress = ProgressLine(model, interrupts=10, stream=stream, min_interval=0.0)
    model.solve(random_state(grid), t_range=50, dt=0.5, solver="etdrk2", tracker=[progress])
    lines = stream.getvalue().splitlines()
    assert len(lines) == 7  # t = 0, 10, ..., 50 and the final line
    assert lines[0].startswith("t=0/50 (  0.0%)")
    for line in lines:
        for piece in ("ETA", "E=", "amp=", "rate="):
            assert piece in line
    assert "(100.0%)" in lines[-1] and "Reached final time" in lines[-1]


def test_progress_tracker_is_throttled_and_uses_stderr(grid, model, capsys):
    progress = ProgressLine(model, interrupts=1, min_interval=3600.0)
    model.solve(random_state(grid), t_range=20, dt=0.5, solver="etdrk2", tracker=[progress])
    assert progress.lines_written == 2  # the first update and the final line
    err = capsys.readouterr().err
    assert "t=20/20 (100.0%)" in err


def test_progress_tracker_without_model(grid, model):
    stream = io.StringIO()
    progress = ProgressLine(interrupts=5, stream=stream, min_interval=0.0)
    model.solve(random_state(grid), t_range=10, dt=0.5, solver="etdrk2", tracker=[progress])
    assert "amp=" in stream.getvalue() and "E=" not in stream.getvalue()


def test_steady_state_tracker_stops_the_run(grid):
    decaying = SphereWrinklingPDE(gamma0=-0.08, gamma2=1 / 12, a=1.0)  # u = 0 is stable
    steady = SteadyStateStop(decaying, tol=1e-6, interrupts=1)
    result, info = decaying.solve(
        random_state(grid), t_range=1000, dt=0.5, solver="etdrk2", tracker=[steady], ret_info=True
    )
    assert steady.converged
    assert steady.t_stop is not None and steady.t_stop < 100
    assert steady.rate_at_stop < 1e-6
    assert steady.times[-1] == steady.t_stop and steady.rates[-1] == steady.rate_at_stop
    assert steady.rates[-2] >= 1e-6
    assert info["controller"]["successful"]
    assert info["controller"]["t_final"] == pytest.approx(steady.t_stop)
    assert "steady state" in info["controller"]["stop_reason"]
    assert rate_l2(decaying, result) < 1e-6
    with pytest.raises(ValueError, match="tol"):
        SteadyStateStop(decaying, tol=0)


def test_steady_state_tracker_keeps_going_when_not_steady(grid, model):
    steady = SteadyStateStop(model, tol=1e-12, interrupts=5)
    model.solve(random_state(grid), t_range=20, dt=0.5, solver="etdrk2", tracker=[steady])
    assert not steady.converged and steady.t_stop is None
    assert steady.times == [0.0, 5.0, 10.0, 15.0, 20.0]


@pytest.mark.slow
def test_relative_steady_state_waits_for_a_small_growing_state(grid, model):
    """Near onset a small state grows slowly: an absolute threshold above its rate_l2 stops
    it at once, the relative one (rate_l2 / rms u < rtol) waits for the saturated pattern."""
    start = random_state(grid, scale=1e-4)
    absolute = SteadyStateStop(model, tol=1e-5, interrupts=50)
    early = model.solve(start.copy(), t_range=5000, dt=1.0, solver="etdrk2", tracker=[absolute])
    assert absolute.t_stop <= 50.0 and np.ptp(early.data) < np.ptp(start.data)  # nothing grew
    relative = SteadyStateStop(model, tol=1e-12, rtol=1e-4, interrupts=50)
    final = model.solve(start.copy(), t_range=20000, dt=1.0, solver="etdrk2", tracker=[relative])
    assert relative.converged and 0 < relative.t_stop < 20000
    rates = np.array(relative.relative_rates)
    assert rates[-1] < 1e-4 <= rates[:-1].min()
    assert np.ptp(final.data) > 1000 * np.ptp(start.data)  # grew to the pattern first
    size = math.sqrt(np.sum(final.data**2 * grid.cell_volumes) / np.sum(grid.cell_volumes))
    assert relative.rates[-1] / size == pytest.approx(rates[-1])
    with pytest.raises(ValueError, match="rtol"):
        SteadyStateStop(model, tol=1e-6, rtol=-1.0)


def test_blowup_guard_stops_pde_solver(grid, model):
    """py-pde's explicit Euler at dt = 0.5 is unstable on Δ²: the guard names t."""
    guard = BlowupGuard(max_amplitude=1e6, interrupts=0.5)
    state = random_state(grid)
    with pytest.raises(NumericalBlowupError, match=r"numerical blow-up at t=\d") as error:
        model.solve(state, t_range=100, dt=0.5, solver="euler", backend="numpy", tracker=[guard])
    assert "BlowupGuard" in str(error.value)
    assert 0 < error.value.t < 100
    assert error.value.last_state is not None and np.all(np.isfinite(error.value.last_state))
    assert guard.t_last_finite == pytest.approx(error.value.t - 0.5)


def test_blowup_guard_catches_non_finite_state(grid, model):
    state = random_state(grid)
    state.data[3, 3] = np.inf
    guard = BlowupGuard()
    with pytest.raises(NumericalBlowupError, match=r"t=0 .*no longer finite"):
        model.solve(state, t_range=10, dt=0.5, solver="euler", backend="numpy", tracker=[guard])


def test_blowup_guard_bound_on_growing_solution(grid):
    growing = SphereWrinklingPDE(gamma0=0.0, gamma2=1 / 12, a=-1.0)  # u ∝ e^t for k = 0
    state = pde.ScalarField(grid, 0.1)
    guard = BlowupGuard(max_amplitude=10.0, interrupts=0.5)
    with pytest.raises(NumericalBlowupError, match=r"t=5 .*max \|u\| = 1[0-9.]+ exceeds") as err:
        growing.solve(state, t_range=50, dt=0.25, solver="etdrk2", tracker=[guard])
    assert err.value.t == pytest.approx(5.0)  # 0.1 e^t > 10 first at t = 4.61 → checked at 5


def test_pattern_tracker_records_classes():
    from sandbox import theory

    kc = theory.critical_wavenumber(-0.08)
    Lx, Ly = 4 * 4 * np.pi / kc, 4 * 4 * np.pi / (np.sqrt(3) * kc)
    grid = geometries.Plane(Lx, Ly).make_grid((64, 38), "spectral")
    x, y = grid.coordinate_arrays
    state = pde.ScalarField(grid, theory.hexagon_field(x, y, -0.4, kc))
    model = SphereWrinklingPDE(**COEFFICIENTS)
    left = np.broadcast_to(x < Lx / 2, grid.shape)
    tracker = PatternTracker(interrupts=5, regions={"left": left})
    model.solve(state, t_range=10, dt=0.5, solver="etdrk2", tracker=[tracker])
    assert tracker.times == [0.0, 5.0, 10.0]
    assert tracker.patterns == ["hexagons"] * 3
    assert tracker.regional["left"] == ["hexagons"] * 3
    assert tracker.reports[0].defect_charge == 0
    flat = PatternTracker(interrupts=5)
    model.solve(pde.ScalarField(grid, 0.0), t_range=5, dt=0.5, solver="etdrk2", tracker=[flat])
    assert flat.patterns == ["flat", "flat"]


# ----------------------------------------------------------------------------- netCDF writer
CONFIG = "geometry: {kind: plane, Lx: 40, Ly: 40}\ngrid: {shape: [32, 32], method: spectral}\n"


def test_writer_layout_plane(tmp_path, grid, model):
    path = tmp_path / "out" / "run.nc"
    writer = NetCDFWriter(path, model, CONFIG, interrupts=10)
    stats = StatisticsTracker(model, interrupts=10)
    result = model.solve(
        random_state(grid), t_range=50, dt=0.5, solver="etdrk2", tracker=[stats, writer]
    )
    assert writer.frames_written == 6
    with xr.open_dataset(path) as ds:
        assert dict(ds.sizes) == {"time": 6, "x": 32, "y": 32, "nv": 2}  # nv: cell bounds
        assert ds["u"].dims == ("time", "x", "y")
        np.testing.assert_allclose(ds["time"], [0, 10, 20, 30, 40, 50])
        # CF: dimensionless numbers (units "1"), the scale named in sandbox_units
        assert ds["time"].attrs["units"] == "1" and ds["time"].attrs["sandbox_units"] == "tau_h"
        for axis in ("x", "y"):
            assert ds[axis].attrs["units"] == "1" and ds[axis].attrs["sandbox_units"] == "h"
        np.testing.assert_allclose(ds["x"], grid.axes_coords[0])
        np.testing.assert_array_equal(ds["u"].isel(time=-1), result.data)
        np.testing.assert_allclose(ds["energy"], stats.energy, rtol=1e-12)
        np.testing.assert_allclose(ds["amplitude"], stats.amplitude, rtol=1e-12)
        np.testing.assert_allclose(ds["rate_l2"], stats.rate_l2, rtol=1e-12)
        patterns = [str(p) for p in ds["pattern"].values]
        assert all(p in PATTERNS for p in patterns)
        assert "H" not in ds and "K" not in ds  # the plane has no curvature
        assert ds.attrs["config"] == CONFIG
        assert ds.attrs["sandbox_version"] == sandbox.__version__
        created = datetime.datetime.fromisoformat(ds.attrs["created"])
        assert abs(datetime.datetime.now(datetime.UTC) - created).total_seconds() < 600
        for name in ("amplitude", "u"):
            assert ds[name].attrs["units"] == "1" and ds[name].attrs["sandbox_units"] == "h"
            assert "in units of the film thickness h" in ds[name].attrs["long_name"]


def test_writer_layout_sphere(tmp_path):
    sphere = geometries.Sphere(5.0)
    grid = sphere.make_grid((32, 16), "spectral")
    model = SphereWrinklingPDE(gamma0=-0.08, gamma2=1 / 12, a=0.0151, c=0.0095)
    path = tmp_path / "sphere.nc"
    writer = NetCDFWriter(path, model, "geometry: {kind: sphere, radius: 5}\n", interrupts=1)
    model.solve(
        random_state(grid, scale=0.01), t_range=2, dt=0.5, solver="etdrk2", tracker=[writer]
    )
    with xr.open_dataset(path) as ds:
        assert dict(ds.sizes) == {"time": 3, "theta1": 32, "theta2": 16, "nv": 2}
        assert ds["u"].dims == ("time", "theta1", "theta2")
        assert ds["theta1"].attrs["units"] == "radian"
        assert ds["theta2"].attrs["units"] == "radian"
        assert float(ds["theta2"].min()) > 0 and float(ds["theta2"].max()) < np.pi
        assert ds["K"].dims == ("theta1", "theta2")
        np.testing.assert_allclose(ds["K"], 1 / 25)
        np.testing.assert_allclose(ds["H"], -1 / 5)
        assert list(ds["pattern"].values) == ["flat"] * 3  # noise of amplitude ~0.05


def test_writer_append_and_read_last_frame(tmp_path, grid, model):
    path = tmp_path / "resume.nc"
    first = NetCDFWriter(path, model, CONFIG, interrupts=5)
    model.solve(random_state(grid), t_range=10, dt=0.5, solver="etdrk2", tracker=[first])
    t, u, config = read_last_frame(path)
    assert t == 10.0 and config == CONFIG and u.shape == grid.shape
    resumed_state = pde.ScalarField(grid, u)
    second = NetCDFWriter(path, model, CONFIG, interrupts=5, mode="append")
    resumed = model.solve(resumed_state, t_range=(t, 20), dt=0.5, solver="etdrk2", tracker=[second])
    assert second.frames_written == 2  # t = 10 is in the file already
    straight = model.solve(random_state(grid), t_range=20, dt=0.5, solver="etdrk2", tracker=None)
    np.testing.assert_allclose(resumed.data, straight.data, rtol=1e-10, atol=1e-12)
    with xr.open_dataset(path) as ds:
        np.testing.assert_allclose(ds["time"], [0, 5, 10, 15, 20])
        np.testing.assert_array_equal(ds["u"].isel(time=-1), resumed.data)
        assert "appended" in ds.attrs["history"]
        assert ds.attrs["config"] == CONFIG
    t_last, u_last, _ = read_last_frame(path)
    assert t_last == 20.0
    np.testing.assert_array_equal(u_last, resumed.data)


def test_writer_append_rejects_other_grid(tmp_path, grid, model):
    path = tmp_path / "other.nc"
    model.solve(
        random_state(grid),
        t_range=1,
        dt=0.5,
        solver="etdrk2",
        tracker=[NetCDFWriter(path, model, interrupts=1)],
    )
    small = geometries.Plane(40.0, 40.0).make_grid((16, 16), "spectral")
    writer = NetCDFWriter(path, model, interrupts=1, mode="append")
    with pytest.raises(ValueError, match="cannot append"):
        model.solve(random_state(small), t_range=1, dt=0.5, solver="etdrk2", tracker=[writer])
    with pytest.raises(ValueError, match="mode"):
        NetCDFWriter(path, model, mode="a")


def test_read_last_frame_errors(tmp_path):
    with pytest.raises(ResultFileError, match="no such result file"):
        read_last_frame(tmp_path / "missing.nc")


CHILD = """
import sys
import numpy as np
import pde
import geometries
import sandbox.solvers
from sandbox.models import SphereWrinklingPDE
from sandbox.trackers import NetCDFWriter

grid = geometries.Plane(40.0, 40.0).make_grid((32, 32), "spectral")
model = SphereWrinklingPDE(**{coefficients!r})
state = pde.ScalarField.random_normal(grid, 0, 0.1, rng=np.random.default_rng(1))
writer = NetCDFWriter(sys.argv[1], model, "killed: true\\n", interrupts=0.5)
model.solve(state, t_range=1e7, dt=0.5, solver="etdrk2", tracker=[writer])
"""


def _frames_on_disk(path) -> int:
    try:
        with netCDF4.Dataset(path, "r") as ds:
            return len(ds.dimensions["time"])
    except (OSError, KeyError, RuntimeError):
        return 0


def test_sigkill_leaves_readable_file(tmp_path, model):
    script = tmp_path / "child.py"
    script.write_text(textwrap.dedent(CHILD.format(coefficients=COEFFICIENTS)))
    path = tmp_path / "killed.nc"
    child = subprocess.Popen([sys.executable, str(script), str(path)], cwd=tmp_path)
    try:
        deadline = time.monotonic() + 60
        while _frames_on_disk(path) < 2:
            assert child.poll() is None, "the writing process ended early"
            assert time.monotonic() < deadline, "no frames written within 60 s"
            time.sleep(0.02)
        time.sleep(0.05)  # kill it while it writes on
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
    assert child.returncode == -signal.SIGKILL
    grid = geometries.Plane(40.0, 40.0).make_grid((32, 32), "spectral")
    with xr.open_dataset(path) as ds:
        n = ds.sizes["time"]
        assert n >= 2
        np.testing.assert_allclose(ds["time"], 0.5 * np.arange(n))
        assert ds.attrs["config"] == "killed: true\n"
        for k in range(n):  # every frame is complete and consistent
            u = ds["u"].isel(time=k).values
            assert np.all(np.isfinite(u))
            assert float(ds["amplitude"][k]) == pytest.approx(np.ptp(u), rel=1e-12)
            field = pde.ScalarField(grid, u)
            assert float(ds["energy"][k]) == pytest.approx(model.energy(field), rel=1e-10)
            assert str(ds["pattern"].values[k]) in PATTERNS
    t, u, config = read_last_frame(path)
    assert t == 0.5 * (n - 1) and config == "killed: true\n"
