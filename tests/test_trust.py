"""The reliability matrix: results a researcher can trust without reading the code.

One parametrised table per class of failure (no code from data; no overwritten or mixed
files; honest reading; the same numbers every time; honest failures; YAML without
traps; resources; versions), each case a scene or a file a careless or a hostile user
could hand the sandbox. Subprocess tests where the behaviour is the process's own
(signals, locks, file size limits, injection, repeated runs); ``sandbox.cli.main``
in-process elsewhere. Under-resolution is tested in tests/test_resolution.py.
"""

from __future__ import annotations

import copy
import json
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import netCDF4
import numpy as np
import pde
import pytest
import xarray as xr
from conftest import run_cli

import geometries
import sandbox.solvers  # noqa: F401  (registers the solvers)
from sandbox.cli import main
from sandbox.models import SphereWrinklingPDE
from sandbox.solvers import NumericalBlowupError, registered
from sandbox.yamlio import dump_yaml, read_yaml

PLANE = {
    "geometry": {"kind": "plane", "Lx": 40.0, "Ly": 40.0},
    "grid": {"shape": [32, 32], "method": "spectral"},
    "model": {
        "equation": "eq43",
        "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095, "b": 0.01, "Gamma1": 0.01},
    },
    "initial": {"kind": "random", "amplitude": 0.1, "seed": 3},
    "solver": {"name": "etd1", "dt": 1.0},
    "time": {"t_end": 60, "save_every": 10},
    "trackers": {"progress": False},
    "output": {"path": "out/plane.nc"},
}
PAYLOAD = "__import__('os').system('touch MARKER')"


# --- helpers ---------------------------------------------------------------------------------
def scene_file(folder: Path, name: str = "scene.yaml", scene: dict | None = None, **changes):
    """A scene file from PLANE (or ``scene``) with ``a__b=value`` changes."""
    data = copy.deepcopy(PLANE if scene is None else scene)
    for path, value in changes.items():
        *keys, last = path.split("__")
        target = data
        for key in keys:
            target = target.setdefault(key, {})
        target[last] = value
    file = folder / name
    file.write_text(dump_yaml(data))
    return file


def run_main(capsys, monkeypatch, folder: Path, *args: str) -> tuple[int, str]:
    """``sandbox ARGS`` in this process (cwd ``folder``): exit status and stderr."""
    monkeypatch.chdir(folder)
    status = main(list(args))
    return status, capsys.readouterr().err


def assert_user_error(status: int, err: str, *needles: str) -> None:
    assert status == 2, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, (needle, err)


@pytest.fixture(scope="module")
def result_file(tmp_path_factory) -> Path:
    """A complete result file of the PLANE scene (read only: tests copy it)."""
    folder = tmp_path_factory.mktemp("result")
    scene = scene_file(folder)
    assert main(["run", str(scene), "-o", str(folder / "plane.nc")]) == 0
    return folder / "plane.nc"


def copy_of(path: Path, folder: Path, name: str = "copy.nc") -> Path:
    target = folder / name
    target.write_bytes(path.read_bytes())
    return target


def set_attributes(path: Path, **attributes: str) -> None:
    """Edit header attributes as a file of an older version holds them: without the
    header checksum (a file whose header was edited and kept its checksum is refused:
    tests/test_received.py)."""
    with netCDF4.Dataset(path, "a") as ds:
        for key, value in attributes.items():
            ds.setncattr(key, value)
        for key in ("header_checksum", "header_checksum_covers"):
            if key in ds.ncattrs():
                ds.delncattr(key)


