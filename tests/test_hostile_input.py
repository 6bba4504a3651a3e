"""Hostile and careless input, second pass (issue 25 items 2, 4 and 5).

- one error path for every command: a closed or full stdout/stderr ends a command with
  141 or its own status, never a traceback; an output of ``plot``, ``report``, ``bench``
  or ``sweep`` that cannot be written is refused before any work (exit 2, the path, the
  cause, the remedy); an OSError that escapes a command is "cannot write PATH: reason";
- limits on the many: run counts, seeds, generated ranges, workers, continuation stages,
  schedulers that are not dask's, runs that cannot write;
- validation that predicts the run: sizes and metrics of surfaces, amplitudes, adaptive
  steps, NaN times and budgets, ``%YAML`` directives, duplicate values; every remedy a
  message suggests is itself valid (following it is tested where it can be).

Each case asserts the exit status, the message's key, value and remedy, and that no
traceback reached stderr. The helpers and fixtures are those of tests/test_trust.py,
tests/test_sweep.py and tests/test_received.py. SIGHUP: tests/test_trust.py; locks:
tests/test_locking.py; received files: tests/test_received.py.
"""

from __future__ import annotations

import contextlib
import errno
import http.server
import io
import os
import resource
import shlex
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import test_received
import test_trust
import xarray as xr
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from test_received import combined
from test_sweep import write_sweep
from test_trust import _obey_permissions, assert_user_error, run_main, scene_file

from sandbox import sweep
from sandbox.cli import main
from sandbox.config import SceneError, load_scene
from sandbox.values import MAX_GENERATED, value_list
from sandbox.yamlio import YAMLError, read_yaml

result_file = test_trust.result_file  # the fixtures: a PLANE result file (module-scoped),
files = test_received.files  # small result files of a sphere of radius 10 and 90
REVOLUTION = {"kind": "surface_of_revolution", "r": "a*sin(theta2)", "z": "a*cos(theta2)"}
FD_GRID = {"shape": [32, 16], "method": "fd"}
LONG = "n" * 300
NOT_UTF8 = os.fsdecode(b"\xff")  # the name bytes b'\xff' as argv gives them (surrogateescape)


# --- item 2: the command's own streams ----------------------------------------------------------
class _BrokenPipe(io.TextIOBase):
    """A stdout whose reader has gone away."""

    def write(self, text: str) -> int:
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    def writable(self) -> bool:
        return True


def _stream(kind: str):
    if kind == "full":
        return open("/dev/full", "w")  # closed by the test
    if kind == "closed":
        return None  # as Python sets sys.stdout when descriptor 1 was closed (>&-)
    return _BrokenPipe()


@pytest.mark.parametrize(
    ("kind", "needle"),
    [
        ("full", "stdout failed: No space left on device; what the command printed is lost"),
        ("closed", "stdout is closed; what the command printed is lost"),
        ("broken_pipe", None),  # a pipe's reader that left: silent, as a shell tool
    ],
    ids=["dev_full", "closed", "broken_pipe"],
)
def test_a_stdout_that_fails_ends_the_command_with_141(tmp_path, capsys, monkeypatch, kind, needle):
    stream = _stream(kind)
    monkeypatch.setattr(sys, "stdout", stream)
    try:
        status, err = run_main(capsys, monkeypatch, tmp_path, "validate", str(scene_file(tmp_path)))
        assert status == 141, err
        assert "Traceback" not in err
        assert (needle in err) if needle else err == ""
        # an error keeps its own status: 2, and its message on stderr
        status, err = run_main(capsys, monkeypatch, tmp_path, "validate", "missing.yaml")
        assert_user_error(status, err, "missing.yaml", "cannot read the file")
    finally:
        if stream is not None:
            with contextlib.suppress(OSError):  # what is left in its buffer cannot be written
                stream.close()


@pytest.mark.slow  # two of its cases over 4 s in the quick tier
@pytest.mark.parametrize(
    ("stdout", "stderr", "status", "needle"),
    [
        ("closed", "pipe", 141, "stdout is closed; what the command printed is lost (the files"),
        ("/dev/full", "pipe", 141, "stdout failed: No space left on device"),
        pytest.param("closed", "closed", 141, None, marks=pytest.mark.slow),
        pytest.param("pipe", "/dev/full", 0, None, marks=pytest.mark.slow),
    ],
    ids=["stdout_closed", "stdout_dev_full", "both_closed", "stderr_dev_full"],
)
def test_run_with_a_closed_or_full_stream_writes_its_file(tmp_path, stdout, stderr, status, needle):
    """`sandbox run s.yaml >&-` (the README promises 141) and `> /dev/full`: the result
    file is complete, no traceback (an AttributeError traceback before)."""
    scene = scene_file(tmp_path)
    closed = [fd for fd, mode in ((1, stdout), (2, stderr)) if mode == "closed"]
    with open("/dev/full", "w") as full:
        streams = {"pipe": subprocess.PIPE, "/dev/full": full, "closed": None}
        result = subprocess.run(
            [sys.executable, "-m", "sandbox.cli", "run", str(scene), "-o", "r.nc"],
            cwd=tmp_path,
            stdout=streams[stdout],
            stderr=streams[stderr],
            text=True,
            preexec_fn=lambda: [os.close(fd) for fd in closed],
            check=False,
        )
    assert result.returncode == status, result.stderr
    if stderr == "pipe":
        assert "Traceback" not in result.stderr and needle in result.stderr, result.stderr
    with xr.open_dataset(tmp_path / "r.nc") as ds:
        assert ds.sizes["time"] == 7 and np.all(np.isfinite(ds["u"].values))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.nc", "scene.yaml"]


