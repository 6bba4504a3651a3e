"""Locks that cannot be tricked (issue 25, item 1): never written through a link, never
truncating a file that is not a stale lock, keyed on the file (its real path; several
names by hard links refused), one sweep per combined file.

In-process: a second ``flock`` on a new open of the same file conflicts with the first
even in one process, so two :class:`ResultLock` objects stand for two writers.
"""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sandbox import sweep
from sandbox.cli import main
from sandbox.locking import LockedError, LockFileError, ResultLock, lock_path_of
from sandbox.yamlio import dump_yaml

PLANE = {
    "geometry": {"kind": "plane", "Lx": 40.0, "Ly": 40.0},
    "grid": {"shape": [32, 32], "method": "spectral"},
    "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095}},
    "initial": {"kind": "random", "amplitude": 0.1, "seed": 3},
    "solver": {"name": "etd1", "dt": 1.0},
    "time": {"t_end": 20, "save_every": 10},
    "trackers": {"progress": False},
    "output": {"path": "x.nc"},
}
PRECIOUS = b"my thesis, chapter 3\n"


def run_main(capsys, monkeypatch, folder: Path, *args: str) -> tuple[int, str]:
    monkeypatch.chdir(folder)
    status = main(list(args))
    return status, capsys.readouterr().err


def scene(folder: Path) -> Path:
    path = folder / "scene.yaml"
    path.write_text(dump_yaml(copy.deepcopy(PLANE)))
    return path


def precious(folder: Path) -> Path:
    path = folder / "precious"
    path.write_bytes(PRECIOUS)
    return path


# --- what lies at the lock's path ---------------------------------------------------------------
def _symlink(folder: Path, lock: Path) -> None:
    lock.symlink_to(precious(folder))


def _dangling(folder: Path, lock: Path) -> None:
    lock.symlink_to(folder / "would-be-created")


def _directory(folder: Path, lock: Path) -> None:
    lock.mkdir()


def _fifo(folder: Path, lock: Path) -> None:
    os.mkfifo(lock)


def _hard_link(folder: Path, lock: Path) -> None:
    os.link(precious(folder), lock)


def _other_file(folder: Path, lock: Path) -> None:
    lock.write_bytes(PRECIOUS)


PLANTED = {
    "symlink": (_symlink, "is a symbolic link"),
    "dangling_symlink": (_dangling, "is a symbolic link"),
    "directory": (_directory, "is a directory"),
    "fifo": (_fifo, "is not a regular file"),
    "hard_link": (_hard_link, "has 2 names"),
    "other_file": (_other_file, "is not a sandbox lock"),
}


@pytest.mark.parametrize("planted", sorted(PLANTED))
def test_a_planted_lock_path_is_refused_and_left_as_it_is(tmp_path, planted):
    plant, needle = PLANTED[planted]
    lock = tmp_path / "x.nc.lock"
    plant(tmp_path, lock)
    with pytest.raises(LockFileError) as info:
        ResultLock(tmp_path / "x.nc").acquire()
    assert needle in str(info.value) and str(lock) in str(info.value)
    assert "remove it" in str(info.value)
    if (tmp_path / "precious").exists():
        assert (tmp_path / "precious").read_bytes() == PRECIOUS
    if planted == "other_file":
        assert lock.read_bytes() == PRECIOUS
    assert not (tmp_path / "would-be-created").exists()
    assert not (tmp_path / "x.nc").exists()


@pytest.mark.parametrize("planted", ["symlink", "directory"])
def test_sandbox_run_meets_a_planted_lock_with_exit_2(tmp_path, capsys, monkeypatch, planted):
    plant, needle = PLANTED[planted]
    plant(tmp_path, tmp_path / "x.nc.lock")
    status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(scene(tmp_path)))
    assert status == 2, err
    assert "Traceback" not in err and needle in err and "x.nc.lock" in err
    assert (tmp_path / "precious").read_bytes() == PRECIOUS if planted == "symlink" else True
    assert not (tmp_path / "x.nc").exists()


