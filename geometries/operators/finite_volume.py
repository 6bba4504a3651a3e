"""Finite-volume operators in numba, for every regular parametrised surface.

The kernels run over the θ1 columns in parallel (numba's threads,
:mod:`~geometries.operators.threads`); every cell value is computed by one thread in the
same order, so the results do not depend on the thread count.

**General metrics** (a_12 ≠ 0: the ellipsoid and bumpy-sphere plugins). The diagonal
parts T^{11}, T^{22} of a tensor go through the schemes below as they are; the
off-diagonal T^{12} adds cross fluxes at the cell corners, from the symmetric energy

    E(u, v) = Σ_corners κ (P_u Q_v + Q_u P_v),   κ = √a T^{12}/4 at the corner,

with P, Q the sums of the two differences along θ1 and along θ2 of the corner's four
cells (≈ 2dθ1 ∂_1u, 2dθ2 ∂_2u), and w̄ the mean weight of the four cells:
K_× = −(Pᵀ diag(κ w̄) Q + Qᵀ diag(κ w̄) P), symmetric with zero row sums, added to the
flux balance (Σ V × result = 0 and the symmetry of diag(V) Δ hold as before). On pole
grids the corners on the axis stand for the disc around each pole (see
:class:`_CornerDifferences`: the gradient at the pole fitted to the ring next to it);
the metric must be orthogonal on the axis (a radial parametrisation is), else the grid
is refused. One code serves every tensor and both schemes; where T^{12} vanishes to
round-off (every orthogonal surface) nothing is added and the operators are bit for bit
those of before. Pole grids with cross terms use the compact scheme: the fitted pole
blocks of the point-value scheme assume a_12 = 0. Accuracy (tests/test_general_metric.py,
ellipsoid 1 : 1.25 : 1.5, manufactured u): Δ second order in the L2 norm and first in the
max norm (the pole rings); the manufactured solutions of (1 − Δ)u = f, (1 + Δ²)u = f and
(1 − ∇·(T∇))u = f (T = −b, c) second order in the max norm, although the truncation
errors of Δ² and of the b, c cross fluxes do not converge in the ring next to a pole.

Cells are the uniform, cell-centred (θ1, θ2) rectangles of the grid. θ1 is always
periodic; θ2 is periodic on tori and ends on an axis at two poles on sphere-like surfaces
(``theta2_ends == "poles"``), where the cell across a pole is the cell at θ1 + π in the
same ring (n_theta1 must be even). Tensors must be diagonal in the coordinate basis (true
for surfaces of revolution, whose coordinate lines are lines of curvature). Every
divergence form ∇_β(w T^{αβ} ∂_α u) is a sum of fluxes that cancel pairwise, divided by
the cell volume V: Σ V × (result) = 0 to round-off (discrete conservation), and for the
metric diag(V) Δ is symmetric and negative semi-definite (Δ is self-adjoint in the
volume-weighted product; the constants are its kernel).

There are two schemes, one class each: :class:`CompactFiniteVolumes` (plane, torus and
coarse pole grids) and :class:`PointValueFiniteVolumes` (pole grids of at least 8 rings
and 6 columns). Their base :class:`FiniteVolumeOperators` holds what both share: the face
geometry and coefficients, the cell volumes, the gradient, the divergence forms, the
sparse matrix of Δ and its θ1-mode blocks. The grids call
``FiniteVolumeOperators(geometry, axes_coords)``, which builds the scheme that
:meth:`FiniteVolumeOperators.scheme_for` picks.

**Doubly periodic surfaces** (plane, torus) use the compact 5-point flux balance

    ∇_β(w T^{αβ} ∂_α u) ≈ (1/V) Σ_faces ± √a T^{αα} w (u_nb − u_ij)/dθ_α × face length,

with √a and T at face centres, w averaged across the face, and V = √a dθ1 dθ2 at the
centre (the trapezoidal rule, spectrally accurate there): second order in the max norm.

**Surfaces with poles.** For m = 1 harmonics (u ∝ θ2 near a pole) the θ1 and θ2 parts of
Δu are each O(1/θ2) and cancel to O(θ2), so an O(h²) *relative* error in either part
leaves O(h²/θ2): O(h) in the rings next to a pole, decaying only like 1/ring. The compact
scheme has three such errors (its θ1 second difference, the third-derivative term of its
θ2 fluxes, cell averages against centre values) and is first order there for m = 1 and
m = 3 (orders 0.95–0.99). No 5-point stencil does better: a ring-0 row that reaches
only ring 1 cannot be exact on x² + y² and on both x and x(x² + y²). Pole grids with
n_theta2 ≥ 8 and n_theta1 ≥ 6 therefore use a point-value scheme, fourth order away from
the poles:

- θ1: the fourth-order difference (−1, 16, −30, 16, −1)/12 in every ring, as pairwise
  cancelling fluxes over one cell (weight 4/3) and over two cells (weight −1/12);
- θ2: the symmetric form −Σ_faces C [(Du)(Dv) + (3/320)(δ³u)(δ³v)] with the four-point
  face gradient D = (u_{j−1} − 27 u_j + 27 u_{j+1} − u_{j+2})/(24 h) and the third
  difference δ³ on the same cells (7 points along θ2). The stencils of the faces next to
  a pole reach the cells across it. The δ³ term is O(h⁴); it lets the pole blocks below
  be exact to one more degree;
- pole blocks: the faces on the axis carry no flux, and the kink of the face lengths
  there breaks the four-point stencils across the pole. On rings 0–2 of each pair of
  columns (i, i + n_theta1/2) a symmetric 6 × 6 block with zero row sums repairs them,
  fitted per surface, pole and tensor (least squares, at construction) so that the
  operator is exact on x, x², x³, x⁴ along the line through the pole. A second,
  antisymmetric block enters with the difference of the two face coefficients next to
  the pole, so that weights that differ across it stay consistent (exact for a weight
  linear across the pole on linear u);
- volumes: a fourth-order flux carries −h²F''/24, so conservation makes the cap sums
  Σ V Δu need pole-end corrected volumes (Euler–Maclaurin): the volumes of rings 0–2 are
  fitted with the metric's blocks (V/V_midpoint = 0.89, 1.009, 0.9995 on the sphere).
  These point-value volumes are multiplied by area/midpoint = 1 + ε = 1 + O(h²), and
  every face coefficient by 1 + ε averaged across the face: K stays symmetric with zero
  row sums, Δ changes by O(h² ∇ε·∇u), not at all where ε is uniform (the sphere), and
  away from the pole rings the volumes are the exact cell areas, so that Σ V f ≈ ∫ f
  keeps the even second-order convergence of the cell areas.

Laplacian of Re Y_l^m on the sphere (R = 1 and 80 alike), relative max-norm errors
against the exact centre values on (32, 16) → (64, 32) → (128, 64)
(tests/test_operator_accuracy.py; the compact scheme's in brackets):

    case    largest error in the 2 rings at each pole      orders: grid     pole rings
    Y_1^1   1.3e-4 2.1e-5 2.8e-6   (2.4e-2 1.2e-2 6.1e-3)      2.65 2.90      2.62 2.90
    Y_2^1   2.3e-3 3.0e-4 3.8e-5   (7.9e-2 4.1e-2 2.0e-2)      2.94 2.99      2.94 2.99
    Y_3^1   8.2e-3 1.1e-3 1.3e-4   (1.2e-1 6.4e-2 3.3e-2)      2.97 3.00      2.97 3.00
    Y_3^3   2.4e-3 2.9e-4 3.6e-5   (3.1e-2 1.6e-2 8.2e-3)      3.02 3.02      3.02 3.02
    Y_1^0   6.0e-5 5.2e-6 3.5e-7   (6.4e-3 1.6e-3 4.0e-4)      3.55 3.87      3.55 3.87
    Y_2^0   2.0e-4 1.7e-5 1.2e-6   (2.1e-2 5.2e-3 1.3e-3)      3.55 3.86      3.55 3.86
    Y_3^2   1.9e-4 1.5e-5 1.0e-6   (3.2e-2 8.3e-3 2.1e-3)      4.20 4.06      3.74 3.84

m = 1, 3 converge at third order at the poles, m = 0, 2 at fourth. On spheroids Δ is
second order over the grid (the O(h² ∇ε·∇u) term) and third or fourth at the poles; the
curvature tensor and weights linear across a pole are second order, other weights first
order at the poles (tests/test_fd_poles.py). A matrix row has 11 entries (12 next to a
pole); ``laplace`` costs more than the compact kernel (README.md, "Accuracy of the
operator families", has the measurements).

Coarser pole grids keep the compact scheme, with the exact cell areas ∫∫ √a dθ1 dθ2
(Gauss–Legendre) as volumes. The cell volumes are also the quadrature weights; with the
point-value scheme they are scaled to sum to the exact area. The gradient is central
differences in both schemes (second order, across the poles). The divergence of a vector
in the point-value scheme follows its θ2 scheme (the compact one averages V^α across the
faces): face values by four-point interpolation, the fourth-order combination
(−Φ_{f+1} + 26 Φ_f − Φ_{f−1})/24 of the face fluxes Φ, the rings next to a pole closed
with point-value derivatives and a flux between the two cells that meet at the pole,
and (−1, 7, 7, −1)/12 face values along θ1: second order, with Σ V ∇·V = 0.
"""

