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
definite and banded, with twice the rings K couples): the exact operator of the surface
of revolution nearest to the grid's. All blocks together are one banded sparse matrix,
factored once per polynomial (a sparse LU in the natural order: no fill beyond the
band), so M⁻¹ r costs an FFT along θ1, one sparse triangular solve pair and the inverse
FFT. On a surface of revolution M = A and CG converges in one iteration; on the
1 : 1.25 : 1.5 ellipsoid it takes a handful (benchmarks/general_metric_step.py). A
polynomial within :data:`NEARBY` (relative, per coefficient) of one already factored
reuses that factorisation (the energy safeguard of ``stabilized`` moves p0 by 5 % a step).

The tolerance (:func:`solve_tolerance`): CG stops at the relative residual
|V c − A x| ≤ rtol |V c|. The preconditioned operator is well conditioned (κ(M⁻¹A) of
order one: a handful of iterations), so the relative error of x is of the order of the
relative residual. A step of the stiff solvers is accepted with a local time error up to
the solver's ``rtol`` (RMS relative to the state); a solve error of
:data:`ERROR_FRACTION` × that is then a thousandth of what the step admits, below what
the time-error estimate resolves (its Richardson differences have a few digits), and even
added up over a thousand steps without decay no larger than one step's admitted error.
The floor :data:`TOLERANCE_FLOOR` keeps it above the round-off of A x (condition × ε).
With the solver's default rtol = 1e-4 CG stops at 1e-7 (it stopped at 1e-10 before).

Measured (benchmarks/general_metric_step.py, 256 × 128 ellipsoid 20 : 25 : 30 h, dt = 1,
load 3 on 2 cores): SBDF2 14.1 ms a step with 4.1 CG iterations a solve, 2.4× the sphere's
fd step (5.9 ms) in the same run; started from 0: 8.0 iterations, 17.5 ms; to 1e-10 with
the warm start: 7.1, 17.5 ms; the sparse LU: 31.3 ms. ``stabilized`` 19.3 ms, 6.0
iterations, 1.1× the sphere's 17.4 ms.

Warm start: a caller may give an initial guess (the schemes give their explicit
prediction of the new state: 2u_n − u_{n−1} for SBDF2, u_n for ``stabilized``); it is
used where its residual is below |V c| (else CG starts from 0). The guess is a function
of the step's own data, so a step's result does not depend on which solves came before
(frames and shadow steps still never change what is computed).

:class:`.linear.SparseLaplacian` (the finite-volume basis of grids without an eigenbasis)
solves with this first; where p is not positive on [−ρ, 0] (ρ the spectral radius bound),
or CG does not reach its tolerance in :data:`MAX_ITERATIONS`, its sparse LU solves instead.
The alternative ``amg`` (:meth:`KrylovSolve.use`): pyamg's smoothed aggregation on the
assembled A, one V-cycle per iteration (evolution strength, energy-minimising prolongation,
two symmetric Gauss–Seidel sweeps, the settings that converged best of those tried). A is
of fourth order (the Δ² of p2), for which aggregation's piecewise-constant coarse spaces
are poor: on the 256 × 128 ellipsoid at dt = 1, from 0 to 1e-7, it takes about 105
iterations and 7 s a solve against the average's 8 and 25 ms (plain smoothed aggregation:
no convergence in 200); warm-started in SBDF2, 16 iterations and 624 ms a step against 4.1
and 14.1 ms. The average stays the default (benchmarks/general_metric_step.py ``--amg``).

The alternative ``factorised``: A⁻¹ r = p(Δ)⁻¹ V⁻¹ r by a direct solve of p(Δ), made once
per polynomial and reused for the polynomials within :data:`NEARBY` (where CG then takes a
few iterations); the caller's ``direct`` (the LU of :class:`.linear.SparseLaplacian`, by
the linear factors of p on meshes), else a sparse LU of A itself. It is the default on
grids without θ1 rings (the vertices of a mesh, :mod:`geometries.mesh_grid`, shape (n,)),
where no axisymmetric average exists: there A = p0 M + p1 L + p2 L M⁻¹ L with L the
cotangent stiffness and M the lumped mass, and the factor is that of the mass-lumped
operator.