# --- item 2: outputs that cannot be written, for every command ----------------------------------
def _outputs(folder: Path, result: Path, study: Path) -> dict[str, tuple[list[str], list[str]]]:
    (folder / "a_file").write_text("x")
    (folder / "folder.png").mkdir()
    (folder / "report").mkdir()
    (folder / "report/study.wavelength.md").write_text("an older report")
    (folder / "occupied/study.wavelength.csv").mkdir(parents=True)
    (folder / "bench_out/bench.nc").mkdir(parents=True)
    r, s = str(result), str(study)
    (folder / "a_result.nc").write_bytes(result.read_bytes())

    def sweep_to(output: str) -> str:
        name = f"sweep{len(list(folder.glob('sweep*.yaml')))}.yaml"
        return str(
            write_sweep(
                folder, {"vary": {"geometry.Lx": [40]}, "output": {"path": output}}, name=name
            )
        )

    bench = ["bench", "--quick", "--scenes", "plane", "--solvers", "etd1", "-o"]
    under = f"'{folder}/a_file' is a regular file, so nothing can be created under it"
    return {
        "plot_under_a_file": (
            ["plot", r, "-o", "a_file/x.png"],
            ["plot: the image 'a_file/x.png'", under, "choose a path in a folder"],
        ),
        "plot_long_name": (
            ["plot", r, "-o", LONG + ".png"],
            ["is 304 bytes long, more than the 255", "choose a shorter name"],
        ),
        "plot_not_utf8": (
            ["plot", r, "-o", NOT_UTF8 + ".png"],
            ["plot: the image '\\udcff.png'", "is not UTF-8 text", "choose a UTF-8 name"],
        ),
        "plot_existing_file": (
            ["plot", r, "-o", "a_file"],
            ["plot: 'a_file' exists; use --overwrite to replace it, or -o another file"],
        ),
        "plot_onto_a_folder": (
            ["plot", r, "-o", "folder.png", "--overwrite"],
            ["plot: 'folder.png' is not a regular file"],
        ),
        "report_under_a_file": (
            ["report", s, "-o", "a_file/sub"],
            ["the report file 'a_file/sub/study.wavelength.md'", under],
        ),
        "report_long_name": (
            ["report", s, "-o", LONG],
            ["is 300 bytes long, more than the 255", "choose a shorter name"],
        ),
        "report_not_utf8": (
            ["report", s, "-o", NOT_UTF8],
            ["the report file '\\udcff/study.wavelength.md'", "choose a UTF-8 name"],
        ),
        "report_existing_file": (
            ["report", s, "-o", "report"],
            ["report/study.wavelength.md", "exists; pass --overwrite to replace it"],
        ),
        "report_onto_a_folder": (
            ["report", s, "-o", "occupied", "--overwrite"],
            [
                "the report file 'occupied/study.wavelength.csv' is not a regular file; "
                "remove it or choose another folder (-o)"
            ],
        ),
        "bench_under_a_file": (
            [*bench, "a_file/sub"],
            ["sandbox bench: --out-dir 'a_file/sub'", under, "choose a path in a folder"],
        ),
        "bench_long_name": (
            [*bench, LONG],
            ["sandbox bench: --out-dir", "is 300 bytes long", "choose a shorter name"],
        ),
        "bench_not_utf8": (
            [*bench, NOT_UTF8],
            ["sandbox bench: --out-dir '\\udcff'", "is not UTF-8 text", "choose a UTF-8 name"],
        ),
        "bench_onto_a_folder": (  # found after the runs before: "cannot write ...: Is a dir"
            [*bench, "bench_out"],
            [
                "sandbox bench: --out-dir 'bench_out': 'bench_out/bench.nc' exists and is not "
                "a regular file, so the bench cannot write it; remove it, or choose another"
            ],
        ),
        "sweep_under_a_file": (
            ["sweep", sweep_to("a_file/s.nc")],
            ["output.path: the run folder 'a_file/s'", under, "choose a path in a folder"],
        ),
        "sweep_long_name": (
            ["sweep", sweep_to(LONG + ".nc")],
            ["output.path: the run folder", "is 300 bytes long", "choose a shorter name"],
        ),
        "sweep_not_utf8": (
            ["sweep", sweep_to(NOT_UTF8 + ".nc")],
            ["output.path: the run folder '\\udcff'", "is not UTF-8 text", "a UTF-8 name"],
        ),
        "sweep_onto_a_result_file": (
            ["sweep", sweep_to("a_result.nc"), "--yes"],
            [
                "output.path: 'a_result.nc' exists and is not the combined file of a sweep; "
                "choose another output.path"
            ],
        ),
        "run_not_utf8": (
            ["run", str(scene_file(folder)), "-o", NOT_UTF8 + ".nc"],
            ["output '\\udcff.nc'", "is not UTF-8 text", "choose a UTF-8 name"],
        ),
    }


OUTPUTS = [
    "plot_under_a_file",
    "plot_long_name",
    "plot_not_utf8",
    "plot_existing_file",
    "plot_onto_a_folder",
    "report_under_a_file",
    "report_long_name",
    "report_not_utf8",
    "report_existing_file",
    "report_onto_a_folder",
    "bench_under_a_file",
    "bench_long_name",
    "bench_not_utf8",
    "bench_onto_a_folder",
    "sweep_under_a_file",
    "sweep_long_name",
    "sweep_not_utf8",
    "sweep_onto_a_result_file",
    "run_not_utf8",
]


@pytest.mark.parametrize("case", OUTPUTS)
def test_an_output_that_cannot_be_written_is_refused_before_work(
    tmp_path, capsys, monkeypatch, result_file, files, case
):
    (tmp_path / "in").mkdir()
    study = combined(tmp_path / "in", [files["sphere"], files["sphere90"]])
    args, needles = _outputs(tmp_path, result_file, study)[case]
    before = sorted(tmp_path.rglob("*"))
    start = time.monotonic()
    status, err = run_main(capsys, monkeypatch, tmp_path, *args)
    assert_user_error(status, err, *needles)
    assert err.startswith("sandbox"), err
    assert sorted(tmp_path.rglob("*")) == before  # nothing made, nothing replaced
    assert (tmp_path / "report/study.wavelength.md").read_text() == "an older report"
    assert time.monotonic() - start < 3  # refused before the work (bench: before any run)
    assert (tmp_path / "a_result.nc").read_bytes() == result_file.read_bytes()


def test_plot_makes_no_folder_and_its_mkdir_remedy_works(
    tmp_path, capsys, monkeypatch, result_file
):
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "plot", str(result_file), "-o", "new dir/x.png"
    )
    assert_user_error(
        status,
        err,
        f"plot: the image 'new dir/x.png': the folder '{tmp_path}/new dir' does not exist, and "
        "this command does not create folders; create it first (mkdir -p ",
    )
    argv = shlex.split(err.split("create it first (")[1].rsplit(")", 1)[0])
    assert argv == ["mkdir", "-p", f"{tmp_path}/new dir"]  # runnable as it stands
    os.makedirs(argv[2])
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "plot", str(result_file), "-o", "new dir/x.png"
    )
    assert status == 0, err
    assert (tmp_path / "new dir/x.png").stat().st_size > 10_000