# --- 1. no code runs from data ------------------------------------------------------------------
SPHERE_PROFILE = {"kind": "surface_of_revolution", "r": "4*sin(theta2)", "z": "4*cos(theta2)"}
INJECTIONS = [
    ("initial_expression", {"initial": {"kind": "expression", "expression": PAYLOAD}}),
    ("initial_lambda", {"initial": {"kind": "expression", "expression": "(lambda: 1)()"}}),
    ("initial_attribute", {"initial": {"kind": "expression", "expression": "x.__class__"}}),
    ("profile_r", {"geometry": {**SPHERE_PROFILE, "r": PAYLOAD}}),
    ("profile_z", {"geometry": {**SPHERE_PROFILE, "z": f"4*cos(theta2) + 0*{PAYLOAD}"}}),
    ("constant_name", {"geometry": {**SPHERE_PROFILE, "constants": {PAYLOAD: 1.0}}}),
    ("constant_value", {"geometry": {**SPHERE_PROFILE, "constants": {"a": PAYLOAD}}}),
    ("power_bomb", {"initial": {"kind": "expression", "expression": "9**9**9**9"}}),
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "change"), INJECTIONS, ids=[i[0] for i in INJECTIONS])
def test_scene_expressions_never_run_code(tmp_path, name, change):
    scene = copy.deepcopy(PLANE)
    scene.update(change)
    if change.get("geometry", {}).get("kind") == "surface_of_revolution":
        scene["grid"] = {"shape": [32, 16], "method": "fd"}
    file = scene_file(tmp_path, scene=scene)
    start = time.monotonic()
    for command in ("validate", "run"):
        result = run_cli(command, str(file), cwd=tmp_path)
        assert result.returncode == 2, result.stderr
        assert "Traceback" not in result.stderr
    assert time.monotonic() - start < 30
    assert not (tmp_path / "MARKER").exists()
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_yaml_tags_that_construct_objects_are_refused(tmp_path):
    text = dump_yaml(PLANE) + "extra: !!python/object/apply:os.system ['touch MARKER']\n"
    (tmp_path / "scene.yaml").write_text(text)
    result = run_cli("validate", "scene.yaml", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert not (tmp_path / "MARKER").exists()


HOSTILE_CONFIG = dump_yaml({**PLANE, "geometry": {**SPHERE_PROFILE, "r": PAYLOAD}})
HOSTILE_GRID = json.dumps(
    {"geometry": {**SPHERE_PROFILE, "r": PAYLOAD}, "shape": [32, 32], "method": "fd"}
)
RESULT_READERS = ["plot", "resume", "initial_file", "analysis"]


@pytest.mark.slow
@pytest.mark.parametrize("reader", RESULT_READERS)
def test_a_received_result_file_never_runs_code(tmp_path, result_file, reader):
    hostile = copy_of(result_file, tmp_path, "received.nc")
    set_attributes(hostile, config=HOSTILE_CONFIG, grid=HOSTILE_GRID)
    if reader == "plot":
        result = run_cli("plot", str(hostile), cwd=tmp_path)
    elif reader == "resume":
        result = run_cli(
            "run", str(scene_file(tmp_path)), "-o", str(hostile), "--resume", cwd=tmp_path
        )
    elif reader == "initial_file":
        scene = scene_file(tmp_path, initial={"kind": "file", "path": str(hostile)})
        result = run_cli("run", str(scene), cwd=tmp_path)
    else:
        code = (
            "import sys, xarray; from sandbox.analysis import grid_of\n"
            "from sandbox.trackers.netcdf import ResultFileError\n"
            "try:\n    grid_of(xarray.open_dataset(sys.argv[1]))\n"
            "except ResultFileError as e:\n    print(e, file=sys.stderr); sys.exit(2)\n"
        )
        result = subprocess.run(
            [sys.executable, "-c", code, str(hostile)], capture_output=True, text=True, cwd=tmp_path
        )
    # every reader rebuilds the surface from the header (plot draws the film in 3-D and its
    # map in arc length), so each refuses the expression as data, none evaluates it
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "MARKER").exists()


# --- 2. no silent overwrite, no mixing ----------------------------------------------------------
def test_an_existing_result_is_never_overwritten_unasked(tmp_path, capsys, monkeypatch):
    scene = scene_file(tmp_path)
    assert run_main(capsys, monkeypatch, tmp_path, "run", str(scene))[0] == 0
    before = (tmp_path / "out/plane.nc").read_bytes()
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene))
    assert_user_error(status, err, "out/plane.nc", "exists", "--overwrite", "--resume")
    assert (tmp_path / "out/plane.nc").read_bytes() == before
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene), "--overwrite")
    assert status == 0, err


@pytest.mark.parametrize(
    "case", ["scene_itself", "initial_file", "directory", "dev_null", "under_a_file", "both_flags"]
)
def test_outputs_that_would_lose_data_are_refused_before_work(
    tmp_path, capsys, monkeypatch, result_file, case
):
    initial = copy_of(result_file, tmp_path, "initial.nc")
    scene = scene_file(tmp_path, initial={"kind": "file", "path": str(initial)})
    (tmp_path / "folder.nc").mkdir()
    (tmp_path / "a_file").write_text("x")
    output, flags, needle = {
        "scene_itself": (str(scene), ["--overwrite"], "own input"),
        "initial_file": (str(initial), ["--overwrite"], "own input"),
        "directory": (str(tmp_path / "folder.nc"), [], "not a regular file"),
        "dev_null": ("/dev/null", ["--overwrite"], "not a regular file"),
        "under_a_file": (str(tmp_path / "a_file/out.nc"), [], "is a regular file"),
        "both_flags": (str(tmp_path / "x.nc"), ["--overwrite", "--resume"], "exclude"),
    }[case]
    kept = {p: p.read_bytes() for p in (scene, initial)}
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene), "-o", output, *flags)
    assert_user_error(status, err, needle)
    assert all(p.read_bytes() == data for p, data in kept.items())


# where an output cannot be written, the refusal names the true cause (sandbox.outputs)
UNWRITABLE = {
    "pseudo_file_system": (
        "/proc/forbidden/x.nc",
        [
            "output '/proc/forbidden/x.nc': the folder '/proc/forbidden' does not exist and "
            "cannot be created: its nearest existing folder '/proc' is on the pseudo file "
            "system proc",
            "choose a folder on a disk",
        ],
    ),
    "under_a_file": ("a_file/x.nc", ["'{tmp}/a_file' is a regular file", "choose a path in"]),
    "deep_under_a_file": ("a_file/sub/dir/x.nc", ["'{tmp}/a_file' is a regular file"]),
    "name_too_long": ("n" * 300 + ".nc", ["is 303 bytes long, more than the", "shorter name"]),
    "folder_name_too_long": ("d" * 300 + "/x.nc", ["is 300 bytes long", "shorter name"]),
    "path_too_long": (("p" * 200 + "/") * 21 + "x.nc", ["the path is", "choose a shorter path"]),
}


