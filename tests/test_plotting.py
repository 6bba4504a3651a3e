"""Figures of a result file and of the study pages (sandbox.plotting, sandbox.movie): units
on every axis from the file's attributes, maps north-up with their physical aspect
(latitude/longitude on spheres, arc lengths on tori and surfaces of revolution), the lit
3-D surface in an equal box with a colour bar, no overlapping tick labels, and the movie
read back frame by frame."""

from __future__ import annotations

import re

import matplotlib
import numpy as np
import pandas as pd
import pytest
from scipy.special import ellipe

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from sandbox import cli
from sandbox.analysis import grid_of, open_result
from sandbox.plotting import (
    AMBIENT,
    light_source,
    map_axes,
    plot_map,
    plot_surface,
    result_figure,
)
from sandbox.studies import Result

COEFFICIENTS = {"gamma0": -0.079, "a": 0.016, "c": 0.075, "nu": 0.5}
R, R1, R2, LX, LY, RS = 10.0, 10.0, 3.0, 30.0, 20.0, 8.0
SCENES = {
    "sphere": ({"kind": "sphere", "radius": R}, [32, 16], {"material": {"eta": 0.329}}),
    "torus": ({"kind": "torus", "R1": R1, "R2": R2}, [48, 16], {"equation": "eq34"}),
    "plane": ({"kind": "plane", "Lx": LX, "Ly": LY}, [24, 16], {"equation": "eq34"}),
    "revolution": (  # a prolate spheroid, θ2 = 0 at its top (z = 1.5 RS)
        {
            "kind": "surface_of_revolution",
            "r": "R*sin(theta2)",
            "z": "1.5*R*cos(theta2)",
            "constants": {"R": RS},
        },
        [32, 16],
        {"equation": "eq34"},
    ),
}
UNIT = re.compile(r"\(([^()]+)\)$")


def make_result(folder, name: str, t_end: float = 2.0) -> object:
    """A tiny run of SCENES[name] (frames at t = 0, 1, ..., t_end), deliberately coarse."""
    from sandbox.config import validate
    from sandbox.experiment import run_scene

    geometry, shape, model = SCENES[name]
    if model.get("equation") == "eq34":
        model = {**model, "coefficients": COEFFICIENTS}
    else:
        model = {"material": {"eta": 0.329, "sigma_e": 0.6}}
    raw = {
        "geometry": geometry,
        "grid": {
            "shape": shape,
            "method": "fd" if name == "revolution" else "spectral",
            "resolution_check": False,
        },
        "model": model,
        "initial": {"kind": "random", "amplitude": 0.1, "seed": 1},
        "solver": {"name": "etdrk2", "dt": 0.5},
        "time": {"t_end": t_end, "save_every": 1},
        "trackers": {"progress": False, "resolution": False},
        "output": {"path": str(folder / f"{name}.nc")},
    }
    with open(folder / "log.txt", "w") as log:
        run_scene(validate(raw, "<test>"), stream=log)
    return folder / f"{name}.nc"


def first_frame_only(source, target):
    """A copy of the result ``source`` with its first frame only (a run saves at least
    two: t = 0 and t_end), every attribute and checksum as written."""
    import netCDF4

    with netCDF4.Dataset(source) as src, netCDF4.Dataset(target, "w") as dst:
        src.set_auto_mask(False)
        dst.setncatts({k: src.getncattr(k) for k in src.ncattrs()})
        for name, dim in src.dimensions.items():
            dst.createDimension(name, None if dim.isunlimited() else len(dim))
        for name, var in src.variables.items():
            fill = var.getncattr("_FillValue") if "_FillValue" in var.ncattrs() else None
            out = dst.createVariable(name, var.datatype, var.dimensions, fill_value=fill)
            out.setncatts({k: var.getncattr(k) for k in var.ncattrs() if k != "_FillValue"})
            out[:] = var[:1] if var.dimensions[:1] == ("time",) else var[:]
    return target


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("results")
    return {name: make_result(folder, name) for name in SCENES}


def _labels(ax) -> list[str]:
    """The axis labels of ``ax`` that carry ticks (a twin's hidden x axis: none)."""
    labels = []
    axes = [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])
    for axis in axes:
        if not axis.get_visible() or not [t for t in axis.get_ticklabels() if t.get_text()]:
            continue
        labels.append(axis.get_label_text())
    return labels