def test_report_makes_its_missing_folder(tmp_path, capsys, monkeypatch, files):
    study = combined(tmp_path, [files["sphere"], files["sphere90"]])
    status, err = run_main(capsys, monkeypatch, tmp_path, "report", str(study), "-o", "new/deeper")
    assert status == 0, err
    assert sorted(p.name for p in (tmp_path / "new/deeper").iterdir()) == [
        "study.wavelength.csv",
        "study.wavelength.md",
        "study.wavelength.png",
    ]


@pytest.mark.parametrize(
    ("command", "target", "error", "needle"),
    [
        ("run", "sandbox.experiment.run_scene", errno.ENOSPC, "cannot write '{x}': No space"),
        ("plot", "sandbox.plotting.plot_result", errno.EROFS, "cannot write '{x}': Read-only"),
        ("report", "sandbox.studies.pages.write_report", errno.EDQUOT, "cannot write '{x}': Disk"),
        ("bench", "sandbox.bench.run_bench", errno.EFBIG, "cannot write '{x}': File too large"),
        ("sweep", "sandbox.sweep.run", errno.ENAMETOOLONG, "cannot write '{x}': File name too"),
        ("plot", "sandbox.plotting.plot_result", errno.EIO, "cannot use '{x}': Input/output"),
    ],
    ids=["run", "plot", "report", "bench", "sweep", "plot_read"],
)
def test_an_os_error_of_any_command_is_one_line_and_exit_2(
    tmp_path, capsys, monkeypatch, result_file, files, command, target, error, needle
):
    """What no check before the work can find (a disk that fills, a quota, a file-size
    limit) is 'cannot write PATH: reason' from every command, never a traceback."""
    import importlib

    module, name = target.rsplit(".", 1)
    where = str(tmp_path / "x.out")

    def fails(*args, **kwargs):
        raise OSError(error, os.strerror(error), where)

    monkeypatch.setattr(importlib.import_module(module), name, fails)
    study = combined(tmp_path, [files["sphere"], files["sphere90"]])
    args = {
        "run": ["run", str(scene_file(tmp_path))],
        "plot": ["plot", str(result_file), "-o", "p.png"],
        "report": ["report", str(study), "-o", "rep"],
        "bench": ["bench", "--quick", "--scenes", "plane"],
        "sweep": ["sweep", str(_sweep(tmp_path, {"geometry.Lx": [40]}))],
    }[command]
    status, err = run_main(capsys, monkeypatch, tmp_path, *args)
    assert_user_error(status, err, needle.format(x=where))
    assert err.count("\n") == 1, err  # one line


@pytest.mark.slow
@pytest.mark.parametrize("command", ["plot", "report", "bench", "sweep", "sweep_dry_run"])
def test_a_read_only_folder_is_named_by_every_command(tmp_path, result_file, files, command):
    """chmod 555 as a user meets it (root's override capabilities dropped: test_trust)."""
    locked = tmp_path / "locked"
    locked.mkdir()
    study = combined(tmp_path, [files["sphere"], files["sphere90"]])
    path = write_sweep(tmp_path, {"vary": {"geometry.Lx": [40]}, "output": {"path": "locked/s.nc"}})
    args, needle = {
        "plot": (
            ["plot", str(result_file), "-o", "locked/x.png"],
            "plot: the image 'locked/x.png'",
        ),
        "report": (["report", str(study), "-o", "locked"], "the report file 'locked/study."),
        "bench": (["bench", "--quick", "--scenes", "plane", "-o", "locked"], "--out-dir 'locked'"),
        "sweep": (["sweep", str(path)], "output.path: the run folder 'locked/s'"),
        "sweep_dry_run": (["sweep", str(path), "--dry-run"], "the run folder 'locked/s'"),
    }[command]
    locked.chmod(0o555)
    try:
        result = subprocess.run(
            [sys.executable, "-m", "sandbox.cli", *args],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            check=False,
            preexec_fn=_obey_permissions,
        )
        assert_user_error(result.returncode, result.stderr, needle, f"'{locked}'", "not writable")
        assert "(permission denied); choose a folder you can write to" in result.stderr
        assert list(locked.iterdir()) == []
    finally:
        locked.chmod(0o755)


# --- item 4: limits on the many -----------------------------------------------------------------
def _sweep(folder: Path, vary=None, **data) -> Path:
    return write_sweep(folder, {"vary": vary or {}, "output": {"path": "s.nc"}, **data})


@pytest.mark.parametrize("command", ["sweep", "validate"])
def test_a_million_runs_are_refused_without_yes_with_the_count(
    tmp_path, capsys, monkeypatch, command
):
    axis = {"linspace": [30, 50, 1000]}
    path = _sweep(tmp_path, {"geometry.Lx": axis, "geometry.Ly": axis})
    start = time.monotonic()
    status, err = run_main(capsys, monkeypatch, tmp_path, command, str(path))
    assert_user_error(
        status,
        err,
        str(path),
        "vary/repeat: 1000000 runs (Lx 1000 × Ly 1000) are more than the 10000 a sweep runs "
        "without confirmation; give fewer values (or seeds), or confirm with --yes (or "
        "--max-runs 1000000)",
    )
    assert time.monotonic() - start < 3  # counted, not expanded
    assert not (tmp_path / "s").exists()


def test_more_runs_than_any_sweep_may_have_are_refused_even_with_yes(tmp_path, capsys, monkeypatch):
    path = _sweep(
        tmp_path,
        {"geometry.Lx": {"linspace": [30, 50, 1000]}, "geometry.Ly": {"linspace": [30, 50, 1001]}},
    )
    status, err = run_main(capsys, monkeypatch, tmp_path, "sweep", str(path), "--yes")
    assert_user_error(
        status,
        err,
        "vary/repeat: 1001000 runs (Lx 1000 × Ly 1001) are more than the 1000000 a sweep may "
        "have; give fewer values (or seeds), or split the study into several sweeps",
    )
    assert "--yes" not in err.split("1001)")[1]  # no remedy that would not work


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        (
            {"repeat": 1_000_000_000},
            "repeat: 1000000000 seeds are more than the 1000000 runs a sweep may have; give "
            "fewer seeds",
        ),
        (
            {"vary": {"geometry.Lx": {"linspace": [30, 50, 10_000_000]}}},
            "vary.geometry.Lx: {linspace: [30, 50, 10000000]} must be {linspace: [a, b, n]} "
            "with finite numbers a, b and an integer n from 1 to 1000000",
        ),
        (
            {"vary": {"geometry.Lx": {"logspace": [1, 400, 3]}}},
            "vary.geometry.Lx: {logspace: [1, 400, 3]} gives values beyond the largest float "
            "(10**308); give smaller exponents",
        ),
        (
            {"vary": {"geometry.Lx": {"linspace": [30, 50, True]}}},
            "an integer n from 1 to 1000000",
        ),
    ],
    ids=["repeat_1e9", "linspace_1e7", "logspace_overflow", "n_true"],
)
def test_seeds_and_generated_ranges_are_bounded(tmp_path, capsys, monkeypatch, data, needle):
    """Issue 25: `repeat: 1000000000` was refused as "choose a smaller grid.shape"; the
    refused key is no longer also "no varied key; give vary" (it was given)."""
    path = write_sweep(tmp_path, {"output": {"path": "s.nc"}, **data})
    start = time.monotonic()
    status, err = run_main(capsys, monkeypatch, tmp_path, "sweep", str(path))
    assert_user_error(status, err, needle, "1 problem(s)")
    assert "grid.shape" not in err and "no varied key" not in err
    assert time.monotonic() - start < 3


