"""The defects of a dimple lattice in 3-D: dimples coloured by coordination, scars drawn.

:func:`plot_defects` draws the frame's surface (grey) with every dimple of its lattice
as a dot coloured by its coordination number z (5 red, 7 blue, 6 grey, others purple:
the charge q = 6 − z of :mod:`sandbox.patterns.defects`) and the triangulation's edges
between neighbouring defect sites (dislocations, scars) as black lines, on the visible
side of the surface (outward normal towards the viewer). :func:`sandbox.plotting.plot_result`
adds it to ``sandbox plot`` for files with defect data (``trackers: {defects: true}``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr

__all__ = ["COORDINATION_COLOURS", "plot_defects"]

COORDINATION_COLOURS: dict[int, str] = {5: "red", 6: "0.55", 7: "blue"}
"""Colour of a dimple of coordination z (others: purple)."""

ELEVATION, AZIMUTH = 25.0, -60.0
"""The view of :func:`sandbox.plotting.plot_surface`."""


def plot_defects(ax, ds: xr.Dataset, time: Any = None) -> dict[str, Any]:
    """Dimples coloured by coordination and the chains of defects on the embedded surface
    (a 3-D matplotlib axes); returns what was drawn (``analysis``, ``visible``: which
    dimples face the viewer, ``segments``: the defect–defect edges drawn)."""
    from .analysis import grid_of
    from .patterns.defects import analyse_defects, triangulate
    from .plotting import _frame, plot_surface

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
