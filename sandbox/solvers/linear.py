"""Coordinates in which the stiff linear part is cheap: polynomials of Δ.

Every model's linear part L = γ0Δ − γ2Δ² − a, and every implicit operator a scheme
needs (1 − hL, 3 − 2hL, 1/h + S + P, …), is a polynomial p(Δ) = p0 + p1Δ + p2Δ² of the
Laplace–Beltrami operator. A :class:`LaplacianBasis` applies and inverts such
polynomials in the grid's best coordinates:

- :class:`DiagonalLaplacian`: coordinates in which Δ is diagonal with eigenvalues μ, so
  p(Δ) is the array p(μ) and any function f(hL) (the φ-functions of exponential
  schemes) is f(hL(μ)). Spherical harmonics (sphere), the 2-D FFT (plane), and wherever
  Δ commutes with θ1 translations — the spectral torus, and the finite volumes of every
  surface of revolution — the FFT along θ1 followed by the eigenvectors of each θ1-mode
  block: with W the cell volumes of a ring, W L_k is symmetric, so W^{1/2} L_k W^{-1/2} =
  Q_k M_k Q_kᵀ with real eigenvalues and orthogonal Q_k (computed once per grid).
- :class:`SparseLaplacian`: the finite-volume matrix, for fd grids whose Δ varies along
  θ1 (non-orthogonal metrics); p(Δ)⁻¹ by conjugate gradients preconditioned with the
  axisymmetric average where p(Δ) is positive definite (:mod:`.krylov`), else by a sparse
  LU factorisation, made once per polynomial and reused.
"""

from __future__ import annotations

import weakref
from abc import ABC, abstractmethod
from collections.abc import Callable

import numpy as np

Array = np.ndarray
Polynomial = tuple[float, float, float]
_BASES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # per operator family

COMPLEX_COST = 4
"""About what an entry of a complex LU costs against a real one (flops per multiply-add)."""
"""(p0, p1, p2) of p(Δ) = p0 + p1Δ + p2Δ²."""


class LaplacianBasis(ABC):
    """Forward/backward maps to coordinates where polynomials of Δ are cheap."""

    diagonal: bool = False

    def __init__(self, forward: Callable[[Array], Array], backward: Callable[[Array], Array]):
        self.forward = forward
        self.backward = backward

    @property
    @abstractmethod
    def spectral_radius(self) -> float:
        """The largest |eigenvalue| of Δ (or a bound on it)."""

    @abstractmethod
    def apply(self, polynomial: Polynomial, coefficients: Array) -> Array:
        """p(Δ) c."""

    @abstractmethod
    def solve(
        self, polynomial: Polynomial, coefficients: Array, guess: Array | None = None
    ) -> Array:
        """p(Δ)⁻¹ c; ``guess``: a prediction of the result, for iterative solves (bases
        that solve directly ignore it)."""


class DiagonalLaplacian(LaplacianBasis):
    """Δ diagonal with eigenvalues μ: an operator family's eigenbasis
    (:class:`~geometries.operators.base.DiagonalBasis`)."""

    diagonal = True

    def __init__(self, eigenbasis):
        super().__init__(eigenbasis.forward, eigenbasis.backward)
        self.eigenvalues = np.asarray(eigenbasis.laplacian_eigenvalues, dtype=float)
        self.covariant_gradient = eigenbasis.covariant_gradient
        """coefficients → ∂_α u, where the basis offers it (else None)."""
        self.fields = eigenbasis.fields
        """coefficients → (u, Δu, ∂_α u) (``DiagonalBasis.fields`` of the family)."""
        self._spectral_radius = float(np.max(np.abs(self.eigenvalues)))  # asked every step

    @property
    def spectral_radius(self) -> float:
        """max |μ|."""
        return self._spectral_radius

    def values(self, polynomial: Polynomial) -> Array:
        """p(μ) per coefficient."""
        p0, p1, p2 = polynomial
        mu = self.eigenvalues
        return p0 + mu * (p1 + p2 * mu)

    def apply(self, polynomial: Polynomial, coefficients: Array) -> Array:
        return self.values(polynomial) * coefficients

    def solve(
        self, polynomial: Polynomial, coefficients: Array, guess: Array | None = None
    ) -> Array:
        return coefficients / self.values(polynomial)


