"""Pictures of a result file: u on the surface in 3-D, a parameter-space map, time series.

:func:`plot_result` draws one figure with the pattern on the actual surface (sphere,
torus, any plugin: the grid's embedding, coloured by u, like the seed's Figs. S1 and
S2), the equirectangular map of u over (θ1, θ2) (the box itself on the plane), and the
time series of energy, amplitude and ‖∂t u‖ saved in the file; files with defect data
(``trackers: {defects: true}``) also the lattice's defects in 3-D
(:func:`plot_defects`: dimples coloured by coordination, 5 red, 7 blue, 6 grey, and the
chains of defects drawn on the visible side). matplotlib only.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

ELEVATION, AZIMUTH = 25.0, -60.0
"""The view of the 3-D pictures (:func:`plot_surface`, :func:`plot_defects`)."""


class PlotError(ValueError):
    """A request the result file cannot answer (a time outside its frames)."""


def _frame(ds: xr.Dataset, time: Any) -> xr.DataArray:
    if time is None:
        return ds["u"].isel(time=-1)
    return ds["u"].sel(time=time, method="nearest")


def check_time(ds: xr.Dataset, time: Any, name: str = "the result") -> None:
    """Refuse (PlotError) a ``time`` that is not a finite number within the saved frames
    (the nearest frame is drawn for a time between two)."""
    if time is None:
        return
    times = ds["time"].values
    if isinstance(time, bool) or not isinstance(time, int | float) or not np.isfinite(time):
        raise PlotError(f"plot --time: {time!r} is not a time; give a finite number")
    if times.size == 0:
        raise PlotError(f"plot: {name} has no frame to draw")
    first, last = float(times.min()), float(times.max())
    slack = 1e-9 * max(1.0, abs(first), abs(last))
    if not first - slack <= time <= last + slack:
        raise PlotError(
            f"plot --time: {time:g} is outside the frames of {name} (t = {first:g} to "
            f"{last:g}); give a time in that range (the nearest frame is drawn), or leave "
            "--time out for the last"
        )


def plot_surface(ax, ds: xr.Dataset, time: Any = None, cmap: str = "viridis") -> None:
    """u on the embedded surface (a 3-D matplotlib axes)."""
    from matplotlib import colormaps, colors

    from .analysis import grid_of

    grid = grid_of(ds)
    u = _frame(ds, time).values
    t1, t2 = grid.coordinate_arrays
    # close the surface: repeat the first θ1 column (and the first θ2 row where periodic)
    t1 = np.concatenate([t1, t1[:1] + 2 * np.pi], axis=0)
    t2 = np.concatenate([t2, t2[:1]], axis=0)
    values = np.concatenate([u, u[:1]], axis=0)
    if grid.periodic[1]:
        t1 = np.concatenate([t1, t1[:, :1]], axis=1)
        t2 = np.concatenate([t2, t2[:, :1] + 2 * np.pi], axis=1)
        values = np.concatenate([values, values[:, :1]], axis=1)
    x, y, z = grid.geometry.embedding(t1, t2)
    norm = colors.Normalize(vmin=float(u.min()), vmax=float(u.max()))
    ax.plot_surface(
        x,
        y,
        z,
        facecolors=colormaps[cmap](norm(values)),
        rstride=1,
        cstride=1,
        linewidth=0,
        antialiased=False,
        shade=False,
    )
    span = max(np.ptp(x), np.ptp(y), np.ptp(z)) / 2
    centre = [(v.max() + v.min()) / 2 for v in (x, y, z)]
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - span, c + span)
    ax.set_box_aspect((1, 1, 1))
    ax.set_axis_off()
    ax.view_init(elev=ELEVATION, azim=AZIMUTH)


def plot_map(ax, ds: xr.Dataset, time: Any = None, cmap: str = "viridis") -> None:
    """u over the parameter rectangle (equirectangular on sphere and torus)."""
    frame = _frame(ds, time)
    dim1, dim2 = frame.dims
    extent = [
        float(ds[dim1].min()),
        float(ds[dim1].max()),
        float(ds[dim2].min()),
        float(ds[dim2].max()),
    ]
    image = ax.imshow(frame.values.T, origin="lower", extent=extent, aspect="auto", cmap=cmap)
    ax.set_xlabel(dim1)
    ax.set_ylabel(dim2)
    ax.figure.colorbar(image, ax=ax, label="u / h")


def plot_statistics(ax, ds: xr.Dataset) -> None:
    """Energy, amplitude and the RMS rate against time (log scale for the rate)."""
    time = ds["time"].values
    ax.plot(time, ds["amplitude"].values, label="amplitude (max − min)")
    ax.set_xlabel("t")
    ax.set_ylabel("amplitude / h")
    twin = ax.twinx()
    twin.semilogy(time, np.abs(ds["rate_l2"].values) + 1e-300, "C1", label="‖∂t u‖ (RMS)")
    twin.set_ylabel("‖∂t u‖")
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], loc="best", fontsize="small")


def plot_result(path: str | Path, output: str | Path | None = None, time: Any = None) -> Path:
    """One PNG with the surface, the map and the time series; returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .analysis import open_result

    path = Path(path)
    output = Path(output) if output is not None else path.with_suffix(".png")
    with open_result(path) as ds:
        check_time(ds, time, str(path))
        curved = "K" in ds
        defects = curved and "lattice" in ds  # trackers.defects: the lattice's defects
        columns = (3 if curved else 2) + defects
        fig = plt.figure(figsize=(5 * columns, 4.8))
        if curved:
            plot_surface(fig.add_subplot(1, columns, 1, projection="3d"), ds, time)
        if defects:
            plot_defects(fig.add_subplot(1, columns, 2, projection="3d"), ds, time)
        plot_map(fig.add_subplot(1, columns, columns - 1), ds, time)
        plot_statistics(fig.add_subplot(1, columns, columns), ds)
        t = float(_frame(ds, time)["time"])
        pattern = str(ds["pattern"].sel(time=t).values) if "pattern" in ds else ""
        fig.suptitle(f"{path.name}: t = {t:g} {pattern}")
        fig.tight_layout()
        fig.savefig(output, dpi=110)
        plt.close(fig)
    return output