@pytest.mark.parametrize("case", sorted(UNWRITABLE))
def test_an_output_that_cannot_be_written_is_refused_with_its_cause(
    tmp_path, capsys, monkeypatch, case
):
    """Not "0 MiB free" for /proc: the cause, the path and the remedy; exit 2, nothing made."""
    output, needles = UNWRITABLE[case]
    scene = scene_file(tmp_path)
    (tmp_path / "a_file").write_text("x")
    before = sorted(tmp_path.iterdir())
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene), "-o", output)
    assert_user_error(status, err, *(n.replace("{tmp}", str(tmp_path)) for n in needles))
    assert "free" not in err and err.count("\n  - ") == 1, err
    assert sorted(tmp_path.iterdir()) == before


def _obey_permissions() -> None:
    """preexec_fn: as root (the tests run as root), drop CAP_DAC_OVERRIDE and
    CAP_DAC_READ_SEARCH from the bounding set, so that the command run after it obeys the
    permission bits as any user does (PR_CAPBSET_DROP; the command keeps root's uid)."""
    import ctypes

    if os.geteuid() != 0:
        return
    libc = ctypes.CDLL(None, use_errno=True)
    for capability in (1, 2):  # CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH
        if libc.prctl(24, capability, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP)")


@pytest.mark.slow
def test_a_folder_without_write_permission_is_named_as_such(tmp_path):
    """chmod 555 refuses a root whose capabilities to override it are dropped: a real
    attempt finds it (os.access says yes to root; it is not what decides)."""
    scene = scene_file(tmp_path)
    locked = tmp_path / "locked"
    locked.mkdir()
    (tmp_path / "read_only.nc").write_text("x")
    (tmp_path / "read_only.nc").chmod(0o444)
    locked.chmod(0o555)
    cases = {
        "locked/x.nc": (
            [],
            f"output 'locked/x.nc': cannot write in '{locked}': it is not writable "
            "(permission denied); choose a folder you can write to",
        ),
        "locked/new/x.nc": (
            [],
            f"output 'locked/new/x.nc': the folder '{locked}/new' does not exist and cannot "
            f"be created: its nearest existing folder '{locked}' is not writable (permission "
            "denied)",
        ),
        "read_only.nc": (
            ["--overwrite"],
            f"output 'read_only.nc': the file '{tmp_path}/read_only.nc' is not writable "
            "(permission denied)",
        ),
    }
    try:
        for output, (flags, needle) in cases.items():
            result = subprocess.run(
                [sys.executable, "-m", "sandbox.cli", "run", str(scene), "-o", output, *flags],
                cwd=tmp_path,
                capture_output=True,
                text=True,
                check=False,
                preexec_fn=_obey_permissions,
            )
            assert_user_error(result.returncode, result.stderr, needle)
        assert list(locked.iterdir()) == []
        assert (tmp_path / "read_only.nc").read_text() == "x"
    finally:
        locked.chmod(0o755)  # so that pytest can remove it


def test_a_read_only_file_system_is_named_as_such(tmp_path, capsys, monkeypatch):
    """No read-only mount can be made in a test: the failure is the one such a mount gives
    (EROFS, on creating the probe file)."""
    import errno

    import sandbox.outputs

    def read_only(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(sandbox.outputs.tempfile, "mkstemp", read_only)
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene_file(tmp_path)))
    assert_user_error(
        status,
        err,
        f"output 'out/plane.nc': the folder '{tmp_path}/out' does not exist and cannot be "
        f"created: its nearest existing folder '{tmp_path}' is on a read-only file system; "
        "choose a folder on a writable one",
    )


def test_plot_report_and_bench_outputs_name_the_cause(tmp_path, capsys, monkeypatch, result_file):
    (tmp_path / "a_file").write_text("x")
    xr.Dataset(attrs={"study": "wavelength"}).to_netcdf(tmp_path / "study.nc")
    cases = {  # savefig makes no folder; report and bench make theirs
        ("plot", str(result_file), "-o", "missing/x.png"): [
            "plot: the image 'missing/x.png': the folder "
            f"'{tmp_path}/missing' does not exist, and this command does not create folders; "
            f"create it first (mkdir -p '{tmp_path}/missing')"
        ],
        ("plot", str(result_file), "-o", "/proc/forbidden.png"): [
            "cannot write in '/proc': it is on the pseudo file system proc"
        ],
        ("report", "study.nc", "-o", "a_file/report"): [
            f"the report file 'a_file/report/study.wavelength.md': '{tmp_path}/a_file' is a "
            "regular file"
        ],
        ("report", "study.nc", "-o", "/proc/forbidden"): ["'/proc' is on the pseudo file system"],
        ("bench", "--quick", "--scenes", "plane", "-o", "/proc/forbidden"): [
            "sandbox bench: --out-dir '/proc/forbidden': the folder '/proc/forbidden' does not "
            "exist and cannot be created: its nearest existing folder '/proc' is on the pseudo"
        ],
        ("bench", "--quick", "--scenes", "plane", "-o", "a_file"): ["a_file' is a regular file"],
    }
    for args, needles in cases.items():
        status, err = run_main(capsys, monkeypatch, tmp_path, *args)
        assert_user_error(status, err, *needles)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "study.nc"]


