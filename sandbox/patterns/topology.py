"""Topology of the spot set: Euler characteristic, Euler density, components, elongation.

**Euler characteristic** χ of the spot set S = {w < mean w} (pixels as vertices,
4-neighbour edges, 2×2 squares as faces; across the poles a polar vertex closes the cap;
see :class:`CellComplex`), counted per hexagon cell of the pattern's wavenumber k
(:func:`~.wavelength.pattern_wavelength`, cell area 8π²/(√3 k²)): ``euler_density``
(:func:`~.classify.classify` counts it per cell (√3/2) d² of the dimples' lattice spacing d
where they have one, of which this cell is the proxy).
Every spot of a hexagon pattern is a disk (χ = 1 per cell: density 1); stripes are bands
closed around the surface (χ = 0); a labyrinth is a branched, perforated cluster with
χ ≈ 0 (the Euler characteristic density of a Gaussian field vanishes at its mean level).
In a region, χ is the sum of the local Euler characteristic of its cells (the set is not
cut at the region's edge, which would turn bands into disks).

**Elongation** of the spot components: sqrt(λ1/λ2) of their second-moment tensor on the
surface (1 for round dimples; ∞ for bands that wrap around the surface).

A dimple is **isolated** when its spot component holds no other dimple and is round
(elongation < :data:`~.thresholds.ELONGATION_DIMPLE`): minima along a stripe's trough do
not count towards the hexagonal area (:mod:`.lattice`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .surface import Isothermal, cell_weights, grid_info
from .thresholds import ELONGATION_DIMPLE, ELONGATION_MIN_CELLS

if TYPE_CHECKING:
    from geometries.grid import SurfaceGrid

__all__ = [
    "CellComplex",
    "SpotTopology",
    "cell_complex",
    "components",
    "euler_characteristic",
    "isolated_dimples",
    "principal_moments",
    "spot_topology",
    "summarised",
]


# ----------------------------------------------------------------------------- cell complex
@dataclass
class CellComplex:
    """The cell complex of a set of grid cells, with its Euler characteristic.

    Vertices are the cells of the set (plus a polar vertex per capped pole), edges join
    4-neighbours in the set (θ1 periodic; θ2 periodic, or joined to the polar vertex on
    sphere-like surfaces), faces are the 2×2 blocks (and polar triangles) in the set.
    ``local`` splits χ among the vertices: each vertex counts 1, each edge −1/2 to both
    ends, each k-gon +1/k to each corner; summed over a region it is the Euler
    characteristic of the set attributed to that region, without the spurious disks and
    bands that cutting the set along the region's edge would create.
    """

    chi: int
    n_components: int
    labels: np.ndarray
    """Component of every cell (−1 outside the set), shape ``grid.shape``."""
    local: np.ndarray
    """Local Euler characteristic of every cell, shape ``grid.shape`` (0 outside)."""
    pole_local: np.ndarray
    """Local Euler characteristic of the two polar vertices (0 where not in the set)."""
    pole_labels: np.ndarray
    """Component of the two polar vertices (−1 where not in the set)."""


def cell_complex(
    inside: np.ndarray, grid: SurfaceGrid, pole_inside: tuple[bool, bool] = (False, False)
) -> CellComplex:
    """Euler characteristic, components and local Euler characteristic of a set of cells.

    Args:
        inside: boolean array of ``grid.shape``.
        grid: the surface grid.
        pole_inside: whether the polar vertices (first, last θ2 end) belong to the set
            (sphere-like surfaces only).
    """
    inside = np.asarray(inside, dtype=bool)
    per1, per2, poles = grid_info(grid)
    n1, n2 = inside.shape
    n = inside.size
    index = np.arange(n).reshape(n1, n2)
    # vertices 0 … n − 1 are the cells, n and n + 1 the polar vertices
    local = np.zeros(n + 2)
    local[:n] = inside.ravel()
    src, dst = _grid_edges(inside, index, per1, per2)
    faces = _square_faces(inside, index, per1, per2, local)
    vertices = int(inside.sum())
    if poles:
        polar_vertices, polar_faces = _polar_caps(inside, index, pole_inside, local, src, dst)
        vertices += polar_vertices
        faces += polar_faces
    src_all = np.concatenate(src).astype(int)
    dst_all = np.concatenate(dst).astype(int)
    np.add.at(local, src_all, -0.5)
    np.add.at(local, dst_all, -0.5)
    member = np.concatenate([inside.ravel(), np.asarray(pole_inside, dtype=bool) & poles])
    n_components, cell_labels = components(src_all, dst_all, member)
    return CellComplex(
        chi=int(vertices - len(src_all) + faces),
        n_components=n_components,
        labels=cell_labels[:n].reshape(n1, n2),
        local=local[:n].reshape(n1, n2),
        pole_local=local[n:],
        pole_labels=cell_labels[n:],
    )


def _shifted(a: np.ndarray, axis: int, periodic: bool) -> np.ndarray:
    """a[i + 1] along ``axis`` (False beyond a non-periodic end)."""
    if periodic:
        return np.roll(a, -1, axis=axis)
    out = np.zeros_like(a)
    if axis == 0:
        out[:-1] = a[1:]
    else:
        out[:, :-1] = a[:, 1:]
    return out


def _grid_edges(
    inside: np.ndarray, index: np.ndarray, per1: bool, per2: bool
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Ends of the edges between 4-neighbours in the set, one array per axis."""
    src, dst = [], []
    for axis, periodic in ((0, per1), (1, per2)):
        both = inside & _shifted(inside, axis, periodic)
        src.append(index[both])
        dst.append(_shifted(index, axis, periodic)[both])
    return src, dst


