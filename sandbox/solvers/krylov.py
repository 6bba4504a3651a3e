"""p(Δ)⁻¹ by preconditioned conjugate gradients, for finite volumes that no basis
diagonalises (non-orthogonal metrics: the ellipsoid, the bumpy sphere; issue 23 item 2).

Every implicit operator of the stiff solvers is a polynomial p(Δ) = p0 + p1Δ + p2Δ²
(:mod:`.linear`). With V the cell volumes, diag(V) Δ = K is symmetric (the finite volumes'
flux balance, cross fluxes included), so

    A = diag(V) p(Δ) = p0 V + p1 K + p2 K V⁻¹ K

is symmetric, and positive definite where p > 0 on the spectrum of Δ (real, ≤ 0): for
SBDF2's 3 − 2hL that is 2hσ_max < 3. Conjugate gradients solve A x = V c.

The preconditioner is the axisymmetric average: K̄ = K averaged over the θ1 translations
of the grid (its entries per offset along θ1 and pair of rings, averaged over the
columns) and V̄ the mean volume of each ring, so that M = p0 V̄ + p1 K̄ + p2 K̄ V̄⁻¹ K̄
is block diagonal in θ1 Fourier modes (one n2 × n2 block per mode: Hermitian, positive
definite and banded, with twice the rings K couples, so a banded Cholesky factor per mode,
made once per polynomial): the exact operator of the surface of revolution nearest to the
grid's. On a
surface of revolution M = A and CG converges in one iteration; on the 1 : 1.25 : 1.5
ellipsoid it takes a handful (tests/test_general_metric.py, benchmarks/general_metric_step.py).

:class:`.linear.SparseLaplacian` (the finite-volume basis of grids without an eigenbasis)
solves with this first; where p is not positive on [−ρ, 0] (ρ the spectral radius bound),
or CG does not reach its tolerance in :data:`MAX_ITERATIONS`, its sparse LU solves instead.
This module imports nothing of :mod:`.linear` (imports run one way). The tolerance
``rtol`` is CG's relative residual |V c − A x| / |V c|; the default 1e-10 is far below any
step's time error (the estimates of :mod:`.accuracy` work at 1e-3 … 1e-6). It is fixed,
not yet tied to the step's error estimate.
"""

from __future__ import annotations

import numpy as np
import scipy.fft
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

Array = np.ndarray
Polynomial = tuple[float, float, float]

MAX_ITERATIONS = 200
"""CG iterations before a solve falls back to the sparse LU."""


def positive_on(polynomial: Polynomial, radius: float) -> bool:
    """Whether p(λ) = p0 + p1 λ + p2 λ² > 0 for every λ in [−radius, 0]."""
    p0, p1, p2 = polynomial
    points = [0.0, -radius]
    if p2 != 0 and -radius < -p1 / (2 * p2) < 0:
        points.append(-p1 / (2 * p2))
    return all(p0 + p1 * x + p2 * x * x > 0 for x in points)


