"""The ``sandbox`` command line end to end: exit codes, messages, files, resume, kill."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from conftest import run_cli

from sandbox import theory
from sandbox.yamlio import dump_yaml, read_yaml

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"

PLANE = {
    "geometry": {"kind": "plane", "Lx": 60.0, "Ly": 60.0},
    "grid": {"shape": [48, 48], "method": "spectral"},
    "model": {
        "equation": "eq43",
        "coefficients": {
            "gamma0": -0.08,
            "a": 0.0151,
            "c": 0.0095,
            "b": 0.01,
            "Gamma1": 0.01,
            "Gamma2": 0.0001,
        },
    },
    "initial": {"kind": "random", "amplitude": 0.1, "seed": 3},
    "solver": {"name": "etd1", "dt": 1.0},
    "time": {"t_end": 200, "save_every": 20},
    "trackers": {"progress": False},
    "output": {"path": "out/plane.nc"},
}


def write_scene(tmp_path: Path, name: str = "scene.yaml", **changes) -> Path:
    scene = read_yaml(dump_yaml(PLANE))
    for path, value in changes.items():
        *keys, last = path.split("__")
        target = scene
        for key in keys:
            target = target[key]
        target[last] = value
    file = tmp_path / name
    file.write_text(dump_yaml(scene))
    return file


def test_info_lists_geometries_methods_operators_solvers_equations():
    result = run_cli("info")
    assert result.returncode == 0, result.stderr
    for name in (
        "plane",
        "sphere",
        "torus",
        "surface_of_revolution",
        "spectral",
        "fd",
        "bilaplace",
        "curvature_laplace",
        "etdrk4",
        "stabilized",
        "eq34",
        "normal-form",
        "NetCDFWriter",
    ):
        assert name in result.stdout


def test_unknown_command_is_a_usage_error_without_traceback():
    result = run_cli("frobnicate")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "invalid choice" in result.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    ("changes", "needles"),
    [
        ({"solver__nme": "etd1"}, ["solver.nme", "did you mean 'name'"]),
        ({"solver__dt": "big"}, ["solver.dt", "'big'", "not a number"]),
        ({"geometry": {"kind": "sphere", "radius": -3}}, ["geometry.radius", "-3"]),
        ({"geometry": {"kind": "torus", "R1": 10, "R2": 20}}, ["geometry.R2", "20"]),
        ({"grid__shape": [16, 16]}, ["grid.shape", "points per pattern wavelength"]),
        ({"solver__name": "rk4"}, ["solver.name", "'rk4'", "etdrk4"]),
    ],
)
def test_validation_errors_exit_2_name_key_value_and_file(tmp_path, changes, needles):
    scene = write_scene(tmp_path, **changes)
    for command in ("validate", "run"):
        result = run_cli(command, str(scene), cwd=tmp_path)
        assert result.returncode == 2, result.stderr
        assert "Traceback" not in result.stderr
        assert str(scene) in result.stderr
        for needle in needles:
            assert needle in result.stderr
    assert not (tmp_path / "out").exists()  # nothing ran


@pytest.mark.slow  # > 4.5 s in the quick tier
def test_bad_expression_and_set_override_errors(tmp_path):
    scene = write_scene(tmp_path, initial={"kind": "expression", "expression": "cos(("})
    result = run_cli("validate", str(scene), cwd=tmp_path)
    assert result.returncode == 2 and "initial.expression" in result.stderr
    assert "Traceback" not in result.stderr
    scene = write_scene(tmp_path)
    result = run_cli("validate", str(scene), "--set", "solver.dt", cwd=tmp_path)
    assert result.returncode == 2 and "key.sub=value" in result.stderr
    result = run_cli("validate", str(scene), "--set", "solver.dt=0.5", cwd=tmp_path)
    assert result.returncode == 0 and "ok" in result.stdout


@pytest.mark.slow
def test_validate_a_sweep_file_and_refuse_an_output_with_its_true_cause(tmp_path):
    """Issue 19 as reported: validate took a sweep for a scene (9 problems: ``base: unknown
    key``, ...); run refused /proc/forbidden/x.nc with "the disk has 0 MiB free"."""
    result = run_cli("validate", str(EXPERIMENTS / "quickstart_sweep.yaml"), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "ok — a sweep of 12 runs: sigma_e 3 × radius 2 (with shape, kappa) × seed 2" in (
        result.stdout
    )
    assert "estimates in all: 12 runs, 108 frames, result files about " in result.stdout
    result = run_cli("run", str(EXPERIMENTS / "quickstart.yaml"), "-o", "/proc/forbidden/x.nc")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "free" not in result.stderr
    assert (
        "output '/proc/forbidden/x.nc': the folder '/proc/forbidden' does not exist and cannot "
        "be created: its nearest existing folder '/proc' is on the pseudo file system proc (as "
        "/proc and /sys are), where no files can be created; choose a folder on a disk"
    ) in result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # > 4.5 s in the quick tier
def test_run_writes_the_documented_file_and_plot(tmp_path):
    scene = write_scene(tmp_path)
    result = run_cli("run", str(scene), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        assert ds["u"].dims == ("time", "x", "y")
        assert ds.sizes["time"] == 11
        for name in ("energy", "amplitude", "rate_l2", "pattern"):
            assert ds[name].dims == ("time",)
        assert np.all(np.diff(ds["energy"].values) <= 1e-12)
        assert read_yaml(ds.attrs["config"])["solver"]["name"] == "etd1"
        assert ds.attrs["sandbox_version"] and ds.attrs["created"]
    result = run_cli("plot", "out/plane.nc", "-o", "plane.png", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "plane.png").stat().st_size > 10_000


@pytest.mark.slow
def test_same_seed_same_file_contents(tmp_path):
    scene = write_scene(tmp_path)
    for name in ("a.nc", "b.nc"):
        assert run_cli("run", str(scene), "-o", name, cwd=tmp_path).returncode == 0
    with xr.open_dataset(tmp_path / "a.nc") as a, xr.open_dataset(tmp_path / "b.nc") as b:
        for name in ("u", "energy", "amplitude", "rate_l2", "pattern"):
            np.testing.assert_array_equal(a[name].values, b[name].values)
        assert a.attrs["config"] == b.attrs["config"]


@pytest.mark.slow
def test_resume_matches_an_uninterrupted_run(tmp_path):
    scene = write_scene(tmp_path)
    assert run_cli("run", str(scene), "-o", "full.nc", cwd=tmp_path).returncode == 0
    first = run_cli("run", str(scene), "-o", "part.nc", "--set", "time.t_end=100", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    resumed = run_cli("run", str(scene), "-o", "part.nc", "--resume", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    with (
        xr.open_dataset(tmp_path / "full.nc") as full,
        xr.open_dataset(tmp_path / "part.nc") as part,
    ):
        np.testing.assert_allclose(part["time"].values, full["time"].values)
        np.testing.assert_allclose(part["u"].values, full["u"].values, rtol=0, atol=1e-12)
    other = write_scene(tmp_path, "other.yaml", solver__dt=0.5)
    mismatch = run_cli("run", str(other), "-o", "part.nc", "--resume", cwd=tmp_path)
    assert mismatch.returncode == 2 and "different scene" in mismatch.stderr


@pytest.mark.slow  # over 4 s in the quick tier
def test_blowup_exits_3_and_keeps_the_frames(tmp_path):
    scene = write_scene(
        tmp_path,
        model__coefficients={"gamma0": -0.08, "a": -1.0, "c": -1.0},
        time={"t_end": 500, "save_every": 0.5},
        initial={"kind": "random", "amplitude": 1.0, "seed": 1},
    )
    result = run_cli("run", str(scene), cwd=tmp_path)
    assert result.returncode == 3, result.stderr
    assert "Traceback" not in result.stderr
    for needle in ("t=", "step", "dt=", "Remedy", "keeps every saved frame"):
        assert needle in result.stderr
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        assert ds.sizes["time"] >= 2
        assert np.all(np.isfinite(ds["u"].values))


@pytest.mark.slow
def test_sigkill_leaves_a_readable_file(tmp_path):
    scene = write_scene(tmp_path, grid__shape=[64, 64], time={"t_end": 1e5, "save_every": 2.0})
    process = subprocess.Popen(
        [sys.executable, "-m", "sandbox.cli", "run", str(scene)],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    path = tmp_path / "out/plane.nc"
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline:
            time.sleep(0.3)
            if path.exists():
                with xr.open_dataset(path) as ds:
                    if ds.sizes["time"] >= 3:
                        break
        else:
            pytest.fail("the run wrote no frames within 60 s")
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL
    with xr.open_dataset(path) as ds:
        frames = ds.sizes["time"]
        assert frames >= 3
        assert np.all(np.isfinite(ds["u"].values))
        np.testing.assert_allclose(ds["amplitude"].values, np.ptp(ds["u"].values, axis=(1, 2)))


@pytest.mark.slow
def test_planar_normal_form_relaxes_to_the_hexagon_amplitude(tmp_path):
    """Eq. (64)/(65) from Eq. (71) on a commensurate box: U within 2 % of Eqs. (79), (72)."""
    result = run_cli("run", str(EXPERIMENTS / "planar_hexagons.yaml"), "-o", "hex.nc", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    nf = theory.normal_form(
        gamma0=-0.08, a=0.0151, b=8.7890625e-06, c=0.0095, Gamma1=0.009375, Gamma2=0.000117
    )
    expected = theory.hexagon_peak_to_peak(theory.hexagon_amplitude(nf["B"], nf["u_star"], nf["A"]))
    with xr.open_dataset(tmp_path / "hex.nc") as ds:
        assert str(ds["pattern"].values[-1]) == "hexagons"
        measured = float(ds["amplitude"].values[-1]) * float(nf["u_star"])
    assert measured == pytest.approx(expected, rel=0.02), (measured, expected)


@pytest.mark.slow
def test_fig_s1_scene_reaches_hexagons(tmp_path):
    """Fig. S1 (R/h = 80, lmax 127) from random data: hexagons, >= 85 % six-fold, Σ(6-z) = 12."""
    from sandbox.analysis import pattern

    result = run_cli(
        "run",
        str(EXPERIMENTS / "fig_s1_sphere_hexagons.yaml"),
        "-o",
        "s1.nc",
        "--set",
        "time.save_every=5000",
        "--set",
        "trackers.progress=false",
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(tmp_path / "s1.nc") as ds:
        assert float(ds["time"][-1]) == 20000
        report = pattern(ds)
        assert str(ds["pattern"].values[-1]) == "hexagons"
    assert report.pattern == "hexagons"
    assert report.six_fold_fraction >= 0.85, report.six_fold_fraction
    assert report.defect_charge == 12


@pytest.mark.slow  # over 4 s in the quick tier
def test_a_reader_that_goes_away_ends_the_command_without_a_traceback():
    """`sandbox info | head -1`: stdout closed before the command writes."""
    process = subprocess.Popen(
        [sys.executable, "-m", "sandbox.cli", "info"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    process.stdout.close()  # before the interpreter has even imported the sandbox
    stderr = process.stderr.read()
    assert process.wait(timeout=120) == 141  # 128 + SIGPIPE, as a shell tool reports
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr
    process.stderr.close()