This module imports nothing of :mod:`.linear` (imports run one way). Counters
(:attr:`KrylovSolve.iterations`, :attr:`KrylovSolve.solves`) let the solvers report CG
iterations per step (``krylov_iterations`` in the solver's info).
"""

from __future__ import annotations

import numpy as np
import scipy.fft
import scipy.sparse
import scipy.sparse.linalg

Array = np.ndarray
Polynomial = tuple[float, float, float]

MAX_ITERATIONS = 200
"""CG iterations before a solve falls back to the sparse LU."""
ERROR_FRACTION = 1e-3
"""CG's relative residual as a fraction of the solver's rtol (module docstring)."""
TOLERANCE_FLOOR = 1e-12
"""The smallest relative residual CG is asked for (round-off of A x)."""
NEARBY = 0.1
"""Relative distance per coefficient within which a factored preconditioner is reused."""
PRECONDITIONERS = ("axisymmetric", "factorised", "amg")
"""``axisymmetric``: the average of the module docstring (the default on (n1, n2) grids);
``factorised``: a sparse LU of A (the default on meshes); ``amg``: pyamg's smoothed
aggregation on A (the ``amg`` extra), measured far slower (module docstring)."""


def default_preconditioner(shape: tuple[int, ...]) -> str:
    """``axisymmetric`` on grids of θ1 rings (n1, n2), ``factorised`` elsewhere (meshes)."""
    return "axisymmetric" if len(shape) == 2 else "factorised"


def solve_tolerance(step_rtol: float) -> float:
    """CG's relative residual for a solver whose steps admit the relative time error
    ``step_rtol``: ERROR_FRACTION × step_rtol, at least TOLERANCE_FLOOR."""
    return max(ERROR_FRACTION * float(step_rtol), TOLERANCE_FLOOR)


def positive_on(polynomial: Polynomial, radius: float) -> bool:
    """Whether p(λ) = p0 + p1 λ + p2 λ² > 0 for every λ in [−radius, 0]."""
    p0, p1, p2 = polynomial
    points = [0.0, -radius]
    if p2 != 0 and -radius < -p1 / (2 * p2) < 0:
        points.append(-p1 / (2 * p2))
    return all(p0 + p1 * x + p2 * x * x > 0 for x in points)


def _near(p: Polynomial, q: Polynomial) -> bool:
    return all(abs(a - b) <= NEARBY * abs(a) for a, b in zip(p, q, strict=True))


class AxisymmetricAverage:
    """K̄ and V̄ of the module docstring: per θ1 Fourier mode the banded (n2 × n2) block of
    K averaged over the columns, all modes as one block-diagonal sparse matrix, and the
    ring volumes V̄; :meth:`inverse` factors M for p."""

    def __init__(self, symmetric: scipy.sparse.csr_matrix, volumes: Array, shape: tuple[int, int]):
        n1, n2 = shape
        entries = symmetric.tocoo()
        column, ring = np.divmod(entries.row, n2)
        other_column, other_ring = np.divmod(entries.col, n2)
        offset = (other_column - column) % n1
        self.bandwidth = int(np.max(np.abs(ring - other_ring)))  # rings K couples
        used, which = np.unique(offset, return_inverse=True)  # the stencil's θ1 offsets
        width = 2 * self.bandwidth + 1
        stencils = np.zeros((used.size, n2, width))  # per offset: K's rings, as bands
        np.add.at(stencils, (which, ring, other_ring - ring + self.bandwidth), entries.data / n1)
        modes = n1 // 2 + 1
        phases = np.exp(2j * np.pi * np.outer(np.arange(modes), used) / n1)
        bands = np.einsum("mk,kab->mab", phases, stencils)  # K̄ per mode: (mode, ring, band)
        rows = np.arange(modes)[:, None, None] * n2 + np.arange(n2)[None, :, None]
        cols = rows + np.arange(-self.bandwidth, self.bandwidth + 1)[None, None, :]
        inside = (cols >= np.arange(modes)[:, None, None] * n2) & (
            cols < (np.arange(modes)[:, None, None] + 1) * n2
        )
        size = modes * n2
        self.blocks = scipy.sparse.csr_matrix(
            (bands[inside], (np.broadcast_to(rows, bands.shape)[inside], cols[inside])),
            shape=(size, size),
        )
        """K̄: the θ1-mode blocks as one block-diagonal (complex) sparse matrix."""
        ring_volumes = np.asarray(volumes, dtype=float).reshape(shape).mean(axis=0)
        self.volumes = np.tile(ring_volumes, modes)
        self.shape = shape

    def inverse(self, polynomial: Polynomial):
        """r ↦ M⁻¹ r on flat vectors, M = p0 V̄ + p1 K̄ + p2 K̄ V̄⁻¹ K̄."""
        p0, p1, p2 = polynomial
        k = self.blocks
        m = scipy.sparse.diags(p0 * self.volumes) + p1 * k
        if p2 != 0:
            m = m + p2 * (k @ scipy.sparse.diags(1 / self.volumes) @ k)
        factor = scipy.sparse.linalg.splu(
            m.tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        )
        n1 = self.shape[0]

        def apply(r: Array) -> Array:
            modes = scipy.fft.rfft(np.reshape(r, self.shape), axis=0)
            solved = factor.solve(modes.ravel()).reshape(modes.shape)
            return scipy.fft.irfft(solved, n1, axis=0).ravel()

        return apply


class KrylovSolve:
    """p(Δ)⁻¹ c by CG preconditioned with the axisymmetric average (module docstring).

    Args:
        matrix: Δ as a sparse matrix on ``u.ravel()``.
        shape: the grid's (n1, n2).
        volumes: the cell volumes V, for which diag(V) Δ is symmetric.
        spectral_radius: a bound on the largest |eigenvalue| of Δ.
        rtol: CG's relative residual (the solvers set :func:`solve_tolerance` of theirs).
        preconditioner: one of :data:`PRECONDITIONERS` (None: :func:`default_preconditioner`).
        direct: ``polynomial ↦ (c ↦ p(Δ)⁻¹ c)``, a direct solver for ``factorised``
            (None: a sparse LU of A).
    """

    def __init__(
        self,
        matrix,
        shape: tuple[int, int],
        volumes: Array,
        spectral_radius: float,
        rtol: float = 1e-10,
        preconditioner: str | None = None,
        direct=None,
    ):
        self.matrix = matrix.tocsr()
        self.volumes = np.asarray(volumes, dtype=float).ravel()
        self.spectral_radius = float(spectral_radius)
        self.rtol = float(rtol)
        self.shape = tuple(int(n) for n in shape)
        self._average: AxisymmetricAverage | None = None  # built where it is first used
        self._direct = direct
        self._preconditioners: dict[Polynomial, object] = {}
        self.kind = default_preconditioner(self.shape)
        self.use(self.kind if preconditioner is None else preconditioner)
        self.iterations = 0
        """CG iterations of all solves so far."""
        self.solves = 0
        """Solves CG finished (the others went to the LU: :attr:`fallbacks`)."""
        self.fallbacks = 0
        """Solves CG did not take (p not positive) or did not finish."""
        self.last_iterations = 0
        """CG iterations of the last solve (0 where it did not solve)."""

    def use(self, preconditioner: str) -> None:
        """Switch the preconditioner (one of :data:`PRECONDITIONERS`); a ValueError names
        the value and the valid ones, an ImportError the extra that ``amg`` needs."""
        if preconditioner not in PRECONDITIONERS:
            msg = f"preconditioner={preconditioner!r} is not valid; use one of {PRECONDITIONERS}"
            raise ValueError(msg)
        if preconditioner == "amg":
            _pyamg()
        if preconditioner == "axisymmetric" and len(self.shape) != 2:
            msg = (
                f"preconditioner='axisymmetric' needs a grid of θ1 rings (n_theta1, n_theta2), "
                f"not shape {self.shape}; use 'factorised' or 'amg'"
            )
            raise ValueError(msg)
        self.kind = preconditioner
        self._preconditioners.clear()

    def preconditioner(self, polynomial: Polynomial):
        """M⁻¹ for p: a cached one of a polynomial within :data:`NEARBY`, else a new one."""
        for known, inverse in self._preconditioners.items():
            if _near(polynomial, known):
                return inverse
        if len(self._preconditioners) >= 8:  # adaptive dt: keep the recent ones
            self._preconditioners.pop(next(iter(self._preconditioners)))
        if self.kind == "amg":
            inverse = self._multigrid(polynomial)
        elif self.kind == "factorised" and self._direct is not None:
            solve, volumes = self._direct(polynomial), self.volumes

            def inverse(r: Array) -> Array:
                return solve(r / volumes)
        elif self.kind == "factorised":
            inverse = scipy.sparse.linalg.splu(self.assembled(polynomial).tocsc()).solve
        else:
            if self._average is None:
                symmetric = (scipy.sparse.diags(self.volumes) @ self.matrix).tocsr()
                self._average = AxisymmetricAverage(symmetric, self.volumes, self.shape)
            inverse = self._average.inverse(polynomial)
        self._preconditioners[polynomial] = inverse
        return inverse

    def assembled(self, polynomial: Polynomial) -> scipy.sparse.csr_matrix:
        """A = p0 V + p1 K + p2 K V⁻¹ K as a sparse matrix."""
        p0, p1, p2 = polynomial
        volumes = scipy.sparse.diags(self.volumes)
        symmetric = volumes @ self.matrix
        return (p0 * volumes + p1 * symmetric + p2 * (symmetric @ self.matrix)).tocsr()

    def _multigrid(self, polynomial: Polynomial):
        """One V-cycle of smoothed aggregation on A (module docstring)."""
        smoother = ("gauss_seidel_nr", {"sweep": "symmetric", "iterations": 2})
        hierarchy = _pyamg().smoothed_aggregation_solver(
            self.assembled(polynomial),
            symmetry="symmetric",
            strength="evolution",
            smooth="energy",
            presmoother=smoother,
            postsmoother=smoother,
            max_coarse=500,
        )
        return hierarchy.aspreconditioner(cycle="V").matvec

    def solve(
        self, polynomial: Polynomial, coefficients: Array, guess: Array | None = None
    ) -> Array | None:
        """p(Δ)⁻¹ c, or None where CG does not apply (p not positive) or does not converge;
        ``guess``: an initial guess (used where its residual is below |V c|)."""
        polynomial = tuple(float(p) for p in polynomial)
        self.last_iterations = 0
        if not positive_on(polynomial, self.spectral_radius):
            self.fallbacks += 1
            return None
        preconditioner = self.preconditioner(polynomial)
        p0, p1, p2 = polynomial
        volumes, matrix = self.volumes, self.matrix

        def operator(x: Array) -> Array:
            laplace_x = matrix @ x
            return volumes * (p0 * x + p1 * laplace_x + p2 * (matrix @ laplace_x))

        rhs = volumes * np.asarray(coefficients, dtype=float)
        limit = self.rtol * np.linalg.norm(rhs)
        solution = np.zeros_like(rhs)
        residual = rhs
        if guess is not None:
            start = np.asarray(guess, dtype=float).ravel()
            started = rhs - operator(start)
            if np.linalg.norm(started) < np.linalg.norm(rhs):
                solution, residual = start.copy(), started
        iterations, converged = 0, np.linalg.norm(residual) <= limit
        direction = rz = None
        while not converged and iterations < MAX_ITERATIONS:
            z = preconditioner(residual)
            rz_new = float(residual @ z)
            direction = z if direction is None else z + (rz_new / rz) * direction
            rz = rz_new
            image = operator(direction)
            step = rz / float(direction @ image)
            solution += step * direction
            residual = residual - step * image
            iterations += 1
            converged = np.linalg.norm(residual) <= limit
        if not converged or not np.all(np.isfinite(solution)):
            self.fallbacks += 1
            return None
        self.iterations += iterations
        self.solves += 1
        self.last_iterations = iterations
        return solution


def _pyamg():
    """pyamg, imported where the ``amg`` preconditioner is asked for."""
    try:
        import pyamg
    except ImportError:
        msg = (
            "preconditioner='amg' needs pyamg: pip install 'wrinkling-sandbox[amg]' "
            "(or use the default 'axisymmetric')"
        )
        raise ImportError(msg) from None
    return pyamg