def assert_units_everywhere(figure) -> list[str]:
    """Every axis with tick labels names a unit: 'quantity (unit)'; returns the labels."""
    figure.canvas.draw()
    labels = []
    for ax in figure.axes:
        for label in _labels(ax):
            assert UNIT.search(label), f"axis label {label!r} names no unit"
            labels.append(label)
    return labels


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 - 0.5 and b.x0 < a.x1 - 0.5 and a.y0 < b.y1 - 0.5 and b.y0 < a.y1 - 0.5


def assert_no_overlapping_ticks(figure) -> int:
    """No two tick labels of one axis overlap on the drawn figure (2-D axes); returns the
    number of labels looked at."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    seen = 0
    for ax in figure.axes:
        if hasattr(ax, "zaxis"):
            continue
        for axis in (ax.xaxis, ax.yaxis):
            boxes = [
                t.get_window_extent(renderer)
                for t in axis.get_ticklabels()
                if t.get_visible() and t.get_text()
            ]
            seen += len(boxes)
            for i, a in enumerate(boxes):
                for b in boxes[i + 1 :]:
                    assert not _overlap(a, b), f"tick labels overlap on {axis.get_label_text()!r}"
    return seen


@pytest.mark.parametrize("name", sorted(SCENES))
def test_result_figures_name_the_files_units_on_every_axis(results, name):
    with open_result(results[name]) as ds:
        figure = result_figure(ds, name=name)
        try:
            labels = assert_units_everywhere(figure)
            assert assert_no_overlapping_ticks(figure) > 10
        finally:
            plt.close(figure)
        assert ds["time"].attrs["sandbox_units"] == "tau_h"
        assert ds["u"].attrs["sandbox_units"] == "h"
    assert "t (τ_h)" in labels  # the time axis, in the file's unit
    assert "amplitude max u − min u (h)" in labels
    assert "‖∂t u‖ (RMS) (h/τ_h)" in labels
    assert "u (h)" in labels  # the map's colour bar
    if name != "plane":
        assert {"x (h)", "y (h)", "z (h)"} <= set(labels)  # the 3-D axes


def test_long_runs_get_few_readable_time_ticks(results):
    """Times up to 2·10⁵ τ_h: at most a few ticks, none overlapping, in the file's unit."""
    from sandbox.plotting import plot_statistics

    with open_result(results["plane"]) as ds:
        long = ds.assign_coords(time=np.array([0.0, 123456.0, 199999.0]))
        long["time"].attrs.update(ds["time"].attrs)
        figure, ax = plt.subplots(figsize=(4, 3))
        try:
            plot_statistics(ax, long)
            assert assert_no_overlapping_ticks(figure) > 0
            ticks = [t for t in ax.get_xticks() if 0 <= t <= 199999.0]
            assert 2 <= len(ticks) <= 6
            assert ax.get_xlabel() == "t (τ_h)"
        finally:
            plt.close(figure)


def _drawn_box_ratio(ax) -> float:
    ax.figure.canvas.draw()
    box = ax.get_window_extent()
    return box.width / box.height


def _cos_colatitude(ds):
    """The file with u = cos θ2 (largest at the north pole, θ2 = 0) in every frame."""
    theta2 = ds["theta2"].values
    return ds.assign(u=ds["u"].copy(data=np.broadcast_to(np.cos(theta2), ds["u"].shape).copy()))


