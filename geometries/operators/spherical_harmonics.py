"""Spherical-harmonic operators on the sphere through ducc0 (imported only here).

Two grids, both with n_theta1 points per ring at θ1_i = (i + ½)2π/n_theta1:

- ``nodes="uniform"``: ducc0's "F1" geometry, n_theta2 rings at θ2_j = (j + ½)π/n_theta2
  (Fejér's first rule, no point on a pole), exactly py-pde's cell-centred uniform grid;
- ``nodes="gauss_legendre"``: ducc0's "GL" geometry, the rings at the Gauss–Legendre nodes
  cos θ2_j. Its analysis is a plain quadrature, where F1's first resamples the rings to
  a finer grid: about a quarter of the cost (docs/guide/solvers.md, "Threads and the
  transform floor").

With lmax = mmax = min(n_theta2 − 1, (n_theta1 − 1)//2) analysis is exact for band-limited
data on both (n_theta1 = 2 n_theta2 gives lmax = n_theta2 − 1). Then

    Δ Y_l^m = −l(l+1)/R² Y_l^m,    Δ² Y_l^m = l²(l+1)²/R⁴ Y_l^m,

the gradient is a spin-1 synthesis, the divergence a spin-1 analysis, and the cell
volumes are the rule's quadrature weights (Fejér's, Gauss's), which integrate band-limited
data exactly.

Grid values come out of ducc0 ring by ring: an array of shape ``(n_theta1, n_theta2)``
here is the transposed view of ducc0's ``(n_theta2, n_theta1)`` map, so no transform
copies its input or output; the pointwise kernels below work in that layout. Every call
takes ``nthreads`` from :func:`~.threads.count`; ducc0 splits its work by rings and by m,
so the results do not depend on it.
"""

from __future__ import annotations

from typing import ClassVar

import ducc0
import numba as nb
import numpy as np

from . import threads
from .base import Array, DiagonalBasis, OperatorFamily

_DUCC0_GEOMETRY = {"uniform": "F1", "gauss_legendre": "GL"}
"""ducc0's name of each grid."""


@nb.njit(cache=True, parallel=True)
def _ring_gradient(maps, sin_theta, out):  # pragma: no cover - compiled
    """out = (∂_θ1 u, ∂_θ2 u) from ducc0's (∂_θ u, (1/sin θ) ∂_φ u), rings first."""
    n2, n1 = maps.shape[1:]
    for j in nb.prange(n2):
        for i in range(n1):
            out[0, j, i] = sin_theta[j] * maps[1, j, i]
            out[1, j, i] = maps[0, j, i]


@nb.njit(cache=True, parallel=True)
def _ring_gradient_squared(du, inverse_sin_squared, inverse_square_radius, out):  # pragma: no cover
    """out = a^{11} (∂_1 u)² + a^{22} (∂_2 u)² from the covariant gradient, rings first."""
    n2, n1 = out.shape
    for j in nb.prange(n2):
        a11 = inverse_sin_squared[j] * inverse_square_radius
        for i in range(n1):
            out[j, i] = a11 * du[0, j, i] * du[0, j, i] + inverse_square_radius * (
                du[1, j, i] * du[1, j, i]
            )


