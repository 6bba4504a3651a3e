"""Pictures of a result file: u on the surface in 3-D, a map of u, time series.

:func:`plot_result` draws one figure with the pattern on the actual surface (sphere,
torus, any plugin: the film's deformed surface Θ + u n at true scale, coloured by u and
lit by a light source, equal aspect, like the seed's Figs. S1 and S2), the map of u
(:func:`map_axes`: north-up with its physical aspect: latitude/longitude on spheres,
arc lengths elsewhere) and the time series of the amplitude and ‖∂t u‖ saved in the file;
files with defect data (``trackers: {defects: true}``) also the lattice's defects in 3-D
(:func:`plot_defects`: dimples coloured by coordination, 5 red, 7 blue, 6 grey, and the
chains of defects drawn on the visible side). Every axis names its unit, read from the
file's attributes (``sandbox_units``: lengths in the film thickness h, time in τ_h,
Eq. 45), and every linear axis takes at most a few ticks (:func:`readable_ticks`), so
that no two tick labels overlap. matplotlib only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

ELEVATION, AZIMUTH = 25.0, -60.0
"""The view of the 3-D pictures (:func:`plot_surface`, :func:`plot_defects`)."""

LIGHT_AZIMUTH, LIGHT_ALTITUDE = AZIMUTH + 60.0, 40.0
"""The light of the 3-D pictures: 60° round the vertical from the viewer, 40° high
(degrees, in the view's convention: azimuth counter-clockwise from x)."""

AMBIENT = 0.25
"""The share of a facet's colour that it keeps facing away from the light."""

MAX_FACETS = (400, 200)
"""The most facets drawn along θ1 and θ2 of a 3-D surface (finer grids are strided)."""

UNIT_SYMBOLS: dict[str, str] = {
    "h": "h",
    "1/h": "1/h",
    "1/h^2": "1/h²",
    "tau_h": "τ_h",
    "h / tau_h": "h/τ_h",
    "radian": "rad",
    "1": "dimensionless",
    "degrees_north": "°N",
    "degrees_east": "°E",
}
"""How an axis label writes a unit of the result file (its ``sandbox_units``/``units``)."""


DIMENSIONLESS = UNIT_SYMBOLS["1"]
"""The unit of the model's coefficients and ratios (Σe, a, κ = h/R, ...) on an axis."""


def key_unit(key: str) -> str:
    """The unit of a scene key's value on an axis: "h" for the geometry's lengths
    (``geometry.radius``, ``geometry.R1``, ...), else dimensionless (the coefficients of
    Eqs. 34, 43 and the material's numbers are all ratios in the scales h and τ_h)."""
    return "h" if str(key).startswith("geometry.") else DIMENSIONLESS


class PlotError(ValueError):
    """A request the result file cannot answer (a time outside its frames)."""


def unit_of(ds: xr.Dataset, name: str) -> str:
    """The unit of the variable ``name`` as an axis label writes it, from the file's
    attributes (``sandbox_units``, else ``units``; :data:`UNIT_SYMBOLS`): ``"h"``,
    ``"τ_h"``, ``"h/τ_h"``, ``"dimensionless"``, ..."""
    from .trackers.netcdf import sandbox_units

    units = sandbox_units(ds[name].attrs)
    if units is None:
        return "unit not recorded"
    return UNIT_SYMBOLS.get(str(units), str(units))


def labelled(quantity: str, unit: str) -> str:
    """An axis label: the quantity and its unit in parentheses, ``"t (τ_h)"``."""
    return f"{quantity} ({unit})"


def readable_ticks(ax, nbins: int = 5) -> None:
    """At most ``nbins`` ticks on each linear axis of ``ax`` with default ticks, numbers
    with a power of ten where they would be long (t = 0 … 2·10⁵ reads 0, 0.5, 1, …
    ×10⁵; up to 99999 plainly): no two tick labels overlap. Log axes and fixed ticks
    are kept."""
    from matplotlib.ticker import AutoLocator, MaxNLocator, ScalarFormatter

    axes = [ax.xaxis, ax.yaxis] + ([ax.zaxis] if hasattr(ax, "zaxis") else [])
    for axis in axes:
        if axis.get_scale() != "linear" or not isinstance(axis.get_major_locator(), AutoLocator):
            continue
        axis.set_major_locator(MaxNLocator(nbins=nbins, steps=[1, 2, 2.5, 5, 10]))
        formatter = ScalarFormatter(useMathText=True)
        formatter.set_powerlimits((-3, 5))
        axis.set_major_formatter(formatter)


def readable_figure(figure) -> None:
    """:func:`readable_ticks` on every axes of ``figure`` (a study page's figure)."""
    for ax in figure.axes:
        readable_ticks(ax)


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


def _frame(ds: xr.Dataset, time: Any) -> xr.DataArray:
    if time is None:
        return ds["u"].isel(time=-1)
    return ds["u"].sel(time=time, method="nearest")


# --- the surface in 3-D ------------------------------------------------------------------


def closed_surface(grid, u: np.ndarray, displaced: bool = True) -> tuple[np.ndarray, ...]:
    """The surface's points ``(3, m1, m2)``, outward normals ``(3, m1, m2)`` and u
    ``(m1, m2)`` on the grid points, closed for a picture: the first θ1 column repeated
    after the last (and the first θ2 row where θ2 is periodic), the poles added where θ2
    ends on the axis (u there: the mean of the nearest ring); at most :data:`MAX_FACETS`
    facets (a finer grid strided). ``displaced``: the film's surface Θ + u n (Eq. 3),
    else Θ itself."""
    geometry = grid.geometry
    t1, t2 = (np.asarray(c, dtype=float) for c in grid.axes_coords)
    stride = [max(1, -(-len(t) // most)) for t, most in zip((t1, t2), MAX_FACETS, strict=True)]
    t1, t2, u = (
        t1[:: stride[0]],
        t2[:: stride[1]],
        np.asarray(u, dtype=float)[:: stride[0], :: stride[1]],
    )
    (lo1, hi1), (lo2, hi2) = geometry.axes_bounds
    if grid.periodic[0]:
        t1, u = np.append(t1, t1[0] + (hi1 - lo1)), np.concatenate([u, u[:1]], axis=0)
    if grid.periodic[1]:
        t2, u = np.append(t2, t2[0] + (hi2 - lo2)), np.concatenate([u, u[:, :1]], axis=1)
    elif getattr(geometry, "theta2_ends", "") == "poles":
        t2 = np.concatenate([[lo2], t2, [hi2]])
        north = np.full((u.shape[0], 1), u[:, 0].mean())
        south = np.full((u.shape[0], 1), u[:, -1].mean())
        u = np.concatenate([north, u, south], axis=1)
    theta1, theta2 = np.meshgrid(t1, t2, indexing="ij")
    points = np.asarray(geometry.embedding(theta1, theta2), dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):
        normal = np.asarray(geometry.normal(theta1, theta2), dtype=float)
    if getattr(geometry, "theta2_ends", "") == "poles" and not grid.periodic[1]:
        # a1 × a2 vanishes on the axis: the normal there is the axis' direction
        columns = slice(0, -1) if grid.periodic[0] else slice(None)  # each point once
        for end, ring in ((0, 1), (-1, -2)):  # away from the centre of the next ring
            outward = points[:, 0, end] - points[:, columns, ring].mean(axis=1)
            normal[:, :, end] = (outward / np.linalg.norm(outward))[:, None]
    normal = np.nan_to_num(normal)
    if displaced:
        points = points + u[None] * normal
    return points, normal, u


def shade(colours: np.ndarray, normal: np.ndarray, light) -> np.ndarray:
    """Colours ``(..., 4)`` lit by ``light`` (a matplotlib LightSource) on a surface of
    unit normals ``(3, ...)``: each keeps :data:`AMBIENT` of its colour, the rest in
    proportion to cos(angle to the light), clipped at 0 (Lambert)."""
    direction = np.asarray(light.direction, dtype=float)
    lit = np.clip(np.einsum("i...,i->...", normal, direction), 0.0, 1.0)
    shaded = np.array(colours, dtype=float, copy=True)
    shaded[..., :3] *= (AMBIENT + (1 - AMBIENT) * lit)[..., None]
    return shaded


def light_source():
    """The light of the 3-D pictures (:data:`LIGHT_AZIMUTH`, :data:`LIGHT_ALTITUDE`)."""
    from matplotlib.colors import LightSource

    # matplotlib's azdeg is a compass bearing: clockwise from north (the view's +y)
    return LightSource(azdeg=90.0 - LIGHT_AZIMUTH, altdeg=LIGHT_ALTITUDE)


def _vertex_normals(points: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Unit normals of the drawn (displaced) surface from its finite differences, on the
    side of ``fallback`` (the undisplaced outward normals, used where they degenerate)."""
    d1, d2 = np.gradient(points, axis=1), np.gradient(points, axis=2)
    cross = np.cross(d1, d2, axis=0)
    size = np.linalg.norm(cross, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        normal = cross / size
    normal *= np.where(np.einsum("i...,i...->...", normal, fallback) < 0, -1.0, 1.0)
    bad = ~np.isfinite(normal).all(axis=0) | (size < 1e-12 * max(size.max(), 1e-300))
    normal[:, bad] = fallback[:, bad]
    return normal


def surface_faces(
    grid, u: np.ndarray, norm, cmap: str = "viridis", displaced: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """The facets of the surface for a 3-D picture: quadrilaterals ``(N, 4, 3)`` between
    neighbouring points of :func:`closed_surface`, and their colours ``(N, 4)``: u at the
    facet (the mean of its corners) through ``norm`` and ``cmap``, lit by
    :func:`light_source` (:func:`shade`, with the normals of the drawn surface)."""
    from matplotlib import colormaps

    points, normal, values = closed_surface(grid, u, displaced=displaced)
    normals = _vertex_normals(points, normal) if displaced else normal

    def faces(a: np.ndarray) -> np.ndarray:  # (..., m1, m2) -> (..., m1-1, m2-1, 4)
        corners = (a[..., :-1, :-1], a[..., 1:, :-1], a[..., 1:, 1:], a[..., :-1, 1:])
        return np.stack(corners, axis=-1)

    quads = np.moveaxis(faces(points), 0, -1).reshape(-1, 4, 3)
    facet_normal = faces(normals).mean(axis=-1).reshape(3, -1)
    facet_normal /= np.maximum(np.linalg.norm(facet_normal, axis=0), 1e-300)
    facet_u = faces(values).mean(axis=-1).ravel()
    colours = shade(colormaps[cmap](norm(facet_u)), facet_normal, light_source())
    return quads, colours


def plot_surface(
    ax,
    ds: xr.Dataset,
    time: Any = None,
    cmap: str = "viridis",
    *,
    displaced: bool = True,
    colorbar: bool = True,
    limits: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """u on the embedded surface (a 3-D matplotlib axes): the film Θ + u n at true scale
    (``displaced``; else Θ), coloured by u (``limits``: the colour range, default the
    frame's), lit by :func:`light_source`, equal aspect, axes in h and a colour bar "u
    (h)" (``colorbar``). Returns what was drawn: ``surface`` (the Poly3DCollection of
    :func:`surface_faces`), ``facets`` (its quadrilaterals) and their ``colours``,
    ``colorbar`` (or None), ``light``, ``norm``, ``cmap``."""
    from matplotlib import cm, colors
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from .analysis import grid_of

    grid = grid_of(ds)
    u = _frame(ds, time).values
    low, high = limits if limits is not None else (float(u.min()), float(u.max()))
    norm = colors.Normalize(vmin=low, vmax=high if high > low else low + 1e-12)
    quads, colours = surface_faces(grid, u, norm, cmap, displaced=displaced)
    surface = Poly3DCollection(quads, facecolors=colours, linewidths=0, antialiaseds=False)
    ax.add_collection3d(surface)
    points = quads.reshape(-1, 3).T
    length = unit_of(ds, "u")
    span = max(float(np.ptp(v)) for v in points) / 2
    centre = [(float(v.max()) + float(v.min())) / 2 for v in points]
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - span, c + span)
    ax.set_box_aspect((1, 1, 1), zoom=1.15)
    ax.set_xlabel(labelled("x", length))
    ax.set_ylabel(labelled("y", length))
    ax.set_zlabel(labelled("z", length))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.pane.set_alpha(0.0)
    ax.grid(False)
    readable_ticks(ax, nbins=4)
    ax.tick_params(labelsize="small")
    ax.view_init(elev=ELEVATION, azim=AZIMUTH)
    bar = None
    if colorbar:
        mappable = cm.ScalarMappable(norm=norm, cmap=cmap)
        bar = ax.figure.colorbar(mappable, ax=ax, shrink=0.7, pad=0.12)
        bar.set_label(labelled("u", length))
    return {
        "surface": surface,
        "facets": quads,
        "colours": colours,
        "colorbar": bar,
        "light": light_source(),
        "norm": norm,
        "cmap": cmap,
    }


# --- the map -----------------------------------------------------------------------------


@dataclass(frozen=True)
class MapAxes:
    """A map of the surface: the edges of the grid's cells in map coordinates (along θ1:
    ``x``, along θ2: ``y``; y increases northwards, as drawn), their labels, and the
    map's length unit (None for degrees)."""

    x: np.ndarray
    y: np.ndarray
    x_label: str
    y_label: str
    kind: str
    """"plane" (x, y in h), "latitude" (longitude, latitude in degrees) or "arc length"."""


def _arc_length(geometry, theta1: np.ndarray, theta2_edges: np.ndarray) -> np.ndarray:
    """∫ √g22 dθ2 from the first edge to each edge (averaged over ``theta1``; exact for
    surfaces of revolution), by Gauss–Legendre quadrature on each cell."""
    nodes, weights = np.polynomial.legendre.leggauss(8)
    lo, hi = theta2_edges[:-1], theta2_edges[1:]
    t2 = (lo[:, None] + hi[:, None]) / 2 + (hi - lo)[:, None] / 2 * nodes[None, :]
    t1, t2 = np.meshgrid(theta1, t2.ravel(), indexing="ij")
    g22 = np.asarray(geometry.metric(t1, t2), dtype=float)[1, 1]
    speed = np.sqrt(np.clip(g22, 0.0, None)).mean(axis=0).reshape(len(lo), len(nodes))
    cells = (hi - lo) / 2 * (speed @ weights)
    return np.concatenate([[0.0], np.cumsum(cells)])


def map_axes(grid, unit: str = "h") -> MapAxes:
    """The map of ``grid``'s surface with its physical aspect and north up: the plane's
    x, y (lengths in ``unit``); on a sphere longitude and latitude (90° − θ2) in degrees
    (one degree as long on both axes: the equator's aspect); on a torus the arc lengths
    R1 θ1 along its centre circle and R2 θ2 round its tube; on other surfaces the arc
    length ⟨√g11⟩ θ1 (the mean radius of the θ1 circles, a surface of revolution's) and
    the arc length along θ2, counted from the end of smaller z where θ2 ends at poles
    (y increases northwards, towards +z)."""
    from .trackers.netcdf import cell_edges, has_latitude

    geometry = grid.geometry
    edges1, edges2 = cell_edges(grid, 0), cell_edges(grid, 1)
    if getattr(geometry, "flat", False):
        return MapAxes(edges1, edges2, labelled("x", unit), labelled("y", unit), "plane")
    if has_latitude(geometry):
        return MapAxes(
            np.degrees(edges1),
            90.0 - np.degrees(edges2),
            labelled("longitude", "°E"),
            labelled("latitude", "°N"),
            "latitude",
        )
    if getattr(geometry, "kind", "") == "torus":
        r1, r2 = float(geometry.R1), float(geometry.R2)
        return MapAxes(
            r1 * edges1,
            r2 * edges2,
            labelled("arc length R1·θ1 (toroidal)", unit),
            labelled("arc length R2·θ2 (poloidal)", unit),
            "arc length",
        )
    t1, t2 = np.meshgrid(*(np.asarray(c, dtype=float) for c in grid.axes_coords), indexing="ij")
    g11 = np.asarray(geometry.metric(t1, t2), dtype=float)[0, 0]
    radius = float(np.sqrt(np.clip(g11, 0.0, None)).mean())
    s = _arc_length(geometry, np.asarray(grid.axes_coords[0], dtype=float), edges2)
    if getattr(geometry, "theta2_ends", "") == "poles":
        z = np.asarray(geometry.embedding(np.zeros(2), edges2[[0, -1]]), dtype=float)[2]
        if z[0] > z[1]:  # θ2 starts at the north end: count from the south
            s = s[-1] - s
    return MapAxes(
        radius * (edges1 - edges1[0]),
        s,
        labelled("arc length ⟨√g11⟩·θ1", unit),
        labelled("arc length along θ2", unit),
        "arc length",
    )


def plot_map(
    ax,
    ds: xr.Dataset,
    time: Any = None,
    cmap: str = "viridis",
    *,
    limits: tuple[float, float] | None = None,
) -> dict[str, Any]:
    """u on the map of the surface (:func:`map_axes`): north up, equal aspect (the map's
    physical one), axes and colour bar with units. Returns ``mesh``, ``colorbar`` and
    ``map`` (the :class:`MapAxes`)."""
    from matplotlib.ticker import MultipleLocator

    from .analysis import grid_of

    frame = _frame(ds, time)
    unit = unit_of(ds, "u")
    drawn = map_axes(grid_of(ds), unit)
    low, high = limits if limits is not None else (None, None)
    mesh = ax.pcolormesh(
        drawn.x,
        drawn.y,
        frame.values.T,
        shading="flat",
        cmap=cmap,
        vmin=low,
        vmax=high,
        rasterized=True,
    )
    ax.set_xlim(float(drawn.x.min()), float(drawn.x.max()))
    ax.set_ylim(float(drawn.y.min()), float(drawn.y.max()))  # increasing: north up
    ax.set_aspect("equal")
    ax.set_xlabel(drawn.x_label)
    ax.set_ylabel(drawn.y_label)
    if drawn.kind == "latitude":
        ax.xaxis.set_major_locator(MultipleLocator(90))
        ax.yaxis.set_major_locator(MultipleLocator(45))
    readable_ticks(ax)
    bar = ax.figure.colorbar(mesh, ax=ax, orientation="horizontal", shrink=0.8, aspect=40)
    bar.set_label(labelled("u", unit))
    readable_ticks(bar.ax)
    return {"mesh": mesh, "colorbar": bar, "map": drawn}


# --- the time series ---------------------------------------------------------------------


def plot_statistics(ax, ds: xr.Dataset) -> None:
    """The amplitude and the RMS rate against time (log scale for the rate), in the
    file's units."""
    time = ds["time"].values
    ax.plot(time, ds["amplitude"].values, label="amplitude (max − min)")
    ax.set_xlabel(labelled("t", unit_of(ds, "time")))
    ax.set_ylabel(labelled("amplitude max u − min u", unit_of(ds, "amplitude")))
    twin = ax.twinx()
    twin.semilogy(time, np.abs(ds["rate_l2"].values) + 1e-300, "C1", label="‖∂t u‖ (RMS)")
    twin.set_ylabel(labelled("‖∂t u‖ (RMS)", unit_of(ds, "rate_l2")))
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(  # above the axes: "best" cannot see the twin's line
        lines,
        [line.get_label() for line in lines],
        loc="lower center",
        bbox_to_anchor=(0.5, 1.0),
        ncol=2,
        frameon=False,
        fontsize="small",
    )
    readable_ticks(ax)


# --- the figure --------------------------------------------------------------------------


WIDE_MAP = 2.5
"""A map wider than this (width / height: a slender torus' 2πR1 × 2πR2) is drawn in a
row of its own below the other panels of :func:`result_figure`."""


def result_figure(ds: xr.Dataset, time: Any = None, name: str = "") -> Any:
    """The figure of :func:`plot_result` for the open result ``ds`` (a matplotlib
    Figure: the 3-D surface where curved, the defects where tracked, the map, the time
    series)."""
    import matplotlib.pyplot as plt

    from .analysis import grid_of

    if "mesh" in ds and ds["u"].dims == ("time", "node"):
        return mesh_figure(ds, time, name)
    curved = "K" in ds
    defects = curved and "lattice" in ds  # trackers.defects: the lattice's defects
    drawn = map_axes(grid_of(ds))
    aspect = float(np.ptp(drawn.x) / np.ptp(drawn.y))
    wide = aspect > WIDE_MAP  # the map in a row of its own, below the others
    columns = curved + defects + 1 + (not wide)
    height = 5.4 + (6 * columns / aspect + 1.6 if wide else 0)
    fig = plt.figure(figsize=(6 * columns, height), layout="constrained")
    grid = fig.add_gridspec(1 + wide, columns, height_ratios=[5.4, height - 5.4] if wide else None)
    if curved:
        plot_surface(fig.add_subplot(grid[0, 0], projection="3d"), ds, time)
    if defects:
        plot_defects(fig.add_subplot(grid[0, 1], projection="3d"), ds, time)
    plot_map(fig.add_subplot(grid[1, :] if wide else grid[0, -2]), ds, time)
    plot_statistics(fig.add_subplot(grid[0, -1]), ds)
    t = float(_frame(ds, time)["time"])
    pattern = str(ds["pattern"].sel(time=t).values) if "pattern" in ds else ""
    fig.suptitle(f"{name}: t = {t:g} {unit_of(ds, 'time')} {pattern}".strip(": "))
    return fig


def mesh_figure(ds: xr.Dataset, time: Any, name: str):
    """The figure of a run on a mesh (``geometry: {kind: mesh}``): its triangles in 3-D,
    each coloured by the mean u of its corners, and the time series (a mesh has no map;
    ``sandbox export --vtk`` gives ParaView the vertex values)."""
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    from .export import mesh_of

    points, cells, _ = mesh_of(ds)
    triangles = cells["triangle"]
    frame = _frame(ds, time)
    u = np.asarray(frame.values, dtype=float)
    fig = plt.figure(figsize=(12, 5.4), layout="constrained")
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    values = u[triangles].mean(axis=1)
    norm = plt.Normalize(float(u.min()), float(u.max()))
    faces = Poly3DCollection(points[triangles], facecolors=plt.cm.viridis(norm(values)))
    faces.set_edgecolor("none")
    ax.add_collection3d(faces)
    low, high = points.min(axis=0), points.max(axis=0)
    ax.set(xlim=(low[0], high[0]), ylim=(low[1], high[1]), zlim=(low[2], high[2]))
    ax.set_box_aspect(tuple(high - low))
    ax.set_axis_off()
    colours = plt.cm.ScalarMappable(norm=norm, cmap="viridis")
    fig.colorbar(colours, ax=ax, shrink=0.7, label=labelled("u", unit_of(ds, "u")))
    plot_statistics(fig.add_subplot(1, 2, 2), ds)
    t = float(frame["time"])
    fig.suptitle(f"{name}: t = {t:g} {unit_of(ds, 'time')} (mesh, {len(points)} vertices)")
    return fig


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
        fig = result_figure(ds, time, path.name)
        try:
            fig.savefig(output, dpi=120)
        finally:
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
    plot_surface(ax, ds, time, cmap="Greys", displaced=False, colorbar=False)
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