class SparseLaplacian(LaplacianBasis):
    """The finite-volume Laplacian as a sparse matrix acting on ``u.ravel()``."""

    def __init__(self, matrix, shape: tuple[int, int], volumes: Array | None = None):
        super().__init__(lambda u: np.ravel(u).astype(float), lambda c: np.reshape(c, shape))
        self.matrix = matrix.tocsr()
        self._factorisations: dict[Polynomial, object] = {}
        self.krylov = None
        """The CG solver of :mod:`.krylov` where the cell volumes are given (they make
        diag(V) Δ symmetric), else None: LU only."""
        self.unstructured = len(shape) != 2
        """A mesh's vertices (shape (n,)): no band order, p(Δ) is solved by its linear
        factors (:meth:`solve`)."""
        if volumes is not None:
            from .krylov import KrylovSolve

            self.krylov = KrylovSolve(
                self.matrix, shape, volumes, self.spectral_radius, direct=self.direct_inverse
            )

    @property
    def spectral_radius(self) -> float:
        """Gershgorin's bound max_i Σ_j |Δ_ij| on the largest |eigenvalue| of Δ."""
        if not hasattr(self, "_spectral_radius"):
            self._spectral_radius = float(abs(self.matrix).sum(axis=1).max())
        return self._spectral_radius

    def apply(self, polynomial: Polynomial, coefficients: Array) -> Array:
        p0, p1, p2 = polynomial
        laplace_c = self.matrix @ coefficients
        return p0 * coefficients + p1 * laplace_c + p2 * (self.matrix @ laplace_c)

    def solve(
        self, polynomial: Polynomial, coefficients: Array, guess: Array | None = None
    ) -> Array:
        """p(Δ)⁻¹ c: by CG (:mod:`.krylov`, warm-started from ``guess`` where given) where
        it applies, else by a sparse LU of p(Δ), or of its linear factors p2(Δ − r1)(Δ − r2).

        p(Δ) has the stencil of Δ². For compact stencils (5 points: Δ² has 13) its real LU
        is the cheaper; for wide ones (the pole grids' 11 points: Δ² has about 50) it fills
        in far more than a shifted Δ, which is as sparse as Δ (measured in docs/guide/solvers.md,
        "Accuracy of the operator families"); the factors are used where Δ² has over
        COMPLEX_COST times Δ's entries. For complex roots r2 = r̄1 one complex
        factorisation serves both: for real c, p(Δ)⁻¹c = Im[(Δ − r)⁻¹c] / (p2 Im r)
        (partial fractions; near a double root, where that cancels, (Δ − r̄)⁻¹z =
        conj((Δ − r)⁻¹ conj z) in turn). On a mesh (:attr:`unstructured`) the factors are
        always used: its vertices have no band order, and the LU of p(Δ) (the stencil of
        two rings) took 1.5 s on an icosphere of 10242 vertices. Factorisations are made
        once per polynomial and cached (8 at most).
        """
        if self.krylov is not None and np.isrealobj(coefficients):
            solved = self.krylov.solve(polynomial, coefficients, guess)
            if solved is not None:
                return solved
        return self.direct_inverse(polynomial)(coefficients)

    def direct_inverse(self, polynomial: Polynomial) -> Callable[[Array], Array]:
        """c ↦ p(Δ)⁻¹ c by the sparse LU of :meth:`solve` (made once, cached): also the
        ``factorised`` preconditioner of :mod:`.krylov` on meshes."""
        polynomial = tuple(float(p) for p in polynomial)
        if polynomial not in self._factorisations:
            if len(self._factorisations) >= 8:  # adaptive dt: keep the recent ones
                self._factorisations.pop(next(iter(self._factorisations)))
            self._factorisations[polynomial] = self._factorise(polynomial)
        scale, factors = self._factorisations[polynomial]

        def inverse(coefficients: Array) -> Array:
            result = coefficients
            for solve in factors:
                result = solve(result)
            return np.real(result) / scale

        return inverse

    @property
    def _square(self):
        """Δ² (cached: its sparsity decides how p(Δ) is factored)."""
        if not hasattr(self, "_squared"):
            self._squared = (self.matrix @ self.matrix).tocsr()
        return self._squared

    def _factorise(self, polynomial: Polynomial) -> tuple[float, list]:
        """(scale, [solvers]) with p(Δ)⁻¹ = (1/scale) ∘ solvers applied in turn."""
        import scipy.sparse
        import scipy.sparse.linalg

        p0, p1, p2 = (float(p) for p in polynomial)
        identity = scipy.sparse.identity(self.matrix.shape[0], format="csc")

        def shifted(shift: complex, scale: float = 1.0):
            dtype = complex if isinstance(shift, complex) else float
            operator = (scale * self.matrix - shift * identity).astype(dtype)
            return scipy.sparse.linalg.splu(operator.tocsc()).solve

        if p2 == 0:
            if p1 == 0:
                return p0, []
            return 1.0, [shifted(-p0, p1)]
        compact = self._square.nnz < COMPLEX_COST * self.matrix.nnz
        if compact and not self.unstructured:  # compact stencils: p(Δ) itself
            operator = p0 * identity + p1 * self.matrix + p2 * self._square
            return 1.0, [scipy.sparse.linalg.splu(operator.tocsc()).solve]
        roots = np.roots([p2, p1, p0])
        root = complex(roots[0])
        if abs(root.imag) > 1e-3 * abs(root):  # partial fractions, for real c:
            # p(Δ)⁻¹c = Im[(Δ − r)⁻¹c] / (p2 Im r): one complex solve per step
            factor = shifted(root)
            return p2 * root.imag, [lambda c: factor(c.astype(complex)).imag]
        if abs(root.imag) > 0:  # nearly a double root: the two conjugate factors in turn
            first = shifted(root)
            return p2, [first, lambda z: np.conj(first(np.conj(z)))]
        return p2, [shifted(float(r.real)) for r in roots]


def laplacian_basis(grid) -> LaplacianBasis:
    """The cheapest basis the grid offers: diagonal, block eigenbasis, or sparse.

    The grid's operator family builds the eigenbasis once and keeps it
    (:meth:`~geometries.operators.base.OperatorFamily.laplacian_eigenbasis`: spherical
    harmonics, the plane's FFT, or the θ1-mode eigenvectors of the torus and of finite
    volumes on surfaces of revolution), and this wrapper once per family, so every solver
    and the heat kernel reuse the same eigenvectors and factorisations."""
    from sandbox.models.base import require_surface_grid

    require_surface_grid(grid, "a stiff solver of the sandbox")  # e.g. not a CartesianGrid
    operators = grid.operators
    if operators in _BASES:
        return _BASES[operators]
    eigenbasis = operators.laplacian_eigenbasis()
    if eigenbasis is not None:
        basis: LaplacianBasis = DiagonalLaplacian(eigenbasis)
    else:
        basis = SparseLaplacian(operators.laplace_matrix(), grid.shape, operators.cell_volumes())
    _BASES[operators] = basis
    return basis
