"""Received files verified as data (issue 25, item 3): a checksum over the header
attributes the code reads, JSON and YAML within depth and size limits and of the right
types, a grid that contradicts its data refused, report outputs never an input.

The files are written by :class:`~sandbox.trackers.netcdf.NetCDFWriter` directly (a few
steps of Eq. 43), then edited as a careless or hostile sender would: with the header
checksum kept (a changed byte no longer verifies) or removed (a *legacy* file, read by
the type and consistency checks alone).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import netCDF4
import numpy as np
import pde
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

import geometries
import sandbox.solvers  # noqa: F401  (registers the solvers)
from sandbox.analysis import grid_of, open_result, scene_of
from sandbox.cli import main
from sandbox.config import SceneError
from sandbox.models import SphereWrinklingPDE
from sandbox.plan import initial_state
from sandbox.received import (
    COMBINED_HEADER,
    MAX_DEPTH,
    check_scene,
    header_checksum,
    parse_json,
    stamp_attributes,
    verify_header,
)
from sandbox.studies import ReportError
from sandbox.studies.pages import write_report
from sandbox.sweep.combined import check_combined
from sandbox.trackers.netcdf import (
    NetCDFWriter,
    ResultFileError,
    check_result_file,
    read_last_frame,
)
from sandbox.yamlio import dump_yaml

MODEL = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "c": 0.0095}


def scene_text(geometry: dict, shape: list[int]) -> str:
    return dump_yaml(
        {
            "geometry": geometry,
            "grid": {"shape": shape, "method": "spectral"},
            "model": {"equation": "eq43", "coefficients": MODEL},
            "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
            "time": {"t_end": 1.0, "save_every": 0.5},
        }
    )


def written(path: Path, geometry: dict, shape: tuple[int, int]) -> Path:
    """A result file of a few steps on ``geometry``'s spectral grid."""
    surface = geometries.get(**geometry)
    grid = surface.make_grid(shape, "spectral")
    model = SphereWrinklingPDE(**MODEL)
    writer = NetCDFWriter(path, model, scene_text(geometry, list(shape)), interrupts=0.5)
    state = pde.ScalarField(grid, np.random.default_rng(1).normal(0, 0.01, shape))
    model.solve(state, t_range=1.0, dt=0.5, solver="etdrk2", tracker=[writer])
    return path


SPHERE = {"kind": "sphere", "radius": 10.0}
TORUS = {"kind": "torus", "R1": 10.0, "R2": 4.0}


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("received")
    return {
        "sphere": written(folder / "sphere.nc", SPHERE, (32, 16)),
        "plane": written(folder / "plane.nc", {"kind": "plane", "Lx": 40.0, "Ly": 40.0}, (16, 16)),
        "sphere90": written(folder / "sphere90.nc", {**SPHERE, "radius": 90.0}, (32, 16)),
    }


def copy_of(path: Path, folder: Path, name: str = "received.nc") -> Path:
    target = folder / name
    target.write_bytes(path.read_bytes())
    return target


def edit(path: Path, *, legacy: bool = False, **attributes) -> Path:
    """Set header attributes; ``legacy``: remove the header checksum as well."""
    with netCDF4.Dataset(path, "a") as ds:
        for key, value in attributes.items():
            ds.setncattr(key, value)
        if legacy:
            for key in ("header_checksum", "header_checksum_covers"):
                ds.delncattr(key)
    return path


def attribute(path: Path, name: str):
    with netCDF4.Dataset(path) as ds:
        return ds.getncattr(name)


def refused(path: Path, *needles: str) -> str:
    """Every reader refuses ``path`` with a ResultFileError naming ``needles``."""
    messages = []
    for read in (check_result_file, read_last_frame):
        with pytest.raises(ResultFileError) as info:
            read(path)
        messages.append(str(info.value))
    for message in messages:
        for needle in needles:
            assert needle in message, (needle, message)
    return messages[0]


def plot_status(capsys, monkeypatch, path: Path) -> tuple[int, str]:
    monkeypatch.chdir(path.parent)
    status = main(["plot", str(path), "-o", str(path.with_suffix(".png"))])
    return status, capsys.readouterr().err


# --- the header checksum -------------------------------------------------------------------------
def test_every_written_file_verifies_its_header(files):
    for path in files.values():
        info = check_result_file(path, frames="all")
        assert info["header"] == "verified"
        assert attribute(path, "header_checksum_covers") == "config geometry grid model"


