"""The spectral torus's eigenbasis of Δ (θ1 Fourier × θ2 eigenvectors) against exact results.

On a torus Δ has exactly one zero eigenvalue (the constants). The pseudo-spectral Δ once
formed ∂_α(w ∂_α u) from first derivatives that drop the Nyquist wavenumber, so (−1)^i,
(−1)^j and (−1)^{i+j} were null modes too, the θ1-Nyquist block a copy of the k1 = 0 one,
and every θ1 mode had a near-null (−1)^j mode (64 × 24, R1 = 10, R2 = 4: four zeros and
−0.010905 beside the exact −0.010290; :mod:`geometries.operators.fourier`). The exact
spectrum: for u = e^{imθ1} f(θ2), ρ = R1 + R2 cos θ2,

    (1/(ρ R2²)) (ρ f')' − m² f/ρ² = μ f,

solved here by Fourier–Galerkin in θ2 (exact Fourier coefficients of ρ and 1/ρ; spectrally
convergent, independent of the operator families).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import geometries

R1, R2 = 10.0, 4.0
SHAPE = (64, 24)
LOWEST = 20


def exact_spectrum(R1: float, R2: float, m_max: int, count: int, order: int = 48) -> np.ndarray:
    """The ``count`` eigenvalues of Δ nearest 0 (descending, ±m counted twice)."""
    theta = 2 * np.pi * np.arange(2048) / 2048
    rho = R1 + R2 * np.cos(theta)
    rho_hat, inverse_hat = np.fft.fft(rho) / theta.size, np.fft.fft(1 / rho) / theta.size
    p = np.arange(-order, order + 1)
    difference = (p[:, None] - p[None, :]) % theta.size
    values = []
    for m in range(m_max + 1):
        stiffness = -(p[:, None] * p[None, :]) * rho_hat[difference] / R2**2
        stiffness -= m**2 * inverse_hat[difference]
        mu = scipy.linalg.eigh(stiffness, rho_hat[difference], eigvals_only=True)
        values += list(mu) * (1 if m == 0 else 2)
    return np.sort(values)[::-1][:count]


def listed(basis, n1: int) -> np.ndarray:
    """The basis's eigenvalues with the multiplicity of the real modes they stand for:
    rfft mode k ∉ {0, n1/2} carries cos and sin (two real modes)."""
    mu = np.asarray(basis.laplacian_eigenvalues)
    twice = np.ones(mu.shape[0], dtype=bool)
    twice[0] = False
    if n1 % 2 == 0:
        twice[-1] = False
    return np.sort(np.concatenate([mu.ravel(), mu[twice].ravel()]))[::-1]


def eigenbasis(shape, method):
    ops = geometries.Torus(R1, R2).make_grid(shape, method=method).operators
    return ops, ops.laplacian_eigenbasis()


@pytest.mark.parametrize("shape", [SHAPE, (63, 25), (32, 16)])
def test_one_zero_eigenvalue_the_constants(shape):
    """Exactly one |μ| below the first nonzero exact eigenvalue's half; its vector is constant."""
    _, basis = eigenbasis(shape, "spectral")
    assert basis is not None and basis.kind == "fourier_theta1_eigenvectors"
    mu = np.asarray(basis.laplacian_eigenvalues)
    assert mu.size * 2 - mu.shape[1] * (1 + (shape[0] % 2 == 0)) == np.prod(shape)
    assert np.all(mu <= 1e-12)
    first = abs(exact_spectrum(R1, R2, 2, 2)[1])  # μ_1 = −0.010290 (m = 1)
    small = np.argwhere(np.abs(mu) < 0.5 * first)
    assert small.tolist() == [list(np.unravel_index(np.argmax(mu), mu.shape))]
    k, j = small[0]
    assert k == 0 and abs(mu[k, j]) < 1e-12
    coefficients = np.zeros(mu.shape, dtype=complex)
    coefficients[k, j] = 1.0
    vector = basis.backward(coefficients)
    assert np.ptp(vector) < 1e-12 * np.max(np.abs(vector))


def test_lowest_eigenvalues_are_the_exact_separable_ones():
    """The lowest 20 (with multiplicity) equal the Fourier–Galerkin spectrum to 1e-9."""
    _, basis = eigenbasis(SHAPE, "spectral")
    exact = exact_spectrum(R1, R2, 8, LOWEST)
    np.testing.assert_allclose(listed(basis, SHAPE[0])[:LOWEST], exact, rtol=1e-9, atol=1e-12)


def test_finite_volumes_converge_to_the_spectral_values():
    """fd eigenvalues approach the spectral ones at second order (error ratio ≈ 4 per
    refinement), so both families discretise the same operator."""
    _, spectral = eigenbasis(SHAPE, "spectral")
    reference = listed(spectral, SHAPE[0])[1:LOWEST]
    errors = []
    for factor in (2, 4):
        shape = (SHAPE[0] * factor, SHAPE[1] * factor)
        _, fd = eigenbasis(shape, "fd")
        errors.append(np.max(np.abs(listed(fd, shape[0])[1:LOWEST] / reference - 1)))
    assert errors[1] < 1e-3
    assert 3.0 < errors[0] / errors[1] < 5.0


def test_laplace_of_every_eigenvector_is_its_eigenvalue():
    """ops.laplace (the model's Δ) of each basis vector is μ times it, the Nyquist slots too;
    so solvers (the basis) and explicit rates (ops.laplace) share one operator."""
    ops, basis = eigenbasis(SHAPE, "spectral")
    mu = np.asarray(basis.laplacian_eigenvalues)
    for k in range(mu.shape[0]):
        for j in range(mu.shape[1]):
            for phase in (1.0, 1j) if 0 < k < mu.shape[0] - 1 else (1.0,):
                coefficients = np.zeros(mu.shape, dtype=complex)
                coefficients[k, j] = phase
                vector = basis.backward(coefficients)
                residual = ops.laplace(vector) - mu[k, j] * vector
                scale = max(abs(mu[k, j]), 1.0) * np.max(np.abs(vector))
                assert np.max(np.abs(residual)) < 1e-11 * scale, (k, j)


def test_checkerboards_are_grid_scale_modes():
    """(−1)^i: Δ = −(n1/2)² a^{11} exactly; (−1)^j: its Rayleigh quotient is
    −(n2/2)² Σ w22(θ2 + h2/2) / Σ √a, with w22 = √a a^{22} = ρ/R2 (module docstring)."""
    ops, _ = eigenbasis(SHAPE, "spectral")
    n1, n2 = SHAPE
    theta2 = ops.axes_coords[1]
    rho = R1 + R2 * np.cos(theta2)
    along_theta1 = np.cos(np.pi * np.arange(n1))[:, None] * np.ones((1, n2))
    expected = -((n1 / 2) ** 2) / rho**2 * along_theta1
    np.testing.assert_allclose(ops.laplace(along_theta1), expected, rtol=1e-12, atol=1e-12)
    along_theta2 = np.ones((n1, 1)) * np.cos(np.pi * np.arange(n2))[None, :]
    root = rho * R2
    quotient = np.sum(root * along_theta2 * ops.laplace(along_theta2)) / np.sum(root * n1)
    midpoint_rho = R1 + R2 * np.cos(theta2 + np.pi / n2)
    exact = -((n2 / 2) ** 2) * np.sum(midpoint_rho / R2) / np.sum(root)
    assert quotient == pytest.approx(exact, rel=1e-12)
    assert quotient < -0.5 * (n2 / 2) ** 2 / R2**2