def test_the_max_runs_remedy_is_itself_valid(tmp_path, capsys, monkeypatch):
    path = _sweep(tmp_path, {"geometry.Lx": [36, 40, 44]})
    status, err = run_main(capsys, monkeypatch, tmp_path, "sweep", str(path), "--max-runs", "2")
    assert_user_error(status, err, "3 runs (Lx 3) are more than the 2", "--yes (or --max-runs 3)")
    for flags in (["--max-runs", "3"], ["--yes"]):
        status = main(["sweep", str(path), *flags, "--dry-run"])
        out, err = capsys.readouterr()
        assert status == 0, err
        assert "3 runs (Lx 3); combined file s.nc" in out
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", str(path), "--max-runs", "0")
    assert_user_error(status, err, "--max-runs: 0 must be an integer >= 1")
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize(
    ("values", "needle"),
    [
        ([1, 1.0], "the value 1.0 appears more than once (1 and 1.0 are the same value)"),
        ([0.01, 0.02, 1e-2], "the value 0.01 appears more than once; give each value once"),
        ([[32, 32], [48, 48], [32.0, 32]], "the value [32.0, 32] appears more than once; give"),
        (["x*y", "x-y"], "the values x*y and x-y give the same run name 'x-y'; write one of"),
    ],
    ids=["int_and_float", "exponent", "shape", "same_run_name"],
)
def test_duplicate_values_after_normalisation_are_refused_with_the_key(
    tmp_path, capsys, monkeypatch, values, needle
):
    key = {str: "initial.expression", list: "grid.shape"}.get(
        type(values[0]), "model.coefficients.b"
    )
    path = _sweep(tmp_path, {key: values})
    for command in ("sweep", "validate"):
        status, err = run_main(capsys, monkeypatch, tmp_path, command, str(path))
        assert_user_error(status, err, f"  - vary.{key}: ", needle, "1 problem(s)")
    assert not (tmp_path / "s").exists()


NUMBERS = st.one_of(
    st.integers(-3, 3),
    st.sampled_from([0.5, 1.0, 2.0, -1.0, 0.1, 0.1 + 1e-13, 3.0, 1e-12]),
    st.floats(-4, 4, allow_nan=False, width=16),
)


@settings(max_examples=150, deadline=None)
@given(st.lists(NUMBERS, min_size=1, max_size=6))
def test_any_value_list_is_refused_exactly_where_two_values_read_alike(values):
    """A value names a run: two values the scene reads alike (1 and 1.0) or whose file
    names clash (12 significant digits) are one run, refused with the key; other lists
    pass this check (the sweep stops at its unreadable base, before any point)."""
    from sandbox.sweep.spec import _format

    with pytest.raises(SceneError) as info:
        sweep.load(
            {"base": 5, "vary": {"model.coefficients.b": values}, "output": {"path": "o.nc"}}
        )
    repeated = [p for p in info.value.problems if "appears more than once" in p]
    alike = len({float(v) for v in values}) < len(values)
    clash = len({_format(v) for v in values}) < len(values)
    assert bool(repeated) == (alike or clash), (values, info.value.problems)
    for problem in repeated:
        assert problem.startswith("vary.model.coefficients.b: the value ")
        assert problem.endswith("give each value once")


@settings(max_examples=200, deadline=None)
@given(
    st.sampled_from(["linspace", "logspace", "geomspace", "range"]),
    st.lists(
        st.one_of(
            st.floats(allow_nan=True, allow_infinity=True),
            st.integers(-5, 50),
            st.sampled_from([MAX_GENERATED + 1, 10**9, 2**64]),
            st.booleans(),
            st.text(max_size=3),
            st.none(),
        ),
        max_size=4,
    ),
)
@example("linspace", [0.0, 2**64, 1])  # found by CI: numpy took 2**64 as an object
@example("linspace", [0.0, 10**400, 3])  # an integer beyond the floats
def test_any_generated_range_is_values_or_a_problem_naming_its_key(form, args):
    problems: list[str] = []
    values = value_list("vary.x", {form: args}, problems)
    if values is None:
        assert len(problems) == 1 and problems[0].startswith("vary.x: "), problems
    else:
        assert not problems and 1 <= len(values) <= MAX_GENERATED
        assert all(isinstance(v, float) and np.isfinite(v) for v in values)
        assert len(values) == args[2]


def test_workers_are_capped_at_the_cores_and_the_memory(monkeypatch):
    import sandbox.resources
    from sandbox.sweep import executors

    monkeypatch.setattr(executors, "default_workers", lambda: 2)
    monkeypatch.setattr(sandbox.resources, "available_memory", lambda: 4 * 2**30)
    assert executors.worker_cap(1000) == (2, "the 2 core(s) this process may use")
    assert executors.worker_cap(None) == (2, "")
    assert executors.worker_cap(1) == (1, "")
    assert executors.worker_cap(1000, 3 * 2**30) == (
        1,
        "the memory: 1 run(s) of about 3.0 GiB each fit in the 4.0 GiB available",
    )
    assert executors.worker_cap(2, 2 * 2**30) == (2, "")
    assert executors.ProcessPool(1000).workers == 2  # no process is started before a submit