@pytest.mark.parametrize("name", ["config", "geometry", "grid", "model"])
def test_one_changed_byte_of_a_header_attribute_no_longer_verifies(
    tmp_path, capsys, monkeypatch, files, name
):
    path = copy_of(files["sphere"], tmp_path)
    text = str(attribute(path, name))
    changed = text.replace("10.0", "90.0", 1) if "10.0" in text else text + " "
    assert changed != text
    edit(path, **{name: changed})
    refused(path, "do not match their checksum", "changed or damaged")
    status, err = plot_status(capsys, monkeypatch, path)
    assert status == 2 and "Traceback" not in err and "checksum" in err, err
    assert not path.with_suffix(".png").exists()


def test_a_checksum_that_no_longer_covers_an_attribute_is_refused(tmp_path, files):
    path = copy_of(files["sphere"], tmp_path)
    attributes = {"config": attribute(path, "config"), "grid": "{}"}
    edit(
        path,
        grid="{}",
        header_checksum_covers="config",
        header_checksum=header_checksum(attributes, ["config"]),
    )
    refused(path, "does not cover", "geometry, grid, model")


def test_a_legacy_file_without_a_header_checksum_is_still_read(
    tmp_path, capsys, monkeypatch, files
):
    path = edit(copy_of(files["sphere"], tmp_path), legacy=True)
    assert check_result_file(path)["header"] == "legacy"
    with open_result(path) as ds:
        assert grid_of(ds).geometry.radius == 10.0
    status, err = plot_status(capsys, monkeypatch, path)
    assert status == 0, err


@settings(max_examples=40, deadline=None)
@given(
    text=st.text(min_size=1, max_size=60),
    position=st.integers(min_value=0),
    replacement=st.characters(),
)
def test_any_one_character_change_changes_the_header_checksum(text, position, replacement):
    position %= len(text)
    changed = text[:position] + replacement + text[position + 1 :]
    before = header_checksum({"config": text, "grid": "g"}, ["config", "grid"])
    after = header_checksum({"config": changed, "grid": "g"}, ["config", "grid"])
    assert (before == after) == (changed == text)


# --- limits and types ------------------------------------------------------------------------
DEEP = 10**5


@pytest.mark.parametrize(
    ("name", "value", "needle"),
    [
        ("grid", "[" * 30_000 + "]" * 30_000, "nested 30000 levels deep"),
        ("grid", '{"a":' * 40 + "1" + "}" * 40, "nested 40 levels deep"),
        ("grid", '{"shape": [16, 16], "geometry": {"kind": "plane", "Lx": NaN}}', "not JSON"),
        ("grid", "x" * 70_000, "at most 65536"),
        ("grid", np.arange(3, dtype="i4"), "not text"),
        ("grid", '{"shape": "16x16"}', "grid shape: '16x16' is not two integers"),
        ("grid", '{"shape": [16, 17]}', "the data u [16, 16]"),
        pytest.param(  # 7.8 s: the YAML parser's recursion on 10^4 levels
            "config",
            "[" * DEEP + "]" * DEEP,
            "config attribute is not readable YAML",
            marks=pytest.mark.slow,
        ),
        ("config", "a:\n" + "".join(f"{' ' * k} b:\n" for k in range(1, 60)), "nested more than"),
        ("config", np.arange(3, dtype="i4"), "not text"),
        ("config", "geometry: {kind: plane, Lx: 'forty'}\n", "config geometry.Lx: 'forty'"),
        ("config", "geometry: {kind: plane, Lx: 1.0e300}\n", "magnitude at most 1e+100"),
        ("config", "grid: {shape: [16, 1.5]}\n", "config grid.shape"),
        ("config", "initial: {seed: 1.5}\n", "config initial.seed: 1.5 must be an integer"),
        ("config", "time: {t_end: .nan}\n", "config time.t_end"),
        ("config", "model: [1, 2]\n", "config model: [1, 2] is not a mapping"),
    ],
    ids=lambda v: str(v)[:24] if isinstance(v, str) else None,
)
def test_header_data_are_parsed_within_limits_and_type_checked(
    tmp_path, capsys, monkeypatch, files, name, value, needle
):
    """Legacy files (no checksum: the harder case), each edit refused by every reader with
    a message, never a RecursionError or a traceback."""
    path = edit(copy_of(files["plane"], tmp_path), legacy=True, **{name: value})
    refused(path, needle)
    status, err = plot_status(capsys, monkeypatch, path)
    assert status == 2 and "Traceback" not in err and needle in err, err
    with pytest.raises(SceneError) as info:  # initial.kind: file
        grid = geometries.Plane(40.0, 40.0).make_grid((16, 16), "spectral")
        initial_state({"kind": "file", "path": str(path)}, grid)
    assert needle in str(info.value)


