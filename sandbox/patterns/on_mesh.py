"""The pattern measures on a triangulated surface: a mesh's vertices (issue 23 item 3).

A mesh grid (:class:`geometries.mesh_grid.MeshGrid`: values (n,) at the vertices, the
triangles ``grid.triangles``, the undirected edges ``grid.geometry.edges``) has no (θ1, θ2)
rings; the measures of :mod:`sandbox.patterns` that look at neighbouring cells look at the
mesh's edges and triangles instead:

- **dimples** (:func:`find_dimples`): vertices below ``threshold`` and below every vertex
  they share an edge with (ties broken by index, as on grids: of two equal neighbours the
  one of lower index is the minimum, a closed plateau has none), refined to a sub-vertex
  position by the quadratic w ≈ w_v + g·s + ½ sᵀHs fitted by least squares to the vertex
  and its ring (s in the vertex's tangent frame, ``grid.operators.frames``), its minimum
  −H⁻¹g where H is positive definite and within the ring's mean edge length (else the
  vertex itself); merged when closer than ``merge_distance``
  (:func:`~.dimples.merge_deepest`);
- **their triangulation** (:func:`triangulate`): the dual of their geodesic Voronoi cells
  on the mesh. Every vertex joins the cell of the dimple nearest along the mesh's edges
  (``scipy.sparse.csgraph.dijkstra``, all dimples as sources at once); a mesh triangle
  whose corners lie in three different cells is a triangle of dimples (a Voronoi vertex's
  dual), its sides the dimples' neighbours. It needs no chart and no convex hull, so it
  holds for any genus (the torus) and any shape; where the cells are proper (dimples many
  edge lengths apart) it triangulates the surface: Σ(6 − z) = 6χ, χ = V − E + F of the
  mesh (:class:`~.triangulation.Triangulation` checks it);
- **the spot set's topology** (:func:`spot_topology`): the subcomplex of the mesh that
  the spot set spans (its vertices, the edges and triangles with all their vertices in
  it), χ = V − E + F, split among the vertices as on grids (vertex 1, edge −½ to each
  end, triangle ⅓ to each corner); components along the edges; a component's elongation
  sqrt(λ1/λ2) of its area-weighted second moments in R³, ∞ for one that is not a disk
  (its own χ ≠ 1: a band around a torus, an annulus);
- **the charge the curvature requires** (:func:`required_charge`): (3/π)|Σ_region δ_v|
  with the vertices' angle defects δ_v (:meth:`geometries.mesh.Mesh.angle_defects`),
  whose sum over the surface is 2πχ exactly.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .dimples import merge_deepest
from .triangulation import Triangulation

__all__ = ["find_dimples", "is_mesh_grid", "required_charge", "spot_topology", "triangulate"]


def is_mesh_grid(grid: Any) -> bool:
    """Whether ``grid`` is a mesh's vertices (values (n,), ``grid.triangles``)."""
    return hasattr(grid, "triangles") and len(getattr(grid, "shape", ())) == 1


def _edge_graph(grid: Any):
    """The mesh's edges as a symmetric sparse matrix of their lengths."""
    from scipy.sparse import coo_matrix

    edges = np.asarray(grid.geometry.edges)
    lengths = np.linalg.norm(grid.points[edges[:, 0]] - grid.points[edges[:, 1]], axis=1)
    n = grid.shape[0]
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    columns = np.concatenate([edges[:, 1], edges[:, 0]])
    return coo_matrix((np.tile(lengths, 2), (rows, columns)), shape=(n, n)).tocsr()