# --- stale locks ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "content",
    [
        b"",
        json.dumps({"host": "h", "pid": 999999, "started": "then", "command": "sandbox run"}),
        json.dumps({"host": "h", "pid": 1, "started": "s", "command": "c", "file": "/x.nc"}),
    ],
    ids=["empty", "older_version", "this_version"],
)
def test_a_stale_lock_record_is_taken_over_and_removed(tmp_path, content):
    lock = tmp_path / "x.nc.lock"
    lock.write_bytes(content if isinstance(content, bytes) else content.encode())
    with ResultLock(tmp_path / "x.nc"):
        record = json.loads(lock.read_text())
        assert record["pid"] == os.getpid()
        assert record["file"] == str(tmp_path / "x.nc")
    assert not lock.exists()


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(content=st.binary(min_size=1, max_size=300) | st.text(max_size=80).map(str.encode))
def test_only_lock_records_are_ever_taken_over(tmp_path, content):
    """Whatever a file at the lock's path holds, it is taken over only when it is a lock
    record (JSON with a pid and no other keys than a lock's), else left byte for byte."""
    lock = tmp_path / "y.nc.lock"
    lock.write_bytes(content)
    try:
        data = json.loads(content.decode("utf-8"))
        is_record = (
            isinstance(data, dict)
            and "pid" in data
            and set(data)
            <= {
                "host",
                "pid",
                "started",
                "command",
                "file",
            }
        )
    except (UnicodeDecodeError, ValueError):
        is_record = False
    is_record = is_record or not content.strip()
    held = ResultLock(tmp_path / "y.nc")
    try:
        held.acquire()
    except LockFileError as err:
        assert not is_record, err
        assert lock.read_bytes() == content
    else:
        assert is_record
        held.release()
        assert not lock.exists()
    finally:
        lock.unlink(missing_ok=True)


# --- keyed on the file --------------------------------------------------------------------------
def test_a_symbolic_link_to_the_output_is_the_same_writer(tmp_path):
    (tmp_path / "a.nc").write_bytes(b"frames")
    (tmp_path / "b.nc").symlink_to("a.nc")
    assert lock_path_of(tmp_path / "b.nc") == tmp_path / "a.nc.lock"
    with ResultLock(tmp_path / "a.nc"), pytest.raises(LockedError) as info:
        ResultLock(tmp_path / "b.nc").acquire()
    message = str(info.value)
    assert f"process {os.getpid()}" in message
    assert f"the same file as '{tmp_path / 'a.nc'}'" in message
    assert not (tmp_path / "b.nc.lock").exists()


def test_a_linked_folder_and_dot_dot_spellings_are_the_same_writer(tmp_path):
    (tmp_path / "runs").mkdir()
    (tmp_path / "alias").symlink_to("runs")
    with ResultLock(tmp_path / "runs/a.nc"):
        for other in ("alias/a.nc", "runs/../alias/./a.nc"):
            with pytest.raises(LockedError):
                ResultLock(tmp_path / other).acquire()
    # the lock of a not yet existing file through a dangling link lies beside its target
    (tmp_path / "new.nc").symlink_to("runs/target.nc")
    assert lock_path_of(tmp_path / "new.nc") == tmp_path / "runs/target.nc.lock"


def test_an_output_with_several_names_is_refused_with_the_remedy(tmp_path, capsys, monkeypatch):
    path = scene(tmp_path)
    assert run_main(capsys, monkeypatch, tmp_path, "run", str(path))[0] == 0
    before = (tmp_path / "x.nc").read_bytes()
    os.link(tmp_path / "x.nc", tmp_path / "copy.nc")
    for args in (["--resume"], ["--overwrite"], ["-o", "copy.nc", "--resume"]):
        status, err = run_main(capsys, monkeypatch, tmp_path, "run", str(path), *args)
        assert status == 2, err
        assert "has 2 names (hard links)" in err and "cp " in err, err
        assert "Traceback" not in err
    assert (tmp_path / "x.nc").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy.nc", "scene.yaml", "x.nc"]