def _square_faces(
    inside: np.ndarray, index: np.ndarray, per1: bool, per2: bool, local: np.ndarray
) -> int:
    """Number of 2×2 blocks fully inside; adds their 1/4 per corner to ``local``."""
    # corners (i, j), (i+1, j), (i, j+1), (i+1, j+1)
    right = _shifted(inside, 0, per1)
    up = _shifted(inside, 1, per2)
    block = inside & right & up & _shifted(up, 0, per1)
    corners = [index, _shifted(index, 0, per1), _shifted(index, 1, per2)]
    corners.append(_shifted(corners[2], 0, per1))
    for corner in corners:
        np.add.at(local, corner[block], 0.25)
    return int(block.sum())


def _polar_caps(
    inside: np.ndarray,
    index: np.ndarray,
    pole_inside: tuple[bool, bool],
    local: np.ndarray,
    src: list[np.ndarray],
    dst: list[np.ndarray],
) -> tuple[int, int]:
    """Polar vertices in the set, joined to their ring and closing its triangles.

    Appends the polar edges to ``src``/``dst``, adds the local χ of vertices and triangles
    to ``local``, and returns the numbers of polar vertices and triangles.
    """
    n = inside.size
    n2 = inside.shape[1]
    vertices = faces = 0
    for k, (column, on) in enumerate(((0, pole_inside[0]), (n2 - 1, pole_inside[1]))):
        if not on:
            continue
        pole = n + k
        vertices += 1
        local[pole] += 1
        ring = inside[:, column]
        src.append(np.full(int(ring.sum()), pole))
        dst.append(index[ring, column])
        triangle = ring & np.roll(ring, -1)
        faces += int(triangle.sum())
        local[pole] += triangle.sum() / 3
        np.add.at(local, index[triangle, column], 1 / 3)
        np.add.at(local, np.roll(index[:, column], -1)[triangle], 1 / 3)
    return vertices, faces