# --- dimples ------------------------------------------------------------------------------------
def find_dimples(
    w: np.ndarray,
    grid: Any,
    threshold: np.ndarray | float,
    merge_distance: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Vertex minima of ``w`` below ``threshold`` and their refined positions (module
    docstring).

    Returns:
        The vertices of the minima (n,) and their positions in R³ (n, 3).
    """
    w = np.asarray(w, dtype=float)
    threshold = np.broadcast_to(np.asarray(threshold, dtype=float), w.shape)
    edges = np.asarray(grid.geometry.edges)  # each once, first < second
    first, second = edges[:, 0], edges[:, 1]
    minimum = w < threshold
    minimum[first[~(w[first] < w[second])]] = False  # strict towards later vertices
    minimum[second[~(w[second] <= w[first])]] = False  # non-strict towards earlier ones
    vertices = np.flatnonzero(minimum)
    positions, values = _refined(w, grid, vertices)
    if merge_distance is not None and merge_distance > 0 and len(vertices) > 1:
        keep = merge_deepest(positions, values, merge_distance)
        vertices, positions = vertices[keep], positions[keep]
    return vertices, positions


def _refined(w: np.ndarray, grid: Any, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sub-vertex positions (k, 3) of the minima at ``vertices`` and the fitted minimum
    values (module docstring)."""
    graph = _edge_graph(grid)
    frames = grid.operators.frames
    points = grid.points
    positions = points[vertices].copy()
    values = w[vertices].copy()
    for k, v in enumerate(vertices):
        ring = graph.indices[graph.indptr[v] : graph.indptr[v + 1]]
        s = (points[ring] - points[v]) @ frames[v].T  # (r, 2) in the tangent frame
        design = np.column_stack([s, 0.5 * s[:, 0] ** 2, s[:, 0] * s[:, 1], 0.5 * s[:, 1] ** 2])
        if len(ring) < 5:
            continue
        fit = np.linalg.lstsq(design, w[ring] - w[v], rcond=None)[0]
        g, hessian = fit[:2], np.array([[fit[2], fit[3]], [fit[3], fit[4]]])
        if np.linalg.eigvalsh(hessian)[0] <= 0:
            continue
        step = -np.linalg.solve(hessian, g)
        if np.linalg.norm(step) <= float(np.mean(np.linalg.norm(s, axis=1))):
            positions[k] = points[v] + step @ frames[v]
            values[k] = w[v] + 0.5 * float(g @ step)
    return positions, values


# --- the dimples' triangulation -----------------------------------------------------------------
def triangulate(vertices: np.ndarray, positions: np.ndarray, grid: Any) -> Triangulation:
    """The triangulation of the dimples at mesh ``vertices`` (positions (n, 3) in R³): the
    dual of their geodesic Voronoi cells on the mesh (module docstring); edge lengths are
    chords between the positions. Fewer than 4 dimples give empty arrays."""
    from scipy.sparse.csgraph import dijkstra

    vertices = np.asarray(vertices, dtype=int)
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    chi = int(grid.geometry.euler_characteristic)
    n = len(vertices)
    if n < 4:
        return Triangulation(np.zeros(0, int), np.zeros((0, 2), int), np.zeros(0), chi)
    _, _, sources = dijkstra(
        _edge_graph(grid), directed=False, indices=vertices, min_only=True,
        return_predecessors=True,
    )  # fmt: skip
    cell = np.full(grid.shape[0], -1)
    owner = np.full(grid.shape[0], -1)
    owner[vertices] = np.arange(n)
    reached = sources >= 0
    cell[reached] = owner[sources[reached]]
    corners = cell[np.asarray(grid.triangles)]
    three = (
        (corners[:, 0] != corners[:, 1])
        & (corners[:, 1] != corners[:, 2])
        & (corners[:, 2] != corners[:, 0])
        & np.all(corners >= 0, axis=1)
    )
    faces = np.unique(np.sort(corners[three], axis=1), axis=0)
    sides = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [0, 2]]])
    edges = np.unique(sides, axis=0) if len(sides) else np.zeros((0, 2), dtype=int)
    z = np.bincount(edges.ravel(), minlength=n).astype(int)
    lengths = np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1)
    return Triangulation(z, edges, lengths, chi)


# --- the spot set -------------------------------------------------------------------------------
def spot_topology(
    w: np.ndarray,
    level: np.ndarray,
    grid: Any,
    region: np.ndarray,
    area: float,
    wavelength: float,
):
    """Topology of the spot set {w < level} on the mesh, attributed to ``region`` (module
    docstring; the same measures as :func:`.topology.spot_topology`)."""
    from .topology import CellComplex, components, principal_moments, summarised

    spots = np.asarray(w < level, dtype=bool)
    edges = np.asarray(grid.geometry.edges)
    triangles = np.asarray(grid.triangles)
    in_edges = spots[edges].all(axis=1)
    in_faces = spots[triangles].all(axis=1)
    local = spots.astype(float)
    np.add.at(local, edges[in_edges].ravel(), -0.5)
    np.add.at(local, triangles[in_faces].ravel(), 1 / 3)
    n_components, labels = components(edges[in_edges, 0], edges[in_edges, 1], spots)
    complex_ = CellComplex(
        chi=int(spots.sum() - in_edges.sum() + in_faces.sum()),
        n_components=n_components,
        labels=labels,
        local=local,
        pole_local=np.zeros(2),
        pole_labels=np.full(2, -1),
    )
    elongations = np.zeros(0)
    if n_components:
        inside = labels >= 0
        lab = labels[inside]
        weights = np.asarray(grid.cell_volumes, dtype=float)[inside]
        eig = principal_moments(grid.points[inside].T, lab, weights, n_components)
        with np.errstate(divide="ignore", invalid="ignore"):
            elongations = np.sqrt(np.where(eig[:, 1] > 0, eig[:, 0] / eig[:, 1], np.inf))
        own_chi = np.bincount(lab, weights=local[inside], minlength=n_components)
        elongations[np.abs(own_chi - 1) > 1e-9] = np.inf  # not a disk
    return summarised(complex_, elongations, spots, region, np.zeros(2, bool), area, wavelength)


def required_charge(grid: Any, region: np.ndarray) -> float:
    """Q = (3/π)|Σ_region δ_v|: the disclination charge the region's curvature requires of
    a triangular lattice (:func:`.surface.required_charge`; 6χ on the whole surface)."""
    defects = np.asarray(grid.geometry.angle_defects(), dtype=float)
    return float(3 / math.pi * abs(np.sum(defects[np.asarray(region, dtype=bool)])))