class AxisymmetricAverage:
    """K̄ and V̄ of the module docstring: per θ1 offset k the (n2 × n2) block of K averaged
    over the columns, and the ring volumes V̄; :meth:`inverse` builds M⁻¹ for p."""

    def __init__(self, symmetric: scipy.sparse.csr_matrix, volumes: Array, shape: tuple[int, int]):
        n1, n2 = shape
        entries = symmetric.tocoo()
        column, ring = np.divmod(entries.row, n2)
        other_column, other_ring = np.divmod(entries.col, n2)
        offset = (other_column - column) % n1
        stencils = np.zeros((n1, n2, n2))
        np.add.at(stencils, (offset, ring, other_ring), entries.data / n1)
        phases = np.exp(2j * np.pi * np.outer(np.arange(n1 // 2 + 1), np.arange(n1)) / n1)
        used = np.unique(offset)  # a few offsets along θ1 (the stencil's, and across a pole)
        self.blocks = np.einsum("mk,kab->mab", phases[:, used], stencils[used])  # K̄ per mode
        self.bandwidth = int(np.max(np.abs(ring - other_ring)))  # rings K couples
        self.ring_volumes = np.asarray(volumes, dtype=float).reshape(shape).mean(axis=0)
        self.shape = shape

    def inverse(self, polynomial: Polynomial):
        """r ↦ M⁻¹ r on flat vectors, M = p0 V̄ + p1 K̄ + p2 K̄ V̄⁻¹ K̄."""
        p0, p1, p2 = polynomial
        n1 = self.shape[0]
        k = self.blocks
        volumes = self.ring_volumes
        m = p0 * np.diag(volumes)[None] + p1 * k + p2 * (k / volumes[None, None, :]) @ k
        width = min(2 * self.bandwidth, m.shape[1] - 1)
        bands = np.zeros((m.shape[0], width + 1, m.shape[1]), dtype=complex)
        for offset in range(width + 1):  # the lower bands, as cholesky_banded takes them
            bands[:, offset, : m.shape[1] - offset] = np.diagonal(m, -offset, axis1=1, axis2=2)
        factors = [scipy.linalg.cholesky_banded(band, lower=True) for band in bands]

        def apply(r: Array) -> Array:
            modes = scipy.fft.rfft(np.reshape(r, self.shape), axis=0)
            solved = np.array(
                [
                    scipy.linalg.cho_solve_banded((f, True), v)
                    for f, v in zip(factors, modes, strict=True)
                ]
            )
            return scipy.fft.irfft(solved, n1, axis=0).ravel()

        return apply


class KrylovSolve:
    """p(Δ)⁻¹ c by CG preconditioned with the axisymmetric average (module docstring).

    Args:
        matrix: Δ as a sparse matrix on ``u.ravel()``.
        shape: the grid's (n1, n2).
        volumes: the cell volumes V, for which diag(V) Δ is symmetric.
        spectral_radius: a bound on the largest |eigenvalue| of Δ.
        rtol: CG's relative residual.
    """

    def __init__(
        self,
        matrix,
        shape: tuple[int, int],
        volumes: Array,
        spectral_radius: float,
        rtol: float = 1e-10,
    ):
        self.matrix = matrix.tocsr()
        self.volumes = np.asarray(volumes, dtype=float).ravel()
        self.spectral_radius = float(spectral_radius)
        self.rtol = float(rtol)
        symmetric = (scipy.sparse.diags(self.volumes) @ self.matrix).tocsr()
        self._average = AxisymmetricAverage(symmetric, self.volumes, shape)
        self._preconditioners: dict[Polynomial, object] = {}
        self.iterations: list[int] = []
        """CG iterations of every solve so far (0 where it did not solve)."""

    def solve(self, polynomial: Polynomial, coefficients: Array) -> Array | None:
        """p(Δ)⁻¹ c, or None where CG does not apply (p not positive) or does not converge."""
        polynomial = tuple(float(p) for p in polynomial)
        if not positive_on(polynomial, self.spectral_radius):
            self.iterations.append(0)
            return None
        if polynomial not in self._preconditioners:
            if len(self._preconditioners) >= 8:  # adaptive dt: keep the recent ones
                self._preconditioners.pop(next(iter(self._preconditioners)))
            self._preconditioners[polynomial] = self._average.inverse(polynomial)
        preconditioner = self._preconditioners[polynomial]
        p0, p1, p2 = polynomial
        size = self.volumes.size
        volumes, matrix = self.volumes, self.matrix

        def operator(x: Array) -> Array:
            laplace_x = matrix @ x
            return volumes * (p0 * x + p1 * laplace_x + p2 * (matrix @ laplace_x))

        count = [0]

        def counted(r: Array) -> Array:
            count[0] += 1
            return preconditioner(r)

        rhs = volumes * np.asarray(coefficients, dtype=float)
        guess = preconditioner(rhs)
        solution, info = scipy.sparse.linalg.cg(
            scipy.sparse.linalg.LinearOperator((size, size), operator, dtype=float),
            rhs,
            x0=guess,
            rtol=self.rtol,
            atol=0.0,
            maxiter=MAX_ITERATIONS,
            M=scipy.sparse.linalg.LinearOperator((size, size), counted, dtype=float),
        )
        self.iterations.append(count[0] if info == 0 else 0)
        return solution if info == 0 else None