@pytest.mark.slow
def test_two_runs_never_write_one_file(tmp_path):
    scene = scene_file(tmp_path, grid__shape=[64, 64], time={"t_end": 3000, "save_every": 10})
    first = subprocess.Popen(
        [sys.executable, "-m", "sandbox.cli", "run", str(scene)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        lock = tmp_path / "out/plane.nc.lock"
        deadline = time.monotonic() + 60
        while not (lock.exists() and lock.stat().st_size) and time.monotonic() < deadline:
            time.sleep(0.05)
        for flags in (["--overwrite"], ["--resume"]):
            second = run_cli("run", str(scene), *flags, cwd=tmp_path)
            assert second.returncode == 2, second.stderr
            assert f"process {first.pid}" in second.stderr, second.stderr
            assert "Traceback" not in second.stderr
    finally:
        _, err = first.communicate(timeout=120)
    assert first.returncode == 0, err
    assert not lock.exists()
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        np.testing.assert_array_equal(ds["time"].values, np.arange(0, 3001, 10.0))


def test_a_stale_lock_of_a_dead_process_is_taken_over(tmp_path, capsys, monkeypatch):
    scene = scene_file(tmp_path)
    (tmp_path / "out").mkdir()
    holder = {"host": "elsewhere", "pid": 999999, "started": "then", "command": "sandbox run"}
    (tmp_path / "out/plane.nc.lock").write_text(json.dumps(holder))
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene))
    assert status == 0, err
    assert not (tmp_path / "out/plane.nc.lock").exists()


# --- 3. honest reading ----------------------------------------------------------------------------
def _damaged(path: Path, folder: Path, damage: str) -> Path:
    target = copy_of(path, folder, f"{damage}.nc")
    data = target.read_bytes()
    if damage == "truncated":
        target.write_bytes(data[: len(data) - 3000])
    elif damage == "cut_in_last_record":
        target.write_bytes(data[: len(data) - 40])
    elif damage == "garbage":
        target.write_bytes(np.random.default_rng(1).bytes(len(data)))
    elif damage == "flipped":
        middle = len(data) - 4000
        target.write_bytes(data[:middle] + bytes([data[middle] ^ 0xFF]) + data[middle + 1 :])
    elif damage == "foreign":
        target.unlink()
        with netCDF4.Dataset(target, "w", format="NETCDF3_64BIT_OFFSET") as ds:
            ds.createDimension("x", 4)
            ds.createVariable("temperature", "f8", ("x",))[:] = 1.0
    elif damage == "empty":
        with netCDF4.Dataset(path) as source, netCDF4.Dataset(target, "w") as ds:
            ds.createDimension("time", None)
            for axis in ("x", "y"):
                ds.createDimension(axis, len(source.dimensions[axis]))
            ds.createVariable("time", "f8", ("time",))
            ds.createVariable("u", "f8", ("time", "x", "y"))
            ds.config = source.config
    return target


DAMAGES = {
    "truncated": "cut off",
    "cut_in_last_record": "checksum",
    "garbage": "not a readable netCDF",
    "flipped": "checksum",
    "foreign": "not a sandbox result",
    "empty": "no saved frame",
}


@pytest.mark.parametrize("damage", sorted(DAMAGES))
def test_damaged_files_are_errors_never_zeros(tmp_path, capsys, monkeypatch, result_file, damage):
    bad = _damaged(result_file, tmp_path, damage)
    scene = scene_file(tmp_path, initial={"kind": "file", "path": str(bad)})
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene))
    assert_user_error(status, err, "initial.path", DAMAGES[damage])
    status, err = run_main(capsys, monkeypatch, tmp_path, "plot", str(bad))
    assert_user_error(status, err, DAMAGES[damage])
    assert not (tmp_path / "out").exists()


def test_a_truncated_initial_file_fails_in_a_fresh_process(tmp_path, result_file):
    bad = _damaged(result_file, tmp_path, "truncated")
    scene = scene_file(tmp_path, initial={"kind": "file", "path": str(bad)})
    result = run_cli("run", str(scene), cwd=tmp_path)
    assert result.returncode == 2 and "cut off" in result.stderr, result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.parametrize(
    ("geometry", "shape", "needle"),
    [
        ({"kind": "plane", "Lx": 41.0, "Ly": 40.0}, [32, 32], "was computed on"),
        ({"kind": "plane", "Lx": 40.0, "Ly": 40.0}, [32, 48], "was computed on"),
        ({"kind": "sphere", "radius": 6.0}, [32, 32], "was computed on"),
    ],
)
def test_an_initial_file_from_another_geometry_or_grid_is_refused(
    tmp_path, capsys, monkeypatch, result_file, geometry, shape, needle
):
    scene = scene_file(
        tmp_path,
        geometry=geometry,
        grid={"shape": shape, "method": "spectral"},
        initial={"kind": "file", "path": str(result_file)},
    )
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene))
    assert_user_error(status, err, "initial.path", needle)