def test_dask_workers_beyond_the_cores_are_capped_with_a_message(tmp_path, capsys, monkeypatch):
    from sandbox.sweep import executors

    monkeypatch.setattr(executors, "default_workers", lambda: 2)
    path = _sweep(tmp_path, {"geometry.Lx": [36, 40]})
    monkeypatch.chdir(tmp_path)
    status = main(["sweep", str(path), "--dask-workers", "1000", "--dry-run"])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert "sandbox: --dask-workers 1000: 2 used, at most the 2 core(s) this process may use" in err
    assert "2 runs (Lx 2)" in out and "Traceback" not in err
    status, err = run_main(capsys, monkeypatch, tmp_path, "sweep", str(path), "--workers", "-3")
    assert_user_error(status, err, "--workers: -3 must be an integer >= 1")


@pytest.mark.slow
def test_a_thousand_workers_on_two_runs_are_capped_and_said(tmp_path):
    path = _sweep(tmp_path, {"geometry.Lx": [36, 40]})
    result = subprocess.run(
        [sys.executable, "-m", "sandbox.cli", "sweep", str(path), "--workers", "1000"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    cores = len(os.sched_getaffinity(0))
    assert (
        f"{cores} worker(s), not the 1000 asked for: at most the {cores} core(s) this process "
        "may use"
    ) in result.stderr
    assert (
        "2 runs (Lx 2), 2 to run: about " in result.stderr and "result files about" in result.stderr
    )
    assert "Traceback" not in result.stderr


def _continuation(folder: Path, n: int) -> Path:
    values = {"linspace": [0.0151, 0.02, n]}
    return scene_file(
        folder,
        time={"save_every": 1},  # no t_end: the stages set it
        protocol={
            "continuation": {
                "key": "model.coefficients.a",
                "values": values,
                "until": "time",
                "t_max": 1,
            }
        },
    )


def test_a_million_continuation_stages_are_refused(tmp_path, capsys, monkeypatch):
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "run", str(_continuation(tmp_path, 10**6))
    )
    assert_user_error(
        status,
        err,
        "protocol.continuation.values: 1000000 stages are more than the 10000 a run may have; "
        "step the values more coarsely, or split the continuation into runs of at most 10000 "
        "stages",
    )
    assert not (tmp_path / "out").exists()


def test_the_stage_limit_is_where_it_says(tmp_path, capsys, monkeypatch):
    """A continuation of MAX_STAGES stages validates (the remedy is valid), one more does
    not (MAX_STAGES lowered to 3 here: 10 000 stages take a minute to validate)."""
    import sandbox.plan

    monkeypatch.setattr(sandbox.plan, "MAX_STAGES", 3)  # where the scene's checks read it
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "validate", str(_continuation(tmp_path, 3))
    )
    assert status == 0, err
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "validate", str(_continuation(tmp_path, 4))
    )
    assert_user_error(status, err, "4 stages are more than the 3", "at most 3 stages")


@pytest.mark.slow
def test_a_sweep_whose_runs_cannot_write_says_why(tmp_path):
    """A file-size limit: the runs stay pending, and the sweep says why (it said nothing)."""
    path = _sweep(tmp_path, {"geometry.Lx": [36, 40]})

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (40_000, 40_000))

    result = subprocess.run(
        [sys.executable, "-m", "sandbox.cli", "sweep", str(path), "--workers", "1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        preexec_fn=limit,
        check=False,
        timeout=120,
    )
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    assert "2 run(s) left pending: ResultWriteError: " in result.stderr
    assert f"{tmp_path}/s/Lx=36.nc: cannot write frame" in result.stderr
    assert "File too large" in result.stderr
    assert f"continue with: sandbox sweep {path} --resume" in result.stderr


# --- item 4: a scheduler that is not dask's -----------------------------------------------------
class _Server:
    """A local TCP server on 127.0.0.1 (no network) that answers as ``behaviour`` says."""

    def __init__(self, behaviour: str):
        self.behaviour = behaviour
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        self.sock.settimeout(0.1)
        while not self.stop.is_set():
            try:
                connection, _ = self.sock.accept()
            except (TimeoutError, OSError):
                continue
            with connection:
                if self.behaviour == "banner":
                    connection.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
                elif self.behaviour == "short":
                    connection.sendall(b"\x10\x00")
                if self.behaviour == "silent":
                    self.stop.wait(30)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=5)
        self.sock.close()


@pytest.fixture
def server(request):
    made = _Server(request.param)
    yield made
    made.close()


@pytest.mark.parametrize(
    ("server", "needle"),
    [
        ("silent", "did not answer with the dask protocol within 0.5 s (it accepts connections"),
        ("banner", "answers, but not with the dask protocol (its first bytes: b'HTTP/1.1 400 Bad"),
        ("closes", "closed the connection without the dask protocol's greeting"),
        ("short", "closed the connection without the dask protocol's greeting"),
    ],
    indirect=["server"],
)
def test_a_scheduler_that_does_not_speak_dask_is_refused_with_its_address(server, needle):
    from sandbox.sweep.executors import probe_scheduler

    address = f"tcp://127.0.0.1:{server.port}"
    start = time.monotonic()
    with pytest.raises(SceneError) as info:
        probe_scheduler(address, timeout=0.5)
    assert time.monotonic() - start < 3
    assert info.value.source == "--scheduler"
    (problem,) = info.value.problems
    assert problem.startswith(address) and needle in problem, problem


@pytest.mark.parametrize(
    ("address", "needle"),
    [
        ("tcp://127.0.0.1:{closed}", "cannot reach the scheduler at tcp://127.0.0.1:{closed}: "),
        ("tcp://127.0.0.1:99999", "'tcp://127.0.0.1:99999' is not a scheduler address; give "),
        ("tcp://:8786", "'tcp://:8786' is not a scheduler address; give tcp://HOST:PORT"),
        ("127.0.0.1:http", "'127.0.0.1:http' is not a scheduler address"),
    ],
    ids=["closed_port", "port_too_large", "no_host", "port_not_a_number"],
)
def test_a_scheduler_address_that_cannot_be_one_is_refused(address, needle):
    from sandbox.sweep.executors import probe_scheduler

    with socket.create_server(("127.0.0.1", 0)) as sock:
        closed = sock.getsockname()[1]  # a port nobody listens on once it is closed
    with pytest.raises(SceneError) as info:
        probe_scheduler(address.format(closed=closed), timeout=2)
    assert needle.format(closed=closed) in info.value.problems[0], info.value.problems


