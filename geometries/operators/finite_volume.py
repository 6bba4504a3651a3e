"""Finite-volume operators in numba, for every orthogonal surface.

Second order in the max norm on the plane and the torus, and on the sphere away from the
poles and in the area-weighted L2 norm. In the two rings next to a pole, harmonics with
m = 1 (u ∝ sin θ2 there) converge at first order in the max norm: the θ1 and θ2 parts of
Δu are each O(1/θ2) and cancel to O(θ2), so their O(h²) relative errors leave O(h²/θ2)
(measured orders 0.97–0.99; tests/test_operator_accuracy.py). The gradient is second
order across the poles.

Cells are the uniform, cell-centred (θ1, θ2) rectangles of the grid. A cell's volume
is √a dθ1 dθ2 at its centre on doubly periodic surfaces (the trapezoidal rule, spectrally
accurate there) and its exact area ∫∫ √a dθ1 dθ2 (Gauss–Legendre in each cell) on
surfaces with poles. Fluxes cancel pairwise, so Σ volume × Δu = 0 holds to round-off
(discrete conservation). The divergence form is a flux balance,

    ∇_β(w T^{αβ} ∂_α u) ≈ (1/A_ij) Σ_faces ± √a T^{αα} w (u_nb − u_ij)/dθ_α × face length,

with √a, T evaluated at face centres and w averaged across the face. On sphere-like
surfaces (``theta2_ends == "poles"``) the faces on the axis have zero length, so no flux
crosses a pole; gradients that need the neighbour across a pole use the cell at
θ1 + π in the same ring (n_theta1 must be even). θ1 is always periodic; θ2 is periodic
on tori. Tensors must be diagonal in the coordinate basis (true for surfaces of
revolution, whose coordinate lines are lines of curvature).
"""

from __future__ import annotations

from typing import ClassVar

import numba as nb
import numpy as np
import scipy.sparse

from .base import Array, OperatorFamily

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)


