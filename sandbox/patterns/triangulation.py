"""The Delaunay triangulation of points on a surface, which the lattice measures and the
defect analysis share.

On surfaces with poles (sphere, spheroids, closed surfaces of revolution) it is the convex
hull (``scipy.spatial.ConvexHull``) of the points projected radially onto a unit sphere
about the surface's centroid — on a sphere exactly the spherical Delaunay triangulation;
on doubly periodic surfaces (plane, torus) the planar Delaunay triangulation
(``scipy.spatial.Delaunay``) of the points and their eight periodic images in isothermal
coordinates (θ1, ψ), ψ = ∫ sqrt(a22/a11) dθ2, in which the metric is conformal
(ds² = a11 (dθ1² + dψ²)) so that "nearest" means the same as on the surface. Euler's
formula gives Σ(6 − z) = 6χ for a triangulation of the whole closed surface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .surface import Isothermal, cell_weights, grid_info

if TYPE_CHECKING:
    from geometries.grid import SurfaceGrid

__all__ = ["Triangulation", "euler_characteristic", "triangulate"]


@dataclass(frozen=True)
class Triangulation:
    """A Delaunay triangulation of points on a surface.

    ``z``: coordination number of each point; ``edges``: pairs of point indices (each edge
    once; on periodic surfaces an edge to a periodic image joins the two originals);
    ``lengths``: their lengths on the surface; ``euler_characteristic``: χ of the
    surface it covers (2 with poles, 0 doubly periodic), so that Σ(6 − z) = 6χ."""

    z: np.ndarray
    edges: np.ndarray
    lengths: np.ndarray
    euler_characteristic: int

    @property
    def charge(self) -> int:
        """Σ(6 − z) over the points (6χ for a valid triangulation of the whole surface)."""
        return int(np.sum(6 - self.z))

    @property
    def valid(self) -> bool:
        """Whether it triangulates the surface: Σ(6 − z) = 6χ (Euler / Gauss–Bonnet)."""
        return len(self.z) > 0 and self.charge == 6 * self.euler_characteristic


def euler_characteristic(grid: SurfaceGrid) -> int:
    """χ of the grid's surface: 2 for a closed surface with poles, 0 doubly periodic; a
    mesh's own V − E + F (:mod:`.on_mesh` triangulates dimples there)."""
    if len(grid.shape) == 1 and hasattr(grid, "triangles"):  # a mesh's vertices
        return int(grid.geometry.euler_characteristic)
    _, _, poles = grid_info(grid)
    return 2 if poles else 0


def triangulate(theta: np.ndarray, grid: SurfaceGrid) -> Triangulation:
    """The Delaunay triangulation of the points ``theta`` = (θ1, θ2), shape (n, 2), on
    the grid's surface (module docstring: convex hull on surfaces with poles, periodic
    Delaunay in isothermal coordinates on doubly periodic ones).

    Points get a deterministic jitter of 1e-9 of their spacing so that degenerate (e.g.
    cocircular) configurations are triangulated consistently in every periodic copy.
    Fewer than 4 points, or points that span no triangulation, give empty arrays."""
    theta = np.asarray(theta, dtype=float).reshape(-1, 2)
    chi = euler_characteristic(grid)
    if len(theta) < 4:
        return Triangulation(*_empty(), chi)
    rng = np.random.default_rng(12345)
    if chi == 2:
        return Triangulation(*_hull_triangulation(theta, grid, rng), chi)
    return Triangulation(*_periodic_triangulation(theta, grid, rng), chi)


def _empty() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return np.zeros(0, dtype=int), np.zeros((0, 2), dtype=int), np.zeros(0)


def _hull_triangulation(
    theta: np.ndarray, grid: SurfaceGrid, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sphere-like surfaces: convex hull of the points projected onto a unit sphere."""
    from scipy.spatial import ConvexHull, QhullError

    n = len(theta)
    geometry = grid.geometry
    points = np.asarray(geometry.embedding(theta[:, 0], theta[:, 1]), dtype=float).T
    t1, t2 = grid.coordinate_arrays
    cells = np.asarray(geometry.embedding(t1, t2), dtype=float).reshape(3, -1)
    weights = cell_weights(grid).ravel()
    centre = cells @ weights / weights.sum()
    radial = points - centre
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    radial += rng.normal(scale=1e-9 / math.sqrt(n), size=radial.shape)
    try:
        hull = ConvexHull(radial)
    except QhullError:
        return _empty()
    simplices = hull.simplices
    edges = np.concatenate([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    z = np.bincount(edges.ravel(), minlength=n)
    lengths = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    return z, edges, lengths


def _periodic_triangulation(
    theta: np.ndarray, grid: SurfaceGrid, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Doubly periodic surfaces: Delaunay triangulation of a 3 × 3 tiling in (θ1, ψ)."""
    from scipy.spatial import Delaunay, QhullError

    n = len(theta)
    iso = Isothermal(grid)
    s = iso.coordinates(theta)
    periods = iso.periods
    spacing = math.sqrt(periods[0] * periods[1] / n)
    s = s + rng.normal(scale=1e-9 * spacing, size=s.shape)
    shifts = np.array([(k1, k2) for k1 in (-1, 0, 1) for k2 in (-1, 0, 1)], dtype=int)
    tiled = (s[None, :, :] + shifts[:, None, :] * periods).reshape(-1, 2)
    try:
        tri = Delaunay(tiled)
    except QhullError:
        return _empty()
    indptr, indices = tri.vertex_neighbor_vertices
    central = 4 * n + np.arange(n)  # shifts[4] == (0, 0): the copies in the original cell
    z = (indptr[central + 1] - indptr[central]).astype(int)
    src = np.repeat(np.arange(n), z)
    neighbours = np.concatenate([indices[indptr[v] : indptr[v + 1]] for v in central])
    dst = neighbours % n
    shift = shifts[neighbours // n]
    # every periodic edge (k, m, shift) is also seen from m as (m, k, −shift): keep one
    forward = (shift[:, 0] > 0) | ((shift[:, 0] == 0) & (shift[:, 1] > 0))
    keep = (src < dst) | ((src == dst) & forward)
    d = tiled[neighbours[keep]] - tiled[central[src[keep]]]
    rho = 0.5 * (iso.rho(theta[src[keep], 1]) + iso.rho(theta[dst[keep], 1]))
    edges = np.stack([src[keep], dst[keep]], axis=-1)
    return z, edges, rho * np.linalg.norm(d, axis=1)
