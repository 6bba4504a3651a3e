"""Spherical-harmonic operators on the sphere through ducc0 (imported only here).

The grid is ducc0's "F1" geometry: n_theta2 rings at θ2_j = (j + ½)π/n_theta2 (Fejér's
first rule, no point on a pole) and n_theta1 points per ring at θ1_i = (i + ½)2π/n_theta1,
exactly py-pde's cell-centred uniform grid. With lmax = mmax = min(n_theta2 − 1,
(n_theta1 − 1)//2) analysis is exact for band-limited data (n_theta1 = 2 n_theta2 gives
lmax = n_theta2 − 1). Then

    Δ Y_l^m = −l(l+1)/R² Y_l^m,    Δ² Y_l^m = l²(l+1)²/R⁴ Y_l^m,

the gradient is a spin-1 synthesis, the divergence a spin-1 analysis, and the cell
volumes are the Fejér quadrature weights, which integrate band-limited data exactly.
"""

from __future__ import annotations

from typing import ClassVar

import ducc0
import numpy as np

from .base import Array, DiagonalBasis, OperatorFamily


class SphericalHarmonicOperators(OperatorFamily):
    """Spherical harmonics on a sphere of radius R (a Sphere geometry)."""

    method: ClassVar[str] = "spectral"
    nthreads: ClassVar[int] = 1

    def __init__(self, geometry, axes_coords):
        super().__init__(geometry, axes_coords)
        self.radius = float(geometry.radius)
        n1, n2 = self.shape
        self.lmax = min(n2 - 1, (n1 - 1) // 2)
        if self.lmax < 1:
            msg = f"sphere grid of shape {self.shape} is too coarse for spherical harmonics"
            raise ValueError(msg)
        self._sht = {
            "lmax": self.lmax,
            "mmax": self.lmax,
            "geometry": "F1",
            "phi0": float(axes_coords[0][0]),
            "nthreads": self.nthreads,
        }
        self._map_shape = {"ntheta": n2, "nphi": n1}
        self.degree = np.concatenate([np.arange(m, self.lmax + 1) for m in range(self.lmax + 1)])
        """Degree l of each coefficient (ducc0/healpy ordering: m-major)."""
        self.eigenvalues = -self.degree * (self.degree + 1.0) / self.radius**2
        """Eigenvalues of Δ for each coefficient."""
        self._weights = ducc0.sht.experimental.get_gridweights("F1", n2)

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
    def analysis(self, u: Array) -> Array:
        """Spherical-harmonic coefficients a_lm of a grid function, with Im a_l0 = 0.

        The m = 0 coefficients of a real function are real; ducc0 leaves a rounding-
        level imaginary part, which synthesis ignores. A solver that keeps coefficients
        between steps would let it grow unseen with the unstable modes of L, so it is
        zeroed here (the m-major ordering puts the m = 0 coefficients first)."""
        maps = np.ascontiguousarray(u.T)[None]
        coefficients = ducc0.sht.experimental.analysis_2d(map=maps, spin=0, **self._sht)[0]
        coefficients[: self.lmax + 1].imag = 0.0
        return coefficients

    def synthesis(self, coefficients: Array) -> Array:
        """Grid values of Σ a_lm Y_l^m."""
        maps = ducc0.sht.experimental.synthesis_2d(
            alm=coefficients[None], spin=0, **self._sht, **self._map_shape
        )
        return maps[0].T

    def _synthesis_gradient(self, coefficients: Array) -> Array:
        """Orthonormal-frame gradient (θ1 = φ component first) of Σ a_lm Y_l^m."""
        maps = ducc0.sht.experimental.synthesis_2d_deriv1(
            alm=coefficients[None], **self._sht, **self._map_shape
        )
        # ducc0 returns (∂_θ, (1/sin θ) ∂_φ) on the unit sphere
        return np.array([maps[1].T, maps[0].T]) / self.radius

    # --- operators ------------------------------------------------------------------------
    def gradient(self, u: Array) -> Array:
        return self._synthesis_gradient(self.analysis(u))

    def covariant_gradient(self, u: Array) -> Array:
        return self._covariant_gradient_of_coefficients(self.analysis(u))

    def _covariant_gradient_of_coefficients(self, coefficients: Array) -> Array:
        return self._synthesis_gradient(coefficients) * self.scale_factors

    def divergence(self, vector: Array) -> Array:
        # spin-1 analysis of (V_θ, V_φ) gives gradient (E) and curl (B) parts, with
        # V = Σ E_lm ∇Y_lm/√(l(l+1)) + curl part (checked against Δ = ∇·∇ in the tests),
        # so on the unit sphere ∇·V = −Σ √(l(l+1)) E_lm Y_lm
        maps = np.ascontiguousarray(np.array([vector[1].T, vector[0].T]))
        e_b = ducc0.sht.experimental.analysis_2d(map=maps, spin=1, **self._sht)
        root = np.sqrt(self.degree * (self.degree + 1.0))
        return self.synthesis(-root * e_b[0]) / self.radius

    def divergence_contravariant(self, vector: Array) -> Array:
        return self.divergence(vector * self.scale_factors)

    def laplace(self, u: Array) -> Array:
        return self.synthesis(self.eigenvalues * self.analysis(u))

    def bilaplace(self, u: Array) -> Array:
        return self.synthesis(self.eigenvalues**2 * self.analysis(u))