def test_a_replaced_file_is_replaced_even_with_several_names(tmp_path):
    """A combined file is renamed over, never written in place: its lock allows links."""
    (tmp_path / "a.nc").write_bytes(b"combined")
    os.link(tmp_path / "a.nc", tmp_path / "b.nc")
    with ResultLock(tmp_path / "b.nc", what="sweep", in_place=False):
        with pytest.raises(LockedError, match="another sweep"):
            ResultLock(tmp_path / "b.nc", what="sweep", in_place=False).acquire()


def test_release_removes_only_its_own_lock_file(tmp_path):
    lock = ResultLock(tmp_path / "a.nc")
    lock.acquire()
    os.unlink(tmp_path / "a.nc.lock")  # removed and replaced by hand meanwhile
    (tmp_path / "a.nc.lock").write_text("someone else's")
    lock.release()
    lock.release()  # twice is safe
    assert (tmp_path / "a.nc.lock").read_text() == "someone else's"


def test_a_lock_file_that_cannot_be_created_names_the_cause(tmp_path):
    name = "n" * 252 + ".nc"  # a valid name; with ".lock" beyond NAME_MAX
    with pytest.raises(LockFileError, match="cannot create the lock file"):
        ResultLock(tmp_path / name).acquire()


# --- one sweep per combined file -----------------------------------------------------------------
def _sweep_file(folder: Path, output: str) -> Path:
    (folder / "plane.yaml").write_text(json.dumps(PLANE))
    path = folder / "sweep.yaml"
    data = {"base": "plane.yaml", "vary": {"initial.seed": [1, 2]}, "output": {"path": output}}
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("name", ["combined.nc", "alias.nc"])
def test_two_sweeps_never_write_one_combined_file(tmp_path, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "alias.nc").symlink_to("combined.nc")
    path = _sweep_file(tmp_path, name)
    with ResultLock(tmp_path / "combined.nc", what="sweep", in_place=False):
        with pytest.raises(LockedError, match="being written by another sweep"):
            sweep.run(path, workers=1)
        with pytest.raises(LockedError):
            sweep.combine(path)
    assert not (tmp_path / name.removesuffix(".nc")).exists()  # no run folder: nothing ran


def test_a_sweep_through_a_linked_output_writes_the_target(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "alias.nc").symlink_to("combined.nc")
    path = _sweep_file(tmp_path, "alias.nc")
    ds = sweep.combine(path)
    assert list(ds["status"].values) == ["pending", "pending"]
    assert (tmp_path / "alias.nc").is_symlink()  # the link stays a link
    assert (tmp_path / "combined.nc").is_file()
    assert not (tmp_path / "combined.nc.lock").exists()


@pytest.mark.parametrize("command", ["steady", "continue"])
def test_steady_and_continue_hold_the_files_lock(tmp_path, capsys, monkeypatch, command):
    scene = copy.deepcopy(PLANE)
    del scene["solver"], scene["time"]  # a steady state has no time
    scene["initial"] = {"kind": "expression", "expression": "0"}
    if command == "continue":
        scene["continuation"] = {
            "key": "model.coefficients.a",
            "start": 0.0151,
            "stop": 0.02,
            "step": 0.001,
            "eigenvalues": 0,
        }
    (tmp_path / "s.yaml").write_text(dump_yaml(scene), encoding="utf-8")
    output = ["-o", "x.nc"]  # steady's default is <scene>_steady.nc; continue's output.path
    with ResultLock(tmp_path / "x.nc"):
        status, err = run_main(capsys, monkeypatch, tmp_path, command, "s.yaml", *output)
    assert status == 2
    assert f"process {os.getpid()}" in err
    assert not (tmp_path / "x.nc").exists()  # nothing written while another writer holds it
    status, _ = run_main(capsys, monkeypatch, tmp_path, command, "s.yaml", *output)
    assert status == 0 and (tmp_path / "x.nc").exists()
