"""Sweeps (sandbox.sweep): expansion, validation, the pool and dask executors giving the
same combined dataset, failed runs, SIGKILL/SIGTERM and resume, the pool without dask."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from conftest import run_cli

from sandbox import sweep
from sandbox.config import SceneError
from sandbox.yamlio import read_yaml

PLANE = {
    "geometry": {"kind": "plane", "Lx": 40.0, "Ly": 40.0},
    "grid": {"shape": [32, 32], "method": "spectral"},
    "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095}},
    "initial": {"kind": "random", "amplitude": 0.5, "seed": 0},
    "solver": {"name": "etdrk2", "dt": 1.0},
    "time": {"t_end": 50, "save_every": 10},
    "output": {"path": "out/plane.nc"},
}
"""Eq. (43) on a 32 × 32 periodic plane: a run to t = 50 takes about 0.1 s."""

SLOW = {"time.t_end": 4000, "time.save_every": 100, "solver.dt": 0.5}
"""A plane run of a few seconds (8000 steps), for the tests that stop a sweep midway."""


def write_sweep(folder: Path, data: dict, name: str = "sweep.yaml", base=None) -> Path:
    """A sweep file in ``folder`` whose base is the scene file plane.yaml beside it (as
    JSON, which is YAML 1.2 and keeps the order of the keys)."""
    (folder / "plane.yaml").write_text(json.dumps(base or PLANE))
    path = folder / name
    path.write_text(json.dumps({"base": "plane.yaml", **data}, indent=1))
    return path


def problems_of(data: dict, folder: Path) -> list[str]:
    with pytest.raises(SceneError) as info:
        sweep.load(write_sweep(folder, data))
    assert info.value.source == str(folder / "sweep.yaml")
    return info.value.problems


def cli(*args: str, cwd: Path, **kwargs) -> subprocess.CompletedProcess:
    """``sandbox sweep ARGS`` in a fresh interpreter, cut off after 120 s."""
    return run_cli("sweep", *args, cwd=cwd, timeout=120, **kwargs)


def outcomes(folder: Path) -> dict[str, dict]:
    return {p.stem: json.loads(p.read_text()) for p in folder.glob("*.json") if p.stem != "sweep"}


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


# --- expansion ----------------------------------------------------------------------------------
def test_product_dims_names_and_scenes(here):
    spec = sweep.load(
        write_sweep(
            here,
            {
                "set": {"time.t_end": 20},
                "vary": {"model.coefficients.a": [0.0151, 0.02], "geometry.Lx": [36, 40, 44]},
                "output": {"path": "out/s.nc"},
            },
        )
    )
    assert spec.dims == {"a": 2, "Lx": 3}
    assert spec.coords["a"].key == "model.coefficients.a" and spec.coords["Lx"].dim == "Lx"
    assert [p.name for p in spec.points[:4]] == [
        "a=0.0151_Lx=36",
        "a=0.0151_Lx=40",
        "a=0.0151_Lx=44",
        "a=0.02_Lx=36",
    ]
    assert [p.index for p in spec.points[:4]] == [(0, 0), (0, 1), (0, 2), (1, 0)]
    point = spec.points[5]
    assert point.path == Path("out/s/a=0.02_Lx=44.nc")
    scene = point.scene
    assert scene["geometry"]["Lx"] == 44 and scene["model"]["coefficients"]["a"] == 0.02
    assert scene["time"]["t_end"] == 20  # set
    assert scene["output"]["path"] == str(here / "out/s/a=0.02_Lx=44.nc")  # absolute
    assert scene["trackers"]["progress"] is False
    assert spec.scenes()[5] is scene and spec.run_folder == Path("out/s")
    assert spec.points[0].label == "{a: 0.0151, Lx: 36}"


def test_zip_and_repeat(here):
    spec = sweep.load(
        write_sweep(
            here,
            {
                "vary": {
                    "geometry.Lx": [36, 40],
                    "model.coefficients.a": [0.0151, 0.02, 0.025],
                    "geometry.Ly": [38, 42],
                },
                "zip": [["geometry.Lx", "geometry.Ly"]],
                "repeat": 3,
                "output": {"path": "out/z.nc"},
            },
        )
    )
    assert spec.dims == {"Lx": 2, "a": 3, "seed": 3}
    assert spec.coords["Ly"].dim == "Lx" and spec.coords["seed"].key == "initial.seed"
    assert len(spec.points) == 18
    last = spec.points[-1]
    assert last.coords == {"Lx": 40, "Ly": 42, "a": 0.025, "seed": 2}
    assert last.name == "Lx=40_Ly=42_a=0.025_seed=2"
    assert last.scene["initial"]["seed"] == 2 and last.scene["geometry"]["Ly"] == 42


@pytest.mark.slow  # > 4.5 s in the quick tier
def test_linspace_logspace_and_point_names(here):
    spec = sweep.load(
        write_sweep(
            here,
            {
                "vary": {
                    "model.coefficients.a": {"linspace": [0.01, 0.03, 5]},
                    "solver.rtol": {"logspace": [-5, -3, 3]},
                    "initial.expression": ["0.1*cos(x/2)", "0.1*sin(y / 3)"],
                    "grid.shape": [[32, 32], [48, 48]],
                },
                "set": {"initial.kind": "expression", "initial.expression": "0"},
                "output": {"path": "out/n.nc"},
            },
        )
    )
    assert spec.coords["a"].values == (0.01, 0.015, 0.02, 0.025, 0.03)  # 12 digits, as numpy
    assert spec.coords["rtol"].values == (1e-05, 0.0001, 0.001)  # exponents, as numpy
    names = [p.name for p in spec.points]
    assert names[0] == "a=0.01_rtol=1e-05_expression=0.1-cos-x-2_shape=32x32"
    assert "expression=0.1-sin-y-3" in names[2] and "shape=48x48" in names[1]
    assert len(set(names)) == len(names)
    # adding values keeps the names (and so the files) of the points there were
    more = sweep.load(
        write_sweep(
            here,
            {
                "vary": {"model.coefficients.a": [0.01, 0.015, 0.0175]},
                "output": {"path": "out/m.nc"},
            },
        )
    )
    fewer = sweep.load(
        write_sweep(
            here, {"vary": {"model.coefficients.a": [0.01, 0.015]}, "output": {"path": "out/m.nc"}}
        )
    )
    assert [p.name for p in fewer.points] == [p.name for p in more.points][:2]
    assert fewer.identity == more.identity


def test_names_that_would_clash_use_the_whole_key(here):
    spec = sweep.load(
        write_sweep(
            here,
            {
                "vary": {"trackers.pattern": [True, False], "model.coefficients.c": [0.0095]},
                "output": {"path": "out/c.nc"},
            },
        )
    )
    # "pattern" is a variable of the combined dataset
    assert list(spec.dims) == ["trackers_pattern", "c"]
    assert spec.points[0].name == "trackers_pattern=true_c=0.0095"


@pytest.mark.slow
def test_radius_sweep_with_kappa_omitted(here):
    sphere = {
        "geometry": {"kind": "sphere", "radius": 12},
        "grid": {"shape": [136, 68]},
        "model": {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.6}},
        "initial": {"amplitude": 0.01},
        "solver": {"name": "etdrk2", "adaptive": True, "rtol": 1e-3},
        "time": {"t_end": 20, "save_every": 10},
    }
    data = {
        "vary": {"geometry.radius": [12, 16], "grid.shape": [[136, 68], [192, 96]]},
        "zip": [["geometry.radius", "grid.shape"]],
        "output": {"path": "out/radii.nc"},
    }
    spec = sweep.load(write_sweep(here, data, base=sphere))
    kappas = [p.scene["model"]["material"]["kappa"] for p in spec.points]
    assert kappas == [pytest.approx(1 / 12), pytest.approx(1 / 16)]
    ds = sweep.run(spec, workers=2, stream=io.StringIO())
    assert list(ds["status"].values) == ["ok", "ok"]
    # a kappa given in the base is checked against every point's radius
    sphere["model"]["material"]["kappa"] = 1 / 12
    with pytest.raises(SceneError) as info:
        sweep.load(write_sweep(here, {**data, "output": {"path": "out/r2.nc"}}, base=sphere))
    assert len(info.value.problems) == 1
    assert info.value.problems[0].startswith("point {radius: 16, shape: [192, 96]}: ")
    assert "model.material.kappa" in info.value.problems[0]


# --- validation ---------------------------------------------------------------------------------
def test_every_problem_at_once(here):
    problems = problems_of(
        {
            "sett": {"time.t_end": 10},
            "vary": {
                "geometry.Lxx": [36, 40],
                "model.coefficients.a": [],
                "geometry.Ly": [30, 40],
                "geometry.Lx": [36, 40, 44],
                "solver.dt": {"linspace": [0.1, 1]},
                "output.path": ["a.nc"],
            },
            "zip": [["geometry.Lx", "geometry.Ly"], ["solver.rtol", "geometry.Ly"]],
            "repeat": 0,
            "output": {"path": "out/s.csv"},
        },
        here,
    )
    expected = [
        "sett: unknown key; valid keys are ['base', 'output', 'repeat', 'set', 'study', "
        "'vary', 'zip']; did you mean 'set'?",
        "vary.model.coefficients.a: [] is empty; give at least one value",
        "vary.solver.dt: {linspace: [0.1, 1]} must be {linspace: [a, b, n]}",
        "vary.output.path: set by the sweep for every run",
        "zip: ['geometry.Lx', 'geometry.Ly'] must have equal numbers of values; geometry.Lx "
        "has 3, geometry.Ly has 2",
        "zip: 'solver.rtol' (in ['solver.rtol', 'geometry.Ly']) is not a key of vary",
        "zip: 'geometry.Ly' is in more than one group",
        "repeat: 0 must be a positive integer",
        "vary: 'geometry.Lxx' is not a key of the scene (geometry.Lxx: unknown key; valid keys "
        "are ['Lx', 'Ly', 'kind']; did you mean 'Lx'?)",
        "output.path: 'out/s.csv' must be the path of a .nc file",
    ]
    assert len(problems) == len(expected)
    for problem, start in zip(problems, expected, strict=True):
        assert problem.startswith(start), (problem, start)


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"vary": {"geometry.Lx": [40]}}, "output: None must be a mapping {path: out/name.nc}"),
        ({"vary": {"geometry.Lx": [40]}, "output": {}}, "output.path: required, but missing"),
        ({"vary": {"geometry.Lx": 40}, "output": {"path": "o.nc"}}, "vary.geometry.Lx: 40 is not"),
        (
            {"vary": {"geometry.Lx": [40, 40]}, "output": {"path": "o.nc"}},
            "vary.geometry.Lx: the value 40 appears more than once",
        ),
        (
            {"vary": {"modle.x": [1]}, "output": {"path": "o.nc"}},
            "vary: 'modle.x' is not a key of the scene (modle: unknown key",
        ),
        (
            {"vary": {"solver.rtoll": [1]}, "output": {"path": "o.nc"}},
            "vary: 'solver.rtoll' is "
            "not a key of the scene (solver.rtoll: unknown key; valid keys are",
        ),
        ({"repeat": True, "output": {"path": "o.nc"}}, "repeat: True must be a positive integer"),
        ({"repeat": "3", "output": {"path": "o.nc"}}, "repeat: '3' must be a positive integer"),
        ({"output": {"path": "o.nc"}}, "vary: no varied key; give vary (or repeat"),
        (
            {"zip": [["geometry.Lx"]], "vary": {"geometry.Lx": [1]}, "output": {"path": "o.nc"}},
            "zip: ['geometry.Lx'] must list at least two keys of vary",
        ),
        (
            {"set": {"time.t_ned": 5}, "vary": {"geometry.Lx": [40]}, "output": {"path": "o.nc"}},
            "base + set: time.t_ned: unknown key",
        ),
        (
            {"vary": {"initial.seed": [1, 2]}, "repeat": 2, "output": {"path": "o.nc"}},
            "repeat: sets initial.seed itself",
        ),
    ],
)
def test_error_classes(here, data, expected):
    problems = problems_of(data, here)
    assert any(p.startswith(expected) for p in problems), problems


def test_point_that_fails_validation_is_named(here):
    problems = problems_of(
        {
            "vary": {"model.coefficients.a": [0.0151, 0.02], "geometry.Lx": [40, -40]},
            "output": {"path": "out/p.nc"},
        },
        here,
    )
    assert problems == [
        "point {a: 0.0151, Lx: -40}: geometry.Lx: plane: Lx=-40 is invalid; expected a finite "
        "length > 0",
        "point {a: 0.02, Lx: -40}: geometry.Lx: plane: Lx=-40 is invalid; expected a finite "
        "length > 0",
    ]


@pytest.mark.slow
def test_cli_exits_2_without_traceback(here):
    bad = write_sweep(here, {"vary": {"geometry.Lxx": [1]}, "repet": 2, "output": {"path": "x"}})
    result = cli(str(bad), cwd=here)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "repet: unknown key" in result.stderr and "did you mean 'repeat'?" in result.stderr
    assert "output.path: 'x' must be the path of a .nc file" in result.stderr
    assert str(bad) in result.stderr
    point = write_sweep(
        here, {"vary": {"geometry.Lx": [-40]}, "output": {"path": "o.nc"}}, name="point.yaml"
    )
    result = cli(str(point), "--workers", "0", cwd=here)
    assert result.returncode == 2 and "--workers: 0 must be an integer >= 1" in result.stderr
    result = cli(str(point), cwd=here)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "point {Lx: -40}: geometry.Lx: plane: Lx=-40 is invalid" in result.stderr
    assert not (here / "o").exists()  # nothing started


# --- sandbox validate SWEEP and sandbox sweep --dry-run ------------------------------------------
EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
SAMPLED = "phase_diagram_sphere_sweep.yaml"
"""The shipped sweep whose points are validated but only a sample of them built here."""


def validate(*args: str, capsys) -> tuple[int, str, str]:
    from sandbox.cli import main

    status = main(["validate", *args])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.slow
def test_every_shipped_sweep_validates(capsys):
    """``sandbox validate`` on every shipped sweep file: ok, with its run count.

    Measured on the 2-core machine, validating all twelve in full (every point built, as
    ``sandbox validate`` does) takes 42 s, 31 s of them for phase_diagram_sphere_sweep
    (216 runs, 72 of them built from a hexagon lattice, up to R = 200: 0.8 s each). That
    one has every point validated (sweep.load: each point's scene, as the CLI does) and
    a sample built: each of its 9 radii with each initial kind (27 of its 216 scenes);
    the others go through ``sandbox validate`` in full.
    """
    import re

    from sandbox.sweep.preview import check_points

    files = sorted(EXPERIMENTS.glob("*_sweep.yaml"))
    assert len(files) >= 12 and SAMPLED in {f.name for f in files}
    for path in files:
        if path.name == SAMPLED:
            continue
        status, out, err = validate(str(path), capsys=capsys)
        assert status == 0, err
        assert re.match(rf"{re.escape(str(path))}: ok — a sweep of \d+ runs?: ", out), out
        assert "estimates in all: " in out and "unknown key" not in out + err
        if path.name == "quickstart_sweep.yaml":
            assert "a sweep of 12 runs: sigma_e 3 × radius 2 (with shape, kappa) × seed 2" in out
    spec = sweep.load(EXPERIMENTS / SAMPLED)
    sample = {}
    for point in spec.points:  # the first Σe of each radius, with each initial kind
        sample.setdefault((point.coords["radius"], point.coords["kind"]), point)
    assert len(spec.points) == 216 and len(sample) == 27
    assert check_points(spec, sample.values()) == 27


def test_validate_builds_every_point_and_names_the_failing_ones(here, capsys):
    good = write_sweep(
        here,
        {
            "vary": {"geometry.Lx": [40, 44], "solver.dt": [1.0, 0.5]},
            "repeat": 2,
            "output": {"path": "out/v.nc"},
        },
    )
    status, out, err = validate(str(good), capsys=capsys)
    assert status == 0, err
    assert out.splitlines() == [
        f"{good}: ok — a sweep of 8 runs: Lx 2 × dt 2 × seed 2; 4 distinct scene(s) built",
        "output: out/v.nc (the combined file); the runs in out/v/",
        "grid.shape: [32, 32] (8 runs)",
        out.splitlines()[3],
        "estimates in all: 8 runs, 48 frames, result files about 1 MiB",
    ]
    assert out.splitlines()[3].startswith("estimates per run: memory about ")
    assert out.splitlines()[3].endswith(", 6 frames, result file about 0 MiB")
    # a start above solver.max_amplitude: only building the point finds it
    bad = write_sweep(
        here,
        {
            "vary": {"solver.max_amplitude": [1e6, 0.1], "geometry.Lx": [40, -40]},
            "repeat": 2,
            "output": {"path": "out/b.nc"},
        },
        name="bad.yaml",
    )
    status, _, err = validate(str(bad), capsys=capsys)
    assert status == 2 and "Traceback" not in err
    assert "point {max_amplitude: 1000000.0, Lx: -40}: geometry.Lx: plane: Lx=-40" in err
    assert "point {max_amplitude: 0.1, Lx: -40}: geometry.Lx" in err  # all at once
    assert err.count("- point") == 2  # the config's problems come before building
    fixed = write_sweep(
        here,
        {
            "vary": {"solver.max_amplitude": [1e6, 0.1], "geometry.Lx": [40, 44]},
            "repeat": 2,
            "output": {"path": "out/b.nc"},
        },
        name="fixed.yaml",
    )
    sweep.load(fixed)  # every point's scene validates ...
    status, _, err = validate(str(fixed), capsys=capsys)  # ... but two cannot be built
    assert status == 2 and "Traceback" not in err
    assert err.count("- point") == 2, err
    for lx in (40, 44):
        assert (
            f"- point {{max_amplitude: 0.1, Lx: {lx}}}: initial: the initial state (random) "
            "has max |u| = "
        ) in err
    status, _, err = validate(str(good), "--set", "time.t_end=10", capsys=capsys)
    assert status == 2 and "--set: a sweep file takes its overrides in its own set" in err
    assert not (here / "out").exists()


@pytest.mark.slow
def test_dry_run_lists_the_runs_and_writes_nothing(here):
    path = write_sweep(
        here,
        {
            "vary": {"model.coefficients.a": [0.0151, 0.02], "grid.shape": [[32, 32], [48, 48]]},
            "zip": [["model.coefficients.a", "grid.shape"]],
            "repeat": 2,
            "output": {"path": "out/d.nc"},
        },
    )
    before = sorted(here.rglob("*"))
    result = cli(str(path), "--dry-run", "--workers", "3", cwd=here)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == [
        "0  a=0.0151 shape=[32, 32]  seed=0  out/d/a=0.0151_shape=32x32_seed=0.nc",
        "1  a=0.0151 shape=[32, 32]  seed=1  out/d/a=0.0151_shape=32x32_seed=1.nc",
        "2  a=0.02 shape=[48, 48]    seed=0  out/d/a=0.02_shape=48x48_seed=0.nc",
        "3  a=0.02 shape=[48, 48]    seed=1  out/d/a=0.02_shape=48x48_seed=1.nc",
        "4 runs (a 2 (with shape) × seed 2); combined file out/d.nc, runs in out/d/; nothing "
        "was run or written (--dry-run)",
    ]
    assert sorted(here.rglob("*")) == before  # no folder, no file, no lock
    # refused as the sweep itself would be, before anything
    (here / "out").write_text("a file")
    result = cli(str(path), "--dry-run", cwd=here)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert f"the run folder 'out/d': '{here}/out' is a regular file" in result.stderr


@pytest.mark.parametrize(
    ("output", "needle"),
    [
        (
            "/proc/forbidden/s.nc",
            "output.path: the run folder '/proc/forbidden/s': the folder '/proc/forbidden/s' "
            "does not exist and cannot be created: its nearest existing folder '/proc' is on "
            "the pseudo file system proc",
        ),
        ("a_file/sub/s.nc", "output.path: the run folder 'a_file/sub/s': '{here}/a_file' is a"),
        ("s" * 300 + ".nc", "is 300 bytes long, more than the"),
    ],
)
def test_an_output_path_that_cannot_be_written_is_refused_with_its_cause(
    here, capsys, output, needle
):
    from sandbox.cli import main

    (here / "a_file").write_text("x")
    path = write_sweep(here, {"vary": {"geometry.Lx": [40]}, "output": {"path": output}})
    before = sorted(here.rglob("*"))
    for flags in ([], ["--dry-run"]):
        assert main(["sweep", str(path), *flags]) == 2
        err = capsys.readouterr().err
        assert needle.replace("{here}", str(here)) in err and "Traceback" not in err, err
    with pytest.raises(SceneError, match=r"cannot be created|regular file|bytes long"):
        sweep.combine(path)
    assert sorted(here.rglob("*")) == before


# --- running --------------------------------------------------------------------------------------
TINY = {
    "vary": {"model.coefficients.c": [0.0095, -0.1]},  # c < 0 with amplitude 0.5 blows up
    "repeat": 2,
}


@pytest.fixture(scope="module")
def pool_sweep(tmp_path_factory):
    """The tiny sweep (2 ok, 2 blow-ups) through the default process pool."""
    folder = tmp_path_factory.mktemp("pool")
    path = write_sweep(folder, {**TINY, "output": {"path": str(folder / "out/tiny.nc")}})
    lines = folder / "progress.txt"
    with open(lines, "w") as stream:
        ds = sweep.run(path, workers=2, stream=stream)
    return path, ds, lines.read_text()


@pytest.mark.slow
def test_pool_sweep_records_ok_and_blowup(pool_sweep):
    _, ds, progress = pool_sweep
    assert ds.sizes == {"c": 2, "seed": 2}
    assert ds["status"].values.tolist() == [["ok", "ok"], ["blowup", "blowup"]]
    ok, blown = ds.sel(c=0.0095), ds.sel(c=-0.1)
    assert all("numerical blow-up" in str(m) for m in blown["message"].values)
    assert (ok["message"] == "").all() and (ok["t_reached"] == 50).all()
    assert (blown["t_reached"] < 50).all() and np.isnan(blown["wavelength"]).all()
    for name in ("amplitude", "energy", "wavelength", "sixfold_fraction", "wall_time"):
        assert np.isfinite(ok[name]).all(), name
    assert set(ok["pattern"].values.ravel()) <= {"flat", "hexagons", "labyrinths", "mixed"}
    assert "4 runs on 2 worker(s) (process pool): 0 finished before, 4 to run" in progress
    assert "4/4 done, 0 running, 2 failed" in progress and "wrote" in progress


@pytest.mark.slow  # > 4.5 s in the quick tier
def test_combined_file_opens_as_it_is(pool_sweep):
    path, ds, _ = pool_sweep
    spec = sweep.load(path)
    with xr.open_dataset(spec.output) as stored:
        assert stored["status"].dims == ("c", "seed")
        assert all(isinstance(v, str) for v in stored["status"].values.ravel())
        assert stored["c"].attrs["key"] == "model.coefficients.c"
        assert stored["seed"].values.tolist() == [0, 1]
        assert stored.attrs["sweep"] == path.read_text()
        assert stored.attrs["py_pde_version"] and stored.attrs["sandbox_version"]
        xr.testing.assert_identical(stored.load(), ds)
    for run_file in ds["path"].values.ravel():
        assert Path(run_file).is_file()
    # rebuilt from the run folder at any time: the same data
    rebuilt = sweep.combine(path)
    xr.testing.assert_equal(rebuilt, ds)
    point = spec.points[0]
    assert read_yaml(xr.open_dataset(point.path).attrs["config"])["initial"]["seed"] == 0


@pytest.mark.slow
def test_dask_gives_the_same_dataset(pool_sweep, tmp_path):
    pytest.importorskip("distributed")
    from sandbox.sweep.executors import THREAD_VARIABLES, dask_executor

    _, pooled, _ = pool_sweep
    path = write_sweep(tmp_path, {**TINY, "output": {"path": str(tmp_path / "out/tiny.nc")}})
    environ = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    with dask_executor(n_workers=2) as executor, open(tmp_path / "log", "w") as stream:
        # the nannies (in this process) set the workers' variables in os.environ: undone
        assert {name: os.environ.get(name) for name in THREAD_VARIABLES} == environ
        ds = sweep.run(path, executor, stream=stream)
    assert "4 runs on 2 worker(s) (dask)" in (tmp_path / "log").read_text()
    names = [Path(p).name for p in ds["path"].values.ravel()]
    assert names == [Path(p).name for p in pooled["path"].values.ravel()]
    # every value, dimension and coordinate (attributes: the sweep's own text and time)
    xr.testing.assert_equal(
        ds.drop_vars(["wall_time", "path"]), pooled.drop_vars(["wall_time", "path"])
    )
    assert {k: c.attrs for k, c in ds.coords.items()} == {
        k: c.attrs for k, c in pooled.coords.items()
    }


def test_another_sweep_is_refused(pool_sweep, tmp_path):
    path, _, _ = pool_sweep
    spec = sweep.load(path)
    other = write_sweep(
        tmp_path,
        {**TINY, "output": {"path": str(spec.output)}},
        base={**PLANE, "grid": {"shape": [48, 48], "method": "spectral"}},
    )
    with pytest.raises(SceneError, match="combined file of a different sweep") as info:
        sweep.run(other, workers=1)
    assert "the base scene differs at grid.shape ([48, 48] here, [32, 32] there)" in str(info.value)
    spec.output.rename(tmp_path / "moved.nc")  # the run folder is protected on its own
    try:
        with pytest.raises(SceneError, match="holds the runs of a different sweep"):
            sweep.run(other, workers=1)
    finally:
        (tmp_path / "moved.nc").rename(spec.output)
    # the same sweep again: --resume, which recomputes nothing
    with pytest.raises(SceneError, match="use --resume to continue it"):
        sweep.run(path, workers=1)
    before = outcomes(spec.run_folder)
    sweep.run(path, workers=1, resume=True, stream=io.StringIO())
    assert outcomes(spec.run_folder) == before


@pytest.mark.slow
def test_dry_run_says_where_each_run_stands(pool_sweep):
    path, _, _ = pool_sweep
    folder = path.parent
    before = {p: p.stat().st_mtime_ns for p in folder.rglob("*")}
    refused = cli(str(path), "--dry-run", cwd=folder)
    assert refused.returncode == 2 and "use --resume to continue it" in refused.stderr
    result = cli(str(path), "--dry-run", "--resume", cwd=folder)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert len(lines) == 5
    assert sum(line.endswith("[finished: ok]") for line in lines) == 2
    assert sum(line.endswith("[finished: blowup]") for line in lines) == 2
    assert ", 4 finished, 0 to run; combined file " in lines[-1]
    assert {p: p.stat().st_mtime_ns for p in folder.rglob("*")} == before


# --- stopping and resuming ------------------------------------------------------------------------
def _wait_for(condition, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.1)


@pytest.mark.slow
def test_sigkill_then_resume_recomputes_only_what_did_not_finish(tmp_path):
    path = write_sweep(
        tmp_path,
        {
            "set": SLOW,
            "vary": {"model.coefficients.a": [0.0151, 0.017, 0.019, 0.021]},
            "output": {"path": "out/k.nc"},
        },
    )
    folder = tmp_path / "out/k"
    command = [sys.executable, "-m", "sandbox.cli", "sweep", str(path), "--workers", "1"]
    process = subprocess.Popen(
        command, cwd=tmp_path, start_new_session=True, stderr=subprocess.PIPE, text=True
    )
    try:
        _wait_for(lambda: len(outcomes(folder)) >= 2 if folder.exists() else False)
        _wait_for(lambda: _frames(folder, unfinished=True) >= 2)  # the third run is under way
    finally:
        os.killpg(process.pid, signal.SIGKILL)  # the sweep and its workers
        process.wait(timeout=30)
    kept = outcomes(folder)
    files = {p.name: (p.stat().st_mtime_ns, p.stat().st_size) for p in folder.glob("*.nc")}
    assert 2 <= len(kept) < 4 and all(o["status"] == "ok" for o in kept.values())
    assert not (tmp_path / "out/k.nc").exists()

    result = cli(str(path), cwd=tmp_path)
    assert result.returncode == 2
    assert "holds runs of this sweep" in result.stderr and "use --resume" in result.stderr

    resumed_at = time.time()
    result = cli(str(path), "--resume", "--workers", "1", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert f"{len(kept)} finished before, {4 - len(kept)} to run" in result.stderr
    after = outcomes(folder)
    assert all(after[name] == outcome for name, outcome in kept.items())  # not rewritten
    for name, stamp in files.items():
        if Path(name).stem in kept:
            stat = (folder / name).stat()
            assert (stat.st_mtime_ns, stat.st_size) == stamp, name
    recomputed = [o for o in after.values() if o["started"] > _iso(resumed_at)]
    assert len(recomputed) == 4 - len(kept) and all(o["status"] == "ok" for o in after.values())
    cut_off = [name for name in files if Path(name).stem not in kept]
    assert cut_off and after[Path(cut_off[0]).stem]["resumed_from"] is not None
    with xr.open_dataset(tmp_path / "out/k.nc") as ds:
        assert (ds["status"] == "ok").all() and (ds["t_reached"] == 4000).all()


def _iso(stamp: float) -> str:
    import datetime

    return datetime.datetime.fromtimestamp(stamp, datetime.UTC).isoformat(timespec="milliseconds")


@pytest.mark.slow
def test_sigterm_stops_runs_cleanly_and_writes_the_combined_file(here):
    tmp_path = here
    path = write_sweep(
        tmp_path,
        {
            "set": SLOW,
            "vary": {"model.coefficients.a": [0.0151, 0.017, 0.019]},
            "output": {"path": "out/t.nc"},
        },
    )
    folder = tmp_path / "out/t"
    command = [sys.executable, "-m", "sandbox.cli", "sweep", str(path), "--workers", "2"]
    process = subprocess.Popen(command, cwd=tmp_path, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: _under_way(folder) == 2)  # both runs, neither finished
        process.send_signal(signal.SIGTERM)  # the sweep process only: it stops the runs
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 143, stderr
    assert "SIGTERM: stopped the sweep" in stderr and "--resume" in stderr
    assert "Traceback" not in stderr
    stopped = [o for o in outcomes(folder).values() if o["status"] == "pending"]
    assert len(stopped) == 2 and all("interrupted by SIGTERM" in o["message"] for o in stopped)
    with xr.open_dataset(tmp_path / "out/t.nc") as ds:
        assert (ds["status"] == "pending").sum() == 3
        assert "interrupted by SIGTERM" in str(ds["message"].values)
    with pytest.raises(SceneError, match="use --resume"):
        sweep.run(path, workers=2)
    with open(tmp_path / "log", "w") as stream:
        ds = sweep.run(path, workers=2, resume=True, stream=stream)
    assert (ds["status"] == "ok").all()
    continued = [o for o in outcomes(folder).values() if (o["resumed_from"] or 0) > 0]
    assert len(continued) == 2  # from their last frames


def _frames(folder: Path, unfinished: bool = False) -> int:
    """Frames saved so far in the result files of ``folder`` (``unfinished``: of the runs
    without an outcome record)."""
    from sandbox.trackers.netcdf import ResultFileError, check_result_file

    total = 0
    for path in folder.glob("*.nc") if folder.exists() else []:
        if unfinished and path.with_suffix(".json").exists():
            continue
        try:
            total += check_result_file(path, allow_empty=True)["frames"]
        except ResultFileError:
            pass
    return total


def _under_way(folder: Path, frames: int = 3) -> int:
    """Runs of ``folder`` without an outcome record that have saved ``frames`` frames."""
    from sandbox.trackers.netcdf import ResultFileError, check_result_file

    running = 0
    for path in folder.glob("*.nc") if folder.exists() else []:
        if path.with_suffix(".json").exists():
            continue
        try:
            running += check_result_file(path, allow_empty=True)["frames"] >= frames
        except ResultFileError:
            pass
    return running


@pytest.mark.slow
def test_pool_sweep_needs_no_dask(tmp_path):
    path = write_sweep(
        tmp_path, {"vary": {"model.coefficients.a": [0.0151]}, "output": {"path": "o.nc"}}
    )
    # xarray imports dask (and distributed) itself whenever they are installed, so the check
    # is that the pool path works with both made unimportable
    code = (
        "import sys; sys.modules['dask'] = sys.modules['distributed'] = None\n"
        "from sandbox import sweep\n"
        f"ds = sweep.run({str(path)!r}, workers=1)\n"
        "assert ds['status'].values.tolist() == ['ok'], ds['status'].values\n"
        "assert sys.modules['dask'] is None and sys.modules['distributed'] is None\n"
        "print('no dask')"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0 and "no dask" in result.stdout, result.stderr


def test_resume_runs_an_errored_point_again_but_not_a_blowup():
    """An error is the code's or the machine's fault (e.g. the ENAMETOOLONG of a long
    point name, since fixed), not a result: --resume retries it; a blowup is a result."""
    from sandbox.sweep.folder import finished

    assert not finished(None, {"status": "error", "message": "OSError"})
    assert finished(None, {"status": "blowup", "t_end": 5.0})
