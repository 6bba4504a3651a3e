"""Pseudo-spectral operators for doubly periodic surfaces: the plane and the torus.

Derivatives are exact for trigonometric polynomials: ∂_α u = F⁻¹[i k_α F u] with the
2-D real FFT (scipy's, on :func:`~.threads.count` workers, which split it by lines: the
result does not depend on their number); the Nyquist mode is dropped from first
derivatives (its derivative is not representable). Metric factors are applied pointwise,
Δu = (1/√a) ∂_α(√a a^{αα} ∂_α u), so the torus (metric depending on θ2) is handled in the
same basis. Where the metric is
constant (the plane) Δ and Δ² are diagonal, −|k|² and |k|⁴, with no transform between.

Where the metric depends on θ2 only (the torus), Δ is not formed from those first
derivatives: they annihilate the Nyquist modes (−1)^i and (−1)^j, so ∂_α(w ∂_α u) would
too, and Δ would have spurious null and near-null modes at the grid scale (on a 64 × 24
torus R1 = 10, R2 = 4: four zero eigenvalues, the whole θ1-Nyquist block a copy of the
k1 = 0 one, and per θ1 mode a (−1)^j mode with μ ≈ −k1²⟨1/ρ²⟩). Instead (Eq. 10)

    Δu = (1/√a) [w11 ∂_1²u + ∂_2(w22 ∂_2 u)],   w_αα = √a a^{αα},

with ∂_1² = −k1² (Nyquist kept: w11 does not depend on θ1) and ∂_2(w22 ∂_2 u) =
−G_2ᵀ diag(w22 at θ2 + h2/2) G_2 u, G_2 the spectral derivative from the cell centres to
the midpoints between them (multiplier i k2 e^{i k2 h2/2}, real at the Nyquist wavenumber:
the derivative of cos(n2 θ2/2) does not vanish there). Both are exact for trigonometric
polynomials of degree < n2/2 − 1, −G_2ᵀ W G_2 is symmetric negative semi-definite with the
constants as its only null space, and for constant w22 it is −k2² on every mode, Nyquist
included (as on the plane): Δ has exactly one zero eigenvalue (the constants).
"""

from __future__ import annotations

from functools import cached_property
from typing import ClassVar

import numpy as np
import scipy.fft

