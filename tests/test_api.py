"""The Python API: ``sandbox.run``, ``sandbox.open``, ``sandbox.to_xarray``, py-pde's
``tolerance=``, a clear error for a grid that is not a surface grid, and ``grid.plot`` /
``field.slice`` on surface grids."""

from __future__ import annotations

import copy
import subprocess
import sys
import tempfile

import numpy as np
import pde
import pytest
import xarray as xr

import geometries
import sandbox
from geometries.fields import SurfaceScalarField
from sandbox.config import SceneError, validate
from sandbox.models import SphereWrinklingPDE
from sandbox.solvers import ETDRK2Solver, NumericalBlowupError
from sandbox.yamlio import dump_yaml

PLANE = {
    "geometry": {"kind": "plane", "Lx": 40.0, "Ly": 40.0},
    "grid": {"shape": [32, 32], "method": "spectral"},
    "model": {
        "equation": "eq43",
        "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095, "b": 0.01},
    },
    "initial": {"kind": "random", "amplitude": 0.1, "seed": 3},
    "solver": {"name": "etd1", "dt": 1.0},
    "time": {"t_end": 40, "save_every": 10},
    "trackers": {"progress": False},
    "output": {"path": "out/plane.nc"},
}
TIMES = [0.0, 10.0, 20.0, 30.0, 40.0]

# attributes that differ between two runs of the same scene
VOLATILE = {"created", "history"}


def plane(**changes):
    """PLANE with ``section__key=value`` set (``section=value``: the whole section)."""
    scene = copy.deepcopy(PLANE)
    for key, value in changes.items():
        section, _, name = key.partition("__")
        if name:
            scene[section][name] = value
        else:
            scene[section] = value
    return scene