@pytest.mark.slow
def test_sweep_at_a_web_server_is_refused_within_ten_seconds(tmp_path, capsys, monkeypatch):
    """Issue 25: `--scheduler` at a port that answers HTTP hung over 100 s without a word."""
    web = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=web.serve_forever, daemon=True)
    thread.start()
    try:
        address = f"tcp://127.0.0.1:{web.server_address[1]}"
        path = _sweep(tmp_path, {"geometry.Lx": [40]})
        start = time.monotonic()
        status, err = run_main(
            capsys, monkeypatch, tmp_path, "sweep", str(path), "--scheduler", address
        )
        assert time.monotonic() - start < 15
        assert_user_error(
            status,
            err,
            f"--scheduler: 1 problem(s):\n  - {address} did not answer with the dask protocol "
            "within 10 s",
            "is it the scheduler's port, not its dashboard's or another server's?",
        )
        assert not (tmp_path / "s").exists()
    finally:
        web.shutdown()
        web.server_close()


# --- item 5: validation that predicts the run ---------------------------------------------------
STOPS_AT_1_3 = "pi/(pi - 2*sin(1.3))*(theta2 - sin(theta2 - 1.3) - sin(1.3))"
"""s(θ2): 0 at 0, π at π, increasing, ds/dθ2 = 0 at θ2 = 1.3 only (between the samples)."""
GEOMETRIES = {
    "constant_1e308": (
        {**REVOLUTION, "constants": {"a": 1e308}},
        [
            "geometry.constants: surface_of_revolution: constants={'a': 1e+308} make the "
            "profile r='a*sin(theta2)', z='a*cos(theta2)' reach a size of 1e+308 h; expected "
            "sizes from 1e-06 to 1e+12 h"
        ],
    ),
    "constant_1e-300": (
        {**REVOLUTION, "constants": {"a": 1e-300}},
        ["geometry.constants:", "reach a size of 1e-300 h; expected sizes from 1e-06 to 1e+12 h"],
    ),
    "degenerate_metric": (
        {**REVOLUTION, "z": "a*cos(theta2)**3", "constants": {"a": 10.0}},
        [
            "z='a*cos(theta2)**3': the metric is singular at theta2=1.5708 inside theta2_range",
            "so g22 = r'^2 + z'^2 vanishes; give a regular profile, whose derivative is nowhere "
            "zero inside the range (e.g. r: a*sin(theta2), z: a*cos(theta2))",
        ],
    ),
    "degenerate_metric_between_samples": (  # a sphere whose speed d/dθ2 is 0 at 1.3 only
        {
            "kind": "surface_of_revolution",
            "r": f"a*sin({STOPS_AT_1_3})",
            "z": f"a*cos({STOPS_AT_1_3})",
            "constants": {"a": 10.0},
        },
        ["the metric is singular at theta2=1.3 inside", "g22 = r'^2 + z'^2 vanishes"],
    ),
    "sphere_radius_1e160": (
        {"kind": "sphere", "radius": 1e160},
        [
            "geometry.radius: sphere: radius=1e+160 is invalid; expected a length from 1e-06 to "
            "1e+12 (in units of the film thickness h)"
        ],
    ),
    "torus_R1_1e160": (
        {"kind": "torus", "R1": 1e160, "R2": 1.0},
        ["geometry.R1: torus: R1=1e+160 is invalid; expected a length from 1e-06 to 1e+12"],
    ),
    "plane_Lx_1e-300": (
        {"kind": "plane", "Lx": 1e-300, "Ly": 40.0},
        ["geometry.Lx: plane: Lx=1e-300 is invalid; expected a length from 1e-06 to 1e+12"],
    ),
}


@pytest.mark.parametrize("case", sorted(GEOMETRIES))
def test_a_surface_that_would_overflow_or_degenerate_is_refused(
    tmp_path, capsys, monkeypatch, case
):
    """Issue 25: LinAlgError (1e308, 1e-300), exit 0 with an energy of 5.4e29 (cos³),
    OverflowError (1e160); now exit 2 before anything is built or written."""
    geometry, needles = GEOMETRIES[case]
    grid = FD_GRID if geometry["kind"] == "surface_of_revolution" else {"shape": [32, 16]}
    scene = scene_file(tmp_path, geometry=geometry, grid=grid)
    for command in ("validate", "run"):
        start = time.monotonic()
        status, err = run_main(capsys, monkeypatch, tmp_path, command, str(scene))
        assert_user_error(status, err, str(scene), *needles)
        assert "LinAlgError" not in err and "Overflow" not in err
        assert time.monotonic() - start < 3
    assert not (tmp_path / "out").exists()


def test_the_regular_profile_the_metric_message_suggests_is_valid(tmp_path):
    """The example of the message, with the constant of the refused scene: a sphere."""
    scene = scene_file(
        tmp_path,
        geometry={"kind": "surface_of_revolution", "r": "a*sin(theta2)", "z": "a*cos(theta2)"}
        | {"constants": {"a": 10.0}},
        grid={**FD_GRID, "resolution_check": False},  # the geometry is what is checked here
    )
    assert load_scene(scene)["geometry"]["z"] == "a*cos(theta2)"


@pytest.mark.parametrize("name", ["r", "z"])
def test_a_derivative_too_large_names_its_profile(tmp_path, capsys, monkeypatch, name):
    """Issue 25: attributed to 'geometry.the derivative of …' instead of 'geometry.r'."""
    product = "*".join(f"sin({k}*theta2)" for k in range(1, 40))
    profile = {**REVOLUTION, "constants": {"a": 4.0}}
    profile[name] = f"{profile[name]} + 0.0001*{product}"
    scene = scene_file(tmp_path, geometry=profile, grid=FD_GRID)
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", str(scene))
    assert_user_error(status, err, f"  - geometry.{name}: surface_of_revolution: {name}='")
    assert "with respect to theta2 is too large: over 50000 nodes" in err
    assert "geometry.the" not in err