from . import threads
from .base import Array, BlockDiagonalBasis, DiagonalBasis, OperatorFamily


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
        self._negative_k1 = (-np.arange(n1)) % n1
        self._self_conjugate_columns = (0, n2 // 2) if n2 % 2 == 0 else (0,)
        if n1 % 2 == 0:
            k1[n1 // 2] = 0.0
        if n2 % 2 == 0:
            k2[-1] = 0.0
        self._ik = (1j * k1[:, None], 1j * k2[None, :])
        self._ik_both = np.array(np.broadcast_arrays(*self._ik))  # both at once: one FFT call
        # the plane: one constant scale factor, so Δ and Δ² are diagonal in k
        h = self.scale_factors
        self.constant_metric = bool(np.ptp(h) <= 1e-14 * np.max(h))
        self._k1_squared = (2 * np.pi * np.fft.rfftfreq(n1, (hi1 - lo1) / n1)) ** 2
        """k1² along θ1 (rfft order), the Nyquist wavenumber kept: the symbol of −∂_1²."""

    def _transform(self, u: Array) -> Array:
        """rfft2 (over the last two axes) with the k2 = 0 (and Nyquist) columns exactly
        Hermitian along k1.

        The FFT leaves those columns Hermitian only to rounding, and the imbalance is
        invisible to irfft2: a solver that keeps the coefficients between steps would let
        it grow unseen with the unstable modes of L until it surfaces (a planar run of
        Eq. 43 blew up after 2·10⁵ ETD1 steps). Exact symmetry survives every diagonal
        operation, so it is restored here, once per transform (O(n1))."""
        coefficients = scipy.fft.rfft2(u, workers=threads.count())
        for column in self._self_conjugate_columns:
            values = coefficients[..., column]
            coefficients[..., column] = 0.5 * (values + np.conj(values[..., self._negative_k1]))
        return coefficients

    def _inverse(self, coefficients: Array) -> Array:
        """irfft2 over the last two axes."""
        return scipy.fft.irfft2(coefficients, s=self.shape, workers=threads.count())

    def covariant_gradient(self, u: Array) -> Array:
        return self._gradient_of_coefficients(self._transform(u))

    def _gradient_of_coefficients(self, coefficients: Array) -> Array:
        return self._inverse(self._ik_both * coefficients)

    def divergence_contravariant(self, vector: Array) -> Array:
        spectra = self._transform(self.sqrt_det * vector)
        total = self._ik[0] * spectra[0] + self._ik[1] * spectra[1]
        return self._inverse(total) / self.sqrt_det

    def diagonal_basis(self) -> DiagonalBasis | None:
        """The 2-D real FFT where the metric is constant: Δ e^{ik·x} = −|k|²/h² e^{ik·x}."""
        if not self.constant_metric:
            return None
        scale = self.scale_factors[0].flat[0] ** 2
        return DiagonalBasis(
            "fourier",
            self._transform,
            self._inverse,
            -self._k_squared / scale,
            self._gradient_of_coefficients,
        )

    def laplace(self, u: Array) -> Array:
        if self.constant_metric:
            scale = self.scale_factors[0].flat[0] ** 2
            return self._inverse(-self._k_squared * self._transform(u)) / scale
        separable = self._separable_laplace
        if separable is None:
            return super().laplace(u)
        w11, root, midpoint_weight, shift = separable
        n1, n2 = self.shape
        workers = threads.count()
        theta1_part = scipy.fft.irfft(
            -self._k1_squared[:, None] * scipy.fft.rfft(u, axis=-2, workers=workers),
            n1,
            axis=-2,
            workers=workers,
        )
        flux = midpoint_weight * scipy.fft.irfft(
            shift * scipy.fft.rfft(u, axis=-1, workers=workers), n2, axis=-1, workers=workers
        )
        theta2_part = scipy.fft.irfft(
            np.conj(shift) * scipy.fft.rfft(flux, axis=-1, workers=workers),
            n2,
            axis=-1,
            workers=workers,
        )
        return (w11 * theta1_part - theta2_part) / root

    @cached_property
    def _separable_laplace(self) -> tuple[Array, Array, Array, Array] | None:
        """(w11, √a, w22 at the θ2 midpoints, G_2's multiplier) along θ2 where the metric
        is not constant and depends on θ2 only (the module docstring), else None."""
        if self.constant_metric or self._metric_depends_on_theta1():
            return None
        n2 = self.shape[1]
        upper = self.tensor("metric")
        root = np.asarray(self.sqrt_det[0], dtype=float)
        w11 = root * upper[0, 0, 0]
        (lo2, hi2) = self.geometry.axes_bounds[1]
        h2 = (hi2 - lo2) / n2
        theta1 = np.full(n2, self.axes_coords[0][0])
        midpoints = np.asarray(self.axes_coords[1], dtype=float) + 0.5 * h2
        midpoint_upper = self.geometry.inverse_metric(theta1, midpoints)
        midpoint_weight = self.geometry.sqrt_det_metric(theta1, midpoints) * midpoint_upper[1, 1]
        k2 = 2 * np.pi * np.fft.rfftfreq(n2, h2)
        shift = 1j * k2 * np.exp(0.5j * k2 * h2)
        if n2 % 2 == 0:
            shift[-1] = shift[-1].real  # i (n2/2) e^{iπ/2} = −n2/2: a real Nyquist derivative
        return (
            np.asarray(w11, dtype=float),
            root,
            np.broadcast_to(np.asarray(midpoint_weight, dtype=float), (n2,)),
            shift,
        )

    def bilaplace(self, u: Array) -> Array:
        if self.constant_metric:
            scale = self.scale_factors[0].flat[0] ** 4
            return self._inverse(self._k_squared**2 * self._transform(u)) / scale
        return super().bilaplace(u)

    def laplace_blocks(self) -> BlockDiagonalBasis:
        """Δ block diagonal in θ1 Fourier modes, for metrics that do not depend on θ1.

        After ``rfft`` along θ1, Δ acts on θ1 mode k (k = 0 … n1//2) as the (n2 × n2)
        matrix on the θ2 grid values, derived from :meth:`laplace` as discretised here
        (the module docstring),

            L_k = diag(1/√a) [−k1² W11 − G2ᵀ W22' G2],

        with W11 = diag(√a a^{11}) along θ2 (the family's parametrisation is orthogonal),
        W22' = diag(√a a^{22}) at the θ2 midpoints, k1 the θ1 wavenumber (Nyquist kept)
        and G2 the spectral derivative from the θ2 centres to the midpoints. The blocks are
        real (stored complex, imaginary part exactly zero) and diag(√a) L_k is symmetric
        negative semi-definite, singular only for k = 0 (the constants).
        Where the metric is constant (the plane) the blocks are those of the diagonal
        Δ = −|k|²/h² that :meth:`laplace` applies, Nyquist wavenumbers kept:
        L_k = −(k1² + K2)/h² with K2 = −∂²_θ2 spectrally. Built on first use and cached
        (n1/2 · n2² complex numbers: 270 MB at 512 × 256).

        Raises:
            ValueError: where the metric depends on θ1.
        """
        cached = getattr(self, "_laplace_blocks", None)
        if cached is not None:
            return cached
        n1, n2 = self.shape
        modes = n1 // 2 + 1
        identity = np.eye(n2)
        if self.constant_metric:
            k1_squared = self._k_squared[:modes, 0]
            k2_squared = self._k_squared[0, :]
            second = np.fft.irfft(k2_squared[:, None] * np.fft.rfft(identity, axis=0), n2, axis=0)
            scale = self.scale_factors[0].flat[0] ** 2
            blocks = -(k1_squared[:, None, None] * identity + second) / scale
            blocks = blocks.astype(complex)
        else:
            if self._metric_depends_on_theta1():
                msg = (
                    f"{self.geometry!r}: laplace_blocks needs a metric independent of "
                    "theta1; use a grid with method='fd' and its laplace_matrix()"
                )
                raise ValueError(msg)
            w11, root, midpoint_weight, shift = self._separable_laplace
            g2 = np.fft.irfft(shift[:, None] * np.fft.rfft(identity, axis=0), n2, axis=0)
            theta2_part = -g2.T @ (midpoint_weight[:, None] * g2)
            k1_squared = self._k1_squared[:modes]
            blocks = (-k1_squared[:, None, None] * np.diag(w11) + theta2_part) / root[:, None]
            blocks = blocks.astype(complex)
        basis = BlockDiagonalBasis.along_theta1(n1, blocks)
        self._laplace_blocks = basis
        return basis

    def _metric_depends_on_theta1(self) -> bool:
        """Whether √a or a^{αβ} varies along θ1 (beyond 1e-12 relative)."""
        upper = self.tensor("metric")
        fields = [self.sqrt_det, *(upper[a, b] for a in range(2) for b in range(2))]
        return any(
            np.max(np.abs(field - field[:1])) > 1e-12 * np.max(np.abs(field)) for field in fields
        )

    def _representation_hint(self) -> str:
        if not self.constant_metric and self._metric_depends_on_theta1():
            return "use a grid with method='fd', whose laplace_matrix() works on every surface"
        return super()._representation_hint()