def test_an_initial_file_of_the_same_grid_continues_the_state(tmp_path, result_file):
    from sandbox.config import load_scene
    from sandbox.plan import make_plan
    from sandbox.trackers.netcdf import read_last_frame

    scene = load_scene(scene_file(tmp_path, initial={"kind": "file", "path": str(result_file)}))
    np.testing.assert_array_equal(make_plan(scene).state.data, read_last_frame(result_file)[1])


def test_resume_of_a_file_killed_before_its_first_frame_starts_afresh(
    tmp_path, capsys, monkeypatch, result_file
):
    scene = scene_file(tmp_path)
    (tmp_path / "out").mkdir()
    empty = _damaged(result_file, tmp_path, "empty")
    set_attributes(empty, config=dump_yaml(read_yaml(scene.read_text())))
    os.replace(empty, tmp_path / "out/plane.nc")
    from sandbox.config import load_scene

    set_attributes(tmp_path / "out/plane.nc", config=load_scene(scene).to_yaml())
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene), "--resume")
    assert status == 0, err
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        assert ds.sizes["time"] == 7


# --- 4. the same numbers every time ---------------------------------------------------------------
@pytest.mark.slow
def test_identical_adaptive_runs_with_progress_are_bitwise_equal(tmp_path):
    scene = scene_file(
        tmp_path,
        grid__shape=[48, 48],
        solver={"name": "etdrk2", "dt": 0.5, "adaptive": True, "rtol": 1e-4},
        time={"t_end": 400, "save_every": 20},
        trackers={"progress": True},
    )
    for name in ("a.nc", "b.nc"):
        result = run_cli("run", str(scene), "-o", name, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        assert "ETA" in result.stderr
    with xr.open_dataset(tmp_path / "a.nc") as a, xr.open_dataset(tmp_path / "b.nc") as b:
        for name in ("time", "u", "energy", "amplitude", "rate_l2", "checksum"):
            np.testing.assert_array_equal(a[name].values, b[name].values)
        np.testing.assert_array_equal(a["time"].values, np.arange(0, 401, 20.0))


def _final_state(solver: str, save_every: float, progress_every: float | None = None, **options):
    from pde.trackers.base import TrackerBase

    from sandbox.trackers import NetCDFWriter  # noqa: F401  (the trackers' module loads)
    from sandbox.trackers.interrupts import ScheduledInterrupts
    from sandbox.trackers.statistics import FrameStatistics

    class Frames(TrackerBase):
        def handle(self, field, t):
            FrameStatistics.compute(None, field, t, with_energy=False, with_rate=False)

    grid = geometries.Plane(40.0, 40.0).make_grid((32, 32))
    model = SphereWrinklingPDE(-0.08, 1 / 12, 0.0151, b=0.01, c=0.0095, Gamma1=0.01)
    state = pde.ScalarField(grid, 0.1 * np.random.default_rng(3).standard_normal(grid.shape))
    # about 430 steps of 0.7 to t = 300: most save and display times fall between two steps
    trackers = [Frames(ScheduledInterrupts(save_every, times=(300.0,)))]
    if progress_every is not None:
        trackers.append(Frames(progress_every))  # another tracker's times, as a display's
    return model.solve(state, 300.0, dt=0.7, solver=solver, tracker=trackers, **options).data


@pytest.mark.slow
@pytest.mark.parametrize(
    ("solver", "options"),
    [
        ("etd1", {}),
        ("etdrk4", {}),
        ("sbdf2", {}),
        ("stabilized", {}),
        ("etdrk2", {"adaptive": True}),
    ],
)
def test_saving_and_displaying_never_change_the_computation(solver, options):
    reference = _final_state(solver, 150.0, **options)
    np.testing.assert_array_equal(_final_state(solver, 5.0, **options), reference)
    np.testing.assert_array_equal(_final_state(solver, 7.3, 3.1, **options), reference)


def test_dt_longer_than_t_end_stops_at_t_end(tmp_path, capsys, monkeypatch):
    scene = scene_file(tmp_path, solver={"name": "etd1", "dt": 7.0}, time={"t_end": 5.0})
    assert run_main(capsys, monkeypatch, tmp_path, "run", str(scene))[0] == 0
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        assert float(ds["time"][-1]) == 5.0
        np.testing.assert_allclose(ds["time"].values, np.arange(0, 5.01, 0.25))


def test_a_reused_solver_equals_a_fresh_one_on_another_grid():
    model = SphereWrinklingPDE(-0.08, 1 / 12, 0.0151, c=0.0095)
    solver = registered()["etd1"](model)
    results = {}
    for n in (32, 48):
        grid = geometries.Plane(40.0, 40.0).make_grid((n, n))
        state = pde.ScalarField(grid, 0.1 * np.random.default_rng(3).standard_normal(grid.shape))
        reused = state.copy()
        solver.make_stepper(reused, 1.0)(reused, 0.0, 50.0)
        fresh = state.copy()
        registered()["etd1"](model).make_stepper(fresh, 1.0)(fresh, 0.0, 50.0)
        np.testing.assert_array_equal(reused.data, fresh.data)
        results[n] = reused.data
    assert results[32].shape != results[48].shape


# --- 5. honest failures -------------------------------------------------------------------------
def test_a_blowup_saves_the_last_state_with_its_own_time_and_step(tmp_path, capsys, monkeypatch):
    scene = scene_file(
        tmp_path,
        model__coefficients={"gamma0": -0.08, "a": -1.0, "c": -1.0},
        initial={"kind": "random", "amplitude": 1.0, "seed": 1},
        solver={"name": "etd1", "dt": 0.25},
        time={"t_end": 500, "save_every": 100},
        trackers={"progress": False, "resolution": False},
    )
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene))
    assert status == 3, err
    assert "the model itself grows without bound" in err and "c = -1" in err
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        t_last, u_last = float(ds["time"][-1]), ds["u"].values[-1]
    assert 0 < t_last < 100  # the state it holds, not the next save time
    step = round(t_last / 0.25)
    assert f"step {step} at t={t_last:.6g}" in err
    assert f"step {step + 1}" in err or f"step {step + 2}" in err
    assert np.all(np.isfinite(u_last)) and np.abs(u_last).max() <= 1e6
    # the saved state is the run's own: stepping it once more fails the same way
    grid = geometries.Plane(40.0, 40.0).make_grid((32, 32))
    model = SphereWrinklingPDE(-0.08, 1 / 12, -1.0, c=-1.0)
    with pytest.raises(NumericalBlowupError):
        model.solve(pde.ScalarField(grid, u_last), 2.0, dt=0.25, solver="etd1", tracker=None)


