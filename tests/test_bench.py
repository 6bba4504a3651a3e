"""``sandbox.bench``: the quick plane benchmark writes a consistent table, and the
``sandbox bench`` command rejects bad names with exit status 2."""

from __future__ import annotations

import itertools
import math
import subprocess
import sys

import numpy as np
import pytest

from sandbox.bench import BenchInputError, band_limited_random, fourier_resample, run_bench

OURS = ("etd1", "etdrk4")


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sandbox.cli", *args], capture_output=True, text=True, check=False
    )


@pytest.fixture(scope="module")
def quick_plane(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    result = run_bench(["plane"], [*OURS, "euler"], out_dir=out, quick=True, verbose=False)
    return out, result


def test_quick_plane_writes_csv_netcdf_and_plot(quick_plane):
    import pandas as pd
    import xarray as xr

    out, result = quick_plane
    for name in ("bench.csv", "bench.nc", "bench_plane.png", "summary.txt"):
        assert (out / name).is_file(), name
    assert (out / "bench_plane.png").stat().st_size > 1000
    table = pd.read_csv(out / "bench.csv")
    with xr.open_dataset(out / "bench.nc") as dataset:
        assert "run" in dataset.dims
        for name in ("scene", "solver", "dt", "shape", "error", "wall_time", "steps"):
            assert name in dataset.variables, name
        assert dataset.sizes["run"] == len(table) == len(result.rows)
        assert set(np.asarray(dataset["solver"]).tolist()) == {*OURS, "euler"}
        assert set(np.asarray(dataset["grid_method"]).tolist()) == {"spectral", "fd"}


@pytest.mark.parametrize("solver", OURS)
def test_our_errors_are_finite_and_decrease_with_dt(quick_plane, solver):
    _, result = quick_plane
    rows = [
        r for r in result.rows if r["solver"] == solver and r["study"] == "dt" and not r["notes"]
    ]
    assert len(rows) >= 3
    rows.sort(key=lambda r: r["dt"], reverse=True)
    errors = [r["error"] for r in rows]
    assert all(math.isfinite(e) and e > 0 for e in errors), errors
    assert all(a > b for a, b in itertools.pairwise(errors)), errors
    assert all(r["wall_time"] > 0 and r["steps"] > 0 for r in rows)


def test_baselines_run_on_both_grids_and_converge(quick_plane):
    """py-pde's euler converges in dt on each grid; against the converged reference only the
    spectral grid gets close, the fd grid keeps its O(h²) spatial error."""
    _, result = quick_plane
    for method in ("fd", "spectral"):
        rows = [
            r
            for r in result.rows
            if r["solver"] == "euler"
            and r["study"] == "dt"
            and r["grid_method"] == method
            and not r["notes"].startswith(("skipped", "aborted"))  # the 5 s budget, on load
        ]
        assert len(rows) >= 2, method
        rows.sort(key=lambda r: -r["dt"])
        errors = [r["error"] for r in rows]
        assert all(math.isfinite(e) for e in errors), (method, errors)
        assert errors[-1] < errors[0], (method, errors)
        if method == "fd":
            spatial = min(r["error_total"] for r in rows)
        else:
            best_spectral = min(r["error_total"] for r in rows)
    assert best_spectral < 0.1 * spatial


def test_fourier_resample_is_exact_for_band_limited_data():
    side = 37.0
    coarse = band_limited_random((24, 24), side, 7, 0.1, seed=3)
    fine = band_limited_random((64, 64), side, 7, 0.1, seed=3)
    assert np.abs(fourier_resample(coarse, (64, 64)) - fine).max() < 1e-12


def test_bad_names_raise_input_errors(tmp_path):
    with pytest.raises(BenchInputError, match="valid scenes"):
        run_bench(["plane", "cube"], out_dir=tmp_path)
    with pytest.raises(BenchInputError, match="'magic'"):
        run_bench(["plane"], ["etd1", "magic"], out_dir=tmp_path)


def test_cli_bad_scene_is_exit_status_2_without_traceback(tmp_path):
    result = run_cli("bench", "--quick", "--scenes", "plane,klein_bottle", "-o", str(tmp_path))
    assert result.returncode == 2
    assert "klein_bottle" in result.stderr
    assert "sphere_s1" in result.stderr  # the valid choices
    assert "Traceback" not in result.stderr + result.stdout


def test_cli_bad_solver_is_exit_status_2_without_traceback(tmp_path):
    result = run_cli("bench", "--solvers", "etd1,leapfrog", "-o", str(tmp_path))
    assert result.returncode == 2
    assert "leapfrog" in result.stderr and "etdrk4" in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
