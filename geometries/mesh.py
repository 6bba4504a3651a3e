"""A triangulated surface read from a file: the ``mesh`` geometry plugin (issue 23 item 3).

Scene: ``geometry: {kind: mesh, path: surface.obj}`` (the path relative to the scene
file's folder, or absolute); the mesh is the grid, so such a scene has no ``grid``
section. Any closed, oriented, manifold triangulation that meshio reads (.obj, .ply,
.stl, .vtk, .vtu, .msh, ...: the ``mesh`` extra) serves; the vertices are the unknowns.

Reading (:func:`read_triangulation`): the file's triangles (point and line cells, which
gmsh files carry, are left out; quadrilaterals, polygons and volume cells are refused),
points that no triangle uses dropped, points with identical coordinates merged (STL
stores each triangle's corners apart); the other points keep the file's order. Checks
(:func:`check_triangulation`), each a :class:`MeshError` that names the file and the
problem:

- a degenerate triangle (a repeated vertex, or zero area);
- holes: boundary edges, which only one triangle has (the sandbox's surfaces are closed);
- non-manifold edges, which more than two triangles share;
- inconsistent orientation: two triangles that traverse their common edge in the same
  direction (their normals disagree; a Möbius-like surface cannot be oriented at all).

A consistently oriented surface whose enclosed volume (1/6)Σ x_a · (x_b × x_c) is
negative is turned outward (every triangle's order reversed), so normals point outward
as the seed's convention asks (docs/seed_conventions.md: a sphere has H = −1/R).

Operators (:mod:`geometries.mesh_grid`): the cotangent Laplace–Beltrami stiffness matrix
L of robust-laplacian and the lumped (mixed Voronoi) mass matrix M of libigl, Δ = −M⁻¹L.

Curvature (:meth:`Mesh.curvature_fields`): libigl's principal curvatures
(``igl.principal_curvature``: a quadric fitted to each vertex's neighbourhood of
:data:`CURVATURE_RADIUS` = 2 mean edge lengths; its default 5 is 4–5 times less accurate on
these meshes), with the seed's sign: libigl's κ are positive where the surface bends away
from its outward normal (a sphere: +1/R), the seed's b_{αβ} = n · a_{α,β} negative there,
so κ_i here = −κ_i(libigl) and H = (κ1 + κ2)/2, K = κ1κ2 (R, S, T of Eq. 26 from them);
the tensors b and c of Eq. (34) as 3 × 3 tangent tensors per vertex, b = Σ κ_i d_i d_iᵀ,
c = Σ κ_i² d_i d_iᵀ (d_i the principal directions). Measured error (tests/test_mesh.py):
on icospheres of radius 20 h with 2562 and 10242 vertices max |H R + 1| = 5.9e-3, 1.5e-3
and max |K R² − 1| = 1.2e-2, 3.0e-3; on the torus R1 = 20, R2 = 8 h (96 × 48 and 192 × 96
vertices) max |H − H_exact| / max |H_exact| = 1.3e-2, 3.3e-3 and max |K − K_exact| /
max |K_exact| = 2.5e-2, 6.2e-3: second order in the edge length. The tensors in each
vertex's orthonormal frame (what Eq. 34 uses, :mod:`geometries.mesh_grid`): on those
icospheres max |b R + δ| = 5.9e-3, 1.5e-3 and max |c R² − δ| = 1.2e-2, 3.0e-3
(tests/test_mesh_eq34.py); as 3 × 3 tensors on the torus max |b − b_exact| / max |κ| =
1.7e-2, 4.2e-3 and |c − c_exact| / max κ² = 3.4e-2, 8.5e-3. Eq. (34) runs on meshes
(:mod:`sandbox.models.eq34`); :meth:`Mesh.angle_defects` is the discrete ∫K (Σ = 2πχ)
that the pattern measures take (:mod:`sandbox.patterns.on_mesh`).

Expressions (``initial: {kind: expression}``) take the vertices' coordinates x, y, z
(:attr:`Mesh.expression_names`, :meth:`MeshGrid.expression_variables`).

Resolution: the rule of :mod:`sandbox.resolution` (its finite-volume line) with the mean
edge length as the grid spacing (:meth:`Mesh.grid_spacing`).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .base import Geometry, invariants_of

Array = np.ndarray

SURFACE_CELLS = ("triangle",)
IGNORED_CELLS = ("vertex", "line", "line3")
"""meshio cell types a surface file may carry besides its triangles (gmsh's points and
curves): left out."""
CURVATURE_RADIUS = 2
"""libigl's neighbourhood for the principal curvatures, in mean edge lengths."""


