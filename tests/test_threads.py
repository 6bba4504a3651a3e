"""Threads (geometries.operators.threads, solver.threads, sandbox run --threads): the one
setting reaches ducc0, scipy's FFTs, numba and the BLAS; results do not depend on it; a
sweep's runs use one thread each."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import ducc0
import numba
import numpy as np
import pde
import pytest
import scipy.fft
import threadpoolctl
import xarray as xr

import geometries
from geometries.operators import threads
from sandbox import sweep
from sandbox.config import SceneError, validate
from sandbox.experiment import run_scene
from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE
from sandbox.solvers import registered

TWO = 2
"""The thread count the tests compare with one (numba caps it at NUMBA_NUM_THREADS)."""


def _scene(tmp_path, **changes) -> dict:
    scene = {
        "geometry": {"kind": "sphere", "radius": 20.0},
        # coarse on purpose (fast): what is compared is the same computation at two counts
        "grid": {"shape": [64, 32], "method": "spectral", "resolution_check": False},
        "model": {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.6}},
        "initial": {"kind": "random", "amplitude": 0.5, "seed": 3},
        "solver": {"name": "etdrk2", "dt": 1.0},
        "time": {"t_end": 20.0, "save_every": 10.0},
        "trackers": {"progress": False},
        "output": {"path": str(tmp_path / "x.nc")},
    }
    for key, value in changes.items():
        section, name = key.split("__")
        scene[section] = {**scene[section], name: value}
    return scene


# --- the setting -----------------------------------------------------------------------------
def test_available_cores_follow_the_affinity(monkeypatch):
    if hasattr(os, "process_cpu_count"):  # Python >= 3.13: it respects the affinity itself
        monkeypatch.setattr(os, "process_cpu_count", lambda: 3)
        assert threads.available() == 3
        monkeypatch.delattr(os, "process_cpu_count")
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 5}, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 64)
    assert threads.available() == 2
    monkeypatch.delattr(os, "sched_getaffinity")
    assert threads.available() == 64
    assert threads.resolve("auto") == 64 and threads.resolve(5) == 5


@pytest.mark.parametrize("value", [0, -1, 1.5, True, "two", None])
def test_bad_settings_are_refused(value, tmp_path):
    with pytest.raises(ValueError, match="positive integer or 'auto'"):
        threads.resolve(value)
    with pytest.raises(SceneError) as info:
        validate(_scene(tmp_path, solver__threads=value))
    assert any(p.startswith("solver.threads: ") for p in info.value.problems)


def test_scene_default_is_every_core(tmp_path):
    assert validate(_scene(tmp_path))["solver"]["threads"] == "auto"
    assert validate(_scene(tmp_path, solver__threads=3))["solver"]["threads"] == 3


def test_the_setting_reaches_ducc0_the_ffts_numba_and_blas(monkeypatch):
    """Query each library inside and after the block: ducc0 and scipy.fft through the
    nthreads/workers passed, numba through get_num_threads, BLAS through threadpoolctl."""
    passed: list[tuple[str, int]] = []

    def recording(module, name, keyword):
        original = getattr(module, name)

        def call(*args, **kwargs):
            passed.append((name, kwargs[keyword]))
            return original(*args, **kwargs)

        monkeypatch.setattr(module, name, call)

    for name in ("synthesis_2d", "synthesis_2d_deriv1", "analysis_2d"):
        recording(ducc0.sht.experimental, name, "nthreads")
    for name in ("rfft", "irfft", "rfft2", "irfft2"):
        recording(scipy.fft, name, "workers")
    sphere = geometries.Sphere(10.0).make_grid((32, 16))
    torus = geometries.Torus(3.0, 1.0).make_grid((32, 16))
    u_sphere = np.random.default_rng(0).standard_normal(sphere.shape)
    u_torus = np.random.default_rng(1).standard_normal(torus.shape)
    numba_before = numba.get_num_threads()
    with threads.using(TWO) as count:
        assert count == TWO == threads.count()
        sphere.operators.gradient_squared(u_sphere)
        sphere.operators.laplace(u_sphere)
        torus.operators.laplace(u_torus)
        torus.operators.covariant_gradient(u_torus)
        torus.operators.laplacian_eigenbasis().forward(u_torus)
        assert numba.get_num_threads() == min(TWO, numba.config.NUMBA_NUM_THREADS)
        blas = [i for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"]
        assert blas and all(i["num_threads"] == TWO for i in blas)
        assert threads.in_force() == {
            "operators": TWO,
            "ducc0": min(TWO, ducc0.misc.thread_pool_size()),
            "numba": min(TWO, numba.config.NUMBA_NUM_THREADS),
            "blas": [TWO],
        }
        with threads.using(1):
            assert threads.in_force() == {"operators": 1, "ducc0": 1, "numba": 1, "blas": [1]}
        assert threads.count() == TWO
    assert {name for name, _ in passed} == {
        "synthesis_2d",
        "synthesis_2d_deriv1",
        "analysis_2d",
        "rfft",
        "irfft",
        "rfft2",
        "irfft2",
    }
    assert all(n == TWO for _, n in passed)
    assert threads.count() == 1 and numba.get_num_threads() == numba_before
    passed.clear()
    sphere.operators.laplace(u_sphere)  # outside a block: one thread, ducc0's own default
    assert passed and all(n == 1 for _, n in passed)


@pytest.mark.slow
def test_cli_threads_overrides_the_scene(tmp_path):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(_scene(tmp_path, solver__threads=1)))
    command = [sys.executable, "-m", "sandbox.cli", "run", str(path), "--threads", "2"]
    result = subprocess.run(command, capture_output=True, text=True, check=False, timeout=300)
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(tmp_path / "x.nc") as ds:
        assert "threads: 2" in ds.attrs["config"]
    bad = subprocess.run([*command[:-1], "0"], capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and "solver.threads: 0 is not valid" in bad.stderr


_RECORDING_RUN = """
import json, sys
import ducc0
from geometries.operators import threads
from sandbox import cli

