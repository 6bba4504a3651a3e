"""Matrix representations of Δ for stiff solvers: sparse (finite volumes), blocks (torus).

- finite volumes: ``laplace_matrix() @ u.ravel()`` is ``laplace(u)`` and its square is
  ``bilaplace(u)`` to round-off; diag(V) L is symmetric (fluxes cancel pairwise) and the
  rows sum to zero (constants are in the kernel);
- Fourier on the torus and the plane: the θ1-mode blocks reproduce ``laplace(u)`` to
  round-off. What the discretisation satisfies exactly, and is tested: D2 is
  antisymmetric, so diag(√a) L_k is Hermitian and negative semi-definite, and the
  k = 0 block annihilates constants. L_k itself is not symmetric where √a varies;
- families without a representation raise a ValueError naming the one to use.

Errors are relative max-norm errors, ``max|approx − exact| / max|exact|``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse

import geometries

ROUND_OFF = 1e-12

FD_GRIDS = {
    "sphere": (lambda: geometries.Sphere(5.0), (64, 32)),
    "torus": (lambda: geometries.Torus(3.0, 1.0), (64, 32)),
    "plane": (lambda: geometries.Plane(20.0, 30.0), (32, 48)),
    "spheroid": (
        lambda: geometries.SurfaceOfRevolution("sin(theta2)", "2*cos(theta2)"),
        (32, 16),
    ),
    "sphere-tiny": (lambda: geometries.Sphere(1.0), (2, 2)),
    "torus-tiny": (lambda: geometries.Torus(3.0, 1.0), (2, 3)),
}

BLOCK_GRIDS = {
    "torus-80-16": (lambda: geometries.Torus(80.0, 16.0), (64, 32)),
    "torus-3-1": (lambda: geometries.Torus(3.0, 1.0), (64, 32)),
    "torus-odd": (lambda: geometries.Torus(3.0, 1.0), (63, 31)),
    "plane": (lambda: geometries.Plane(20.0, 30.0), (32, 48)),
    "plane-odd": (lambda: geometries.Plane(20.0, 30.0), (33, 47)),
}


class WavyPlane(geometries.Plane):
    """A periodic plane with the conformal metric (1 + sin(2πx/Lx)/2)² δ: depends on θ1."""

    def metric(self, theta1, theta2):
        factor = (1 + 0.5 * np.sin(2 * np.pi * np.asarray(theta1) / self.Lx)) ** 2
        factor = np.broadcast_to(factor, np.broadcast(theta1, theta2).shape)
        zero = np.zeros_like(factor)
        return np.array([[factor, zero], [zero, factor]])


def relative_error(approx: np.ndarray, exact: np.ndarray) -> float:
    return float(np.max(np.abs(approx - exact)) / np.max(np.abs(exact)))


def smooth(operators) -> np.ndarray:
    """A smooth, non-separable periodic field on the grid of ``operators``."""
    (lo1, hi1), (lo2, hi2) = operators.geometry.axes_bounds
    x1 = 2 * np.pi * (operators.coordinates[0] - lo1) / (hi1 - lo1)
    x2 = 2 * np.pi * (operators.coordinates[1] - lo2) / (hi2 - lo2)
    return np.exp(np.sin(x1 + 0.3) * np.cos(2 * x2)) + np.cos(3 * x1 - x2)


# --- finite volumes: the sparse matrix -------------------------------------------------------
@pytest.fixture(params=sorted(FD_GRIDS), scope="module")
def fd_operators(request):
    make_geometry, shape = FD_GRIDS[request.param]
    return make_geometry().make_grid(shape, method="fd").operators


def test_fd_matrix_is_the_laplacian(fd_operators):
    ops = fd_operators
    matrix = ops.laplace_matrix()
    n = ops.shape[0] * ops.shape[1]
    assert isinstance(matrix, scipy.sparse.csr_matrix)
    assert matrix.shape == (n, n)
    assert ops.laplace_matrix() is matrix  # cached
    rng = np.random.default_rng(1)
    for _ in range(3):
        u = rng.standard_normal(ops.shape)
        assert relative_error(matrix @ u.ravel(), ops.laplace(u).ravel()) < ROUND_OFF
        assert relative_error(matrix @ (matrix @ u.ravel()), ops.bilaplace(u).ravel()) < ROUND_OFF
        assert relative_error((matrix @ matrix) @ u.ravel(), ops.bilaplace(u).ravel()) < ROUND_OFF


def test_fd_matrix_structure(fd_operators):
    ops = fd_operators
    matrix = ops.laplace_matrix()
    # 5-point stencil; on pole grids 9 points in a ring and 7 along θ2 (12 next to a pole)
    assert np.max(np.diff(matrix.indptr)) <= (12 if ops.point_values else 5)
    volume_weighted = scipy.sparse.diags(ops.cell_volumes().ravel()) @ matrix
    asymmetry = abs(volume_weighted - volume_weighted.T).max()
    assert asymmetry <= ROUND_OFF * abs(volume_weighted).max()
    row_sums = np.asarray(matrix.sum(axis=1)).ravel()
    assert np.max(np.abs(row_sums)) <= ROUND_OFF * abs(matrix).max()
    assert np.all(matrix.diagonal() < 0)


def test_fd_matrix_on_poles_has_no_flux_across_the_axis():
    ops = geometries.Sphere(5.0).make_grid((16, 8), method="fd").operators
    matrix = ops.laplace_matrix().tocoo()
    n2 = ops.shape[1]
    ring_row, ring_col = matrix.row % n2, matrix.col % n2
    # couplings along θ2 only between neighbouring rings, never first ring ↔ last ring
    assert not np.any((ring_row == 0) & (ring_col == n2 - 1))
    assert not np.any((ring_row == n2 - 1) & (ring_col == 0))


# --- Fourier: θ1-mode blocks -----------------------------------------------------------------
@pytest.fixture(params=sorted(BLOCK_GRIDS), scope="module")
def spectral_operators(request):
    make_geometry, shape = BLOCK_GRIDS[request.param]
    return make_geometry().make_grid(shape, method="spectral").operators


def test_blocks_reproduce_laplace(spectral_operators):
    ops = spectral_operators
    basis = ops.laplace_blocks()
    n1, n2 = ops.shape
    assert basis.blocks.shape == (n1 // 2 + 1, n2, n2)
    assert np.iscomplexobj(basis.blocks)
    assert ops.laplace_blocks() is basis  # cached
    rng = np.random.default_rng(2)
    u = rng.standard_normal(ops.shape)
    np.testing.assert_allclose(basis.forward(u), np.fft.rfft(u, axis=0))
    assert relative_error(basis.backward(basis.forward(u)), u) < ROUND_OFF
    for field in (u, smooth(ops)):
        assert relative_error(basis.apply(field), ops.laplace(field)) < ROUND_OFF
    squared = np.einsum("kij,kjl->kil", basis.blocks, basis.blocks)
    assert relative_error(basis.apply(u, squared), ops.bilaplace(u)) < ROUND_OFF


EVEN_BLOCK_GRIDS = sorted(name for name, (_, shape) in BLOCK_GRIDS.items() if shape[0] % 2 == 0)


@pytest.mark.parametrize("name", EVEN_BLOCK_GRIDS)
def test_blocks_of_the_nyquist_modes(name):
    """Δ keeps the θ1 Nyquist wavenumber (first derivatives drop it, Δ does not: else
    (−1)^i would be a spurious null mode): Δ(−1)^i = −(π/h1)² a^{11} (−1)^i exactly
    (h1 the θ1 spacing), on the plane and the torus, and the blocks agree.

    Only grids with even n_theta1 have a θ1 Nyquist mode."""
    make_geometry, shape = BLOCK_GRIDS[name]
    ops = make_geometry().make_grid(shape, method="spectral").operators
    n1, n2 = ops.shape
    alternating = np.cos(np.pi * np.arange(n1))[:, None] * np.ones((1, n2))
    expected = ops.laplace(alternating)
    basis = ops.laplace_blocks()
    np.testing.assert_allclose(basis.apply(alternating), expected, atol=1e-12)
    exact = -((np.pi / ops.spacing[0]) ** 2) * ops.tensor("metric")[0, 0] * alternating
    assert relative_error(expected, exact) < ROUND_OFF


def test_blocks_are_hermitian_with_the_area_element(spectral_operators):
    """diag(√a) L_k is Hermitian and negative semi-definite; L_0 annihilates constants."""
    ops = spectral_operators
    blocks = ops.laplace_blocks().blocks
    weighted = ops.sqrt_det[0][None, :, None] * blocks
    scale = np.max(np.abs(weighted))
    assert np.max(np.abs(weighted - np.conj(np.swapaxes(weighted, 1, 2)))) < ROUND_OFF * scale
    eigenvalues = np.linalg.eigvalsh(weighted)
    assert np.max(eigenvalues) < ROUND_OFF * scale
    assert np.max(np.abs(blocks[0] @ np.ones(ops.shape[1]))) < ROUND_OFF * np.max(np.abs(blocks))
    if not ops.constant_metric:  # √a varies along θ2: L_k itself is not symmetric
        assert np.max(np.abs(blocks - np.swapaxes(blocks, 1, 2))) > 1e-6 * np.max(np.abs(blocks))


def test_plane_blocks_match_the_diagonal_basis():
    ops = geometries.Plane(20.0, 30.0).make_grid((32, 48)).operators
    diagonal = ops.diagonal_basis()
    u = np.random.default_rng(3).standard_normal(ops.shape)
    expected = diagonal.apply(diagonal.laplacian_eigenvalues, u)
    assert relative_error(ops.laplace_blocks().apply(u), expected) < ROUND_OFF


# --- families without a representation -------------------------------------------------------
def test_blocks_need_a_metric_independent_of_theta1():
    ops = WavyPlane(20.0, 30.0).make_grid((16, 12)).operators
    with pytest.raises(ValueError, match=r"WavyPlane\(Lx=20.0, Ly=30.0\).*theta1.*fd"):
        ops.laplace_blocks()


@pytest.mark.parametrize(
    ("make_geometry", "method", "name", "hint"),
    [
        (lambda: WavyPlane(20.0, 30.0), "fd", "laplace_blocks", "laplace_matrix"),
        (lambda: geometries.Torus(3.0, 1.0), "spectral", "laplace_matrix", "laplace_blocks"),
        (lambda: geometries.Plane(20.0, 30.0), "spectral", "laplace_matrix", "diagonal_basis"),
        (lambda: geometries.Sphere(5.0), "spectral", "laplace_matrix", "diagonal_basis"),
        (lambda: geometries.Sphere(5.0), "spectral", "laplace_blocks", "diagonal_basis"),
        (lambda: WavyPlane(20.0, 30.0), "spectral", "laplace_matrix", "method='fd'"),
    ],
)
def test_missing_representations_raise(make_geometry, method, name, hint):
    geometry = make_geometry()
    ops = geometry.make_grid((16, 8), method=method).operators
    with pytest.raises(ValueError, match="has no") as info:
        getattr(ops, name)()
    assert repr(geometry) in str(info.value)
    assert hint in str(info.value)