def components(src: np.ndarray, dst: np.ndarray, member: np.ndarray) -> tuple[int, np.ndarray]:
    """Number of connected components of the set, and the component of every vertex (−1
    outside the set)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    size = len(member)
    graph = coo_matrix((np.ones(len(src)), (src, dst)), shape=(size, size))
    _, labels = connected_components(graph, directed=False)
    cell_labels = np.full(size, -1)
    if not member.any():
        return 0, cell_labels
    _, compact = np.unique(labels[member], return_inverse=True)
    cell_labels[member] = compact
    return int(compact.max() + 1), cell_labels


def euler_characteristic(
    inside: np.ndarray, grid: SurfaceGrid, pole_inside: tuple[bool, bool] = (False, False)
) -> tuple[int, int]:
    """Euler characteristic χ and number of connected components of a set of cells.

    χ of a disk is 1, of a band closed around a torus 0, of the whole sphere 2 (with
    ``pole_inside=(True, True)``); see :class:`CellComplex` for the complex.
    """
    complex_ = cell_complex(inside, grid, pole_inside)
    return complex_.chi, complex_.n_components


# ----------------------------------------------------------------------------- elongation
def _elongations(labels: np.ndarray, grid: SurfaceGrid, n_components: int) -> np.ndarray:
    """sqrt(λ1/λ2) of the area-weighted second moments of each component on the surface."""
    if n_components == 0:
        return np.zeros(0)
    inside = labels >= 0
    lab = labels[inside]
    w = cell_weights(grid)[inside]
    _, _, poles = grid_info(grid)
    t1, t2 = (np.broadcast_to(c, grid.shape)[inside] for c in grid.coordinate_arrays)
    if poles:  # (θ1, θ2) are singular at the poles: moments in R³
        x = np.asarray(grid.geometry.embedding(t1, t2), dtype=float)  # (3, m)
        wrapped = np.zeros(n_components, dtype=bool)
    else:
        x, wrapped = _unwrapped(lab, w, t1, t2, grid, n_components)
    eig = principal_moments(x, lab, w, n_components)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.sqrt(np.where(eig[:, 1] > 0, eig[:, 0] / eig[:, 1], np.inf))
    ratio[wrapped] = np.inf
    return ratio


def _unwrapped(
    lab: np.ndarray,
    w: np.ndarray,
    t1: np.ndarray,
    t2: np.ndarray,
    grid: SurfaceGrid,
    n_components: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Lengths from each component's circular mean in isothermal coordinates, shape (2, m),
    and which components wrap around the surface (span more than 0.45 of a period)."""
    iso = Isothermal(grid)
    s = iso.coordinates(np.stack([t1, t2], axis=-1))
    rho = iso.rho(t2)
    deltas = []
    wrapped = np.zeros(n_components, dtype=bool)
    for axis in range(2):
        period = iso.periods[axis]
        angle = 2 * np.pi * s[:, axis] / period
        c = np.bincount(lab, weights=w * np.cos(angle), minlength=n_components)
        sn = np.bincount(lab, weights=w * np.sin(angle), minlength=n_components)
        centre = np.arctan2(sn, c) * period / (2 * np.pi)
        delta = np.mod(s[:, axis] - centre[lab] + 0.5 * period, period) - 0.5 * period
        extent = np.zeros(n_components)
        np.maximum.at(extent, lab, np.abs(delta))
        wrapped |= extent > 0.45 * period
        deltas.append(delta * rho)
    return np.array(deltas), wrapped


def principal_moments(
    x: np.ndarray, lab: np.ndarray, w: np.ndarray, n_components: int
) -> np.ndarray:
    """Eigenvalues (descending) of each component's area-weighted covariance of x (dim, m)."""
    total = np.bincount(lab, weights=w, minlength=n_components)
    mean = np.array([np.bincount(lab, weights=w * xi, minlength=n_components) for xi in x])
    mean /= total
    d = x - mean[:, lab]
    dim = len(x)
    cov = np.empty((n_components, dim, dim))
    for a in range(dim):
        for b in range(a, dim):
            m = np.bincount(lab, weights=w * d[a] * d[b], minlength=n_components) / total
            cov[:, a, b] = cov[:, b, a] = m
    return np.linalg.eigvalsh(cov)[:, ::-1]