class SphericalHarmonicOperators(OperatorFamily):
    """Spherical harmonics on a sphere of radius R (a Sphere geometry)."""

    method: ClassVar[str] = "spectral"
    node_kinds: ClassVar[tuple[str, ...]] = tuple(_DUCC0_GEOMETRY)

    def __init__(self, geometry, axes_coords, nodes: str = "uniform"):
        super().__init__(geometry, axes_coords, nodes)
        self.radius = float(geometry.radius)
        n1, n2 = self.shape
        self.lmax = min(n2 - 1, (n1 - 1) // 2)
        if self.lmax < 1:
            msg = f"sphere grid of shape {self.shape} is too coarse for spherical harmonics"
            raise ValueError(msg)
        self._sht = {
            "lmax": self.lmax,
            "mmax": self.lmax,
            "geometry": _DUCC0_GEOMETRY[nodes],
            "phi0": float(axes_coords[0][0]),
        }
        self._map_shape = {"ntheta": n2, "nphi": n1}
        self.degree = np.concatenate([np.arange(m, self.lmax + 1) for m in range(self.lmax + 1)])
        """Degree l of each coefficient (ducc0/healpy ordering: m-major)."""
        self.eigenvalues = -self.degree * (self.degree + 1.0) / self.radius**2
        """Eigenvalues of Δ for each coefficient."""
        self._weights = ducc0.sht.experimental.get_gridweights(self._sht["geometry"], n2)
        sin_theta = np.sin(np.asarray(axes_coords[1], dtype=float))
        self._sin_theta = sin_theta
        self._inverse_sin_squared = 1.0 / sin_theta**2

    @classmethod
    def theta2_nodes(cls, n2: int, nodes: str) -> Array:
        """The θ2 of the rings of the ``nodes`` grid (ascending)."""
        if nodes == "gauss_legendre":
            return np.asarray(ducc0.misc.GL_thetas(n2), dtype=float)
        return super().theta2_nodes(n2, nodes)

    def diagonal_basis(self) -> DiagonalBasis:
        """Spherical harmonics: Δ Y_l^m = −l(l+1)/R² Y_l^m (ducc0 ordering, m-major)."""
        return DiagonalBasis(
            "spherical_harmonics",
            self.analysis,
            self.synthesis,
            self.eigenvalues,
            self._covariant_gradient_of_coefficients,
        )

    def project(self, values: Array) -> Array:
        """Band-limit to lmax: synthesis(analysis(values))."""
        return self.synthesis(self.analysis(values))

    def cell_volumes(self) -> Array:
        ring = self._weights * self.radius**2 / self.shape[0]
        return np.broadcast_to(ring[None, :], self.shape).copy()

    # --- transforms: our arrays are (θ1, θ2) = (φ, θ); ducc0 maps are (θ, φ) -------------
    def _options(self) -> dict:
        return {**self._sht, "nthreads": threads.count()}

    def analysis(self, u: Array) -> Array:
        """Spherical-harmonic coefficients a_lm of a grid function, with Im a_l0 = 0.

        The m = 0 coefficients of a real function are real; ducc0 leaves a rounding-
        level imaginary part, which synthesis ignores. A solver that keeps coefficients
        between steps would let it grow unseen with the unstable modes of L, so it is
        zeroed here (the m-major ordering puts the m = 0 coefficients first)."""
        maps = np.asarray(u, dtype=float).T[None]  # ducc0 reads any strides: no copy
        coefficients = ducc0.sht.experimental.analysis_2d(map=maps, spin=0, **self._options())[0]
        coefficients[: self.lmax + 1].imag = 0.0
        return coefficients

    def synthesis(self, coefficients: Array) -> Array:
        """Grid values of Σ a_lm Y_l^m (the transposed view of ducc0's map)."""
        maps = ducc0.sht.experimental.synthesis_2d(
            alm=coefficients[None], spin=0, **self._options(), **self._map_shape
        )
        return maps[0].T

    def _derivative_maps(self, coefficients: Array) -> Array:
        """ducc0's (∂_θ u, (1/sin θ) ∂_φ u) of Σ a_lm Y_l^m on the unit sphere, rings first."""
        return ducc0.sht.experimental.synthesis_2d_deriv1(
            alm=coefficients[None], **self._options(), **self._map_shape
        )

    # --- operators ------------------------------------------------------------------------
    def gradient(self, u: Array) -> Array:
        """Orthonormal-frame gradient (θ1 = φ component first)."""
        maps = self._derivative_maps(self.analysis(u))
        return np.array([maps[1].T, maps[0].T]) / self.radius

    def covariant_gradient(self, u: Array) -> Array:
        return self._covariant_gradient_of_coefficients(self.analysis(u))

    def _covariant_gradient_of_coefficients(self, coefficients: Array) -> Array:
        """(∂_1 u, ∂_2 u) = (∂_φ u, ∂_θ u), each the transposed view of a ring-major array."""
        return self._covariant_gradient_of_maps(self._derivative_maps(coefficients))

    def _covariant_gradient_of_maps(self, maps: Array) -> Array:
        out = np.empty((2, *self.shape[::-1]))
        _ring_gradient(maps, self._sin_theta, out)
        return out.transpose(0, 2, 1)

    def gradient_squared(self, u: Array, du: Array | None = None) -> Array:
        """(∇u)² = a^{11}(∂_1 u)² + a^{22}(∂_2 u)², in the layout of the transforms."""
        du = self.covariant_gradient(u) if du is None else du
        out = np.empty(self.shape[::-1])
        ring_major = np.asarray(du, dtype=float).transpose(0, 2, 1)
        _ring_gradient_squared(ring_major, self._inverse_sin_squared, self.radius**-2, out)
        return out.T

    def divergence(self, vector: Array) -> Array:
        # spin-1 analysis of (V_θ, V_φ) gives gradient (E) and curl (B) parts, with
        # V = Σ E_lm ∇Y_lm/√(l(l+1)) + curl part (checked against Δ = ∇·∇ in the tests),
        # so on the unit sphere ∇·V = −Σ √(l(l+1)) E_lm Y_lm
        maps = np.ascontiguousarray(np.array([vector[1].T, vector[0].T]))
        e_b = ducc0.sht.experimental.analysis_2d(map=maps, spin=1, **self._options())
        root = np.sqrt(self.degree * (self.degree + 1.0))
        return self.synthesis(-root * e_b[0]) / self.radius

    def divergence_contravariant(self, vector: Array) -> Array:
        return self.divergence(vector * self.scale_factors)

    def laplace(self, u: Array) -> Array:
        return self.synthesis(self.eigenvalues * self.analysis(u))

    def bilaplace(self, u: Array) -> Array:
        return self.synthesis(self.eigenvalues**2 * self.analysis(u))