def test_an_amplitude_beyond_float64_and_its_remedies(tmp_path, capsys, monkeypatch):
    """Issue 25: initial 1e300 with max_amplitude 1e308 gave an OverflowError and an empty
    file. Each remedy the messages give is followed until the run works."""
    huge = scene_file(
        tmp_path,
        initial={"kind": "random", "amplitude": 1e300},
        solver={"name": "etd1", "dt": 1.0, "max_amplitude": 1e308},
    )
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(huge))
    assert_user_error(
        status,
        err,
        "solver.max_amplitude: 1e+308 is above 1e+50, where the cubic terms of the models and "
        "the energy overflow float64; give at most 1e+50 (default 1e6)",
    )
    at_limit = scene_file(
        tmp_path,
        initial={"kind": "random", "amplitude": 1e300},
        solver={"name": "etd1", "dt": 1.0, "max_amplitude": 1e50},
    )
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(at_limit))
    assert_user_error(
        status,
        err,
        "initial: the initial state (random) has max |u| = 3.9e+300, above solver."
        "max_amplitude=1e+50; lower it (initial.amplitude; solver.max_amplitude can be at "
        "most 1e+50)",
    )
    assert "raise solver.max_amplitude" not in err  # it cannot be raised further
    lowered = scene_file(
        tmp_path,
        initial={"kind": "expression", "expression": "1e49*cos(2*pi*x/40)"},
        solver={"name": "etdrk4", "dt": 1.0, "max_amplitude": 1e50},
        time={"t_end": 10, "save_every": 5},
    )
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(lowered), "-o", "r.nc")
    assert status == 0, err
    assert "Traceback" not in err and "overflow" not in err.lower()
    with xr.open_dataset(tmp_path / "r.nc") as ds:  # at 1e99 (the old limit 1e100): inf
        assert np.all(np.isfinite(ds["energy"].values)) and ds.sizes["time"] == 3
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("solver", "needle"),
    [
        (
            {"dt": 1e-17},
            "solver.dt: 1e-17 is below 1e-08, the smallest first adaptive step (100 × the "
            "solvers' dt_min 1e-10, room for the controller to halve it); give dt >= 1e-08",
        ),
        (
            {"dt": 1.0, "dt_max": 1e-17},
            "solver.dt_max: 1e-17 is below 1e-08, the smallest adaptive step (100 × the "
            "solvers' dt_min 1e-10); give dt_max >= 1e-08, or leave it out (no upper bound)",
        ),
        (
            {"dt": 1.0, "dt_max": 1e-8},
            "solver.dt_max: 1e-08 needs at least 6e+09 steps to t_end=60; at most 1e+09 (raise "
            "dt_max, or leave it out)",
        ),
    ],
    ids=["first_step_1e-17", "dt_max_1e-17", "dt_max_too_many_steps"],
)
def test_adaptive_steps_that_cannot_advance_are_refused(
    tmp_path, capsys, monkeypatch, solver, needle
):
    """Issue 25: adaptive from dt 1e-17 stayed at its first frame and ignored SIGTERM;
    dt_max = 1e-17 did the same after that was fixed (found here)."""
    scene = scene_file(tmp_path, solver={"name": "etdrk2", "adaptive": True, **solver})
    start = time.monotonic()
    for command in ("validate", "run"):
        status, err = run_main(capsys, monkeypatch, tmp_path, command, str(scene))
        assert_user_error(status, err, needle)
    assert time.monotonic() - start < 3
    assert not (tmp_path / "out").exists()


def test_the_adaptive_floor_remedy_runs(tmp_path, capsys, monkeypatch):
    scene = scene_file(
        tmp_path,
        solver={"name": "etdrk2", "adaptive": True, "dt": 1e-8},
        time={"t_end": 1, "save_every": 0.5},
    )
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene))
    assert status == 0, err
    with xr.open_dataset(tmp_path / "out/plane.nc") as ds:
        assert float(ds["time"][-1]) == 1.0


@pytest.mark.parametrize(
    ("time_flag", "needle"),
    [
        ("--time=nan", "plot --time: nan is not a time; give a finite number (default: the last)"),
        ("--time=inf", "plot --time: inf is not a time; give a finite number"),
        ("--time=-inf", "plot --time: -inf is not a time; give a finite number"),
        ("--time=1e9", "plot --time: 1e+09 is outside the frames of"),
        ("--time=-5", "(t = 0 to 60); give a time in that range (the nearest frame is drawn)"),
    ],
)
def test_plot_times_that_are_not_frames_are_refused(
    tmp_path, capsys, monkeypatch, result_file, time_flag, needle
):
    """Issue 25: `plot --time nan` gave a KeyError."""
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "plot", str(result_file), "-o", "p.png", time_flag
    )
    assert_user_error(status, err, needle)
    assert not (tmp_path / "p.png").exists()


@pytest.mark.parametrize("budget", ["-1", "0", "nan", "inf", "-inf"])
def test_bench_budgets_that_are_not_seconds_are_refused(tmp_path, capsys, monkeypatch, budget):
    """Issue 25: `bench --budget -1` exited 0 with a ratio of nan."""
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "bench", "--quick", "--scenes", "plane", f"--budget={budget}"
    )
    assert_user_error(
        status,
        err,
        f"sandbox bench: --budget: {float(budget)!r} must be a finite number of seconds > 0 "
        "(default 5 with --quick, else 180)",
    )
    assert list(tmp_path.iterdir()) == []


# --- item 5: %YAML directives -------------------------------------------------------------------
YAML_11 = "geometry: {kind: sphere, radius: 010}\n"  # 1.1: octal 8; 1.2: 10


@pytest.mark.parametrize("directive", ["%YAML 1.1", "%YAML 1.0", "%YAML 2.0", "%YAML\t1.1 # c"])
def test_a_yaml_directive_other_than_12_is_refused_and_12_is_the_remedy(
    tmp_path, capsys, monkeypatch, directive
):
    """Issue 25: `%YAML 1.1` was honoured (radius: 010 became 8, 1:30 became 90)."""
    text = scene_file(tmp_path, "base.yaml").read_text()
    (tmp_path / "s.yaml").write_text(f"{directive}\n---\n{text}")
    status, err = run_main(capsys, monkeypatch, tmp_path, "validate", "s.yaml")
    shown = " ".join(directive.split("#")[0].split())
    assert_user_error(
        status,
        err,
        f"s.yaml: 1 problem(s):\n  - the directive '{shown}' (line 1): scene and sweep files "
        "are read as YAML 1.2 only; remove the directive (or write %YAML 1.2)",
    )
    for remedy in (text, f"%YAML 1.2\n---\n{text}"):  # both remedies validate
        (tmp_path / "s.yaml").write_text(remedy)
        status, err = run_main(capsys, monkeypatch, tmp_path, "validate", "s.yaml")
        assert status == 0, err


