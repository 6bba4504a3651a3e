"""The vertices of a triangulated surface as a py-pde grid, and its operators (issue 23).

:class:`MeshGrid` is a one-axis py-pde grid (axis ``node``, one point per vertex of a
:class:`~geometries.mesh.Mesh`) whose cell volumes are the lumped (Voronoi) mass matrix,
so ``field.integral`` is ∫ dω. :class:`MeshOperators` (``grid.operators``) does the
calculus the models and the stiff solvers ask of a grid:

- Δ = −M⁻¹L, L the cotangent stiffness matrix of robust-laplacian
  (``robust_laplacian.mesh_laplacian``: on a Delaunay mesh the classic cotangent weights,
  elsewhere those of its intrinsic Delaunay triangulation, which keep every weight ≥ 0),
  M the lumped mass: Meyer's mixed Voronoi areas (``igl.massmatrix``, VORONOI). With
  robust-laplacian's own barycentric mass (``mass="barycentric"``) the eigenvalues
  converge as well (l ≤ 5 on icospheres: the same errors within 15 %), but Δ is not
  consistent pointwise: Δz on an icosphere of 2562 vertices is 12 % off −2z/R², and stays
  so on finer ones (the barycentric areas differ from the Voronoi ones by 11 % on the
  irregular rings), which the pointwise nonlinear terms of Eq. (43) (uΔu) would see; with
  the Voronoi areas that error is 7.6 % at 2562 vertices, 3.8 % at 10242 (first order).
  diag(M) Δ = −L is symmetric either way, as :mod:`sandbox.solvers.krylov` needs;
- (∇u)²: the gradient of u's linear interpolant on each triangle (``igl.grad``), its
  square averaged over each vertex's triangles by area; for u = z on icospheres of radius
  20 h the error is 5.2e-3 (2562 vertices), 2.6e-3 (10242): first order. (The carré du
  champ ½Δ(u²) − uΔu, which would keep ∫(∇u)² = −∫uΔu exactly, is 6–14 % off pointwise
  and does not converge);
- Δ², the heat kernel exp(tΔ) (``expm_multiply``), the identity projection (every
  vertex value is a degree of freedom).

The grid has no coordinate lines: py-pde's calls that need them (interpolation at a
point, line data, images) raise a TypeError that says so. Result files store the
vertices and triangles instead (:mod:`sandbox.trackers.netcdf`, CF-UGRID-like).

Layers: this module takes its mesh duck-typed (``points``, ``triangles``) and imports
only :mod:`geometries.fields`; robust-laplacian and libigl (the ``mesh`` extra) are
imported when the operators are first built.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from pde.grids.base import GridBase
from pde.grids.coordinates.base import CoordinatesBase

from .fields import SurfaceScalarField

Array = np.ndarray


class VertexCoordinates(CoordinatesBase):
    """The one coordinate of a mesh grid: the vertex index ``node``."""

    dim = 1

    def __init__(self, mesh: Any):
        self.mesh = mesh
        self.axes = ["node"]
        self.coordinate_limits = [(0.0, float(len(mesh.points)))]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, VertexCoordinates) and self.mesh == other.mesh

    def __hash__(self) -> int:
        return hash(self.mesh)

    def _pos_to_cart(self, points: Array) -> Array:
        index = np.asarray(points[..., 0], dtype=int)
        return self.mesh.points[index]


MASS_MATRICES = ("voronoi", "barycentric")
"""The lumped mass of Δ = −M⁻¹L: Meyer's mixed Voronoi areas (libigl, the default) or the
barycentric thirds of robust-laplacian (module docstring)."""


class MeshOperators:
    """Δ, Δ², (∇u)², the heat kernel on a mesh's vertices (module docstring).

    Args:
        mesh: ``points`` (n, 3) and ``triangles`` (m, 3), oriented outward.
        mass: one of :data:`MASS_MATRICES`.
    """

    def __init__(self, mesh: Any, mass: str = "voronoi"):
        if mass not in MASS_MATRICES:
            raise ValueError(f"mass={mass!r} is not valid; use one of {MASS_MATRICES}")
        try:
            import igl
            import robust_laplacian
        except ImportError:
            msg = "geometry 'mesh' needs robust-laplacian: pip install 'wrinkling-sandbox[mesh]'"
            raise ImportError(msg) from None
        import scipy.sparse

        points = np.ascontiguousarray(mesh.points, dtype=float)
        triangles = np.ascontiguousarray(mesh.triangles, dtype=np.int64)
        stiffness, lumped = robust_laplacian.mesh_laplacian(points, triangles)
        self.stiffness = stiffness.tocsr()
        """L: symmetric, positive semidefinite, rows summing to 0."""
        if mass == "voronoi":
            lumped = igl.massmatrix(points, triangles, igl.MASSMATRIX_TYPE_VORONOI)
        self.mass = np.asarray(lumped.diagonal(), dtype=float)
        """diag(M): the vertices' areas."""
        self._matrix = (scipy.sparse.diags(-1.0 / self.mass) @ self.stiffness).tocsr()
        self._face_gradient = scipy.sparse.csr_matrix(igl.grad(points, triangles))
        """u ↦ the gradient of its linear interpolant on each face: (3m,) as (x…, y…, z…)."""
        areas = 0.5 * igl.doublearea(points, triangles)
        corners = triangles.ravel()
        weights = scipy.sparse.csr_matrix(
            (np.repeat(areas, 3), (corners, np.repeat(np.arange(len(triangles)), 3))),
            shape=(len(points), len(triangles)),
        )
        self._face_average = scipy.sparse.diags(1.0 / np.asarray(weights.sum(axis=1)).ravel())
        self._face_average = (self._face_average @ weights).tocsr()
        """face values ↦ at each vertex their average over its triangles, by area."""

    def laplace_matrix(self):
        """Δ = −M⁻¹L as a sparse matrix on vertex values."""
        return self._matrix

    def cell_volumes(self) -> Array:
        """The lumped mass diag(M): ∫ f dω = Σ M_i f_i."""
        return self.mass

    def laplacian_eigenbasis(self) -> None:
        """No basis diagonalises Δ on a mesh: the stiff solvers take the sparse path."""
        return None

    def laplace(self, u: Array) -> Array:
        """Δu = −M⁻¹Lu."""
        return self._matrix @ np.asarray(u, dtype=float)

    def bilaplace(self, u: Array) -> Array:
        """Δ²u."""
        return self.laplace(self.laplace(u))

    def gradient_squared(self, u: Array, du: Array | None = None) -> Array:
        """(∇u)²: |∇u|² of the linear interpolant per triangle, averaged over each vertex's
        triangles by area (module docstring; ``du`` is not used)."""
        gradient = self._face_gradient @ np.asarray(u, dtype=float)
        per_face = np.sum(gradient.reshape(3, -1) ** 2, axis=0)
        return self._face_average @ per_face

    def project(self, values: Array) -> Array:
        """Every vertex value is a degree of freedom: the identity."""
        return values

    def heat_kernel(self, u: Array, time: float) -> Array:
        """exp(time Δ) u (∫ u dω is kept)."""
        import scipy.sparse.linalg

        if time == 0:
            return np.array(u, dtype=float)
        return scipy.sparse.linalg.expm_multiply(time * self._matrix, np.asarray(u, float))