class MeshError(ValueError):
    """A mesh file that cannot be read or is not a closed, oriented, manifold surface."""


def _example(pairs: Array) -> str:
    i, j = (int(v) for v in pairs[0])
    return f"e.g. between vertices {i} and {j}"


def read_triangulation(path: str | os.PathLike) -> tuple[Array, Array]:
    """(points (n, 3), triangles (m, 3)) of a surface file, read by meshio and checked
    (:func:`check_triangulation`, module docstring); MeshError names file and problem."""
    try:
        import meshio
    except ImportError:
        msg = "geometry 'mesh' reads files with meshio: pip install 'wrinkling-sandbox[mesh]'"
        raise ImportError(msg) from None
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"{path}: mesh file not found")
    try:
        mesh = meshio.read(os.fspath(path))
    except Exception as err:  # meshio's own errors name the format's problem
        raise MeshError(f"{path}: cannot read the mesh ({type(err).__name__}: {err})") from None
    triangles, others = [], set()
    for block in mesh.cells:
        if block.type in SURFACE_CELLS:
            triangles.append(np.asarray(block.data, dtype=np.int64))
        elif block.type not in IGNORED_CELLS:
            others.add(block.type)
    if others:
        msg = (
            f"{path}: cells of type {sorted(others)} are not triangles; the mesh geometry "
            "takes triangulated surfaces (triangulate quadrilaterals and polygons, take the "
            "boundary surface of a volume mesh)"
        )
        raise MeshError(msg)
    if not triangles:
        raise MeshError(f"{path}: the file has no triangles")
    points = np.asarray(mesh.points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise MeshError(f"{path}: points must have 3 coordinates, not shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise MeshError(f"{path}: a point coordinate is not finite")
    triangles = np.concatenate(triangles)
    if triangles.min() < 0 or triangles.max() >= len(points):
        raise MeshError(f"{path}: a triangle refers to a point the file does not have")
    used = np.unique(triangles)  # drop unused points, merge duplicates, keep the order
    unique, first, inverse = np.unique(points[used], axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    renumber = np.empty(len(points), dtype=np.int64)
    renumber[used] = rank[inverse.ravel()]
    merged = unique[order]
    return merged, check_triangulation(merged, renumber[triangles], path)


def check_triangulation(points: Array, triangles: Array, source: Any = "mesh") -> Array:
    """The triangles of a closed, consistently oriented, manifold surface, turned outward;
    a :class:`MeshError` naming ``source`` and the first problem found (module docstring)."""
    triangles = np.asarray(triangles, dtype=np.int64)
    a, b, c = triangles.T
    repeated = np.flatnonzero((a == b) | (b == c) | (c == a))
    if repeated.size:
        k = int(repeated[0])
        msg = f"{source}: triangle {k} repeats a vertex ({triangles[k].tolist()}): degenerate"
        raise MeshError(msg)
    normals = np.cross(points[b] - points[a], points[c] - points[a])
    areas = 0.5 * np.linalg.norm(normals, axis=1)
    flat = np.flatnonzero(areas <= 1e-12 * areas.mean())
    if flat.size:
        msg = f"{source}: triangle {int(flat[0])} has zero area (its corners are collinear)"
        raise MeshError(msg)
    directed = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges, counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    boundary = edges[counts == 1]
    if boundary.size:
        msg = (
            f"{source}: the surface has holes: {len(boundary)} boundary edge(s) that only one "
            f"triangle has ({_example(boundary)}); the mesh geometry needs a closed surface"
        )
        raise MeshError(msg)
    shared = edges[counts > 2]
    if shared.size:
        msg = (
            f"{source}: {len(shared)} non-manifold edge(s) shared by more than two triangles "
            f"({_example(shared)}); every edge of a surface belongs to exactly two"
        )
        raise MeshError(msg)
    same, twice = np.unique(directed, axis=0, return_counts=True)
    clashing = same[twice > 1]
    if clashing.size:
        msg = (
            f"{source}: inconsistent orientation: {len(clashing)} edge(s) traversed in the "
            f"same direction by both their triangles ({_example(clashing)}); orient every "
            "triangle the same way (counter-clockwise seen from outside)"
        )
        raise MeshError(msg)
    volume = np.sum(np.einsum("ij,ij->i", points[a], np.cross(points[b], points[c]))) / 6
    return triangles if volume > 0 else triangles[:, ::-1].copy()


class Mesh(Geometry):
    """A closed triangulated surface from the file at ``path`` (lengths in units of h).

    Args:
        path: a surface file meshio reads (module docstring); relative paths are taken
            from the working directory (scene files resolve theirs from their folder).
    """

    kind: ClassVar[str] = "mesh"
    axes: ClassVar[tuple[str, ...]] = ("node",)
    own_grid: ClassVar[bool] = True
    """The mesh is the grid: a scene has no ``grid`` section (:func:`sandbox.plan.check_scene`)."""
    expression_names: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    """The variables of expressions on the mesh (``initial: {kind: expression}``): the
    vertices' coordinates in R³, in units of h (:meth:`MeshGrid.expression_variables`)."""

    def __init__(self, path: str | os.PathLike):
        if not isinstance(path, str | os.PathLike) or not os.fspath(path):
            raise MeshError(f"geometry 'mesh': path={path!r} must be the name of a mesh file")
        self.path = os.fspath(path)
        self.points, self.triangles = read_triangulation(self.path)
        self.axes_bounds = ((0.0, float(len(self.points))),)
        self.periodic = (False,)

    def parameters(self) -> dict[str, Any]:
        return {"path": self.path}

    # --- a mesh has no parametrisation ---------------------------------------------------
    def _no_parameters(self, *args: Any) -> Array:
        msg = (
            f"{self!r} has no parametrisation Θ(θ1, θ2): its points are the mesh's vertices "
            "(grid.points), its curvature comes from curvature_fields(grid)"
        )
        raise TypeError(msg)

    embedding = tangents = second_derivatives = _no_parameters

    # --- the triangulation's measures ---------------------------------------------------------
    @functools.cached_property
    def edges(self) -> Array:
        """The undirected edges (pairs of vertex indices), each once."""
        t = self.triangles
        pairs = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        return np.unique(np.sort(pairs, axis=1), axis=0)

    def grid_spacing(self) -> float:
        """The mean edge length: the spacing of the resolution rule (module docstring)."""
        p = self.points
        return float(np.mean(np.linalg.norm(p[self.edges[:, 0]] - p[self.edges[:, 1]], axis=1)))

    @property
    def grid_size(self) -> int:
        """The number of vertices: the unknowns of a field on the mesh."""
        return len(self.points)

    @property
    def euler_characteristic(self) -> int:
        """V − E + F: 2 for a sphere, 0 for a torus (2 − 2 genus per component)."""
        return len(self.points) - len(self.edges) + len(self.triangles)

    def angle_defects(self) -> Array:
        """2π minus the angles of the triangles at each vertex: the discrete ∫K dω of the
        vertex's share of the surface, whose sum is 2πχ exactly (Gauss–Bonnet)."""
        p, t = self.points, self.triangles
        defects = np.full(len(p), 2 * np.pi)
        for corner in range(3):
            here = p[t[:, corner]]
            a = p[t[:, (corner + 1) % 3]] - here
            b = p[t[:, (corner + 2) % 3]] - here
            angle = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1))
            np.subtract.at(defects, t[:, corner], angle)
        return defects

    def area(self) -> float:
        """The triangles' total area."""
        p, t = self.points, self.triangles
        cross = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
        return float(0.5 * np.sum(np.linalg.norm(cross, axis=1)))

    # --- grids and fields ---------------------------------------------------------------------
    def spectral_family(self) -> type | None:
        return None

    def make_grid(self, shape: Any = None, method: str = "fem", nodes: str = "uniform"):
        """The mesh's own grid (:class:`~geometries.mesh_grid.MeshGrid`): its vertices.
        ``shape``, where given, must be the number of vertices; ``method`` 'fem'."""
        from .mesh_grid import MeshGrid

        n = len(self.points)
        if shape is not None and tuple(np.atleast_1d(shape)) != (n,):
            msg = f"{self!r}: the mesh is the grid ({n} vertices); shape={shape!r} does not fit"
            raise ValueError(msg)
        if method != "fem" or nodes != "uniform":
            msg = f"{self!r}: method={method!r}, nodes={nodes!r}; a mesh has 'fem', 'uniform'"
            raise ValueError(msg)
        return MeshGrid(self)

    @functools.cached_property
    def principal_curvatures(self) -> tuple[Array, Array, Array, Array]:
        """(κ1, κ2, d1, d2): principal curvatures per vertex in the seed's sign (module
        docstring) and their unit directions (n, 3), from libigl."""
        try:
            import igl
        except ImportError:
            msg = "geometry 'mesh' needs libigl: pip install 'wrinkling-sandbox[mesh]'"
            raise ImportError(msg) from None
        d1, d2, k1, k2, _ = igl.principal_curvature(
            np.ascontiguousarray(self.points), np.ascontiguousarray(self.triangles),
            radius=CURVATURE_RADIUS,
        )  # fmt: skip
        return -np.asarray(k1), -np.asarray(k2), np.asarray(d1), np.asarray(d2)

    def curvature_invariants(self, *nodes: Array) -> dict[str, Array]:
        """H, K and R = 4H² − 2K, S = 2H(4H² − 3K), T = 16H²(H² − K) + 2K² (Eq. 26) per
        vertex: at every vertex, or at the vertex indices ``nodes[0]`` (a mesh grid's
        ``coordinate_arrays``, in place of the (θ1, θ2) of parametrised surfaces)."""
        k1, k2, _, _ = self.principal_curvatures
        if nodes:
            index = np.asarray(nodes[0]).astype(int)
            k1, k2 = k1[index], k2[index]
        return invariants_of(0.5 * (k1 + k2), k1 * k2)

    def curvature_tensors(self) -> dict[str, Array]:
        """b = Σ κ_i d_i d_iᵀ and c = Σ κ_i² d_i d_iᵀ per vertex, shape (n, 3, 3): the
        tensors b^{αβ}, c^{αβ} of Eq. (34) as tangent tensors in R³."""
        k1, k2, d1, d2 = self.principal_curvatures
        outer1 = np.einsum("ni,nj->nij", d1, d1)
        outer2 = np.einsum("ni,nj->nij", d2, d2)
        return {
            "b_upper": k1[:, None, None] * outer1 + k2[:, None, None] * outer2,
            "c_upper": (k1**2)[:, None, None] * outer1 + (k2**2)[:, None, None] * outer2,
        }

    def curvature_fields(self, grid) -> dict[str, Any]:
        """Scalar fields "H", "K", "R", "S", "T" on the mesh grid (Eq. 26, from libigl's
        principal curvatures: module docstring) and the tensors "b_upper", "c_upper" as
        arrays (n, 3, 3) in R³ (:meth:`curvature_tensors`)."""
        from .fields import SurfaceScalarField

        fields: dict[str, Any] = {
            name: SurfaceScalarField(grid, value, label=name)
            for name, value in self.curvature_invariants().items()
        }
        fields.update(self.curvature_tensors())
        return fields

    @functools.cached_property
    def orientation(self) -> float:
        """+1: :func:`check_triangulation` turned the triangles outward."""
        return 1.0