@pytest.mark.parametrize(
    ("initial", "needle"),
    [
        ({"kind": "random", "amplitude": 1e10}, "above solver.max_amplitude"),
        ({"kind": "expression", "expression": "log(x - 100)"}, "not finite"),
        ({"kind": "expression", "expression": "sqrt(-1 - x)"}, "not finite"),
        ({"kind": "expression", "expression": "1e300*1e300"}, "not finite"),
    ],
)
def test_bad_initial_states_are_refused_before_work(tmp_path, capsys, monkeypatch, initial, needle):
    scene = scene_file(tmp_path, initial=initial)
    for command in ("validate", "run"):
        status, err = run_main(capsys, monkeypatch, tmp_path, command, str(scene))
        assert_user_error(status, err, "initial", needle)
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_sigint_and_sigterm_save_close_and_say_how_to_resume(tmp_path, signum, status):
    scene = scene_file(
        tmp_path,
        grid__shape=[64, 64],
        solver={"name": "etd1", "dt": 0.1},
        time={"t_end": 20000, "save_every": 5},
    )
    process = subprocess.Popen(
        [sys.executable, "-m", "sandbox.cli", "run", str(scene)],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    path = tmp_path / "out/plane.nc"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        time.sleep(0.2)
        if path.exists():
            with netCDF4.Dataset(path) as ds:
                if len(ds.dimensions["time"]) >= 3:
                    break
    process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    assert process.returncode == status, err
    assert "Traceback" not in err and "--resume" in err
    with xr.open_dataset(path) as ds:
        t_stop = float(ds["time"][-1])
        frames = ds.sizes["time"]
    assert f"at t={t_stop:.6g}" in err
    assert round(t_stop / 0.1) == pytest.approx(t_stop / 0.1, abs=1e-6)  # a step's own state
    assert not (tmp_path / "out/plane.nc.lock").exists()
    resumed = run_cli(
        "run", str(scene), "--resume", "--set", f"time.t_end={t_stop + 20}", cwd=tmp_path
    )
    assert resumed.returncode == 0, resumed.stderr
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] > frames and float(ds["time"][-1]) == t_stop + 20