@pytest.fixture
def private_tmp(tmp_path, monkeypatch):
    """Temporary files of the run go under tmp_path/tmp (to see that none are left)."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


# --- sandbox.run ---------------------------------------------------------------------------
def test_run_in_memory_calls_back_at_every_saved_time_and_leaves_no_file(private_tmp):
    seen = []
    ds = sandbox.run(PLANE, callback=lambda state, t: seen.append((t, state)), progress=False)
    assert isinstance(ds, xr.Dataset)
    np.testing.assert_allclose(ds["time"], TIMES)
    assert [t for t, _ in seen] == pytest.approx(TIMES)
    for (_, state), u in zip(seen, ds["u"].values, strict=True):  # copies, not live views
        np.testing.assert_array_equal(state.data, u)
    assert list(private_tmp.iterdir()) == []  # the temporary result file is gone
    assert float(ds["u"].isel(time=-1).std()) > 0  # and the data were read before
    assert set(ds["pattern"].values) <= {"flat", "hexagons", "labyrinths", "mixed", "none"}


def test_run_gives_the_same_dataset_as_the_command_line(tmp_path, monkeypatch):
    from sandbox.cli import main

    scene = tmp_path / "plane.yaml"
    scene.write_text(dump_yaml(PLANE))
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(scene), "-o", "cli.nc"]) == 0
    ours = sandbox.run(scene, progress=False)  # a path; in memory
    with sandbox.open(tmp_path / "cli.nc") as cli:
        assert set(ours.variables) == set(cli.variables)
        for name in cli.variables:
            xr.testing.assert_identical(ours[name], cli[name])
        assert {k: v for k, v in ours.attrs.items() if k not in VOLATILE} == {
            k: v for k, v in cli.attrs.items() if k not in VOLATILE
        }


def test_run_takes_a_scene_a_mapping_or_a_path_and_overrides(tmp_path):
    checked = validate(PLANE, "plane")
    path = tmp_path / "plane.yaml"
    path.write_text(dump_yaml(PLANE))
    for scene in (checked, PLANE, path, str(path)):
        ds = sandbox.run(scene, progress=False, overrides=["time.t_end=20"])
        np.testing.assert_allclose(ds["time"], TIMES[:3])
    with pytest.raises(TypeError, match="not a scene"):
        sandbox.run(42)


def test_run_reports_every_problem_of_the_scene_before_any_work(private_tmp):
    bad = plane(solver__dt=-1.0, initial__amplitude="big")
    bad["grid"]["shap"] = [32, 32]
    with pytest.raises(SceneError) as error:
        sandbox.run(bad)
    text = str(error.value)
    assert len(error.value.problems) >= 3
    for needle in ("solver.dt", "initial.amplitude", "grid.shap"):
        assert needle in text
    assert list(private_tmp.iterdir()) == []


def test_run_with_an_output_behaves_as_the_command_line(tmp_path):
    path = tmp_path / "out" / "run.nc"
    ds = sandbox.run(PLANE, output=path, progress=False)
    assert path.is_file()
    np.testing.assert_allclose(ds["time"], TIMES)
    ds.close()
    with pytest.raises(SceneError, match="exists; use --resume"):
        sandbox.run(PLANE, output=path, progress=False)
    longer = sandbox.run(PLANE, output=path, overrides=["time.t_end=60"], resume=True)
    np.testing.assert_allclose(longer["time"], [*TIMES, 50.0, 60.0])
    longer.close()
    again = sandbox.run(PLANE, output=path, overwrite=True, progress=False)
    np.testing.assert_allclose(again["time"], TIMES)
    again.close()
    with pytest.raises(SceneError, match="need an output file"):
        sandbox.run(PLANE, resume=True)


def test_run_with_output_true_writes_the_scenes_output_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with sandbox.run(PLANE, output=True, progress=False) as ds:
        assert ds.sizes["time"] == len(TIMES)
    assert (tmp_path / "out" / "plane.nc").is_file()


def test_further_trackers_run_beside_the_scenes_and_to_xarray_reads_a_storage(private_tmp):
    storage = pde.MemoryStorage()
    ds = sandbox.run(PLANE, trackers=[storage.tracker(10)], progress=False)
    assert len(storage) == len(TIMES)
    stored = sandbox.to_xarray(storage)
    assert stored["u"].dims == ("time", "x", "y")
    np.testing.assert_allclose(stored["time"], ds["time"])
    np.testing.assert_allclose(stored["u"].values, ds["u"].values, rtol=0, atol=0)
    assert stored["x"].attrs == {k: ds["x"].attrs[k] for k in stored["x"].attrs}
    assert stored["x"].attrs["axis"] == "X" and stored["time"].attrs["axis"] == "T"


def test_to_xarray_on_a_sphere_has_latitude_and_longitude():
    grid = geometries.Sphere(5.0).make_grid((16, 8))
    storage = pde.MemoryStorage()
    storage.start_writing(SurfaceScalarField(grid))
    for t in (0.0, 1.0):
        storage.append(SurfaceScalarField(grid, np.full(grid.shape, t)), t)
    ds = sandbox.to_xarray(storage)
    assert ds["u"].dims == ("time", "theta1", "theta2")
    assert float(ds["latitude"][0]) > 75 and float(ds["latitude"][-1]) < -75  # north first
    assert 0 < float(ds["longitude"].min()) < float(ds["longitude"].max()) < 360
    with pytest.raises(ValueError, match="holds no field"):
        sandbox.to_xarray(pde.MemoryStorage())


def test_a_callback_that_raises_stop_iteration_ends_the_run(private_tmp):
    def stop_after_two(state, t):
        if t >= 10:
            raise StopIteration

    ds = sandbox.run(PLANE, callback=stop_after_two, progress=False)
    assert float(ds["time"][-1]) < TIMES[-1]


def test_a_callback_of_the_state_alone_is_called_too(private_tmp):
    seen = []
    sandbox.run(PLANE, callback=lambda state: seen.append(state.integral), progress=False)
    assert len(seen) == len(TIMES)


def test_a_blowup_carries_the_frames_saved_before(private_tmp):
    scene = plane(
        model__coefficients={"gamma0": -0.08, "a": -1.0, "c": -1.0},
        time={"t_end": 500, "save_every": 0.5},
        initial={"kind": "random", "amplitude": 1.0, "seed": 1},
    )
    with pytest.raises(NumericalBlowupError) as error:
        sandbox.run(scene, progress=False)
    frames = error.value.dataset
    assert frames.sizes["time"] >= 2 and np.all(np.isfinite(frames["u"].values))
    assert list(private_tmp.iterdir()) == []


# --- names ------------------------------------------------------------------------------------
def test_the_api_names_and_the_plan_runner_stay_apart():
    from sandbox import api, experiment

    assert sandbox.run is api.run and sandbox.open is api.open
    assert sandbox.to_xarray is api.to_xarray
    assert experiment.run is not api.run  # the plan runner under sandbox run
    assert "run" in sandbox.__all__ and "to_xarray" in sandbox.__all__
    assert "open" not in sandbox.__all__  # a star import does not shadow the builtin


def test_import_sandbox_stays_light():
    code = "import sys, sandbox; print(' '.join(sorted(sys.modules)))"
    modules = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    for heavy in ("sandbox.api", "sandbox.experiment", "xarray", "netCDF4"):
        assert heavy not in modules


# --- py-pde users' ways -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def plane_state():
    grid = geometries.Plane(32.0, 32.0).make_grid((32, 32))
    data = 0.01 * np.random.default_rng(2).standard_normal(grid.shape)
    return SurfaceScalarField(grid, data)


MODEL = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "c": 0.0095}


def test_pypde_tolerance_is_the_adaptive_tolerance(plane_state):
    model = SphereWrinklingPDE(**MODEL)
    assert ETDRK2Solver(model, adaptive=True, tolerance=1e-3).rtol == 1e-3
    assert ETDRK2Solver(model, adaptive=True, rtol=1e-3, tolerance=1e-3).rtol == 1e-3
    assert ETDRK2Solver(model, adaptive=True).rtol == 1e-4
    with pytest.raises(ValueError, match="same option"):
        ETDRK2Solver(model, adaptive=True, rtol=1e-4, tolerance=1e-3)
    loose = model.solve(
        plane_state,
        t_range=20,
        dt=1.0,
        solver="etdrk2",
        adaptive=True,
        tolerance=1e-2,
        tracker=None,
        ret_info=True,
    )[1]["solver"]
    tight = model.solve(
        plane_state,
        t_range=20,
        dt=1.0,
        solver="etdrk2",
        adaptive=True,
        tolerance=1e-6,
        tracker=None,
        ret_info=True,
    )[1]["solver"]
    assert tight["steps"] > loose["steps"]


def test_a_cartesian_grid_is_refused_with_the_plane_grid_to_use():
    grid = pde.CartesianGrid([[0, 32], [0, 16]], [32, 16], periodic=True)
    state = pde.ScalarField.random_normal(grid, 0.01)
    model = SphereWrinklingPDE(**MODEL)
    for call in (
        lambda: model.solve(state, t_range=1, dt=0.1, solver="etdrk4", tracker=None),
        lambda: model.evolution_rate(state),
        lambda: pde.Controller(ETDRK2Solver(model), t_range=1, tracker=None).run(state, dt=0.1),
    ):
        with pytest.raises(
            TypeError, match=r"geometries\.Plane\(32, 16\)\.make_grid\(\(32, 16\)\)"
        ):
            call()
    plane_grid = geometries.Plane(32, 16).make_grid((32, 16))
    np.testing.assert_allclose(plane_grid.axes_coords[0], grid.axes_coords[0])  # as it says


# --- grid.plot and field.slice ---------------------------------------------------------------
@pytest.mark.parametrize(
    ("geometry", "shape"),
    [
        (geometries.Sphere(5.0), (16, 8)),
        (geometries.Torus(3.0, 1.0), (16, 8)),
        (geometries.Plane(10.0, 20.0), (8, 16)),
    ],
)
def test_surface_grids_plot_and_slice(geometry, shape):
    import matplotlib.pyplot as plt

    grid = geometry.make_grid(shape)
    grid.plot(action="close")
    _, ax = plt.subplots()
    grid.plot(ax=ax, action="none")
    assert len(ax.lines) == shape[0] + shape[1] + 2  # every cell face
    plt.close("all")
    t1, t2 = grid.coordinate_arrays
    field = SurfaceScalarField(grid, np.cos(t2) + 0.1 * np.sin(t1))
    ax1, ax2 = grid.axes
    along2 = field.slice({ax1: grid.axes_coords[0][3]})  # a coordinate line along θ2
    assert along2.grid.axes == [ax2] and along2.grid.shape == (shape[1],)
    np.testing.assert_allclose(along2.grid.axes_coords[0], grid.axes_coords[1])
    np.testing.assert_array_equal(along2.data, field.data[3, :])
    along1 = field.slice({ax2: grid.axes_coords[1][5]})
    np.testing.assert_array_equal(along1.data, field.data[:, 5])
    assert along1.grid.periodic == [True]
    along1.plot(action="close")


def test_slicing_across_gauss_legendre_rings_says_what_to_use():
    grid = geometries.Sphere(5.0).make_grid((16, 8), nodes="gauss_legendre")
    field = SurfaceScalarField(grid, np.ones(grid.shape))
    with pytest.raises(NotImplementedError, match="get_line_data"):
        field.slice({"theta1": 0.5})
    assert field.slice({"theta2": "mid"}).grid.shape == (16,)  # θ1 is uniform