def test_the_sphere_map_is_north_up_in_latitude_and_longitude(results):
    with open_result(results["sphere"]) as ds:
        ds = _cos_colatitude(ds)
        figure, ax = plt.subplots(figsize=(8, 6))
        try:
            drawn = plot_map(ax, ds)
            ratio = _drawn_box_ratio(ax)
            mesh = drawn["mesh"]
            y = mesh.get_coordinates()[:, 0, 1]  # the rows' edges, as drawn
            values = np.asarray(mesh.get_array()).reshape(len(y) - 1, -1)
        finally:
            plt.close(figure)
        theta2 = ds["theta2"].values
    assert ax.get_xlabel() == "longitude (°E)" and ax.get_ylabel() == "latitude (°N)"
    assert ax.get_ylim() == (-90.0, 90.0) and ax.get_xlim() == (0.0, 360.0)
    # north up: the row drawn highest is the ring nearest the north pole (u = cos θ2 largest)
    top = np.argmax((y[:-1] + y[1:]) / 2)
    np.testing.assert_allclose(values[top], np.cos(theta2[0]))
    np.testing.assert_allclose((y[:-1] + y[1:])[top] / 2, 90 - np.degrees(theta2[0]), rtol=1e-2)
    assert ax.get_aspect() == 1.0  # a degree of latitude as long as one of longitude
    assert ratio == pytest.approx(2.0, rel=0.01)
    assert drawn["colorbar"].ax.get_xlabel() == "u (h)"


def test_the_torus_map_is_in_arc_length_with_the_physical_aspect(results):
    with open_result(results["torus"]) as ds:
        figure, ax = plt.subplots(figsize=(8, 6))
        try:
            drawn = plot_map(ax, ds)
            ratio = _drawn_box_ratio(ax)
        finally:
            plt.close(figure)
    assert ax.get_xlim() == pytest.approx((0.0, 2 * np.pi * R1))
    assert ax.get_ylim() == pytest.approx((0.0, 2 * np.pi * R2))
    assert ratio == pytest.approx(R1 / R2, rel=0.01)  # not the 1:1 of (θ1, θ2)
    assert ax.get_xlabel().endswith("(h)") and ax.get_ylabel().endswith("(h)")
    assert drawn["map"].kind == "arc length"


def test_the_plane_map_is_the_box_in_h(results):
    with open_result(results["plane"]) as ds:
        figure, ax = plt.subplots(figsize=(8, 6))
        try:
            plot_map(ax, ds)
            ratio = _drawn_box_ratio(ax)
        finally:
            plt.close(figure)
    assert (ax.get_xlim(), ax.get_ylim()) == ((0.0, LX), (0.0, LY))
    assert ratio == pytest.approx(LX / LY, rel=0.01)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (h)", "y (h)")


def test_a_surface_of_revolution_maps_its_profile_arc_length_north_up(results):
    """The spheroid r = R sin θ2, z = 1.5 R cos θ2: y is the arc length from the south
    pole (half the ellipse's perimeter, 2 a E(1 − b²/a²), in all), x the mean radius of
    the θ1 circles times θ1."""
    with open_result(results["revolution"]) as ds:
        grid = grid_of(ds)
    drawn = map_axes(grid)
    a, b = 1.5 * RS, RS
    assert drawn.y[0] == pytest.approx(2 * a * ellipe(1 - b**2 / a**2), rel=1e-9)
    assert drawn.y[-1] == pytest.approx(0.0, abs=1e-12)  # θ2 = π, the bottom: y = 0
    assert np.all(np.diff(drawn.y) < 0)  # θ2 runs southwards, y northwards
    theta2 = np.asarray(grid.axes_coords[1])
    assert drawn.x[-1] == pytest.approx(2 * np.pi * RS * np.sin(theta2).mean(), rel=1e-12)


def test_the_3d_surface_is_lit_in_an_equal_box_with_a_colour_bar(results):
    """On a sphere with u = 0 everywhere, a facet's colour is the colour map's one colour
    times AMBIENT + (1 − AMBIENT) max(0, n · light): brightness follows the light."""
    with open_result(results["sphere"]) as ds:
        flat = ds.assign(u=ds["u"] * 0.0)
        figure = plt.figure()
        ax = figure.add_subplot(projection="3d")
        try:
            drawn = plot_surface(ax, flat)
            quads = drawn["facets"]
            colours = drawn["colours"]
            limits = [ax.get_xlim(), ax.get_ylim(), ax.get_zlim()]
            box = np.array(ax.get_box_aspect())
        finally:
            plt.close(figure)
    normal = quads.mean(axis=1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)  # a sphere's: radial
    lit = np.clip(normal @ np.asarray(light_source().direction), 0, 1)
    base = np.array(matplotlib.colormaps["viridis"](drawn["norm"](0.0)))[:3]
    expected = (AMBIENT + (1 - AMBIENT) * lit)[:, None] * base
    np.testing.assert_allclose(colours[:, :3], expected, atol=0.02)
    assert lit.min() == 0 and lit.max() > 0.95  # a dark side and a lit side
    spans = [hi - lo for lo, hi in limits]
    np.testing.assert_allclose(spans, spans[0])
    np.testing.assert_allclose(box / box[0], 1.0)
    assert drawn["colorbar"].ax.get_ylabel() == "u (h)"
    assert ax.get_xlabel() == "x (h)" and ax.get_zlabel() == "z (h)"