COORDINATION_COLOURS: dict[int, str] = {5: "red", 6: "0.55", 7: "blue"}
"""Colour of a dimple of coordination z (others: purple)."""


def plot_defects(ax, ds: xr.Dataset, time: Any = None) -> dict[str, Any]:
    """Dimples coloured by coordination and the chains of defects on the embedded surface
    (a 3-D matplotlib axes); returns what was drawn (``analysis``, ``visible``: which
    dimples face the viewer, ``segments``: the defect–defect edges drawn)."""
    from .analysis import grid_of
    from .patterns.defects import analyse_defects
    from .patterns.triangulation import triangulate

    grid = grid_of(ds)
    u = _frame(ds, time).values
    plot_surface(ax, ds, time, cmap="Greys")
    analysis = analyse_defects(u, grid)
    drawn: dict[str, Any] = {"analysis": analysis, "visible": np.zeros(0, bool), "segments": 0}
    if not analysis.lattice:
        ax.set_title(analysis.reason, fontsize="small")
        return drawn
    geometry = grid.geometry
    theta = analysis.theta
    normal = np.asarray(geometry.normal(theta[:, 0], theta[:, 1]), dtype=float).reshape(3, -1).T
    e, a = np.radians(ELEVATION), np.radians(AZIMUTH)
    view = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    visible = normal @ view > 0
    lift = 0.01 * float(np.ptp(analysis.positions, axis=0).max())
    points = analysis.positions + lift * normal
    z = analysis.z
    colours = np.array([COORDINATION_COLOURS.get(int(k), "purple") for k in z], dtype=object)
    sizes = np.where(z == 6, 6.0, 22.0)
    ax.scatter(
        *points[visible].T,
        c=list(colours[visible]),
        s=sizes[visible],
        edgecolors="black",
        linewidths=0.3,
        depthshade=False,
    )
    edges = triangulate(theta, grid).edges
    defect = z != 6
    chain = defect[edges[:, 0]] & defect[edges[:, 1]]
    chain &= visible[edges[:, 0]] & visible[edges[:, 1]]
    chain &= analysis.cluster[edges[:, 0]] == analysis.cluster[edges[:, 1]]
    for i, j in edges[chain]:
        if np.linalg.norm(points[i] - points[j]) < 0.2 * lift / 0.01:  # not across a seam
            ax.plot(*np.stack([points[i], points[j]]).T, color="black", linewidth=1.5)
            drawn["segments"] += 1
    ax.set_title(
        f"{analysis.n_disclinations} disclinations, {analysis.n_dislocations} dislocations, "
        f"{analysis.n_scars} scars (5 red, 7 blue)",
        fontsize="small",
    )
    drawn["visible"] = visible
    return drawn