calls, in_force = [], []
for name in ("synthesis_2d", "synthesis_2d_deriv1", "analysis_2d"):
    def call(*args, _original=getattr(ducc0.sht.experimental, name), **kwargs):
        # (the setting, what ducc0 runs of it: nthreads capped at its pool)
        calls.append((threads.count(), min(kwargs["nthreads"], ducc0.misc.thread_pool_size())))
        if threads.count() > 1 and not in_force:
            in_force.append(threads.in_force())
        return _original(*args, **kwargs)
    setattr(ducc0.sht.experimental, name, call)
status = cli.main(sys.argv[1:])
print(json.dumps({"status": status, "calls": sorted(set(calls)), "in_force": in_force}))
"""


@pytest.mark.skipif(threads.available() < TWO, reason="ducc0's pool has one thread per core")
def test_a_cli_run_computes_with_the_threads_it_asks_for_whatever_omp_num_threads_says(
    tmp_path,
):
    """``sandbox run --threads 2`` in an environment with ``OMP_NUM_THREADS=1`` (a
    cluster's default, a sweep worker's): ducc0 sized its pool from it and ran the
    transforms of the run on one thread in silence, while numba and the BLAS ran two (2
    threads as slow as 1). Every transform of the run must run on the threads the run
    asks for, and the libraries' settings in force during the run be those requested."""
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(_scene(tmp_path, solver__threads=1)))
    env = {k: v for k, v in os.environ.items() if k != "DUCC0_NUM_THREADS"}  # as a shell has
    env["OMP_NUM_THREADS"] = "1"
    command = [sys.executable, "-c", _RECORDING_RUN, "run", str(path), "--threads", "2"]
    result = subprocess.run(
        command, capture_output=True, text=True, check=False, timeout=300, env=env
    )
    assert result.returncode == 0, result.stderr
    seen = json.loads(result.stdout.splitlines()[-1])
    assert seen["status"] == 0
    assert [TWO, TWO] in seen["calls"]  # the run's transforms, under its setting
    assert all(setting == ran for setting, ran in seen["calls"]), seen["calls"]
    assert seen["in_force"] == [
        {
            "operators": TWO,
            "ducc0": TWO,
            "numba": min(TWO, numba.config.NUMBA_NUM_THREADS),
            "blas": [TWO],
        }
    ]


# --- results do not depend on the thread count ---------------------------------------------
SCENES = {
    "sphere F1 etdrk2": {},
    "sphere GL etdrk4": {"grid__nodes": "gauss_legendre", "solver__name": "etdrk4"},
    "sphere GL adaptive": {
        "grid__nodes": "gauss_legendre",
        "solver__adaptive": True,
        "solver__rtol": 1e-3,
    },
    "fd sphere sbdf2": {"grid__method": "fd", "solver__name": "sbdf2"},
    "torus eq34 etd1": {
        "geometry__kind": "torus",
        "grid__shape": [64, 32],
        "solver__name": "etd1",
    },
    "fd torus eq34 stabilized": {
        "grid__method": "fd",
        "grid__shape": [64, 32],
        "solver__name": "stabilized",
    },
    "plane etdrk4": {"grid__shape": [48, 48], "solver__name": "etdrk4"},
}
"""Scenes that exercise every parallel piece: ducc0 (F1, GL), the FFTs and the torus'
per-mode kernels, the finite-volume kernels and sparse solves, the fused nonlinear terms."""


def _geometry_and_model(name: str) -> dict:
    if "torus" in name:
        return {
            "geometry": {"kind": "torus", "R1": 20.0, "R2": 8.0},
            "model": {
                "equation": "eq34",
                "coefficients": {"gamma0": -0.079, "a": 0.016, "c": 0.075, "nu": 0.5},
            },
        }
    if "plane" in name:
        return {
            "geometry": {"kind": "plane", "Lx": 50.0, "Ly": 50.0},
            "model": {
                "equation": "eq43",
                "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095, "b": 0.01},
            },
        }
    return {}


