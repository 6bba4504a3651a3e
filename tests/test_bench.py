"""``sandbox.bench``: the quick plane benchmark writes a consistent table, and the
``sandbox bench`` command rejects bad names with exit status 2."""

from __future__ import annotations

import csv
import itertools
import math
import sys

import numpy as np
import pytest
from conftest import run_cli

from sandbox.bench import BenchInputError, band_limited_random, fourier_resample, run_bench

OURS = ("etd1", "etdrk4")


@pytest.fixture(scope="module")
def quick_plane(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    # a budget far above the quick runs' seconds: the tests check convergence, and on a
    # loaded machine the default 5 s would cut runs off (a time-dependent outcome)
    result = run_bench(
        ["plane"], [*OURS, "euler"], out_dir=out, quick=True, verbose=False, budget_s=60.0
    )
    return out, result


@pytest.mark.slow
def test_quick_plane_writes_csv_netcdf_and_plot(quick_plane):
    import xarray as xr

    out, result = quick_plane
    for name in ("bench.csv", "bench.nc", "bench_plane.png", "summary.txt"):
        assert (out / name).is_file(), name
    assert (out / "bench_plane.png").stat().st_size > 1000
    with open(out / "bench.csv", newline="") as file:
        table = list(csv.DictReader(file))
    with xr.open_dataset(out / "bench.nc") as dataset:
        assert "run" in dataset.dims
        for name in ("scene", "solver", "dt", "shape", "error", "wall_time", "steps"):
            assert name in dataset.variables, name
        assert dataset.sizes["run"] == len(table) == len(result.rows)
        assert set(np.asarray(dataset["solver"]).tolist()) == {*OURS, "euler"}
        assert set(np.asarray(dataset["grid_method"]).tolist()) == {"spectral", "fd"}


@pytest.mark.slow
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


@pytest.mark.slow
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
            and not r["notes"].startswith(("skipped", "aborted"))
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


def test_scenes_are_read_from_the_experiment_files():
    from sandbox.bench import scenes
    from sandbox.config import load_scene
    from sandbox.models import NormalFormPDE

    files = {"plane": "bench_plane.yaml", "sphere_s1": "fig_s1_sphere_hexagons.yaml"}
    files["torus_s2"] = "fig_s2_torus_b.yaml"
    for name, file in files.items():
        full = scenes.load(name)
        assert full.scene.source == str(scenes.EXPERIMENTS / file)
        assert full.scene.config == load_scene(scenes.EXPERIMENTS / file).config
        quick = scenes.load(name, quick=True)
        assert quick.scene["model"] == full.scene["model"]
        assert quick.shape[0] < full.shape[0]
    # the plane's normal form is that of the Fig. S1 coefficients (Eq. 66)
    model, _ = NormalFormPDE.from_coefficients(**scenes.fig_s1_coefficients())
    plane = scenes.load("plane").scene["model"]["coefficients"]
    assert plane["A"] == pytest.approx(model.A, rel=1e-12)
    assert plane["B"] == pytest.approx(model.B, rel=1e-12)


def test_our_solvers_are_the_registered_ones():
    from sandbox.bench.solvers import BASELINES, sandbox_solvers, solver_names
    from sandbox.solvers import registered

    ours = sandbox_solvers()
    derived = [f"{n}-adaptive" for n, cls in registered().items() if cls.supports_adaptive]
    assert set(ours) == set(registered()) | set(derived)
    assert "etdrk2-adaptive" in ours
    assert solver_names() == (*ours, *BASELINES)


@pytest.mark.slow
def test_csv_is_what_pandas_would_write(quick_plane, tmp_path):
    pd = pytest.importorskip("pandas")
    from sandbox.bench.report import write_csv
    from sandbox.bench.study import COLUMNS

    _, result = quick_plane
    rows = [*result.rows, {**result.rows[0], "notes": 'a "quoted", comma', "error": math.inf}]
    write_csv(rows, tmp_path / "ours.csv")
    pd.DataFrame(rows, columns=list(COLUMNS)).to_csv(tmp_path / "pandas.csv", index=False)
    assert (tmp_path / "ours.csv").read_text() == (tmp_path / "pandas.csv").read_text()


def test_blas_threads_are_limited_or_the_summary_says_why(monkeypatch):
    from sandbox.bench.harness import NO_THREADPOOLCTL, blas_threads

    try:
        import threadpoolctl  # noqa: F401
    except ImportError:
        pass
    else:
        with blas_threads(1) as (threads, note):
            assert note == "" and threads and all(n == 1 for n in threads)
    monkeypatch.setitem(sys.modules, "threadpoolctl", None)  # as if not installed
    with blas_threads(1) as (threads, note):
        assert threads == [] and note == NO_THREADPOOLCTL
    assert "threadpoolctl" in NO_THREADPOOLCTL


@pytest.mark.slow  # over 4 s in the quick tier
def test_large_scenes_are_named_only_and_report_the_memory_of_each_run():
    """sphere_r400 and torus_1024: scene files of experiments/, not in the default set, and
    each run in a fresh process whose peak resident set size its outcome carries."""
    from sandbox.bench import ALL_SCENES, SCENES, scenes
    from sandbox.bench.harness import RunSpec, measure

    assert set(ALL_SCENES) - set(SCENES) == {"sphere_r400", "torus_1024"}
    sphere = scenes.load("sphere_r400")
    assert sphere.shape == (1920, 960) and sphere.scene["grid"]["nodes"] == "gauss_legendre"
    assert scenes.load("torus_1024").shape == (1024, 256)
    quick = scenes.load("torus_1024", quick=True)
    initial = quick.build(quick.shape, "spectral").state.data
    outcome = measure(quick, RunSpec("etd1", "spectral", quick.shape, 1.0), initial)
    assert outcome.data is not None and outcome.data.shape == quick.shape
    assert 50 * 2**20 < outcome.peak_rss < 4 * 2**30 and outcome.steps == quick.t_end
