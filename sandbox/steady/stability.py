r"""Stability of a steady state: the leading eigenvalues of J(u), matrix-free.

The models are gradient flows, so J(u) = −Hess E is self-adjoint for the area inner
product (up to the grid's aliasing): its eigenvalues are real, bounded above, and
unbounded below (−γ2μ² on short scales). The leading (rightmost) ones decide stability.
ARPACK (scipy.sparse.linalg.eigs) runs on the shift-invert transform

    T = (J − σ)^{-1} P,   ν = 1/(λ − σ),

with σ to the right of the spectrum: the eigenvalues closest to σ are then the
rightmost, they are the largest |ν|, and the stiff short-scale modes map to ν ≈ 0
(a Cayley transform would map them to |C| ≈ 1, among the marginal modes; exp(τJ)
would be exact only to the time steps' error). P keeps the Arnoldi vectors in the
range of the grid's projection, where J acts (on the sphere the grid holds more values
than coefficients; without P rounding outside that range grows through the Arnoldi
orthogonalisation until the inner solves fail). Each application of T is a GMRES solve
of (J − σ)x = b preconditioned by the exact (L − σ)^{-1} (:mod:`.system`), to
``inner_tol``. σ starts at the preconditioner's shift s = max(σ_max, 0) + scale (above
the spectrum of L by the linear part's size); if an eigenvalue is found within
scale/2 of σ, σ moves to it + scale and the search repeats (at most 3 times).

Accuracy: every eigenvalue comes with the residual ‖Jv − λv‖/‖v‖ of its eigenvector
(area norms, exact J), against which |λ| can be read.

Symmetry modes are eigenvalues with |λ| ≤ ``zero_tol`` × scale whose eigenvector lies in
span{G_k u} (:mod:`.symmetry`) to ``symmetry_tol``; they are reported apart, and the
unstable count (Re λ > zero_tol × scale) excludes them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pde
import scipy.sparse.linalg

from .newton import bordered_solve
from .symmetry import symmetry_directions
from .system import SteadySystem

Array = np.ndarray

ZERO_TOL = 1e-5
"""|λ| below this × the linear scale counts as zero (marginal)."""
SYMMETRY_TOL = 1e-3
"""An eigenvector within this (relative distance) of span{G u} is a symmetry mode."""


@dataclass
class Stability:
    """The leading eigenvalues of J at a steady state.

    Attributes:
        eigenvalues: the k leading eigenvalues, real part descending.
        residuals: ‖Jv − λv‖/‖v‖ of each.
        eigenvectors: the eigenvectors (grid values, complex), ``(k, n1, n2)``.
        symmetry: True where the eigenpair is a symmetry mode.
        multiplicities: (eigenvalue, count) of the clusters of equal eigenvalues.
        unstable_modes: eigenvalues with Re λ > 0 that are not symmetry modes.
        symmetry_modes: eigenpairs identified as symmetry modes.
        complete: False where every computed eigenvalue is unstable (the count is then a
            lower bound: ask for more).
        sigma: the shift σ of the transform.
        scale: the linear part's size (what zero is measured against).
    """

    eigenvalues: Array
    residuals: Array
    eigenvectors: Array
    symmetry: Array
    multiplicities: list[tuple[complex, int]] = field(default_factory=list)
    unstable_modes: int = 0
    symmetry_modes: int = 0
    complete: bool = True
    sigma: float = 0.0
    scale: float = 1.0


def clusters(values: Array, tol: float) -> list[tuple[complex, int]]:
    """(mean, count) of groups of values within ``tol`` of their neighbours (ordered)."""
    groups: list[list[complex]] = []
    for value in values:
        if groups and abs(value - groups[-1][-1]) <= tol:
            groups[-1].append(value)
        else:
            groups.append([value])
    return [(complex(np.mean(g)), len(g)) for g in groups]


def stability(
    pde_model,
    state: pde.ScalarField,
    k: int = 6,
    *,
    system: SteadySystem | None = None,
    inner_tol: float = 1e-11,
    tol: float = 1e-10,
    zero_tol: float = ZERO_TOL,
    symmetry_tol: float = SYMMETRY_TOL,
    seed: int = 0,
) -> Stability:
    """The ``k`` leading eigenvalues of J(u) at ``state`` (see the module docstring).

    Args:
        pde_model: the model (with ``nonlinear_jvp``).
        state: the steady state.
        k: how many eigenvalues.
        system: a :class:`SteadySystem` of the model and grid to reuse.
        inner_tol: GMRES tolerance of each shift-invert solve.
        tol: ARPACK's tolerance on the Ritz values of T.
        zero_tol, symmetry_tol: see :data:`ZERO_TOL`, :data:`SYMMETRY_TOL`.
        seed: of ARPACK's start vector.
    """
    system = system or SteadySystem(pde_model, state.grid)
    u = system.project(state.data)
    jacobian = system.jacobian(u)
    _, scale = system.linear_extent
    sigma = system.shift
    n = system.size
    k = int(min(k, n - 2))
    start = system.to_krylov(system.project(np.random.default_rng(seed).standard_normal(n)))
    for _ in range(4):
        preconditioner = system.preconditioner(u, sigma)

        def shifted(v: Array, sigma: float = sigma) -> Array:
            return jacobian(v) - sigma * v

        def inverse(b: Array, shifted=shifted, preconditioner=preconditioner) -> Array:
            rhs = system.project(system.from_krylov(b))  # T = (J − σ)^{-1} P
            x = bordered_solve(system, shifted, rhs, None, inner_tol, preconditioner).delta
            return system.to_krylov(x)

        nu, vectors = _deflated_eigs(inverse, n, k, start, tol)
        eigenvalues = sigma + 1.0 / nu
        top = float(np.max(eigenvalues.real))
        if top < sigma - 0.5 * scale:
            break
        sigma = top + scale
    order = np.argsort(-eigenvalues.real, kind="stable")
    eigenvalues = eigenvalues[order]
    vectors = np.array([system.from_krylov(vectors[:, i].real) for i in order]) + 1j * np.array(
        [system.from_krylov(vectors[:, i].imag) for i in order]
    )
    residuals = np.array(
        [_residual(system, jacobian, lam, v) for lam, v in zip(eigenvalues, vectors, strict=True)]
    )
    directions, _ = symmetry_directions(system, u)
    symmetric = np.array(
        [
            abs(lam) <= zero_tol * scale and _distance(system, v, directions) <= symmetry_tol
            for lam, v in zip(eigenvalues, vectors, strict=True)
        ],
        dtype=bool,
    )
    unstable = int(np.sum((eigenvalues.real > zero_tol * scale) & ~symmetric))
    return Stability(
        eigenvalues=eigenvalues,
        residuals=residuals,
        eigenvectors=vectors,
        symmetry=symmetric,
        multiplicities=clusters(eigenvalues, 1e-6 * scale),
        unstable_modes=unstable,
        symmetry_modes=int(symmetric.sum()),
        complete=unstable < len(eigenvalues),
        sigma=float(sigma),
        scale=float(scale),
    )


def _deflated_eigs(inverse, n: int, k: int, start: Array, tol: float) -> tuple[Array, Array]:
    """The k largest-|ν| eigenpairs of T (``inverse``, Krylov coordinates), multiple ones
    included: a single-vector Krylov method finds one copy of an eigenvalue per start
    vector (the 2l + 1 copies of a degree on a sphere), so ARPACK is rerun on
    (1 − QQᵀ)T(1 − QQᵀ), Q an orthonormal basis of the eigenvectors found so far (Schur
    deflation: the complement's eigenvalues are T's others), until a round adds nothing
    to the k largest (at most 8 rounds)."""
    values = np.zeros(0, dtype=complex)
    vectors = np.zeros((n, 0), dtype=complex)
    basis = np.zeros((n, 0))
    for _ in range(8):

        def deflated(b: Array, basis: Array = basis) -> Array:
            b = b - basis @ (basis.T @ b)
            x = inverse(b)
            return x - basis @ (basis.T @ x)

        operator = scipy.sparse.linalg.LinearOperator((n, n), matvec=deflated, dtype=float)
        v0 = start - basis @ (basis.T @ start)
        nu, found = scipy.sparse.linalg.eigs(
            operator, k=k, which="LM", v0=v0, tol=tol, ncv=min(n - 1, max(2 * k + 1, 20))
        )
        smallest = np.min(np.abs(values)) if len(values) >= k else 0.0
        new = np.abs(nu) > smallest * (1 + 1e-8)
        if len(values) and not np.any(new):
            break
        values = np.concatenate([values, nu])
        vectors = np.concatenate([vectors, found], axis=1)
        keep = np.argsort(-np.abs(values), kind="stable")[:k]
        values, vectors = values[keep], vectors[:, keep]
        left, singular, _ = np.linalg.svd(
            np.concatenate([vectors.real, vectors.imag], axis=1), full_matrices=False
        )
        basis = left[:, singular > 1e-10 * singular[0]]
        if 2 * k >= n - 2:
            break
    return values, vectors


def _residual(system: SteadySystem, jacobian, eigenvalue: complex, vector: Array) -> float:
    """‖Jv − λv‖/‖v‖ for a complex eigenpair (J real: on the real and imaginary parts)."""
    re, im = vector.real, vector.imag
    image = jacobian(re) + 1j * (jacobian(im) if np.any(im) else 0.0)
    error = image - eigenvalue * vector
    size = np.hypot(system.norm(re), system.norm(im))
    return float(np.hypot(system.norm(error.real), system.norm(error.imag)) / size)


def _distance(system: SteadySystem, vector: Array, directions: Array) -> float:
    """Relative distance of a (complex) vector from the span of orthonormal directions."""
    if len(directions) == 0:
        return 1.0
    total, rest = 0.0, 0.0
    for part in (vector.real, vector.imag):
        coefficients = [system.inner(g, part) for g in directions]
        remainder = part - np.tensordot(coefficients, directions, axes=1)
        total += system.inner(part, part)
        rest += system.inner(remainder, remainder)
    return float(np.sqrt(rest / total)) if total > 0 else 1.0
