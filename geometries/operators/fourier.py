"""Pseudo-spectral operators for doubly periodic surfaces: the plane and the torus.

Derivatives are exact for trigonometric polynomials: ∂_α u = F⁻¹[i k_α F u] with the
2-D real FFT; the Nyquist mode is dropped from first derivatives (its derivative is not
representable). Metric factors are applied pointwise, Δu = (1/√a) ∂_α(√a a^{αα} ∂_α u),
so the torus (metric depending on θ2) is handled in the same basis. Where the metric is
constant (the plane) Δ and Δ² are diagonal, −|k|² and |k|⁴, with no transform between.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .base import Array, DiagonalBasis, OperatorFamily


class FourierOperators(OperatorFamily):
    """2-D FFT on a grid periodic along both axes."""

    method: ClassVar[str] = "spectral"

    def __init__(self, geometry, axes_coords):
        super().__init__(geometry, axes_coords)
        if not all(geometry.periodic):
            msg = f"{geometry!r}: Fourier operators need a surface periodic in both axes"
            raise ValueError(msg)
        n1, n2 = self.shape
        (lo1, hi1), (lo2, hi2) = geometry.axes_bounds
        k1 = 2 * np.pi * np.fft.fftfreq(n1, (hi1 - lo1) / n1)
        k2 = 2 * np.pi * np.fft.rfftfreq(n2, (hi2 - lo2) / n2)
        self._k_squared = k1[:, None] ** 2 + k2[None, :] ** 2
        if n1 % 2 == 0:
            k1[n1 // 2] = 0.0
        if n2 % 2 == 0:
            k2[-1] = 0.0
        self._ik = (1j * k1[:, None], 1j * k2[None, :])
        # the plane: one constant scale factor, so Δ and Δ² are diagonal in k
        h = self.scale_factors
        self.constant_metric = bool(np.ptp(h) <= 1e-14 * np.max(h))

    def _transform(self, u: Array) -> Array:
        return np.fft.rfft2(u)

    def _inverse(self, coefficients: Array) -> Array:
        return np.fft.irfft2(coefficients, s=self.shape)

    def covariant_gradient(self, u: Array) -> Array:
        coefficients = self._transform(u)
        return np.array([self._inverse(ik * coefficients) for ik in self._ik])

    def divergence_contravariant(self, vector: Array) -> Array:
        flux = self.sqrt_det * vector
        total = self._ik[0] * self._transform(flux[0]) + self._ik[1] * self._transform(flux[1])
        return self._inverse(total) / self.sqrt_det

    def diagonal_basis(self) -> DiagonalBasis | None:
        """The 2-D real FFT where the metric is constant: Δ e^{ik·x} = −|k|²/h² e^{ik·x}."""
        if not self.constant_metric:
            return None
        scale = self.scale_factors[0].flat[0] ** 2
        return DiagonalBasis("fourier", self._transform, self._inverse, -self._k_squared / scale)

    def laplace(self, u: Array) -> Array:
        if self.constant_metric:
            scale = self.scale_factors[0].flat[0] ** 2
            return self._inverse(-self._k_squared * self._transform(u)) / scale
        return super().laplace(u)

    def bilaplace(self, u: Array) -> Array:
        if self.constant_metric:
            scale = self.scale_factors[0].flat[0] ** 4
            return self._inverse(self._k_squared**2 * self._transform(u)) / scale
        return super().bilaplace(u)