@nb.njit(cache=True)
def _neighbour_theta2(i: int, j: int, n1: int, n2: int, poles: bool) -> tuple[int, int]:
    """Index of the cell next to (i, j) along θ2, with j = −1 or n2 beyond the ends."""
    if 0 <= j < n2:
        return i, j
    if poles:  # across a pole: same ring, opposite meridian
        return (i + n1 // 2) % n1, (0 if j < 0 else n2 - 1)
    return i, j % n2


@nb.njit(cache=True)
def _flux_balance(u, weight, coeff1, coeff2, inverse_volume, poles, out):  # pragma: no cover
    """out = (1/A) Σ fluxes; coeff1[i, j] belongs to face (i+½, j), coeff2[i, j] to (i, j−½)."""
    n1, n2 = u.shape
    for i in range(n1):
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


@nb.njit(cache=True)
def _central_differences(u, spacing1, spacing2, poles, out):  # pragma: no cover
    """out[α] = ∂_α u by central differences, across the poles where needed."""
    n1, n2 = u.shape
    for i in range(n1):
        ip = (i + 1) % n1
        im = (i - 1) % n1
        for j in range(n2):
            out[0, i, j] = (u[ip, j] - u[im, j]) / (2 * spacing1)
            iu, ju = _neighbour_theta2(i, j + 1, n1, n2, poles)
            il, jl = _neighbour_theta2(i, j - 1, n1, n2, poles)
            out[1, i, j] = (u[iu, ju] - u[il, jl]) / (2 * spacing2)


@nb.njit(cache=True)
def _face_divergence(
    vector, face_area1, face_area2, inverse_volume, poles, out
):  # pragma: no cover
    """(1/A) Σ √a V^α × face length, V^α averaged across each face (zero on the axis)."""
    n1, n2 = out.shape
    for i in range(n1):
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


class FiniteVolumeOperators(OperatorFamily):
    """Conservative finite volumes on any orthogonal surface grid."""

    method: ClassVar[str] = "fd"

    def __init__(self, geometry, axes_coords):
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
        # periodic axes: the midpoint rule is the trapezoidal rule, spectrally accurate;
        # towards a pole √a is not periodic, so there the cells get their exact areas
        self._volumes = self._exact_cell_areas() if self.poles else super().cell_volumes()
        self._inverse_volume = 1.0 / self._volumes
        self._face_coefficients: dict[str, tuple[Array, Array]] = {}

    def _exact_cell_areas(self) -> Array:
        """∫∫_cell √a dθ1 dθ2 by 4 × 4 Gauss–Legendre points in every cell."""
        d1, d2 = self.spacing
        area = np.zeros(self.shape)
        for x1, w1 in zip(_GAUSS_NODES, _GAUSS_WEIGHTS, strict=True):
            for x2, w2 in zip(_GAUSS_NODES, _GAUSS_WEIGHTS, strict=True):
                t1 = self.coordinates[0] + 0.5 * x1 * d1
                t2 = self.coordinates[1] + 0.5 * x2 * d2
                area += w1 * w2 * self.geometry.sqrt_det_metric(t1, t2)
        return area * d1 * d2 / 4

    def cell_volumes(self) -> Array:
        return self._volumes

    def _coefficients(self, tensor: str) -> tuple[Array, Array]:
        """Face coefficients √a T^{αα} × face length / dθ_α of the flux balance."""
        if tensor not in self._face_coefficients:
            compute = self.tensor_function(tensor)
            d1, d2 = self.spacing
            upper1 = compute(*self._faces1) * np.ones(self._faces1[0].shape)
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                upper2 = compute(*self._faces2) * np.ones(self._faces2[0].shape)
            if self.poles:  # singular on the axis, where the face has no length anyway
                upper2[..., 0] = upper2[..., -1] = 0.0
            for upper in (upper1, upper2):
                bound = 1e-10 * np.maximum(np.abs(upper[0, 0]), np.abs(upper[1, 1])) + 1e-300
                if np.any(np.abs(upper[0, 1]) > bound):
                    msg = f"finite volumes need a diagonal {tensor} tensor on {self.geometry!r}"
                    raise ValueError(msg)
            coeff2 = self._sqrt_det_faces[1] * upper2[1, 1] * d1 / d2
            self._face_coefficients[tensor] = (
                np.ascontiguousarray(self._sqrt_det_faces[0] * upper1[0, 0] * d2 / d1),
                np.ascontiguousarray(coeff2),
            )
        return self._face_coefficients[tensor]

    def built_tensors(self) -> set[str]:
        return super().built_tensors() | set(self._face_coefficients)

    def covariant_gradient(self, u: Array) -> Array:
        out = np.empty((2, *self.shape))
        _central_differences(np.ascontiguousarray(u, dtype=float), *self.spacing, self.poles, out)
        return out

    def divergence_contravariant(self, vector: Array) -> Array:
        d1, d2 = self.spacing
        out = np.empty(self.shape)
        _face_divergence(
            np.ascontiguousarray(vector, dtype=float),
            self._sqrt_det_faces[0] * d2,
            self._sqrt_det_faces[1] * d1,
            self._inverse_volume,
            self.poles,
            out,
        )
        return out

    def divergence_form_sum(
        self, u: Array, weights: dict[str, Array | float], du: Array | None = None
    ) -> Array:
        """Σ_T of compact flux balances (each tensor has its own face coefficients)."""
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
        """Compact flux balance from u itself (``du`` is not needed and ignored)."""
        coeff1, coeff2 = self._coefficients(tensor)
        weight = (
            np.ones(self.shape) if weight is None else np.ascontiguousarray(weight, dtype=float)
        )
        out = np.empty(self.shape)
        _flux_balance(
            np.ascontiguousarray(u, dtype=float),
            weight,
            coeff1,
            coeff2,
            self._inverse_volume,
            self.poles,
            out,
        )
        return out

    def laplace_matrix(self) -> scipy.sparse.csr_matrix:
        """Δ as a sparse (N × N) matrix, N = n1 n2, acting on ``u.ravel()`` (index i n2 + j).

        The 5-point flux balance of :meth:`laplace` (= ``divergence_form(u, "metric")``)
        with the same face coefficients and inverse volumes: ``laplace_matrix() @
        u.ravel()`` equals ``laplace(u).ravel()`` to round-off, and its square is
        :meth:`bilaplace`. No flux crosses a pole face; θ1 is periodic, and θ2 on tori.
        Rows sum to zero (constants are in the kernel), and ``diag(V) L`` is symmetric for
        the cell volumes V (fluxes cancel pairwise). Built on first use and cached: the
        same matrix is returned on every call, so do not modify it in place.
        """
        cached = getattr(self, "_laplace_matrix", None)
        if cached is not None:
            return cached
        n1, n2 = self.shape
        coeff1, coeff2 = self._coefficients("metric")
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
        inverse_volume = self._inverse_volume
        diagonal = -(c_east + c_west + c_north + c_south)
        rows = np.tile(index.ravel(), 5)
        columns = np.concatenate([a.ravel() for a in (index, east, west, north, south)])
        values = np.concatenate(
            [(c * inverse_volume).ravel() for c in (diagonal, c_east, c_west, c_north, c_south)]
        )
        matrix = scipy.sparse.coo_matrix((values, (rows, columns)), shape=(n1 * n2, n1 * n2))
        matrix = matrix.tocsr()  # sums duplicates (n1 = 2, n2 = 2)
        matrix.eliminate_zeros()  # the pole faces
        matrix.sort_indices()
        self._laplace_matrix = matrix
        return matrix