@pytest.mark.slow
def test_a_full_disk_ends_with_a_message_and_a_resumable_file(tmp_path):
    scene = scene_file(tmp_path, grid__shape=[64, 64], time={"t_end": 200, "save_every": 2})

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (400_000, 400_000))

    result = subprocess.run(
        [sys.executable, "-m", "sandbox.cli", "run", str(scene)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        preexec_fn=limit,
        check=False,
    )
    assert result.returncode == 1, (result.returncode, result.stderr)
    assert "cannot write frame" in result.stderr and "Traceback" not in result.stderr
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        frames = ds.sizes["time"]
        assert frames >= 2 and np.all(np.isfinite(ds["u"].values))
    resumed = run_cli("run", str(scene), "--resume", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        assert float(ds["time"][-1]) == 200 and ds.sizes["time"] == 101


def _user_error_cases(folder: Path, result_file: Path) -> dict[str, list[str]]:
    good = scene_file(folder, "good.yaml")
    (folder / "latin1.yaml").write_bytes(dump_yaml(PLANE).encode() + b"# caf\xe9\n")
    (folder / "a_folder.yaml").mkdir()
    (folder / "list.yaml").write_text("- 1\n- 2\n")
    (folder / "broken.yaml").write_text("geometry: {kind: plane\n")
    (folder / "garbage.nc").write_bytes(b"CDF\x02" + b"\x00" * 100)
    profile = {**SPHERE_PROFILE, "r": "a*sin(theta2)", "z": "a*cos(theta2)"}
    scenes = {
        "bad_constants": scene_file(
            folder, "c.yaml", geometry={**profile, "constants": {"a": "four"}}
        ),
        "constants_not_a_map": scene_file(folder, "m.yaml", geometry={**profile, "constants": 4}),
        "huge_grid": scene_file(folder, "h.yaml", grid={"shape": [60000, 60000]}),
        "bad_range": scene_file(folder, "r.yaml", geometry={**profile, "theta2_range": "all"}),
        "string_radius": scene_file(folder, "s.yaml", geometry={"kind": "sphere", "radius": "5"}),
        "list_kind": scene_file(folder, "k.yaml", geometry={"kind": ["plane"]}),
        "list_solver": scene_file(folder, "l.yaml", solver={"name": ["etd1"]}),
    }
    return {
        "non_utf8": ["validate", str(folder / "latin1.yaml")],
        "missing_file": ["validate", str(folder / "missing.yaml")],
        "directory_as_scene": ["validate", str(folder / "a_folder.yaml")],
        "not_a_mapping": ["validate", str(folder / "list.yaml")],
        "yaml_syntax": ["validate", str(folder / "broken.yaml")],
        "set_without_value": ["validate", str(good), "--set", "solver.dt"],
        "set_empty_key": ["validate", str(good), "--set", "=1"],
        "set_double_dot": ["validate", str(good), "--set", "solver..dt=1"],
        "set_bad_yaml": ["validate", str(good), "--set", "solver.dt=[1"],
        "set_through_a_value": ["validate", str(good), "--set", "solver.dt.x=1"],
        **{name: ["run", str(path)] for name, path in scenes.items()},
        "plot_garbage": ["plot", str(folder / "garbage.nc")],
        "plot_missing": ["plot", str(folder / "missing.nc")],
        "plot_over_its_result": ["plot", str(result_file), "-o", str(result_file), "--overwrite"],
        "resume_missing": ["run", str(good), "--resume", "-o", str(folder / "none.nc")],
    }


USER_ERRORS = [
    "non_utf8",
    "missing_file",
    "directory_as_scene",
    "not_a_mapping",
    "yaml_syntax",
    "set_without_value",
    "set_empty_key",
    "set_double_dot",
    "set_bad_yaml",
    "set_through_a_value",
    "bad_constants",
    "constants_not_a_map",
    "huge_grid",
    "bad_range",
    "string_radius",
    "list_kind",
    "list_solver",
    "plot_garbage",
    "plot_missing",
    "plot_over_its_result",
    "resume_missing",
]


@pytest.mark.parametrize("case", USER_ERRORS)
def test_every_user_error_is_exit_2_without_traceback(
    tmp_path, capsys, monkeypatch, result_file, case
):
    args = _user_error_cases(tmp_path, result_file)[case]
    status, err = run_main(capsys, monkeypatch, tmp_path, *args)
    assert_user_error(status, err)
    assert err.startswith("sandbox: ") and len(err.strip()) > 20


# --- 6. YAML without traps ----------------------------------------------------------------------
YAML_CASES = [
    ("solver:\n  rtol: 1e-4\n", lambda s: s["solver"]["rtol"] == 1e-4),
    ("solver:\n  max_amplitude: 1.0e50\n", lambda s: s["solver"]["max_amplitude"] == 1e50),
    ("solver:\n  stabilization: off\n", lambda s: s["solver"]["stabilization"] == "off"),
    ("solver:\n  stabilization: 'off'\n", lambda s: s["solver"]["stabilization"] == "off"),
    ("output:\n  path: no\n", lambda s: s["output"]["path"] == "no"),
    ("output:\n  path: on.nc\n", lambda s: s["output"]["path"] == "on.nc"),
]


@pytest.mark.parametrize(("text", "check"), YAML_CASES, ids=[c[0].strip() for c in YAML_CASES])
def test_yaml_12_reads_numbers_as_numbers_and_words_as_words(tmp_path, text, check):
    from sandbox.config import load_scene

    base = {k: v for k, v in PLANE.items() if k not in ("solver", "output")}
    (tmp_path / "s.yaml").write_text(dump_yaml(base) + text)
    assert check(load_scene(tmp_path / "s.yaml").config)


@pytest.mark.parametrize(
    ("override", "expected"),
    [("solver.rtol=1e-4", 1e-4), ("solver.stabilization=off", "off"), ("time.t_end=2e3", 2000.0)],
)
def test_set_values_are_yaml_12(tmp_path, override, expected):
    from sandbox.config import load_scene

    scene = load_scene(scene_file(tmp_path), [override])
    section, key = override.split("=")[0].split(".")
    assert scene[section][key] == expected


YAML_ERRORS = [
    ("duplicate", "solver: {name: etd1}\nsolver: {name: sbdf2}\n", "duplicate key"),
    ("false_string", "trackers: {progress: 'false'}\n", "trackers.progress: 'false'"),
    ("true_length", "geometry: {kind: plane, Lx: true, Ly: 40}\n", "Lx=True"),
    ("string_number", "solver: {name: etd1, dt: '0.5'}\n", "solver.dt: '0.5'"),
    ("yes_bool", "trackers: {progress: yes}\n", "trackers.progress: 'yes'"),
    ("float_seed", "initial: {kind: random, seed: 1.5}\n", "initial.seed: 1.5"),
]


@pytest.mark.parametrize(("name", "text", "needle"), YAML_ERRORS, ids=[c[0] for c in YAML_ERRORS])
def test_yaml_values_are_checked_not_coerced(tmp_path, capsys, monkeypatch, name, text, needle):
    base = read_yaml(dump_yaml(PLANE))
    head = read_yaml(text.split("\n")[0] + "\n") if name == "duplicate" else read_yaml(text)
    for key in head:
        base.pop(key, None)
    (tmp_path / "s.yaml").write_text(dump_yaml(base) + text)
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", "s.yaml")
    assert_user_error(status, err, needle)


def test_an_unknown_key_does_not_hide_the_other_problems(tmp_path, capsys, monkeypatch):
    """Nor those of its round: each section alone first (an unknown key, a bad t_end),
    then, once they pass, the plugin's parameters (geometry.Lx) and the cross checks."""
    scene = scene_file(tmp_path, solver__nme="etd1", time__t_end=-5, geometry__Lx="wide")
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", str(scene))
    assert_user_error(status, err, "solver.nme", "time.t_end: -5", "2 problem(s)")
    assert "geometry.Lx" not in err
    scene = scene_file(tmp_path, "round2.yaml", geometry__Lx="wide")
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", str(scene))
    assert_user_error(status, err, "geometry.Lx", "1 problem(s)")


# --- 7. resources -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"grid__shape": [40000, 40000]}, "of memory"),
        ({"solver": {"name": "etd1", "dt": 1e-8}, "time": {"t_end": 1000}}, "steps"),
        ({"time": {"t_end": 1e6, "save_every": 1}}, "frames"),
        ({"grid__shape": [10**6, 8]}, "points along an axis"),
    ],
)
def test_limits_are_checked_before_work(tmp_path, capsys, monkeypatch, changes, needle):
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "run", str(scene_file(tmp_path, **changes))
    )
    assert_user_error(status, err, needle)
    assert not (tmp_path / "out").exists()