# ----------------------------------------------------------------------------- the spot set
@dataclass
class SpotTopology:
    """The topological measures of the spot set in a region (see the module docstring)."""

    complex: CellComplex
    """The complex of the spot set on the whole surface."""
    elongations: np.ndarray
    """Elongation of every component of ``complex``."""
    euler_characteristic: float
    n_components: int
    euler_density: float
    elongation: float
    """Median elongation of the components in the region of ≥ ELONGATION_MIN_CELLS cells."""


def spot_topology(
    w: np.ndarray,
    level: np.ndarray,
    grid: SurfaceGrid,
    region: np.ndarray,
    area: float,
    wavelength: float,
) -> SpotTopology:
    """Topology of the spot set {w < level}, attributed to ``region``.

    Args:
        w: the spot field (:func:`~.dimples.spot_field`), shape ``grid.shape``.
        level: the spot level per cell (the mean of w in the cell's region).
        grid: the surface grid.
        region: boolean array of ``grid.shape``; the set is built on the whole surface.
        area: area of the region.
        wavelength: the pattern wavelength λ = 2π/k, which sets the hexagon cell.
    """
    spots = w < level
    _, _, poles = grid_info(grid)
    pole_inside = (False, False)
    pole_in_region = np.zeros(2, dtype=bool)
    if poles:  # a pole's value is that of the ring of cells around it
        pole_inside = tuple(bool(np.mean(w[:, c]) < np.mean(level[:, c])) for c in (0, -1))
        pole_in_region = np.array([np.mean(region[:, c]) > 0.5 for c in (0, -1)])
    cx = cell_complex(spots, grid, pole_inside)
    elongations = _elongations(cx.labels, grid, cx.n_components)
    return summarised(cx, elongations, spots, region, pole_in_region, area, wavelength)


def summarised(
    cx: CellComplex,
    elongations: np.ndarray,
    spots: np.ndarray,
    region: np.ndarray,
    pole_in_region: np.ndarray,
    area: float,
    wavelength: float,
) -> SpotTopology:
    """The :class:`SpotTopology` in ``region`` of the spot set's complex ``cx`` (a grid's,
    or a mesh's: :mod:`.on_mesh`) with the elongation of each of its components."""
    chi = float(np.sum(cx.local[region]) + np.sum(cx.pole_local[pole_in_region]))
    # area of one cell of a hexagonal lattice of wavenumber k: (√3/2) d², d = 4π/(√3 k),
    # that is (2/√3) λ²
    cell_area = 2 * wavelength**2 / math.sqrt(3)
    in_region_labels = np.unique(
        np.concatenate([cx.labels[region & spots], cx.pole_labels[pole_in_region]])
    )
    in_region_labels = in_region_labels[in_region_labels >= 0]
    sizes = np.bincount(cx.labels[cx.labels >= 0], minlength=cx.n_components)
    chosen = in_region_labels[sizes[in_region_labels] >= ELONGATION_MIN_CELLS]
    return SpotTopology(
        complex=cx,
        elongations=elongations,
        euler_characteristic=chi,
        n_components=len(in_region_labels),
        euler_density=chi * cell_area / area,
        elongation=float(np.median(elongations[chosen])) if len(chosen) else math.nan,
    )


def isolated_dimples(topology: SpotTopology, *cells: np.ndarray) -> np.ndarray:
    """Which dimples (cells (i, j); on a mesh their vertices) are alone in a round spot
    component."""
    cx = topology.complex
    dimple_label = cx.labels[cells]
    valid = dimple_label >= 0
    per_component = np.bincount(dimple_label[valid], minlength=cx.n_components)
    isolated = np.zeros(len(dimple_label), dtype=bool)
    isolated[valid] = (per_component[dimple_label[valid]] == 1) & (
        topology.elongations[dimple_label[valid]] < ELONGATION_DIMPLE
    )
    return isolated
