"""Export of a run to ParaView (``sandbox export --vtk RESULT.nc [-o DIR]``).

Each saved frame becomes a VTK unstructured grid (``<stem>_<k>.vtu``, written with
meshio: the ``vtk`` extra) of the grid's points Θ(θ1, θ2) in 3-D (lengths in units of
the film thickness h), with the point data ``u`` (the frame's normal displacement, in
h), ``Normals`` (the outward unit normal n, Eq. 3: ParaView's *Warp By Scalar* on u
then draws the film Θ + u n) and, on curved surfaces, ``H`` and ``K``; the cells are
the quadrilaterals between neighbouring points, closed across θ1 (and θ2) where the
surface closes (not on the plane, whose box is a period, not a closed surface), and
a fan of triangles over each pole of a sphere-like surface (made of the first or last
ring's points: no point is added). A run on a mesh (``geometry: {kind: mesh}``) is
exported on its own vertices and triangles, read from the result file's CF-UGRID topology
(:func:`mesh_of`; the mesh file itself is not needed), with area-weighted vertex
normals. ``<stem>.pvd`` lists the frames with their times (τ_h): opened in ParaView, it
is the run as a time series.
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

__all__ = ["ExportError", "export_vtk", "mesh_of", "surface_mesh"]


class ExportError(ValueError):
    """An export the user must change (not a run result, files in the way)."""


def surface_mesh(grid) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The points ``(n1·n2, 3)`` of ``grid`` in 3-D (index ``i·n2 + j`` for the grid
    point (θ1_i, θ2_j): u's C order) and its cells by VTK type (``quad``: four point
    indices each, counter-clockwise in (θ1, θ2); ``triangle``: the poles' fans)."""
    geometry = grid.geometry
    n1, n2 = grid.shape
    t1, t2 = np.meshgrid(*(np.asarray(c, dtype=float) for c in grid.axes_coords), indexing="ij")
    points = np.asarray(geometry.embedding(t1, t2), dtype=float).reshape(3, -1).T
    index = np.arange(n1 * n2).reshape(n1, n2)
    closes = [bool(grid.periodic[k]) and not getattr(geometry, "flat", False) for k in (0, 1)]
    i = np.arange(n1 if closes[0] else n1 - 1)
    j = np.arange(n2 if closes[1] else n2 - 1)
    i, j = np.meshgrid(i, j, indexing="ij")
    ip, jp = (i + 1) % n1, (j + 1) % n2
    quads = np.stack([index[i, j], index[ip, j], index[ip, jp], index[i, jp]], axis=-1)
    cells: dict[str, np.ndarray] = {"quad": quads.reshape(-1, 4)}
    if getattr(geometry, "theta2_ends", "") == "poles" and not grid.periodic[1] and n1 >= 3:
        fans = []
        for ring in (index[:, 0], index[:, -1]):
            k = np.arange(1, n1 - 1)
            fans.append(np.stack([np.full_like(k, ring[0]), ring[k], ring[k + 1]], axis=-1))
        cells["triangle"] = np.concatenate(fans)
    return points, cells


def mesh_of(ds) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray]:
    """(points (n, 3), {"triangle": (m, 3)}, outward unit normals (n, 3)) of a mesh run's
    result (an xarray Dataset with the topology of
    :func:`~sandbox.trackers.netcdf.create_mesh_topology`); the normal at a vertex is the
    area-weighted mean of its triangles' normals."""
    from .trackers.netcdf import MESH_FACE_NODES, MESH_NODE_COORDINATES

    names = MESH_NODE_COORDINATES
    points = np.stack([np.asarray(ds[name].values, dtype=float) for name in names], axis=1)
    faces = np.asarray(ds[MESH_FACE_NODES].values, dtype=np.int64)
    faces = faces - int(ds[MESH_FACE_NODES].attrs.get("start_index", 0))
    a, b, c = (points[faces[:, k]] for k in range(3))
    normals = np.zeros_like(points)
    for k in range(3):  # |a × b| is twice the area: the sum weights by area
        np.add.at(normals, faces[:, k], np.cross(b - a, c - a))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return points, {"triangle": faces}, normals


def _frame_names(stem: str, frames: int) -> list[str]:
    digits = max(4, len(str(frames - 1)))
    return [f"{stem}_{k:0{digits}d}.vtu" for k in range(frames)]