def test_the_drawn_surface_is_the_film_displaced_by_u(results):
    """The 3-D picture is Θ + u n: on the sphere |point| = R + u (u = 0.7 everywhere)."""
    with open_result(results["sphere"]) as ds:
        lifted = ds.assign(u=ds["u"] * 0.0 + 0.7)
        figure = plt.figure()
        try:
            drawn = plot_surface(figure.add_subplot(projection="3d"), lifted)
            points = drawn["facets"].reshape(-1, 3)
        finally:
            plt.close(figure)
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), R + 0.7, rtol=1e-12)


# --- the study pages -------------------------------------------------------------------


def _study_results() -> dict[str, Result]:
    """Small hand-made results of each study, as its page's figure reads them."""
    from sandbox.studies.phase import EDGES, STARTS, THEORIES
    from sandbox.studies.torus import SEED

    radii = np.array([20.0, 40.0, 60.0, 80.0, 100.0])
    wavelength = pd.DataFrame(
        {
            "kappa": 1 / radii,
            "wavelength_spectral": 9.0 + 0.1 * np.arange(5),
            "wavelength_step": 0.2,
            "wavelength": 9.05 + 0.1 * np.arange(5),
            "lambda_47b": 9.1 + 0.05 * np.arange(5),
            "lambda_57": 9.2 + 0.05 * np.arange(5),
            "lambda_planar": 9.13,
        }
    )
    hexagons = pd.DataFrame(
        {
            "radius": radii,
            "U": [2.1, 2.2, 2.25, 2.3, 2.3],
            "U_H_averaged": 1.83,
            "U_H_triad": 2.0,
            "six_fold_fraction": [0.7, 0.8, 0.85, 0.9, 0.92],
            "defect_charge": [12, 12, 13, 12, 12],
        }
    )
    a = np.array(sorted(SEED, reverse=True))
    torus = pd.DataFrame(
        {
            "a": a,
            "six_fold_fraction_outer": [0.9, 0.8, 0.3],
            "six_fold_fraction_inner": [0.7, 0.2, 0.1],
            "skewness_outer": [-1.0, -0.8, 0.0],
            "skewness_inner": [-0.5, 0.0, 0.1],
        }
    )
    sigma = np.linspace(0.1, 0.9, 9)
    stages = pd.concat(
        [
            pd.DataFrame(
                {
                    "radius": radius,
                    "realisation": 0,
                    "sigma_e": np.concatenate([sigma, sigma[::-1]]),
                    "U": np.concatenate([sigma, sigma[::-1]]) * 3,
                    "pattern": ["hexagons"] * 9 + ["labyrinths"] * 9,
                    "branch": ["start"] + ["up"] * 8 + ["down"] * 9,
                    "U_H_averaged": 1.8,
                    "U_H_triad": 2.0,
                    "U_L": 2 * np.sqrt(np.concatenate([sigma, sigma[::-1]])),
                }
            )
            for radius in (40.0, 60.0)
        ],
        ignore_index=True,
    )
    runs = pd.DataFrame(
        [
            {"start": s, "radius": r, "ratio": x, "pattern": p, "grown": g}
            for s in STARTS
            for r, x, p, g in zip(
                radii,
                [0.2, 0.6, 1.1, 2.0, 3.5],
                ["flat", "hexagons", "mixed", "labyrinths", "hexagons"],
                [True, True, False, True, True],
                strict=True,
            )
        ]
    )
    curve_radii = np.geomspace(20, 100, 20)
    curves = {
        "radius": curve_radii,
        "edges": {
            name: {edge: 0.5 + k + 0.1 * j + 0 * curve_radii for j, edge in enumerate(EDGES)}
            for k, name in enumerate(THEORIES)
        },
        "uniform_onset": 3.0 + 0 * curve_radii,
    }
    parameter = np.linspace(0.0, 0.5, 11)
    branch = pd.DataFrame(
        {
            "sigma_e": parameter,
            "amplitude": np.sqrt(parameter),
            "energy": -(parameter**2),
            "stability": ["stable"] * 5 + ["unstable"] * 6,
            "special": [False] * 4 + [True] + [False] * 6,
        }
    )
    return {
        "wavelength": Result("wavelength", wavelength),
        "hexagons": Result("hexagons", hexagons),
        "torus": Result("torus", torus),
        "hysteresis": Result("hysteresis", stages, tables={"stages": stages}),
        "phase": Result("phase", runs, tables={"runs": runs}, data={"curves": curves}),
        "branch": Result(
            "branch",
            branch,
            tables={
                "special": pd.DataFrame({"kind": ["fold"], "point": [4]}),
                "theory": pd.DataFrame({"eq76": [0.3], "reduction": ["averaged"]}),
            },
            data={"parameter": "sigma_e", "key": "model.material.sigma_e"},
        ),
    }