JSON = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
    lambda children: (
        st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=6), children)
    ),
    max_leaves=30,
)


@settings(max_examples=150, deadline=None)
@given(data=JSON)
def test_json_within_the_limits_reads_back_as_written(data):
    text = json.dumps(data)
    try:
        json.dumps(data, allow_nan=False)
        finite = True
    except ValueError:  # an infinity among the numbers ("Infinity" as text is fine)
        finite = False
    if not finite:
        with pytest.raises(ResultFileError):
            parse_json(text, "grid", "f.nc")
    else:
        assert parse_json(text, "grid", "f.nc") == data


@settings(max_examples=200, deadline=None)
@given(text=st.text(alphabet='[]{}":,0123456789 \\ae', max_size=200))
def test_any_text_is_json_or_a_result_file_error(text):
    try:
        parse_json(text, "grid", "f.nc", max_depth=MAX_DEPTH)
    except ResultFileError as err:
        assert "f.nc: the grid attribute" in str(err)


@settings(max_examples=150, deadline=None)
@given(
    scene=st.dictionaries(st.sampled_from(["geometry", "grid", "model", "initial", "time"]), JSON)
)
def test_any_stored_scene_is_accepted_or_refused_by_name(scene):
    try:
        check_scene(scene, "f.nc")
    except ResultFileError as err:
        assert str(err).startswith("f.nc: config ")


# --- the data agree with the header ----------------------------------------------------------
def test_a_torus_grid_over_sphere_data_is_refused(tmp_path, capsys, monkeypatch, files):
    path = copy_of(files["sphere"], tmp_path)
    torus = geometries.get(**TORUS).make_grid((32, 16), "spectral")
    edit(
        path,
        legacy=True,
        grid=json.dumps(torus.state),
        config=scene_text(TORUS, [32, 16]),
        geometry=json.dumps(torus.geometry.description),
    )
    with open_result(path) as ds, pytest.raises(ResultFileError, match="coordinates of theta2"):
        grid_of(ds)
    status, err = plot_status(capsys, monkeypatch, path)
    assert status == 2 and "not those of its grid attribute" in err, err


def test_a_radius_changed_everywhere_in_the_header_is_refused_by_the_curvature(tmp_path, files):
    """Radius 10 -> 90 in config and grid alike (a legacy file): the stored K = 1/R² says
    otherwise."""
    path = copy_of(files["sphere"], tmp_path)
    ninety = {**SPHERE, "radius": 90.0}
    state = json.loads(attribute(path, "grid"))
    edit(path, legacy=True, grid=json.dumps({**state, "geometry": ninety}))
    edit(path, config=scene_text(ninety, [32, 16]))
    with open_result(path) as ds, pytest.raises(ResultFileError, match="stored curvature"):
        grid_of(ds)
    grid = geometries.get(**ninety).make_grid((32, 16), "spectral")
    with pytest.raises(SceneError, match="curvature"):  # initial.kind: file
        initial_state({"kind": "file", "path": str(path)}, grid)


def test_a_header_that_contradicts_itself_is_refused(tmp_path, files):
    path = edit(
        copy_of(files["sphere"], tmp_path),
        legacy=True,
        config=scene_text({**SPHERE, "radius": 90.0}, [32, 16]),
    )
    with open_result(path) as ds:
        assert scene_of(ds)["geometry"]["radius"] == 90.0  # types are fine
        with pytest.raises(ResultFileError, match="contradicts itself"):
            grid_of(ds)


def test_resume_onto_data_of_another_surface_is_refused(tmp_path, files):
    """The appending writer (``sandbox run --resume``) compares the file's coordinates
    and curvature with its own grid: frames of R = 90 are not continued at R = 10."""
    path = copy_of(files["sphere90"], tmp_path)
    grid = geometries.Sphere(10.0).make_grid((32, 16), "spectral")
    writer = NetCDFWriter(path, None, "", mode="append")
    with pytest.raises(ResultFileError, match="stored curvature"):
        writer.open(grid)
    assert check_result_file(path)["frames"] == 3  # the file is as it was