def test_oversized_and_alias_bomb_files_are_refused(tmp_path, capsys, monkeypatch):
    (tmp_path / "big.yaml").write_text(dump_yaml(PLANE) + "#" * (1 << 21) + "\n")
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", "big.yaml")
    assert_user_error(status, err, "bytes")
    lines = ["a: &a [x, x, x, x, x, x, x, x, x, x]"]
    lines += [
        f"{k}: &{k} [{', '.join([f'*{p}'] * 10)}]"
        for p, k in zip("abcdefgh", "bcdefghi", strict=True)
    ]
    (tmp_path / "bomb.yaml").write_text("\n".join(lines) + "\n")
    start = time.monotonic()
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", "bomb.yaml")
    assert_user_error(status, err, "alias")
    assert time.monotonic() - start < 10


def test_the_disk_estimate_refuses_a_file_that_cannot_fit(tmp_path, capsys, monkeypatch):
    import sandbox.experiment

    monkeypatch.setattr(sandbox.experiment, "free_disk", lambda path: 1000)
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene_file(tmp_path)))
    assert_user_error(status, err, "frames", "free")


def test_the_eta_extrapolates_the_pace_after_set_up():
    from sandbox.trackers import ProgressLine

    tracker = ProgressLine(stream=open(os.devnull, "w"))
    grid = geometries.Plane(10.0, 10.0).make_grid((8, 8))
    field = pde.ScalarField(grid, 0.0)
    tracker.initialize(field, {"controller": {"t_start": 0.0, "t_end": 100.0}})
    tracker._wall_start -= 50.0  # fifty seconds of set-up before the first step
    tracker.line(field, 0.0)
    tracker._first = (tracker._first[0] - 10.0, 0.0)  # then ten seconds for t = 0 … 10
    line = tracker.line(field, 10.0)
    assert "ETA 01:30" in line, line  # 90 s more, not the 540 s set-up would extrapolate to


# --- 8. results record what computed them -------------------------------------------------------
def test_results_record_the_versions_and_the_platform(result_file):
    with xr.open_dataset(result_file) as ds:
        attributes = ds.attrs
    for name in (
        "sandbox_version",
        "py_pde_version",
        "numba_version",
        "numpy_version",
        "scipy_version",
        "ducc0_version",
        "netCDF4_version",
        "netcdf_library_version",
        "python_version",
        "platform",
    ):
        assert attributes.get(name), name
    assert attributes["numpy_version"] == np.__version__
    assert attributes["python_version"] == ".".join(map(str, sys.version_info[:3]))


def test_resume_accepts_a_file_of_an_older_version_without_the_newer_keys(
    tmp_path, capsys, monkeypatch
):
    from sandbox.config import load_scene

    scene = scene_file(tmp_path)
    assert run_main(capsys, monkeypatch, tmp_path, "run", str(scene))[0] == 0
    older = load_scene(scene).config
    older["trackers"].pop("resolution")
    older["grid"].pop("resolution_check")
    set_attributes(tmp_path / "out/plane.nc", config=dump_yaml(older))
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "run", str(scene), "--resume", "--set", "time.t_end=80"
    )
    assert status == 0, err
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        assert float(ds["time"][-1]) == 80