@pytest.mark.parametrize(
    "study", ["branch", "hexagons", "hysteresis", "phase", "torus", "wavelength"]
)
def test_each_study_figure_names_units_and_keeps_ticks_apart(study):
    import importlib

    result = _study_results()[study]
    figure = importlib.import_module(f"sandbox.studies.pages.{study}").figure(result)
    try:
        labels = assert_units_everywhere(figure)
        assert assert_no_overlapping_ticks(figure) > 4
    finally:
        plt.close(figure)
    assert labels
    if study == "branch":
        assert "sigma_e (dimensionless)" in labels and "max |u| (h)" in labels


# --- the movie -------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["sphere", "plane"])
def test_a_movie_has_one_gif_frame_per_saved_frame(results, tmp_path, name, capsys):
    from PIL import Image

    movie = tmp_path / f"{name}.gif"
    assert cli.main(["plot", str(results[name]), "--movie", str(movie)]) == 0
    assert f"wrote {movie}: 3 frames" in capsys.readouterr().out
    with Image.open(movie) as image:
        assert image.format == "GIF"
        assert image.n_frames == 3  # t = 0, 1, 2
        sizes = set()
        for k in range(image.n_frames):
            image.seek(k)
            sizes.add(image.size)
        assert len(sizes) == 1


def test_the_movie_refuses_what_it_cannot_write(results, tmp_path, capsys):
    result = str(results["plane"])
    cases = [
        (["--movie", str(tmp_path / "run.avi")], "'.avi'; give a .gif"),
        (["--movie", str(tmp_path / "run")], "'(none)'; give a .gif"),
        (["--movie", str(tmp_path / "run.gif"), "--time", "1"], "leave --time out"),
        (["--movie", str(tmp_path / "run.gif"), "-o", str(tmp_path / "a.png")], "leave -o out"),
    ]
    for extra, words in cases:
        assert cli.main(["plot", result, *extra]) == 2
        err = capsys.readouterr().err
        assert "plot --movie" in err and words in err, err
    existing = tmp_path / "kept.gif"
    existing.write_bytes(b"not a movie")
    assert cli.main(["plot", result, "--movie", str(existing)]) == 2
    assert "exists; use --overwrite" in capsys.readouterr().err
    assert existing.read_bytes() == b"not a movie"
    assert cli.main(["plot", result, "--movie", str(existing), "--overwrite"]) == 0
    assert existing.read_bytes()[:6] == b"GIF89a"
    one = first_frame_only(results["plane"], tmp_path / "one.nc")
    assert cli.main(["plot", str(one), "--movie", str(tmp_path / "one.gif")]) == 2
    assert "1 saved frame(s); a movie needs at least 2" in capsys.readouterr().err
    assert not (tmp_path / "one.gif").exists()
    mp4 = tmp_path / "run.mp4"
    status = cli.main(["plot", result, "--movie", str(mp4)])
    from sandbox.movie import ffmpeg_available

    if ffmpeg_available():
        assert status == 0 and mp4.stat().st_size > 1000
    else:
        assert status == 2 and "needs the ffmpeg program" in capsys.readouterr().err
        assert not mp4.exists()
