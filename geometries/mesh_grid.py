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
  vertex value is a degree of freedom);
- what Eq. (34) asks of a grid (:mod:`sandbox.models.eq34`): tensors in an orthonormal
  tangent frame (e1, e2) per vertex (e1 ⟂ the vertex normal, the area-weighted mean of
  its triangles' normals; e2 = n × e1), so that the metric's components are δ_{αβ}
  (:attr:`MeshOperators.orthonormal_frame`) and b^{αβ}, c^{αβ} are e_α · b · e_β of the
  mesh's 3 × 3 tangent tensors (:meth:`~geometries.mesh.Mesh.curvature_tensors`);
  ∂_αu as e_α · ∇u, ∇u the area-weighted mean of the P1 face gradients around the
  vertex; the quadratic forms T^{αβ}∂_αu∂_βu per face (g_fᵀ T_f g_f, T_f the mean of
  the three corners' tensors), averaged to the vertices as (∇u)² is; and the
  anisotropic divergences as the P1 (Galerkin) form with the lumped mass,

      Σ_T ∇·(w_T T∇u)  ≈  −M⁻¹ Gᵀ A Σ_T w̄_T T_f G u,

  G the face gradient (``igl.grad``), A the face areas, w̄_T the mean of the corners'
  weights (:meth:`MeshOperators.divergence_form_sum`). With T the metric and w = 1 this
  is −M⁻¹ Gᵀ A G = −M⁻¹L, the cotangent Laplacian itself (equal to robust-laplacian's
  on Delaunay meshes: the icospheres, to 3e-15); diag(M) times it is symmetric for any
  weights and tensors (:meth:`MeshOperators.divergence_form_matrix`).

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
    """Δ, Δ², (∇u)², the heat kernel and the anisotropic operators of Eq. (34) on a
    mesh's vertices (module docstring).

    Args:
        mesh: ``points`` (n, 3) and ``triangles`` (m, 3), oriented outward; for the
            curvature tensors also ``curvature_tensors()`` ({"b_upper", "c_upper"}: (n, 3, 3)).
        mass: one of :data:`MASS_MATRICES`.
    """

    fluxes_at_centres = False
    """Eq. (34)'s divergences are assembled on the faces (:meth:`divergence_form_sum`)."""
    orthonormal_frame = True
    """Tensor and gradient components are in an orthonormal frame per vertex: a_{αβ} = δ."""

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
        self._mesh = mesh
        self._points, self._triangles, self._areas = points, triangles, areas
        self._tensors: dict[str, Array] = {}
        self._face_tensors: dict[str, Array] = {}

    # --- Eq. (34): frames, tensors, anisotropic operators ---------------------------------------
    @functools.cached_property
    def frames(self) -> Array:
        """(e1, e2) per vertex, shape (n, 2, 3): orthonormal, tangent to the vertex normal
        (module docstring)."""
        p, t = self._points, self._triangles
        face_normals = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])  # 2 × area
        normals = np.zeros_like(p)
        for corner in range(3):
            np.add.at(normals, t[:, corner], face_normals)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        axis = np.eye(3)[np.argmin(np.abs(normals), axis=1)]  # the axis least along n
        e1 = axis - np.sum(axis * normals, axis=1, keepdims=True) * normals
        e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
        return np.stack([e1, np.cross(normals, e1)], axis=1)

    def _tensor3(self, name: str) -> Array:
        """Tensor ``name`` of TENSORS per vertex in R³, shape (n, 3, 3)."""
        if name == "metric":
            e = self.frames
            return np.einsum("nai,naj->nij", e, e)  # the tangent projector I − nnᵀ
        keys = {"curvature": "b_upper", "third_form": "c_upper"}
        if name not in keys:
            raise ValueError(f"unknown tensor {name!r}; valid: ['metric', *{list(keys)}]")
        if not hasattr(self._mesh, "curvature_tensors"):
            raise ValueError(f"{self._mesh!r} has no curvature tensors (curvature_tensors())")
        return np.asarray(self._mesh.curvature_tensors()[keys[name]], dtype=float)

    def tensor(self, name: str) -> Array:
        """T^{αβ} of ``name`` ('metric', 'curvature' b, 'third_form' c) in each vertex's
        frame, shape (2, 2, n) (the metric: δ^{αβ})."""
        if name not in self._tensors:
            if name == "metric":
                n = len(self._points)
                tensor = np.zeros((2, 2, n))
                tensor[0, 0] = tensor[1, 1] = 1.0
            else:
                e = self.frames
                tensor = np.einsum("nai,nij,nbj->abn", e, self._tensor3(name), e)
                tensor = 0.5 * (tensor + tensor.transpose(1, 0, 2))
            self._tensors[name] = tensor
        return self._tensors[name]

    def face_tensor(self, name: str) -> Array:
        """T_f per face, shape (m, 3, 3): the mean of its corners' tensors in R³ (the P1
        forms see only its part in the face's plane); the metric's is the identity (its
        part in the plane: the face's own metric)."""
        if name not in self._face_tensors:
            if name == "metric":
                tensor = np.broadcast_to(np.eye(3), (len(self._triangles), 3, 3))
            else:
                tensor = self._tensor3(name)[self._triangles].mean(axis=1)
            self._face_tensors[name] = tensor
        return self._face_tensors[name]

    def face_gradients(self, u: Array) -> Array:
        """The gradient of u's linear interpolant on each face, shape (m, 3)."""
        return (self._face_gradient @ np.asarray(u, dtype=float)).reshape(3, -1).T

    def covariant_gradient(self, u: Array) -> Array:
        """∂_αu in each vertex's frame, shape (2, n): e_α · (area mean of the face
        gradients around the vertex)."""
        faces = self.face_gradients(u)
        vertex = np.stack([self._face_average @ faces[:, k] for k in range(3)], axis=1)
        return np.einsum("nai,ni->an", self.frames, vertex)

    def gradient(self, u: Array) -> Array:
        """The surface gradient's components in each vertex's (orthonormal) frame."""
        return self.covariant_gradient(u)

    def quadratic_form(self, u: Array, tensor: str = "metric", du: Array | None = None) -> Array:
        """T^{αβ}∂_αu∂_βu: g_fᵀ T_f g_f per face, averaged over each vertex's faces by area
        (with the metric: :meth:`gradient_squared`; ``du`` is not used)."""
        if tensor == "metric":
            return self.gradient_squared(u)
        g = self.face_gradients(u)
        return self._face_average @ np.einsum("fi,fij,fj->f", g, self.face_tensor(tensor), g)

    def _face_weights(self, weight: Array | float) -> Array:
        """The mean of each face's corner values of ``weight`` (m,)."""
        weight = np.asarray(weight, dtype=float)
        if weight.ndim == 0:
            return np.full(len(self._triangles), float(weight))
        return weight[self._triangles].mean(axis=1)

    def divergence_form_sum(
        self, u: Array, weights: dict[str, Array | float], du: Array | None = None
    ) -> Array:
        """Σ_T ∇·(w_T T∇u) = −M⁻¹ Gᵀ A Σ_T w̄_T T_f G u (module docstring; ``du`` is not
        used: the face gradients are u's own)."""
        g = self.face_gradients(u)
        flux = np.zeros_like(g)
        for name, weight in weights.items():
            w = self._face_weights(weight)
            flux += w[:, None] * np.einsum("fij,fj->fi", self.face_tensor(name), g)
        flux *= self._areas[:, None]
        return -(self._face_gradient.T @ flux.T.ravel()) / self.mass

    def divergence_form(
        self,
        u: Array,
        tensor: str = "metric",
        weight: Array | float | None = None,
        du: Array | None = None,
    ) -> Array:
        """∇·(w T∇u) for a weight w (1 if omitted): :meth:`divergence_form_sum` of one."""
        return self.divergence_form_sum(u, {tensor: 1.0 if weight is None else weight})

    def divergence_form_matrix(self, tensor: str = "metric", weight: Array | float = 1.0):
        """u ↦ ∇·(w T∇u) as a sparse matrix, −M⁻¹ Gᵀ A w̄ T_f G (diag(M) times it is
        symmetric)."""
        import scipy.sparse

        m = len(self._triangles)
        blocks = (
            self.face_tensor(tensor) * (self._face_weights(weight) * self._areas)[:, None, None]
        )
        rows = (np.arange(3)[:, None, None] * m + np.arange(m)[None, None, :]).repeat(3, axis=1)
        columns = (np.arange(3)[None, :, None] * m + np.arange(m)[None, None, :]).repeat(3, axis=0)
        middle = scipy.sparse.csr_matrix(
            (blocks.transpose(1, 2, 0).ravel(), (rows.ravel(), columns.ravel())),
            shape=(3 * m, 3 * m),
        )
        weak = self._face_gradient.T @ middle @ self._face_gradient
        return (scipy.sparse.diags(-1.0 / self.mass) @ weak).tocsr()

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

    def expression_variables(self) -> dict[str, Array]:
        """x, y, z: the vertices' coordinates, the variables of expressions on the mesh
        (:func:`geometries.fields.expression_variables`; ``initial: {kind: expression}``)."""
        return dict(zip(("x", "y", "z"), self.points.T, strict=True))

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