def _pvd(names: list[str], times: np.ndarray) -> str:
    rows = "\n".join(
        f'    <DataSet timestep={quoteattr(repr(float(t)))} group="" part="0" '
        f"file={quoteattr(name)}/>"
        for name, t in zip(names, times, strict=True)
    )
    return (
        '<?xml version="1.0"?>\n'
        '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
        f"  <Collection>\n{rows}\n  </Collection>\n</VTKFile>\n"
    )


def export_vtk(
    path: str | Path, out_dir: str | Path | None = None, *, overwrite: bool = False
) -> dict[str, Any]:
    """Every saved frame of the run result ``path`` as VTK files in ``out_dir`` (default:
    ``<result without .nc>_vtk`` beside it): ``<stem>_<k>.vtu`` per frame and
    ``<stem>.pvd`` (module docstring). Refuses (:class:`ExportError`) a file that is not
    a run result (no ``u`` over time on a surface grid: a branch file, a sweep's combined
    file), and files of the export that exist, without ``overwrite``; the result's
    ``ResultFileError`` for a file that is no sandbox result. Returns ``pvd``, ``frames``
    (the .vtu paths) and ``folder``."""
    from .analysis import grid_of, open_result
    from .studies.pages.files import replace_file
    from .trackers.netcdf import ResultFileError

    if importlib.util.find_spec("meshio") is None:
        msg = (
            "export --vtk needs meshio; install the vtk extra "
            "(pip install 'wrinkling-sandbox[vtk]')"
        )
        raise ExportError(msg)
    import meshio

    path = Path(path)
    folder = Path(out_dir) if out_dir is not None else path.with_name(f"{path.stem}_vtk")
    try:
        opened = open_result(path)
    except ResultFileError as err:
        raise ExportError(f"export --vtk: {err}; give the result file of sandbox run") from None
    with opened as ds:
        u = ds.get("u")
        on_mesh = u is not None and u.dims == ("time", "node") and "mesh" in ds
        if u is None or u.dims[:1] != ("time",) or (u.ndim != 3 and not on_mesh):
            dims = "none" if u is None else f"u{u.dims}"
            msg = (
                f"export --vtk: {str(path)!r} is not a run result (u over time, theta1, "
                f"theta2; it has {dims}); give the result file of sandbox run"
            )
            raise ExportError(msg)
        if not on_mesh:
            try:
                grid = grid_of(ds)
            except ResultFileError as err:
                raise ExportError(f"export --vtk: {err}") from None
        times = np.asarray(ds["time"].values, dtype=float)
        names = _frame_names(path.stem, len(times))
        targets = [folder / name for name in names] + [folder / f"{path.stem}.pvd"]
        if folder.exists() and not folder.is_dir():
            raise ExportError(f"export -o: {str(folder)!r} is not a folder; give a folder")
        in_the_way = [t for t in targets if os.path.lexists(t)]
        if in_the_way and not overwrite:
            msg = (
                f"export: {str(in_the_way[0])!r} exists ({len(in_the_way)} of the export's "
                f"{len(targets)} files do); use --overwrite to replace them, or -o another folder"
            )
            raise ExportError(msg)
        not_files = [t for t in in_the_way if not os.path.isfile(t) or os.path.islink(t)]
        if not_files:
            msg = (
                f"export: {str(not_files[0])!r} is not a regular file; remove it or -o "
                "another folder"
            )
            raise ExportError(msg)
        if on_mesh:
            points, cells, normals = mesh_of(ds)
        else:
            points, cells = surface_mesh(grid)
            t1, t2 = np.meshgrid(*(np.asarray(c, float) for c in grid.axes_coords), indexing="ij")
            normals = np.asarray(grid.geometry.normal(t1, t2), dtype=float).reshape(3, -1).T
        static = {"Normals": normals}
        for name in ("H", "K"):
            if name in ds:
                static[name] = np.asarray(ds[name].values, dtype=float).ravel()
        folder.mkdir(parents=True, exist_ok=True)
        blocks = [meshio.CellBlock(kind, data) for kind, data in cells.items()]
        for k, target in enumerate(targets[:-1]):
            values = np.asarray(ds["u"].isel(time=k).values, dtype=float).ravel()
            mesh = meshio.Mesh(points, blocks, point_data={"u": values, **static})
            replace_file(target, lambda to, mesh=mesh: meshio.write(to, mesh, file_format="vtu"))
        pvd = _pvd(names, times)
        replace_file(targets[-1], lambda to: to.write_text(pvd, encoding="utf-8"))
    return {"pvd": targets[-1], "frames": targets[:-1], "folder": folder}