def test_a_yaml_11_sweep_file_is_refused_too(tmp_path, capsys, monkeypatch):
    path = _sweep(tmp_path, {"geometry.Lx": [36, 40]})
    path.write_text("%YAML 1.1\n---\n" + path.read_text())
    status, err = run_main(capsys, monkeypatch, tmp_path, "sweep", str(path), "--dry-run")
    assert_user_error(status, err, "the directive '%YAML 1.1' (line 1)", "YAML 1.2 only")
    status, err = run_main(
        capsys,
        monkeypatch,
        tmp_path,
        "validate",
        str(scene_file(tmp_path)),
        "--set",
        "solver.name=%YAML 1.1",
    )
    assert_user_error(status, err, "--set 'solver.name=%YAML 1.1': the value is the directive")


def test_a_yaml_12_directive_reads_yaml_12():
    assert read_yaml("%YAML 1.2\n---\n" + YAML_11) == {"geometry": {"kind": "sphere", "radius": 10}}
    data = read_yaml("%YAML 1.2\n---\na: 1:30\nb: off\nc: 0x1f\n")
    assert data == {"a": "1:30", "b": "off", "c": 31}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.sampled_from(["%YAML", "%YAML ", "%YAML\t", "%YAML  ", "\ufeff%YAML ", "%YAM", "%TAG "]),
    st.one_of(
        st.sampled_from(["1.1", "1.2", "1.0", "1.3", "01.1", "1.1.0", "1.10", "2", " 1.1"]),
        st.text(st.characters(blacklist_categories=["Cs"]), max_size=8),
    ),
    st.sampled_from(["\n", "\r\n", "\r", "\x85", "\u2028"]),
)
def test_no_directive_line_makes_a_file_mean_yaml_11(head, version, newline):
    """Whatever follows ``%YAML`` on the first line, the file reads as YAML 1.2 (010 is 10,
    1:30 a string, off a word) or is refused with a YAMLError naming the line."""
    text = f"{head}{version}{newline}---{newline}a: 010{newline}b: 1:30{newline}c: off{newline}"
    try:
        data = read_yaml(text)
    except YAMLError as err:
        assert "line" in str(err) or "YAML" in str(err), err
        return
    assert data == {"a": 10, "b": "1:30", "c": "off"}, (text, data)


# --- item 5: remedies that are themselves valid -------------------------------------------------
def test_the_remedy_for_a_cut_off_run_file_keeps_its_frames_and_runs(
    tmp_path, capsys, monkeypatch, result_file
):
    """Issue 25: a cut-off file offered only --overwrite (throwing its frames away)."""
    scene = scene_file(tmp_path)
    data = result_file.read_bytes()
    (tmp_path / "my run.nc").write_bytes(data[: len(data) - 3000])
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "run", str(scene), "-o", "my run.nc", "--resume"
    )
    assert_user_error(
        status, err, "--resume: my run.nc: frame 6 (of 7)", "or replace it with --overwrite"
    )
    command = err.split("move it aside (")[1].split(":")[0]
    assert command == "mv 'my run.nc' 'my run.nc.damaged'"
    argv = shlex.split(command)  # runnable as it stands (the name has a space)
    os.rename(tmp_path / argv[1], tmp_path / argv[2])
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene), "-o", "my run.nc")
    assert status == 0, err
    with (
        netCDF4.Dataset(tmp_path / "my run.nc.damaged") as aside,
        xr.open_dataset(result_file) as whole,
    ):
        np.testing.assert_array_equal(aside["u"][:5], whole["u"].values[:5])  # kept


def test_the_remedy_for_a_damaged_combined_file_rebuilds_it(tmp_path, capsys, monkeypatch):
    """Issue 25: it said "choose another output.path" (recomputing every run); deleting
    the combined file is enough, and the message says so as a runnable command."""
    from sandbox.sweep import folder

    monkeypatch.chdir(tmp_path)
    path = write_sweep(
        tmp_path,
        {"vary": {"geometry.Lx": [36, 40]}, "output": {"path": "c.nc"}},
        name="my sweep.yaml",
    )
    spec = sweep.load(path)
    folder.claim(spec, resume=False)
    sweep.combine(path)
    (tmp_path / "c.nc").write_bytes((tmp_path / "c.nc").read_bytes()[:300])
    status, err = run_main(
        capsys, monkeypatch, tmp_path, "sweep", str(path), "--resume", "--dry-run"
    )
    assert_user_error(
        status,
        err,
        "output.path: 'c.nc' cannot be read as a combined file (damaged or cut off), but the "
        "run folder 'c' is this sweep's",
        "nothing finished is recomputed",
    )
    assert "choose another output.path" not in err
    remove = err.split("delete it (")[1].split(")")[0]
    again = err.split(") and run ")[1].split(": it is rebuilt")[0]
    assert shlex.split(remove) == ["rm", "c.nc"]
    assert shlex.split(again) == ["sandbox", "sweep", str(path), "--resume"]
    os.remove(tmp_path / "c.nc")
    status = main([*shlex.split(again)[1:], "--dry-run"])
    out, err = capsys.readouterr()
    assert status == 0, err
    assert "2 runs (Lx 2)" in out


def test_the_closing_hint_of_a_pending_sweep_is_a_runnable_command(tmp_path, capsys, monkeypatch):
    """Issue 25: the sweep's closing hint is not a runnable command (a path with a space)."""
    import sandbox.sweep

    path = write_sweep(
        tmp_path, {"vary": {"geometry.Lx": [40]}, "output": {"path": "s.nc"}}, name="my sweep.yaml"
    )
    pending = xr.Dataset({"status": ("Lx", np.array(["pending"], dtype=object))})
    monkeypatch.setattr(sandbox.sweep, "run", lambda *args, **kwargs: pending)
    status, err = run_main(capsys, monkeypatch, tmp_path, "sweep", str(path))
    assert status == 1 and "Traceback" not in err, err
    hint = err.split("continue with: ")[1].strip()
    assert shlex.split(hint) == ["sandbox", "sweep", str(path), "--resume"]


def test_bench_refuses_to_replace_an_earlier_bench_without_overwrite(tmp_path, capsys, monkeypatch):
    """Nothing a user computed is replaced unasked: an earlier bench's files stay."""
    import sandbox.bench

    (tmp_path / "bench.csv").write_text("an earlier bench\n", encoding="utf-8")
    ran = []
    monkeypatch.setattr(sandbox.bench, "load", lambda *args: ran.append(args))
    status = main(["bench", "--quick", "--scenes", "plane", "-o", str(tmp_path)])
    err = capsys.readouterr().err
    assert status == 2 and not ran  # refused before any run
    assert "bench.csv" in err and "pass --overwrite" in err
    assert (tmp_path / "bench.csv").read_text(encoding="utf-8") == "an earlier bench\n"