class MeshGrid(GridBase):
    """The vertices of a :class:`~geometries.mesh.Mesh` as a py-pde grid of shape (n,)."""

    cell_volume_data = None

    def __init__(self, mesh: Any):
        self.geometry = mesh
        self.method = "fem"
        self.nodes = "uniform"
        self.c = VertexCoordinates(mesh)
        n = len(mesh.points)
        self._shape = (n,)
        self._periodic = [False]
        self._axes_bounds = ((0.0, float(n)),)
        self._axes_coords = (np.arange(n, dtype=float),)
        self._discretization = np.array([1.0])
        super().__init__()
        self._operators: MeshOperators | None = None

    @property
    def operators(self) -> MeshOperators:
        """The mesh's operators (built on first use)."""
        if self._operators is None:
            self._operators = MeshOperators(self.geometry)
        return self._operators

    @property
    def cell_volumes(self) -> Array:  # type: ignore[override]
        return self.operators.cell_volumes()

    @property
    def volume(self) -> float:
        return float(self.cell_volumes.sum())

    @property
    def points(self) -> Array:
        """The vertices' coordinates in R³, shape (n, 3)."""
        return self.geometry.points

    @property
    def triangles(self) -> Array:
        """The triangles (m, 3) as vertex indices, oriented outward."""
        return self.geometry.triangles

    # --- identity ---------------------------------------------------------------------------
    @property
    def state(self) -> dict[str, Any]:
        return {"geometry": self.geometry.description, "shape": list(self.shape), "method": "fem"}

    def __eq__(self, other: object) -> bool:
        return isinstance(other, MeshGrid) and self.geometry == other.geometry

    __hash__ = None  # type: ignore[assignment]

    def _cache_hash(self) -> int:
        return hash((type(self).__name__, self.geometry))

    def compatible_with(self, other: GridBase) -> bool:
        return self == other

    def copy(self) -> MeshGrid:
        return MeshGrid(self.geometry)

    __copy__ = copy

    def __reduce__(self) -> tuple[Any, ...]:
        return (MeshGrid, (self.geometry,))

    # --- what the fields ask ------------------------------------------------------------------
    def smooth_field(self, field, sigma: float = 1, *, out=None, label: str | None = None):
        """Gaussian smoothing of width ``sigma`` (in h): the heat kernel exp(σ²Δ/2)."""
        sigma = float(sigma)
        if not (np.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"smooth: sigma={sigma!r} must be a finite length >= 0")
        if field.rank > 0:
            raise ValueError("smooth: only scalar fields are smoothed on a mesh")
        out = field.copy() if out is None else out
        out.data[...] = self.operators.heat_kernel(field.data, 0.5 * sigma**2)
        if label:
            out.label = label
        return out

    def _no_coordinate_lines(self, *args: Any, **kwargs: Any):
        msg = (
            f"{self.geometry!r}: a mesh grid has no coordinate lines (θ1, θ2); use the "
            "vertex values with grid.points and grid.triangles"
        )
        raise TypeError(msg)

    uniform_equivalent = get_line_data = get_image_data = slice = _no_coordinate_lines
    get_random_point = _no_coordinate_lines

    def field(self, data: Array, label: str | None = None) -> SurfaceScalarField:
        """A scalar field of vertex values."""
        return SurfaceScalarField(self, np.asarray(data, dtype=float), label=label)

    @functools.cached_property
    def edge_lengths(self) -> Array:
        """The length of each undirected edge."""
        edges = self.geometry.edges
        return np.linalg.norm(self.points[edges[:, 0]] - self.points[edges[:, 1]], axis=1)