# --- combined files and reports --------------------------------------------------------------
def combined(folder: Path, runs: list[Path], **changes) -> Path:
    """A combined file of the wavelength study over two radii (the header stamped)."""
    radius = np.array([10.0, 90.0])
    floats = {
        name: ("radius", np.array([1.0, 2.0]))
        for name in ("amplitude", "energy", "wavelength", "degree", "t_reached", "wall_time")
    }
    variables = {
        "status": ("radius", np.array(["ok", "ok"], dtype=object)),
        "pattern": ("radius", np.array(["hexagons", "hexagons"], dtype=object)),
        "path": ("radius", np.array([str(p) for p in runs], dtype=object)),
        **floats,
    }
    attrs = {"sweep": "vary: {}", "study": "wavelength", "sweep_source": "s.yaml"}
    attrs.update(sweep_identity="{}", run_folder=str(folder))
    ds = xr.Dataset(variables, coords={"radius": ("radius", radius, {"key": "geometry.radius"})})
    ds.attrs = stamp_attributes(attrs, COMBINED_HEADER)
    for name, value in changes.items():
        if name in ds.attrs:
            ds.attrs[name] = value
        elif value is None:
            ds = ds.drop_vars(name)
        else:
            ds[name] = value
    path = folder / "study.nc"
    ds.to_netcdf(path, format="NETCDF4", engine="netcdf4")
    return path


def report_status(capsys, monkeypatch, folder: Path, *args: str) -> tuple[int, str]:
    monkeypatch.chdir(folder)
    status = main(["report", *args])
    return status, capsys.readouterr().err


@pytest.mark.parametrize(
    ("changes", "needle"),
    [
        ({"study": np.arange(3)}, "do not match their checksum"),
        ({"study": "hexagons"}, "do not match their checksum"),
        ({"path": None}, "the variable 'path' is missing"),
        ({"degree": ("radius", np.array([3.0, 1e300]))}, "holds 1e+300, not integers"),
        ({"energy": ("radius", np.array([np.inf, 1.0]))}, "holds inf, not finite"),
        ({"status": ("radius", np.array([1, 2]))}, "'status' holds int64, not text"),
        ({"radius": ("radius", np.array(["10", "ninety"], dtype=object))}, "not numbers"),
    ],
    ids=[
        "study_array",
        "study_edited",
        "no_path",
        "degree_1e300",
        "energy_inf",
        "int_status",
        "radius_text",
    ],
)
def test_a_combined_file_is_checked_as_data_before_its_report(
    tmp_path, capsys, monkeypatch, files, changes, needle
):
    path = combined(tmp_path, [files["sphere"], files["sphere90"]], **changes)
    status, err = report_status(capsys, monkeypatch, tmp_path, str(path), "-o", "report")
    assert status == 2, err
    assert "Traceback" not in err and needle in err, err
    assert not (tmp_path / "report").exists() or not any((tmp_path / "report").iterdir())


def test_a_legacy_combined_file_is_checked_by_its_types(tmp_path, files):
    path = combined(tmp_path, [files["sphere"]] * 2)
    with xr.open_dataset(path) as ds:
        assert check_combined(ds) is True
        legacy = ds.load()
    del legacy.attrs["header_checksum"]
    assert check_combined(legacy) is False
    legacy.attrs["study"] = np.arange(2)
    with pytest.raises(ResultFileError, match="study attribute is"):
        check_combined(legacy)


@pytest.mark.parametrize("link", ["result", "run_file", "hard_link"])
def test_a_report_file_is_never_an_input(tmp_path, capsys, monkeypatch, files, link):
    run = copy_of(files["sphere"], tmp_path, "run.nc")
    path = combined(tmp_path, [run, run])
    before = {p: p.read_bytes() for p in (path, run)}
    target = tmp_path / "report" / "study.wavelength.csv"
    target.parent.mkdir()
    if link == "hard_link":
        os.link(path, target)
    else:
        target.symlink_to(path if link == "result" else run)
    with pytest.raises(ReportError, match="would replace the input"):
        write_report(path, tmp_path / "report", overwrite=True)
    status, err = report_status(
        capsys, monkeypatch, tmp_path, str(path), "-o", "report", "--overwrite"
    )
    assert status == 2 and "Traceback" not in err and "would replace the input" in err, err
    assert {p: p.read_bytes() for p in (path, run)} == before


def test_verify_header_says_legacy_for_no_checksum():
    assert verify_header({"config": "x"}, ["config"], "f.nc") is False
    attributes = stamp_attributes({"config": "x"}, ["config"])
    assert verify_header(attributes, ["config"], "f.nc") is True
    attributes["header_checksum"] = "not a number"
    with pytest.raises(ResultFileError, match="do not match"):
        verify_header(attributes, ["config"], "f.nc")
    assert math.isfinite(header_checksum({}, ["config"]))