@pytest.mark.parametrize("name", sorted(SCENES))
def test_results_are_bitwise_equal_at_one_and_two_threads(name, tmp_path):
    changes = {k: v for k, v in SCENES[name].items() if not k.startswith("geometry__")}
    frames = []
    for count in (1, TWO):
        scene = {**_scene(tmp_path, **changes), **_geometry_and_model(name)}
        scene["solver"] = {**scene["solver"], "threads": count}
        output = tmp_path / f"{count}.nc"
        summary = run_scene(validate(scene), output)
        assert summary["threads"]["operators"] == count
        with xr.open_dataset(output) as ds:
            frames.append({k: ds[k].values for k in ("u", "energy", "amplitude", "rate_l2")})
    for key in frames[0]:
        np.testing.assert_array_equal(frames[0][key], frames[1][key], err_msg=key)


def test_operators_and_kernels_are_bitwise_equal_across_thread_counts():
    """Every transform and kernel at 1, 2 and 3 threads (3: an uneven split)."""
    rng = np.random.default_rng(5)
    sphere_f1 = geometries.Sphere(30.0).make_grid((96, 48))
    sphere_gl = geometries.Sphere(30.0).make_grid((96, 48), nodes="gauss_legendre")
    torus = geometries.Torus(20.0, 8.0).make_grid((96, 48))
    fd = geometries.Sphere(30.0).make_grid((96, 48), method="fd")
    torus_model = SurfaceWrinklingPDE(torus.geometry, -0.079, 1 / 12, 0.016, 0.075, 0.5)
    sphere_model = SphereWrinklingPDE(-0.08, 1 / 12, 0.015, 0.001, 0.0095, 0.01, 2e-4)

    def evaluate():
        out = []
        for grid in (sphere_f1, sphere_gl, torus, fd):
            u = rng.standard_normal(grid.shape)
            operators = grid.operators
            out += [operators.laplace(u), operators.gradient(u), operators.bilaplace(u)]
            basis = operators.laplacian_eigenbasis()
            if basis is not None:
                out += [basis.backward(basis.forward(u))]
        u = rng.standard_normal(torus.shape)
        out += [torus_model.nonlinear_rate(u, torus), *torus_model.nonlinear_stiffness(u, torus)]
        u = rng.standard_normal(sphere_gl.shape)
        out += [sphere_model.nonlinear_rate(u, sphere_gl)]
        out += [*sphere_model.nonlinear_stiffness(u, sphere_gl)]
        return out

    results = []
    for count in (1, TWO, 3):
        rng = np.random.default_rng(5)
        with threads.using(count):
            results.append(evaluate())
    for other in results[1:]:
        for a, b in zip(results[0], other, strict=True):
            np.testing.assert_array_equal(a, b)


def test_a_stepper_does_not_depend_on_the_threads_it_was_made_with():
    """A solver made (basis, φ-functions) under one count and stepped under another."""
    grid = geometries.Torus(20.0, 8.0).make_grid((64, 32))
    model = SurfaceWrinklingPDE(grid.geometry, -0.079, 1 / 12, 0.016, 0.075, 0.5)
    u0 = 0.5 * np.random.default_rng(2).standard_normal(grid.shape)
    states = []
    for made, stepped in ((1, 1), (TWO, 1), (1, TWO)):
        grid = geometries.Torus(20.0, 8.0).make_grid((64, 32))  # a fresh basis
        state = pde.ScalarField(grid, u0.copy())
        with threads.using(made):
            stepper = registered()["etdrk2"](model).make_stepper(state, 1.0)
        with threads.using(stepped):
            stepper(state, 0.0, 10.0)
        states.append(state.data.copy())
    for other in states[1:]:
        np.testing.assert_array_equal(states[0], other)


# --- a sweep ---------------------------------------------------------------------------------
@pytest.mark.slow
def test_a_sweep_with_two_workers_runs_one_thread_each(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    base = _scene(tmp_path, solver__threads=4)  # the sweep sets 1 whatever the base says
    del base["output"]
    data = {
        "base": base,
        "vary": {"initial.seed": [0, 1]},
        "output": {"path": str(tmp_path / "out/threads.nc")},
    }
    path = tmp_path / "sweep.json"
    path.write_text(json.dumps(data))
    with open(tmp_path / "progress.txt", "w") as stream:
        ds = sweep.run(path, workers=2, stream=stream)
    assert ds["status"].values.tolist() == ["ok", "ok"]
    records = [json.loads(p.read_text()) for p in (tmp_path / "out/threads").glob("*.json")]
    records = [r for r in records if "threads" in r]
    # in the pool's worker processes (one that starts first may take both short runs)
    assert len(records) == 2 and os.getpid() not in {r["pid"] for r in records}
    assert len({r["pid"] for r in records}) <= 2
    for record in records:
        assert record["threads"] == {"operators": 1, "ducc0": 1, "numba": 1, "blas": [1]}
    for run in ds["path"].values.ravel():
        with xr.open_dataset(tmp_path / str(run)) as result:
            assert "threads: 1" in result.attrs["config"]