from __future__ import annotations

import contextlib
from abc import abstractmethod
from collections.abc import Callable, Iterator
from functools import cached_property, partial
from typing import Any, ClassVar

import numba as nb
import numpy as np
import scipy.sparse

from .base import Array, BlockDiagonalBasis, OperatorFamily, SurfaceGeometry

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)
_MIN_RINGS, _MIN_COLUMNS = 8, 6
"""Smallest pole grid for the point-value scheme (the blocks of both poles stay apart)."""


class _PerTensor(dict):
    """Values per tensor name, built by ``build(name)`` on first use: a grid builds the
    coefficients and pole blocks only of the tensors its models use."""

    def __init__(self, build: Callable[[str], Any]):
        super().__init__()
        self._build = build

    def __missing__(self, tensor: str) -> Any:
        value = self[tensor] = self._build(tensor)
        return value


@nb.njit(cache=True)
def _neighbour_theta2(i: int, j: int, n1: int, n2: int, poles: bool) -> tuple[int, int]:
    """Index of the cell next to (i, j) along θ2, with j = −1 or n2 beyond the ends."""
    if 0 <= j < n2:
        return i, j
    if poles:  # across a pole: same ring, opposite meridian
        return (i + n1 // 2) % n1, (0 if j < 0 else n2 - 1)
    return i, j % n2


@nb.njit(cache=True, parallel=True)
def _central_differences(u, spacing1, spacing2, poles, out):  # pragma: no cover
    """out[α] = ∂_α u by central differences, across the poles where needed."""
    n1, n2 = u.shape
    for column in nb.prange(n1):
        i = np.int64(column)  # prange's index is unsigned: the neighbours' need a sign
        ip = (i + 1) % n1
        im = (i - 1) % n1
        for j in range(n2):
            out[0, i, j] = (u[ip, j] - u[im, j]) / (2 * spacing1)
            iu, ju = _neighbour_theta2(i, j + 1, n1, n2, poles)
            il, jl = _neighbour_theta2(i, j - 1, n1, n2, poles)
            out[1, i, j] = (u[iu, ju] - u[il, jl]) / (2 * spacing2)


# --- what both schemes share --------------------------------------------------------------
class FiniteVolumeOperators(OperatorFamily):
    """Conservative finite volumes on any orthogonal surface grid: the common base.

    Calling this class builds the scheme :meth:`scheme_for` picks for the grid (a
    :class:`CompactFiniteVolumes` or a :class:`PointValueFiniteVolumes`). A scheme
    supplies its cell volumes (``_volumes``, ``_inverse_volume``, set in its
    ``__init__``), its flux balance (:meth:`_balance`), its divergence of vectors
    (:meth:`_divergence`) and the entries of its matrix (:meth:`_entries`).
    """

    method: ClassVar[str] = "fd"
    fluxes_at_centres: ClassVar[bool] = False
    general_metrics: ClassVar[bool] = True
    point_values: ClassVar[bool]
    """Whether this is the point-value scheme of pole grids (module docstring)."""
    _volumes: Array
    _inverse_volume: Array

    def __new__(cls, *args: Any, **kwargs: Any) -> FiniteVolumeOperators:
        # the grids call the base class: build the scheme of the grid. A scheme's own class
        # builds itself, also without arguments (as unpickling and copy do)
        if cls is FiniteVolumeOperators:
            cls = cls.scheme_for(*args, **kwargs)
        return super().__new__(cls)

    @staticmethod
    def scheme_for(
        geometry: SurfaceGeometry, axes_coords: tuple[Array, Array]
    ) -> type[FiniteVolumeOperators]:
        """The scheme of a grid: point values on pole grids with n_theta2 ≥ 8 and n_theta1 ≥
        6, where the pole blocks fit; the compact scheme on coarser pole grids and on doubly
        periodic surfaces."""
        n1, n2 = (len(c) for c in axes_coords)
        if (
            geometry.theta2_ends == "poles"
            and n1 >= _MIN_COLUMNS
            and n2 >= _MIN_RINGS
            and not _has_cross_terms(geometry, axes_coords)
        ):
            return PointValueFiniteVolumes
        return CompactFiniteVolumes

    def __init__(self, geometry: SurfaceGeometry, axes_coords: tuple[Array, Array]):
        super().__init__(geometry, axes_coords)
        n1, n2 = self.shape
        self.poles = geometry.theta2_ends == "poles"
        if self.poles and n1 % 2:
            msg = f"{geometry!r}: n_theta1={n1} must be even to reach across the poles"
            raise ValueError(msg)
        d1, d2 = self.spacing
        (lo1, _), (lo2, _) = geometry.axes_bounds
        t1, t2 = axes_coords
        # face centres: θ1 faces at i + ½ (periodic), θ2 faces at j − ½ for j = 0 … n2
        self._faces1 = np.meshgrid(lo1 + (np.arange(n1) + 1.0) * d1, t2, indexing="ij")
        self._faces2 = np.meshgrid(t1, lo2 + np.arange(n2 + 1) * d2, indexing="ij")
        sqrt_det2 = geometry.sqrt_det_metric(*self._faces2) * np.ones(self._faces2[0].shape)
        if self.poles:
            sqrt_det2[:, 0] = sqrt_det2[:, -1] = 0.0  # the faces on the axis have no length
        self._sqrt_det_faces = (
            geometry.sqrt_det_metric(*self._faces1) * np.ones(self._faces1[0].shape),
            sqrt_det2,
        )
        # √a dθ1 dθ2 at the centres (OperatorFamily's volumes): what each scheme starts from
        self._midpoint_volumes = super().cell_volumes() * np.ones(self.shape)
        self._face_coefficients = _PerTensor(self._scheme_coefficients)
        """(θ1, θ2) face coefficients of the scheme per tensor (:meth:`_scheme_coefficients`)."""
        self._cross = _PerTensor(self._cross_coefficients)
        self._corner_differences: _CornerDifferences | None = None
        self._weight_records: list | None = None
        """Corner coefficients of the cross fluxes per tensor, None where T^{12} = 0."""

    def _exact_cell_areas(self) -> Array:
        """∫∫_cell √a dθ1 dθ2 by 4 × 4 Gauss–Legendre points in every cell."""
        return self.cell_integrals(None)

    def cell_integrals(self, function: Callable[[Array, Array], Array] | None) -> Array:
        """∫∫_cell f √a dθ1 dθ2 of ``function(θ1, θ2)`` (1 where None) by 4 × 4
        Gauss–Legendre points in every cell: eighth order for a smooth f, so Σ over the
        cells is ∫ f dω to round-off on moderate grids (Gauss–Bonnet: ∫ K dω = 4π)."""
        d1, d2 = self.spacing
        total = np.zeros(self.shape)
        for x1, w1 in zip(_GAUSS_NODES, _GAUSS_WEIGHTS, strict=True):
            for x2, w2 in zip(_GAUSS_NODES, _GAUSS_WEIGHTS, strict=True):
                t1 = self.coordinates[0] + 0.5 * x1 * d1
                t2 = self.coordinates[1] + 0.5 * x2 * d2
                value = self.geometry.sqrt_det_metric(t1, t2)
                if function is not None:
                    value = value * function(t1, t2)
                total += w1 * w2 * value
        return total * d1 * d2 / 4

    def cell_volumes(self) -> Array:
        return self._volumes

    def built_tensors(self) -> set[str]:
        return super().built_tensors() | set(self._face_coefficients) | set(self._cross)

    # --- face coefficients --------------------------------------------------------------------
    def _flux_coefficients(self, tensor: str) -> tuple[Array, Array]:
        """Face coefficients √a T^{αα} × face length / dθ_α of the flux balance."""
        compute = self.tensor_function(tensor)
        d1, d2 = self.spacing
        upper1 = compute(*self._faces1) * np.ones(self._faces1[0].shape)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            upper2 = compute(*self._faces2) * np.ones(self._faces2[0].shape)
        if self.poles:  # singular on the axis, where the face has no length anyway
            upper2[..., 0] = upper2[..., -1] = 0.0
        # the diagonal parts T^{αα}: the off-diagonal T^{12} flows through the cross fluxes
        # at the cell corners (:meth:`_cross_coefficients`)
        return (
            np.ascontiguousarray(self._sqrt_det_faces[0] * upper1[0, 0] * d2 / d1),
            np.ascontiguousarray(self._sqrt_det_faces[1] * upper2[1, 1] * d1 / d2),
        )

    def _scheme_coefficients(self, tensor: str) -> tuple[Array, Array]:
        """The face coefficients the scheme's kernels use: those of the flux balance."""
        return self._flux_coefficients(tensor)

    def _cross_coefficients(self, tensor: str) -> Array | None:
        """κ = √a T^{12}/4 at the cell corners (i + ½, f − ½), f = 0 … n2 (module
        docstring, "General metrics"), or None where T^{12} vanishes to round-off (every
        orthogonal surface: its operators stay as they were, bit for bit).

        Corners on the axis (pole grids) carry nothing: √a = 0 there; on a periodic θ2
        the corner ring f = n2 is the ring f = 0."""
        n1, n2 = self.shape
        d1, d2 = self.spacing
        (lo1, _), (lo2, _) = self.geometry.axes_bounds
        corners = np.meshgrid(
            lo1 + (np.arange(n1) + 1.0) * d1, lo2 + np.arange(n2 + 1) * d2, indexing="ij"
        )
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            upper = self.tensor_function(tensor)(*corners) * np.ones(corners[0].shape)
            sqrt_det = self.geometry.sqrt_det_metric(*corners) * np.ones(corners[0].shape)
        kappa = sqrt_det * upper[0, 1] / 4.0
        if self.poles:  # the discs around the poles (see _CornerDifferences): d1 h² κ_axis/2
            (_, hi2) = self.geometry.axes_bounds[1]
            near = 1e-6 * d2
            for f, t2 in ((0, lo2 + near), (n2, hi2 - near)):
                t1 = corners[0][:, f]
                with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                    limit = self.tensor_function(tensor)(t1, t2) * np.ones(t1.shape)
                    area = self.geometry.sqrt_det_metric(t1, t2) * np.ones(t1.shape)
                kappa[:, f] = d1 * d2**2 * (area * limit[0, 1] / 4.0) / 2.0
        else:
            kappa[:, -1] = 0.0  # the ring f = n2 is the ring f = 0
        if not np.all(np.isfinite(kappa)):
            msg = f"{self.geometry!r}: the {tensor} tensor is not finite at a cell corner"
            raise ValueError(msg)
        inner = upper[:, :, :, 1:-1] if self.poles else upper
        bound = 1e-10 * np.max(np.maximum(np.abs(inner[0, 0]), np.abs(inner[1, 1])))
        if np.max(np.abs(inner[0, 1])) <= bound:
            return None
        return np.ascontiguousarray(kappa)

    def _check_orthogonal_at_poles(self) -> None:
        """A ValueError unless a^{12} / √(a^{11} a^{22}) → 0 at the poles (the cosine of
        the angle between the coordinate lines): with coordinate lines oblique on the axis
        the compact scheme's own (diagonal) fluxes next to the pole lose consistency."""
        (_, _), (lo2, hi2) = self.geometry.axes_bounds
        t1 = self.axes_coords[0]
        near = 1e-6 * self.spacing[1]
        for t2 in (lo2 + near, hi2 - near):
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                upper = self.geometry.inverse_metric(t1, t2) * np.ones(t1.shape)
            cosine = np.abs(upper[0, 1]) / np.sqrt(np.abs(upper[0, 0] * upper[1, 1]))
            if not np.all(cosine <= 1e-6):
                msg = (
                    f"{self.geometry!r}: the coordinates are not orthogonal at the pole "
                    f"theta2={t2:.6g} (|a^12| / sqrt(a^11 a^22) up to "
                    f"{float(np.nanmax(cosine)):.3g}); finite volumes on pole grids need "
                    "coordinate lines that meet at right angles on the axis"
                )
                raise ValueError(msg)

    @property
    def _corners(self) -> _CornerDifferences:
        """The corner differences, built on first use (only general metrics need them)."""
        if self._corner_differences is None:
            if self.poles:
                self._check_orthogonal_at_poles()
            discs = [self._pole_disc(k) for k in range(2)] if self.poles else None
            self._corner_differences = _CornerDifferences(self.shape, self.poles, discs)
        return self._corner_differences

    def _pole_disc(self, pole: int) -> tuple[Array, Array]:
        """(P rows, Q rows) of the disc around pole 0 (θ2 = start) or 1 (end): per corner
        direction θ1 = (i + 1) dθ1, P_i = e1_i · g and Q_i = e2_i · g as rows over the ring
        next to the pole, g the gradient at the pole fitted to that ring (least squares of
        u ≈ c + g · x in the tangent plane), e2 = a_2 on the axis, e1 = lim a_1/ρ (ρ the
        distance from the pole in θ2)."""
        n1, n2 = self.shape
        d1, d2 = self.spacing
        (lo1, _), (lo2, hi2) = self.geometry.axes_bounds
        end, ring, step = (lo2, 0, 1.0) if pole == 0 else (hi2, n2 - 1, -1.0)
        near = 1e-6 * d2
        directions = lo1 + (np.arange(n1) + 1.0) * d1
        tangents = self.geometry.tangents(directions, end + step * near)
        e1, e2 = tangents[0] / near, tangents[1]
        centre = self.geometry.embedding(np.zeros(1), np.full(1, end))[:, 0]
        normal = np.cross(e1[:, 0], e2[:, 0])
        normal /= np.linalg.norm(normal)
        basis1 = e2[:, 0] - normal * (normal @ e2[:, 0])
        basis1 /= np.linalg.norm(basis1)
        basis2 = np.cross(normal, basis1)
        basis = np.array([basis1, basis2])  # (2, 3): the tangent plane at the pole
        points = self.geometry.embedding(self.axes_coords[0], self.coordinates[1][:, ring])
        x = basis @ (points - centre[:, None])  # (2, n1)
        design = np.stack([np.ones(n1), x[0], x[1]], axis=1)
        gradient = np.linalg.pinv(design)[1:]  # (2, n1): g (in the basis) from the ring
        return (basis @ e1).T @ gradient, (basis @ e2).T @ gradient

    def _add_cross(self, u: Array, tensor: str, weight: Array | None, out: Array) -> None:
        """out += (1/V) K_× u, the cross fluxes of ``tensor`` (nothing where T^{12} = 0)."""
        kappa = self._cross[tensor]
        if kappa is None:
            return
        w = None if weight is None else np.broadcast_to(np.asarray(weight, dtype=float), self.shape)
        if self._weight_records is not None:
            self._weight_records.append((tensor, None if w is None else np.array(w)))
        out += self._corners.apply(u, kappa, w).reshape(self.shape) * self._inverse_volume

    @contextlib.contextmanager
    def recording_cross_weights(self) -> Iterator[list]:
        """While the block runs, the weights the cross fluxes are given, one (tensor, w or
        None) per call of a tensor with cross fluxes, in call order: the discs around
        the poles couple the ring next to each through the ring mean of w
        (:class:`_CornerDifferences`; :mod:`sandbox.steady.sparse_jacobian` probes it)."""
        records: list = []
        self._weight_records = records
        try:
            yield records
        finally:
            self._weight_records = None

    def pole_discs(self, tensors) -> list[tuple[Array, Array]]:
        """Per pole whose disc carries cross fluxes of one of ``tensors``: (the flat indices
        of the ring next to it, (2 n_θ1, n_θ1) rows over that ring): the disc rows of P and
        Q (:class:`_CornerDifferences`), the functionals of u, rank 2 (the fitted gradient
        at the pole), through which the disc couples the ring besides the mean of w.
        Empty on grids without poles or where no such tensor has cross fluxes."""
        if not self.poles or all(self._cross[t] is None for t in tensors):
            return []
        n1, n2 = self.shape
        corners = np.arange(n1 * (n2 + 1)).reshape(n1, n2 + 1)
        cells = np.arange(n1 * n2).reshape(n1, n2)
        discs = []
        for f, ring in ((0, 0), (n2, n2 - 1)):
            rows = corners[:, f]
            ring_cells = cells[:, ring]
            block = [m[rows][:, ring_cells].toarray() for m in (self._corners.p, self._corners.q)]
            discs.append((ring_cells, np.vstack(block)))
        return discs

    # --- operators ------------------------------------------------------------------------
    def covariant_gradient(self, u: Array) -> Array:
        out = np.empty((2, *self.shape))
        _central_differences(np.ascontiguousarray(u, dtype=float), *self.spacing, self.poles, out)
        return out

    def divergence_contravariant(self, vector: Array) -> Array:
        d1, d2 = self.spacing
        out = np.empty(self.shape)
        areas = (self._sqrt_det_faces[0] * d2, self._sqrt_det_faces[1] * d1)
        self._divergence(np.ascontiguousarray(vector, dtype=float), areas, out)
        return out

    def divergence_form_sum(
        self, u: Array, weights: dict[str, Array | float], du: Array | None = None
    ) -> Array:
        """Σ_T of flux balances (each tensor has its own face coefficients)."""
        return sum(
            self.divergence_form(u, tensor, np.broadcast_to(weight, self.shape))
            for tensor, weight in weights.items()
        )

    def divergence_form(
        self,
        u: Array,
        tensor: str = "metric",
        weight: Array | None = None,
        du: Array | None = None,
    ) -> Array:
        """Flux balance from u itself (``du`` is not needed and ignored): the scheme's
        fluxes of T^{11}, T^{22} and the cross fluxes of T^{12} at the corners."""
        out = np.empty(self.shape)
        u = np.ascontiguousarray(u, dtype=float)
        self._balance(u, tensor, weight, out)
        self._add_cross(u, tensor, weight, out)
        return out

    @abstractmethod
    def _balance(self, u: Array, tensor: str, weight: Array | None, out: Array) -> None:
        """out = ∇_β(w T^{αβ} ∇_α u) for contiguous u (w = 1 where ``weight`` is None)."""

    @abstractmethod
    def _divergence(self, vector: Array, face_areas: tuple[Array, Array], out: Array) -> None:
        """out = ∇_α V^α from contiguous V^α and the face areas √a × length (θ1, θ2 faces)."""

    # --- Δ as a matrix --------------------------------------------------------------------
    def laplace_matrix(self) -> scipy.sparse.csr_matrix:
        """Δ as a sparse (N × N) matrix, N = n1 n2, acting on ``u.ravel()`` (index i n2 + j).

        The stencil of :meth:`laplace` (= ``divergence_form(u, "metric")``) with the same
        coefficients and inverse volumes: ``laplace_matrix() @ u.ravel()`` equals
        ``laplace(u).ravel()`` to round-off, and its square is :meth:`bilaplace`. Rows sum
        to zero (constants are in the kernel), and ``diag(V) L`` is symmetric and negative
        semi-definite for the cell volumes V. Rows have 5 entries on doubly periodic
        surfaces and coarse pole grids; with the point-value scheme of pole grids 11 (7
        along θ2, 5 along θ1), 12 next to the poles. Built on first use and cached: the
        same matrix is returned on every call, so do not modify it in place. Non-orthogonal
        metrics add the cross fluxes' 9-point couplings (module docstring, "General metrics").
        """
        return self.divergence_form_matrix("metric")

    def divergence_form_matrix(self, tensor: str = "metric") -> scipy.sparse.csr_matrix:
        """∇_β(T^{αβ} ∇_α ·) as a sparse matrix on ``u.ravel()``, T ∈ TENSORS (w = 1): the
        stencil of :meth:`divergence_form` (``matrix @ u.ravel()`` equals
        ``divergence_form(u, tensor).ravel()`` to round-off); ``diag(V) matrix`` is
        symmetric. Built on first use per tensor and cached (do not modify it in place)."""
        cache = self.__dict__.setdefault("_matrices", {})
        if tensor not in cache:
            cache[tensor] = self._assemble(tensor)
        return cache[tensor]

    def _assemble(self, tensor: str) -> scipy.sparse.csr_matrix:
        n1, n2 = self.shape
        rows, columns, values = self._entries(tensor)
        kappa = self._cross[tensor]
        if kappa is not None:
            cross = self._corners.energy_matrix(kappa).tocoo()
            rows, columns, values = (
                np.concatenate(pair)
                for pair in zip(
                    (rows, columns, values), (cross.row, cross.col, cross.data), strict=True
                )
            )
        matrix = scipy.sparse.coo_matrix(
            (values * self._inverse_volume.ravel()[rows], (rows, columns)), shape=(n1 * n2,) * 2
        )
        matrix = matrix.tocsr()  # sums duplicates
        matrix.eliminate_zeros()  # the pole faces
        matrix.sort_indices()
        return matrix

    @abstractmethod
    def _entries(self, tensor: str) -> tuple[Array, Array, Array]:
        """(row, column, K value) of the flux balance of ``tensor`` (Δ = V⁻¹ K for the
        metric) without the cross fluxes; duplicates are summed, zeros dropped."""

    def laplace_blocks(self) -> BlockDiagonalBasis:
        """Δ block diagonal in θ1 Fourier modes, where the scheme is the same on every column.

        On surfaces of revolution every coefficient and volume depends on θ2 only, so
        (Δu)_{i,j} = Σ_{k,j'} A_k[j, j'] u_{i+k, j'} with the same A_k in every column i
        (the cells across a pole are the offset k = n1/2), and after a real FFT along θ1
        mode m sees the (n2 × n2) block Σ_k A_k e^{2πi mk/n1}. Built from the rows of
        column 0 of :meth:`laplace_matrix`, checked against the whole matrix, and cached.

        Raises:
            ValueError: where the matrix or the volumes vary along θ1.
        """
        return self._laplace_blocks

    @cached_property
    def _laplace_blocks(self) -> BlockDiagonalBasis:
        n1, n2 = self.shape
        matrix = self.laplace_matrix()
        first = matrix[:n2].tocoo()  # the rows of column i = 0
        offsets, targets = np.divmod(first.col, n2)  # (k, j') of each entry
        stencils = np.zeros((n1, n2, n2))  # A_k
        np.add.at(stencils, (offsets, first.row, targets), first.data)
        shift = scipy.sparse.csr_matrix(np.roll(np.eye(n1), 1, axis=1))  # (P u)_i = u_{i+1}
        circulant = sum(
            scipy.sparse.kron(shift**k, scipy.sparse.csr_matrix(stencils[k]))
            for k in np.unique(offsets)
        )
        volumes = self.cell_volumes()
        scale = abs(matrix).max()
        if abs(matrix - circulant).max() > 1e-12 * scale or np.max(
            np.abs(volumes - volumes[:1])
        ) > 1e-12 * np.max(volumes):
            msg = (
                f"{self.geometry!r}: the finite-volume Δ varies along theta1, so it has no "
                "θ1-mode blocks; use laplace_matrix()"
            )
            raise ValueError(msg)
        phases = np.exp(2j * np.pi * np.outer(np.arange(n1 // 2 + 1), np.arange(n1)) / n1)
        blocks = np.einsum("mk,kab->mab", phases, stencils)
        return BlockDiagonalBasis.along_theta1(n1, blocks)


# --- cross fluxes of general metrics -----------------------------------------------------------
def _has_cross_terms(geometry: SurfaceGeometry, axes_coords: tuple[Array, Array]) -> bool:
    """Whether a^{12} or b^{12} (hence c^{12}) is not zero at the cell centres."""
    t1, t2 = np.meshgrid(*axes_coords, indexing="ij")
    for tensor in (geometry.metric(t1, t2), geometry.curvature_upper(t1, t2)):
        tensor = np.broadcast_to(tensor, (2, 2, *t1.shape))
        scale = np.max(np.maximum(np.abs(tensor[0, 0]), np.abs(tensor[1, 1])))
        if np.max(np.abs(tensor[0, 1])) > 1e-10 * scale:
            return True
    return False


class _CornerDifferences:
    """The corner differences of the cross fluxes as sparse matrices (corners × cells).

    Corner (i + ½, f − ½) has the cells (i, f − 1), (i + 1, f − 1), (i, f), (i + 1, f);
    P = Σ ±u along θ1 (≈ 2 dθ1 ∂_1u), Q = Σ ±u along θ2 (≈ 2 dθ2 ∂_2u), and
    ``average`` the mean of the four cells (the weight w̄ at the corner).

    On pole grids the rows of the corners on the axis (f = 0, n2) stand for the disc of
    radius h/2 around each pole, which no corner covers: there ∂_1u ≈ ρ e1·g, ∂_2u ≈ e2·g
    with g the gradient at the pole (fitted to the ring next to it), so its cross energy
    ∫ 4κ (∂_1u ∂_2v + ∂_2u ∂_1v) is Σ_i κ̃_i (P_i Q'_i + Q_i P'_i) with P_i = e1_i·g,
    Q_i = e2_i·g and κ̃_i = dθ1 h² κ_i/2 (∫_0^{h/2} ρ dρ = h²/8), κ_i on the axis; w̄ is
    the mean over that ring. Where √a T^{12} vanishes on the axis (the metric of a
    radial parametrisation) these rows carry nothing; where it does not (the curvature
    tensor at an anisotropic pole) they keep the cross fluxes consistent next to it.
    """

    def __init__(
        self,
        shape: tuple[int, int],
        poles: bool,
        discs: list[tuple[Array, Array]] | None = None,
    ):
        n1, n2 = shape
        index = np.arange(n1 * n2).reshape(n1, n2)
        i = np.arange(n1)[:, None]
        ip = (i + 1) % n1
        rows_p, rows_q, cells_p, cells_q, values_p, values_q = [], [], [], [], [], []
        corner = np.arange(n1 * (n2 + 1)).reshape(n1, n2 + 1)

        def add(rows: list, cells: list, values: list, c: Array, cell: Array, v: float) -> None:
            c, cell = np.broadcast_arrays(c, cell)
            rows.append(c.ravel())
            cells.append(cell.ravel())
            values.append(np.full(c.size, v))

        f = np.arange(1, n2)[None, :] if poles else np.arange(n2)[None, :]
        lo, hi = (f - 1) % n2, f % n2
        c = corner[i, f]
        for cell, p, q in (
            (index[i, lo], -1.0, -1.0),
            (index[ip, lo], 1.0, -1.0),
            (index[i, hi], -1.0, 1.0),
            (index[ip, hi], 1.0, 1.0),
        ):
            add(rows_p, cells_p, values_p, c, cell, p)
            add(rows_q, cells_q, values_q, c, cell, q)
        size = (n1 * (n2 + 1), n1 * n2)
        average = abs(self._matrix(rows_q, cells_q, values_q, size)) * 0.25
        if discs is not None:  # dense rows over the ring next to each pole
            rows_a, cells_a, values_a = [], [], []
            for (p_rows, q_rows), f, ring in zip(discs, (0, n2), (0, n2 - 1), strict=True):
                c = corner[:, f][:, None]
                cells = index[:, ring][None, :]
                for rows, cols, values, block in (
                    (rows_p, cells_p, values_p, p_rows),
                    (rows_q, cells_q, values_q, q_rows),
                    (rows_a, cells_a, values_a, np.full((n1, n1), 1.0 / n1)),
                ):
                    r, col = np.broadcast_arrays(c, cells)
                    rows.append(r.ravel())
                    cols.append(col.ravel())
                    values.append(block.ravel())
            average = average + self._matrix(rows_a, cells_a, values_a, size)
        self.p = self._matrix(rows_p, cells_p, values_p, size)
        self.q = self._matrix(rows_q, cells_q, values_q, size)
        self.average = average.tocsr()

    @staticmethod
    def _matrix(rows: list, cells: list, values: list, size: tuple[int, int]):
        matrix = scipy.sparse.coo_matrix(
            (np.concatenate(values), (np.concatenate(rows), np.concatenate(cells))), shape=size
        )
        return matrix.tocsr()

    def energy_matrix(self, kappa: Array) -> scipy.sparse.csr_matrix:
        """K_× = −(Pᵀ diag κ Q + Qᵀ diag κ P): symmetric, with zero row sums."""
        weights = scipy.sparse.diags(kappa.ravel())
        return -(self.p.T @ weights @ self.q + self.q.T @ weights @ self.p).tocsr()

    def apply(self, u: Array, kappa: Array, weight: Array | None) -> Array:
        """K_× u for the corner coefficients κ (times the weight's corner mean w̄)."""
        flat = u.ravel()
        k = kappa.ravel() if weight is None else kappa.ravel() * (self.average @ weight.ravel())
        return -(self.p.T @ (k * (self.q @ flat)) + self.q.T @ (k * (self.p @ flat)))


# --- the compact scheme -------------------------------------------------------------------
@nb.njit(cache=True, parallel=True)
def _flux_balance(u, weight, coeff1, coeff2, inverse_volume, poles, out):  # pragma: no cover
    """out = (1/A) Σ fluxes; coeff1[i, j] belongs to face (i+½, j), coeff2[i, j] to (i, j−½)."""
    n1, n2 = u.shape
    for i in nb.prange(n1):
        ip = (i + 1) % n1
        im = (i - 1) % n1
        for j in range(n2):
            east = coeff1[i, j] * 0.5 * (weight[i, j] + weight[ip, j]) * (u[ip, j] - u[i, j])
            west = coeff1[im, j] * 0.5 * (weight[im, j] + weight[i, j]) * (u[i, j] - u[im, j])
            if j + 1 < n2:
                north = (
                    coeff2[i, j + 1]
                    * 0.5
                    * (weight[i, j] + weight[i, j + 1])
                    * (u[i, j + 1] - u[i, j])
                )
            elif poles:
                north = 0.0
            else:
                north = coeff2[i, n2] * 0.5 * (weight[i, j] + weight[i, 0]) * (u[i, 0] - u[i, j])
            if j > 0:
                south = (
                    coeff2[i, j] * 0.5 * (weight[i, j - 1] + weight[i, j]) * (u[i, j] - u[i, j - 1])
                )
            elif poles:
                south = 0.0
            else:
                south = (
                    coeff2[i, 0]
                    * 0.5
                    * (weight[i, n2 - 1] + weight[i, j])
                    * (u[i, j] - u[i, n2 - 1])
                )
            out[i, j] = (east - west + north - south) * inverse_volume[i, j]


@nb.njit(cache=True, parallel=True)
def _face_divergence(
    vector, face_area1, face_area2, inverse_volume, poles, out
):  # pragma: no cover
    """(1/A) Σ √a V^α × face length, V^α averaged across each face (zero on the axis)."""
    n1, n2 = out.shape
    for i in nb.prange(n1):
        ip = (i + 1) % n1
        im = (i - 1) % n1
        for j in range(n2):
            east = face_area1[i, j] * 0.5 * (vector[0, i, j] + vector[0, ip, j])
            west = face_area1[im, j] * 0.5 * (vector[0, im, j] + vector[0, i, j])
            if j + 1 < n2:
                north = face_area2[i, j + 1] * 0.5 * (vector[1, i, j] + vector[1, i, j + 1])
            elif poles:
                north = 0.0
            else:
                north = face_area2[i, n2] * 0.5 * (vector[1, i, j] + vector[1, i, 0])
            if j > 0:
                south = face_area2[i, j] * 0.5 * (vector[1, i, j - 1] + vector[1, i, j])
            elif poles:
                south = 0.0
            else:
                south = face_area2[i, 0] * 0.5 * (vector[1, i, n2 - 1] + vector[1, i, j])
            out[i, j] = (east - west + north - south) * inverse_volume[i, j]


class CompactFiniteVolumes(FiniteVolumeOperators):
    """The compact 5-point flux balance: plane, torus and pole grids too coarse for the
    point-value scheme (module docstring)."""

    point_values: ClassVar[bool] = False

    def __init__(self, geometry: SurfaceGeometry, axes_coords: tuple[Array, Array]):
        super().__init__(geometry, axes_coords)
        if self.poles:  # towards a pole √a is not periodic: exact cell areas
            self._volumes = self._exact_cell_areas()
        else:  # periodic axes: the midpoint rule is the trapezoidal rule, spectrally accurate
            self._volumes = self._midpoint_volumes
        self._inverse_volume = 1.0 / self._volumes

    def _balance(self, u: Array, tensor: str, weight: Array | None, out: Array) -> None:
        coeff1, coeff2 = self._face_coefficients[tensor]
        weight = (
            np.ones(self.shape) if weight is None else np.ascontiguousarray(weight, dtype=float)
        )
        _flux_balance(u, weight, coeff1, coeff2, self._inverse_volume, self.poles, out)

    def _divergence(self, vector: Array, face_areas: tuple[Array, Array], out: Array) -> None:
        _face_divergence(vector, *face_areas, self._inverse_volume, self.poles, out)

    def _entries(self, tensor: str) -> tuple[Array, Array, Array]:
        """(row, column, K value) of the compact 5-point flux balance of ``tensor``."""
        n1, n2 = self.shape
        coeff1, coeff2 = self._face_coefficients[tensor]
        index = np.arange(n1 * n2).reshape(n1, n2)
        east, west = np.roll(index, -1, axis=0), np.roll(index, 1, axis=0)
        north, south = np.roll(index, -1, axis=1), np.roll(index, 1, axis=1)
        # face coefficients seen from cell (i, j), as in _flux_balance
        c_east = coeff1
        c_west = np.roll(coeff1, 1, axis=0)  # face (i − ½, j) = coeff1[i − 1, j]
        c_north = coeff2[:, 1:].copy()  # face (i, j + ½); j = n2 − 1 uses coeff2[i, n2]
        c_south = coeff2[:, :-1].copy()  # face (i, j − ½); j = 0 uses coeff2[i, 0]
        if self.poles:  # the faces on the axis carry no flux
            c_north[:, -1] = 0.0
            c_south[:, 0] = 0.0
        diagonal = -(c_east + c_west + c_north + c_south)
        rows = np.tile(index.ravel(), 5)
        columns = np.concatenate([a.ravel() for a in (index, east, west, north, south)])
        values = np.concatenate([c.ravel() for c in (diagonal, c_east, c_west, c_north, c_south)])
        return rows, columns, values


# --- the point-value scheme of pole grids ----------------------------------------------------
_FACE_GRADIENT = np.array([1.0, -27.0, 27.0, -1.0]) / 24.0
"""h ∂u/∂θ2 at a face from the four cells around it (fourth order)."""
_THIRD_DIFFERENCE = np.array([-1.0, 3.0, -3.0, 1.0])
_DAMPING = 3.0 / 320.0
"""Weight of the squared third difference in the θ2 energy (see the module docstring)."""
_WINDOW_RING = np.array([2, 1, 0, 0, 1, 2])
"""Ring, counted from the pole, of the cells of a pole block: column i + n1/2, then i."""


def _coupling(a: int, b: int) -> np.ndarray:
    """−(e_a − e_b)(e_a − e_b)ᵀ on the six cells of a pole block: symmetric, zero row sums."""
    edge = np.zeros(6)
    edge[a], edge[b] = 1.0, -1.0
    return -np.outer(edge, edge)


def _edge_bases(antisymmetric: bool) -> np.ndarray:
    """Bases of the pole blocks on (ring 2, 1, 0 of column i + n1/2; ring 0, 1, 2 of i).

    Each couples cells a and b plus (symmetric) or minus (antisymmetric) the mirror image
    (5 − b, 5 − a) across the pole, over at most 4 cells along the line through the pole.
    """
    bases, seen = [], set()
    for a in range(6):
        for b in range(a + 1, min(a + 5, 6)):
            mirror = (5 - b, 5 - a)
            if (a, b) in seen or (antisymmetric and mirror == (a, b)):
                continue
            seen |= {(a, b), mirror}
            basis = _coupling(a, b)
            if mirror != (a, b):
                basis = basis + (-1.0 if antisymmetric else 1.0) * _coupling(*mirror)
            bases.append(basis)
    return np.array(bases)


_SYMMETRIC_BASES = _edge_bases(antisymmetric=False)  # 8 matrices
_ANTISYMMETRIC_BASES = _edge_bases(antisymmetric=True)  # 6 matrices


def _across_faces(values: Array) -> Array:
    """Cell values averaged across the θ2 faces f = 0 … n2 (the end faces copy the end cells)."""
    middle = 0.5 * (values[:, 1:] + values[:, :-1])
    return np.concatenate([values[:, :1], middle, values[:, -1:]], axis=1)


@nb.njit(cache=True, parallel=True)
def _pole_balance(
    u, near, far, theta, symmetric, antisymmetric, inverse_volume, out
):  # pragma: no cover
    """The point-value scheme of pole grids (module docstring): out = (1/V) K u.

    Coefficients with the weight folded in (:meth:`PointValueFiniteVolumes._pole_terms`):
    near[i, j] of the θ1 flux between cells i and i + 1, far[i, j] of the one between i and
    i + 2, theta[i, f] of the θ2 face (i, f − ½); symmetric/antisymmetric[pole, p] are the
    blocks of the columns (p, p + n1/2) per unit mean and half difference of the two θ2
    face coefficients next to the pole.
    """
    n1, n2 = u.shape
    half = n1 // 2
    # θ2: −Σ_faces C [(Du)(D·) + (3/320)(δ³u)(δ³·)]. Per face, C Du and (3/320) C δ³u,
    # stored at f + 1 with two zero faces beyond each pole (the axis faces have C = 0)
    gradient = np.zeros((n1, n2 + 3))
    third = np.zeros((n1, n2 + 3))
    for i in nb.prange(n1):
        across = (i + half) % n1
        ui, ci, g, t = u[i], theta[i], gradient[i], third[i]
        for f in range(1, n2):
            # rings −1 and n2 lie across the pole: extend u by the opposite column
            u0 = ui[f - 2] if f >= 2 else u[across, 0]
            u3 = ui[f + 1] if f + 1 < n2 else u[across, n2 - 1]
            g[f + 1] = ci[f] * (u0 - 27.0 * ui[f - 1] + 27.0 * ui[f] - u3) / 24.0
            t[f + 1] = ci[f] * _DAMPING * (-u0 + 3.0 * ui[f - 1] - 3.0 * ui[f] + u3)
    for i in nb.prange(n1):
        im, imm = (i - 1) % n1, (i - 2) % n1
        ui, up, um = u[i], u[(i + 1) % n1], u[im]
        upp, umm = u[(i + 2) % n1], u[imm]
        east, west, far_east, far_west = near[i], near[im], far[i], far[imm]
        g, t, volume = gradient[i], third[i], inverse_volume[i]
        for j in range(n2):
            # cell j is the 4th, 3rd, 2nd, 1st cell of the faces j − ½ … j + 5/2
            theta2 = (
                (27.0 / 24.0) * (g[j + 2] - g[j + 1])
                + (g[j] - g[j + 3]) / 24.0
                + 3.0 * (t[j + 1] - t[j + 2])
                + t[j + 3]
                - t[j]
            )
            theta1 = (
                east[j] * (up[j] - ui[j])
                - west[j] * (ui[j] - um[j])
                - far_east[j] * (upp[j] - ui[j])
                + far_west[j] * (ui[j] - umm[j])
            )
            out[i, j] = (theta2 + theta1) * volume[j]
        # the faces next to a pole in the opposite column reach cell (i, 0) and (i, n2 − 1)
        across = (i + half) % n1
        out[i, 0] -= (gradient[across, 2] / 24.0 - third[across, 2]) * volume[0]
        out[i, n2 - 1] += (gradient[across, n2] / 24.0 - third[across, n2]) * volume[n2 - 1]
    # pole blocks on rings 0–2 of the columns p and p + n1/2 (cells ordered along the line)
    columns = np.empty(6, dtype=np.int64)
    rings = np.empty(6, dtype=np.int64)
    values = np.empty(6)
    for pole in range(2):
        face = 1 if pole == 0 else n2 - 1
        for k in range(3):
            rings[2 - k] = rings[3 + k] = k if pole == 0 else n2 - 1 - k
        for p in range(half):
            q = p + half
            for k in range(3):
                columns[k], columns[3 + k] = q, p
            mean = 0.5 * (theta[p, face] + theta[q, face])
            difference = 0.5 * (theta[p, face] - theta[q, face])
            for b in range(6):
                values[b] = u[columns[b], rings[b]]
            for a in range(6):
                total = 0.0
                for b in range(6):
                    total += (
                        mean * symmetric[pole, p, a, b] + difference * antisymmetric[pole, p, a, b]
                    ) * values[b]
                out[columns[a], rings[a]] += total * inverse_volume[columns[a], rings[a]]


@nb.njit(cache=True, parallel=True)
def _pole_divergence(
    vector, face_area1, face_area2, ring_scale, inverse_volume, out
):  # pragma: no cover
    """∇·V on pole grids: fourth-order fluxes, the rings next to each pole closed by
    point-value derivatives and a flux between the two cells that meet at the pole."""
    n1, n2 = out.shape
    half = n1 // 2
    # θ1: fourth-order face values (−V_{i−1} + 7 V_i + 7 V_{i+1} − V_{i+2})/12
    v = vector[0]
    for i in nb.prange(n1):
        ip, im = (i + 1) % n1, (i - 1) % n1
        ipp, imm = (i + 2) % n1, (i - 2) % n1
        for j in range(n2):
            east = (-v[im, j] + 7.0 * v[i, j] + 7.0 * v[ip, j] - v[ipp, j]) / 12.0
            west = (-v[imm, j] + 7.0 * v[im, j] + 7.0 * v[i, j] - v[ip, j]) / 12.0
            out[i, j] = face_area1[i, j] * 0.5 * (ring_scale[i, j] + ring_scale[ip, j]) * east
            out[i, j] -= face_area1[im, j] * 0.5 * (ring_scale[im, j] + ring_scale[i, j]) * west
    # θ2: face fluxes Φ from four-point interpolation; across a pole V^2 changes sign
    # (the θ2 direction of the opposite column points the other way)
    flux = np.zeros((n1, n2 + 1))
    v = vector[1]
    for i in nb.prange(n1):
        across = (i + half) % n1
        vi, area, phi = v[i], face_area2[i], flux[i]
        for f in range(1, n2):
            v0 = vi[f - 2] if f >= 2 else -v[across, 0]
            v3 = vi[f + 1] if f + 1 < n2 else -v[across, n2 - 1]
            phi[f] = area[f] * (-v0 + 9.0 * vi[f - 1] + 9.0 * vi[f] - v3) / 16.0
    # fourth-order combination G = (−Φ_{f+1} + 26 Φ_f − Φ_{f−1})/24 away from the poles
    total = np.zeros((n1, n2 + 1))
    for i in nb.prange(n1):
        for f in range(3, n2 - 2):
            total[i, f] = (-flux[i, f + 1] + 26.0 * flux[i, f] - flux[i, f - 1]) / 24.0
    # the three rings next to each pole: ring flux = V × (point-value derivative)
    pole_flux = np.zeros((2, n1))
    for i in nb.prange(n1):
        ii = (i + half) % n1
        for k in (2, 1, 0):  # north: G_k = G_{k+1} − ρ_k h ∂Φ(θ_k)
            below = flux[ii, 1] if k == 0 else flux[i, k - 1]  # Φ across the pole
            derivative = (below - 27.0 * flux[i, k] + 27.0 * flux[i, k + 1] - flux[i, k + 2]) / 24
            total[i, k] = total[i, k + 1] - ring_scale[i, k] * derivative
        pole_flux[0, i] = total[i, 0]
        for k in range(n2 - 3, n2):  # south: G_{k+1} = G_k + ρ_k h ∂Φ(θ_k)
            above = flux[ii, n2 - 1] if k == n2 - 1 else flux[i, k + 2]
            derivative = (flux[i, k - 1] - 27.0 * flux[i, k] + 27.0 * flux[i, k + 1] - above) / 24
            total[i, k + 1] = total[i, k] + ring_scale[i, k] * derivative
        pole_flux[1, i] = total[i, n2]
    for i in nb.prange(n1):  # the flux through a pole leaves one cell and enters the other
        ii = (i + half) % n1
        total[i, 0] = 0.5 * (pole_flux[0, i] - pole_flux[0, ii])
        total[i, n2] = 0.5 * (pole_flux[1, i] - pole_flux[1, ii])
    for i in nb.prange(n1):
        for j in range(n2):
            out[i, j] = (out[i, j] + total[i, j + 1] - total[i, j]) * inverse_volume[i, j]


def _least_squares(rows: list[Array], rhs: list[Array], scale: Array) -> Array:
    """Per pair p, the least-squares solution of the stacked rows[k][p] x = rhs[k][p]."""
    matrix = np.concatenate(rows, axis=1) / scale[:, None, None]
    vector = np.concatenate(rhs, axis=1) / scale[:, None]
    return np.einsum("pij,pj->pi", np.linalg.pinv(matrix), vector)


class _PoleEquations:
    """Test functions u = x^k along the lines through a pole, and what K and Δ_T make of them.

    ``x`` is the signed distance across the pole (θ2 units) on every column, ``slope``
    = dx/dθ2 (±1) and ``cells`` the (columns, rings) of the six cells of each block.
    """

    def __init__(
        self,
        ops: PointValueFiniteVolumes,
        tensor: str,
        coeff2: Array,
        x: Array,
        slope: Array,
        cells: tuple[Array, Array],
    ):
        self.ops, self.coeff2, self.x, self.slope, self.cells = ops, coeff2, x, slope, cells
        h, d1 = ops.spacing[1], ops.spacing[0]
        self.sqrt_det = ops.sqrt_det * np.ones(ops.shape)
        self.along = self.sqrt_det * ops.tensor(tensor)[1, 1]  # P = √a T^22, centres
        faces = coeff2 * h / d1  # P on the faces: zero on the axis, odd across it
        faces = np.concatenate([-faces[:, 1:2], faces, -faces[:, -2:-1]], axis=1)
        self.slope_along = (
            faces[:, :-3] - 27 * faces[:, 1:-2] + 27 * faces[:, 2:-1] - faces[:, 3:]
        ) / (24 * h)  # dP/dθ2 at the centres, fourth order

    def template(self, u: Array, weight: Array) -> Array:
        """K u of the θ2 four-point faces alone (no θ1 part, no blocks, V = 1)."""
        shape = self.ops.shape
        none, blocks, out = np.zeros(shape), np.zeros((2, shape[0] // 2, 6, 6)), np.empty(shape)
        theta = self.coeff2 * _across_faces(weight)
        _pole_balance(u, none, none, theta, blocks, blocks, np.ones(shape), out)
        return out

    def terms(self, power: int, weighted: bool) -> tuple[Array, Array, Array]:
        """(Δ_w u, K_w u without blocks, u) on the block cells, for u = x^power and the
        weight w = x/h (weighted) or 1; Δ_w u = (1/√a) d/dθ2(w √a T^22 du/dθ2)."""
        x, slope, h = self.x, self.slope, self.ops.spacing[1]
        u = x**power
        du = slope * power * x ** (power - 1)
        ddu = power * (power - 1) * x ** (power - 2)
        weight = x / h if weighted else np.ones_like(x)
        flux_slope = weight * self.slope_along + (slope / h if weighted else 0.0) * self.along
        exact = (flux_slope * du + weight * self.along * ddu) / self.sqrt_det
        known = self.template(u, weight)
        return exact[self.cells], known[self.cells], u[self.cells]


class PointValueFiniteVolumes(FiniteVolumeOperators):
    """The point-value scheme of pole grids with fitted pole blocks (module docstring).

    The blocks and the volumes of the rings next to the poles are fitted at construction
    with the metric; the blocks of the other tensors when they are first used.
    """

    point_values: ClassVar[bool] = True

    def __init__(self, geometry: SurfaceGeometry, axes_coords: tuple[Array, Array]):
        super().__init__(geometry, axes_coords)
        if self.scheme_for(geometry, axes_coords) is not PointValueFiniteVolumes:
            msg = (
                f"{geometry!r}: the point-value scheme needs poles, n_theta1 >= {_MIN_COLUMNS} "
                f"and n_theta2 >= {_MIN_RINGS}, not {self.shape}"
            )
            raise ValueError(msg)
        midpoint = self._midpoint_volumes
        areas = self._exact_cell_areas()
        # the fitted point-value volumes (the midpoint rule away from the pole rings),
        # times area/midpoint = 1 + O(h²); every face coefficient gets the same factor
        # (see _face_factors), so Δ is unchanged where the factor is uniform (sphere)
        *blocks, point_volumes = self._fit_blocks("metric")
        self._ring_scale = point_volumes / midpoint
        self._area_ratio = areas / midpoint
        self._factors = self._face_factors()
        design = self._ring_scale * areas
        # quadrature weights ∝ V keep diag(weights) Δ symmetric; their sum is the area
        self._volumes = design * (areas.sum() / design.sum())
        self._inverse_volume = 1.0 / design
        self._blocks = _PerTensor(self._fit_tensor_blocks)
        """(symmetric, antisymmetric) pole blocks per tensor (see :meth:`_fit_blocks`)."""
        self._blocks["metric"] = tuple(blocks)
        self._unit_terms = _PerTensor(partial(self._fold_weight, weight=None))
        """The coefficients of :func:`_pole_balance` per tensor for w = 1 (as in Δ)."""

    # --- face coefficients and pole blocks ----------------------------------------------------
    def _face_factors(self) -> tuple[Array, Array]:
        """Factors (1 + ε) of the θ1 and θ2 face coefficients of pole grids, ε = area/midpoint
        − 1 averaged across each face.

        Scaling every edge of K by 1 + ε (its mean over the two cells) keeps K symmetric
        with zero row sums and turns V_midpoint⁻¹ K into ((1 + ε) V_midpoint)⁻¹ K (1 + ε)
        = V_midpoint⁻¹ K + O(h² ∇ε·∇): second order, and exactly the fourth-order operator
        where ε is uniform (the sphere). The volumes are then the exact cell areas away from
        the pole rings, which makes their quadrature (Σ V f ≈ ∫ f) converge evenly.
        """
        ratio = self._area_ratio
        return 0.5 * (ratio + np.roll(ratio, -1, axis=0)), _across_faces(ratio)

    def _scheme_coefficients(self, tensor: str) -> tuple[Array, Array]:
        """(θ1, θ2) face coefficients with the face factors of :meth:`_face_factors`, the θ1
        ones also with V/V_midpoint (the θ1 part of Δ at point values)."""
        coeff1, coeff2 = self._flux_coefficients(tensor)
        across1, across2 = self._factors
        ring = self._ring_scale
        coeff1 = coeff1 * across1 * 0.5 * (ring + np.roll(ring, -1, axis=0))
        coeff2 = coeff2 * across2
        return np.ascontiguousarray(coeff1), np.ascontiguousarray(coeff2)

    def _fit_blocks(self, tensor: str, volumes: Array | None = None) -> tuple[Array, Array, Array]:
        """Fit the pole blocks of ``tensor`` (and, for the metric, the volumes of rings 0–2).

        Along the line through a pole, x = ±(θ2 − θ2_pole) on the columns i and i + n1/2
        (cells at x/h = ±½, ±3/2, …). Per pole and pair of columns, least squares on the six
        cells of the block, the powers of x weighing as their Taylor terms do:

        - the symmetric block (8 unknowns) so that K u = V Δ_T u for u = x, x², x³, x⁴
          (constants are exact by construction). With ``volumes`` None (the metric) the
          volumes of rings 0–2 are fitted too (3 unknowns; the residual is O(h⁴)
          relative); otherwise they are given and u = x is fitted exactly;
        - then the antisymmetric block (6 unknowns) so that the divergence form with the
          weight w = x/h is exact for u = x, and as close as it gets for u = x², x³.

        Returns (symmetric, antisymmetric, volumes): the blocks per unit mean face
        coefficient, and the point-value volumes (the midpoint rule outside rings 0–2).
        """
        n2, half = self.shape[1], self.shape[0] // 2
        pairs = np.arange(half)
        # the cells of each block: rings 2, 1, 0 of column p + n1/2, then 0, 1, 2 of p
        columns = np.concatenate([np.tile(pairs[:, None] + half, 3), np.tile(pairs[:, None], 3)], 1)
        _, coeff2 = self._flux_coefficients(tensor)
        side = np.where(np.arange(self.shape[0]) < half, 1.0, -1.0)[:, None]
        blocks = np.zeros((2, 2, half, 6, 6))  # (symmetric/antisymmetric, pole, pair)
        fit_volumes = volumes is None
        volumes = self._midpoint_volumes.copy() if fit_volumes else volumes
        ends = zip(self.geometry.axes_bounds[1], (1.0, -1.0), strict=True)
        for pole, (end, direction) in enumerate(ends):
            cells = (columns, _WINDOW_RING if pole == 0 else n2 - 1 - _WINDOW_RING)
            face = 1 if pole == 0 else n2 - 1
            x = side * direction * (self.coordinates[1] - end)  # signed distance
            equations = _PoleEquations(self, tensor, coeff2, x, side * direction, cells)
            mean = 0.5 * (coeff2[pairs, face] + coeff2[pairs + half, face])  # the scale of K
            # 1. symmetric block (and volumes): K_t u + B u − δV Δu = V Δu
            rows, rhs = [], []
            for power in range(1, 5):
                exact, known, window = equations.terms(power, weighted=False)
                block = np.einsum("eab,pb->pae", _SYMMETRIC_BASES, window)
                if fit_volumes:
                    volume = -exact[..., None] * (_WINDOW_RING[None, :, None] == np.arange(3))
                    block = np.concatenate([block, volume], axis=2)
                emphasis = 1.0 if fit_volumes or power > 1 else 1e3
                rows.append(emphasis * block)
                rhs.append(emphasis * (volumes[cells] * exact - known))
            solution = _least_squares(rows, rhs, mean)
            symmetric = np.einsum("pe,eab->pab", solution[:, :8], _SYMMETRIC_BASES)
            blocks[0, pole] = symmetric / mean[:, None, None]  # per unit mean coefficient
            if fit_volumes:
                for k in range(3):
                    ring = cells[1][3 + k]
                    volumes[pairs, ring] += solution[:, 8 + k]
                    volumes[pairs + half, ring] += solution[:, 8 + k]
            # 2. antisymmetric block for w = x/h: w̄ = ±1 on the two faces next to the pole,
            # so the block enters with the mean of their coefficients (and the symmetric
            # one with half their difference, zero on surfaces of revolution)
            rows, rhs = [], []
            for power, emphasis in ((1, 1e3), (2, 1.0), (3, 1.0)):
                exact, known, window = equations.terms(power, weighted=True)
                block = np.einsum("eab,pb->pae", _ANTISYMMETRIC_BASES, window)
                rows.append(emphasis * mean[:, None, None] * block)
                skew = 0.5 * (coeff2[pairs, face] - coeff2[pairs + half, face])
                known = known + skew[:, None] * np.einsum("pab,pb->pa", blocks[0, pole], window)
                rhs.append(emphasis * (volumes[cells] * exact - known))
            solution = _least_squares(rows, rhs, mean)
            blocks[1, pole] = np.einsum("pe,eab->pab", solution, _ANTISYMMETRIC_BASES)
        return np.ascontiguousarray(blocks[0]), np.ascontiguousarray(blocks[1]), volumes

    def _fit_tensor_blocks(self, tensor: str) -> tuple[Array, Array]:
        """(symmetric, antisymmetric) pole blocks of ``tensor`` with the volumes of the
        metric (see :meth:`_fit_blocks`)."""
        *blocks, _ = self._fit_blocks(tensor, self._midpoint_volumes * self._ring_scale)
        return tuple(blocks)

    def _pole_terms(self, tensor: str, weight: Array | None) -> tuple[Array, Array, Array]:
        """(near, far, theta) coefficients of :func:`_pole_balance`, weight folded in
        (cached for w = 1)."""
        return self._unit_terms[tensor] if weight is None else self._fold_weight(tensor, weight)

    def _fold_weight(self, tensor: str, weight: Array | None) -> tuple[Array, Array, Array]:
        """θ1: the fluxes over one cell get 4/3 of the face coefficient times w averaged
        across the face, those over two cells (between i and i + 2) −1/12 of the mean of
        the two face coefficients around cell i + 1 times w there; θ2: the face
        coefficient times w averaged across the face."""
        coeff1, coeff2 = self._face_coefficients[tensor]
        w = np.ones(self.shape) if weight is None else np.asarray(weight, dtype=float)
        w_next = np.roll(w, -1, axis=0)
        near = 4.0 / 3.0 * coeff1 * 0.5 * (w + w_next)
        far = 0.5 * (coeff1 + np.roll(coeff1, -1, axis=0)) * w_next / 12.0
        return tuple(np.ascontiguousarray(c) for c in (near, far, coeff2 * _across_faces(w)))

    # --- operators ------------------------------------------------------------------------
    def _balance(self, u: Array, tensor: str, weight: Array | None, out: Array) -> None:
        terms = self._pole_terms(tensor, weight)
        _pole_balance(u, *terms, *self._blocks[tensor], self._inverse_volume, out)

    def _divergence(self, vector: Array, face_areas: tuple[Array, Array], out: Array) -> None:
        areas = tuple(a * f for a, f in zip(face_areas, self._factors, strict=True))
        _pole_divergence(vector, *areas, self._ring_scale, self._inverse_volume, out)

    def _entries(self, tensor: str) -> tuple[Array, Array, Array]:
        """(row, column, K value) of the point-value scheme of ``tensor``, term by term as
        in :func:`_pole_balance`."""
        n1, n2 = self.shape
        half = n1 // 2
        near, far, theta = self._pole_terms(tensor, None)
        index = np.arange(n1 * n2).reshape(n1, n2)
        rows, columns, values = [], [], []

        def add(row: Array, column: Array, value: Array) -> None:
            row, column, value = np.broadcast_arrays(row, column, value)
            rows.append(row.ravel())
            columns.append(column.ravel())
            values.append(value.ravel())

        # θ2 faces f = 1 … n2 − 1 and their four cells, across the poles where needed
        i, f = np.meshgrid(np.arange(n1), np.arange(1, n2), indexing="ij")
        cells = []
        for offset in (-2, -1, 0, 1):
            j = f + offset
            ring = np.where(j < 0, -1 - j, np.where(j >= n2, 2 * n2 - 1 - j, j))
            column = np.where((j < 0) | (j >= n2), (i + half) % n1, i)
            cells.append(index[column, ring])
        energy = np.outer(_FACE_GRADIENT, _FACE_GRADIENT)
        energy += _DAMPING * np.outer(_THIRD_DIFFERENCE, _THIRD_DIFFERENCE)
        for a in range(4):
            for b in range(4):
                add(cells[a], cells[b], -theta[:, 1:n2] * energy[a, b])
        # θ1: fluxes between i and i ± 1 (near) and i ± 2 (far, with the opposite sign)
        for shift, coefficient in ((1, near), (2, -far)):
            for neighbour, c in ((-shift, coefficient), (shift, np.roll(coefficient, shift, 0))):
                add(index, np.roll(index, neighbour, axis=0), c)
                add(index, index, -c)
        # pole blocks (mean and half difference of the two face coefficients)
        pairs = np.arange(half)
        column = np.concatenate([np.tile(pairs[:, None] + half, 3), np.tile(pairs[:, None], 3)], 1)
        for pole in range(2):
            ring = _WINDOW_RING if pole == 0 else n2 - 1 - _WINDOW_RING
            face = 1 if pole == 0 else n2 - 1
            cell = index[column, ring]  # (pairs, 6)
            plus, minus = theta[pairs, face], theta[pairs + half, face]
            symmetric, antisymmetric = self._blocks[tensor]
            block = 0.5 * (plus + minus)[:, None, None] * symmetric[pole]
            block += 0.5 * (plus - minus)[:, None, None] * antisymmetric[pole]
            add(cell[:, :, None], cell[:, None, :], block)
        return np.concatenate(rows), np.concatenate(columns), np.concatenate(values)
