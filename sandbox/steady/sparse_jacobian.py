r"""The exact sparse Jacobian of a finite-volume steady problem, and its sparse LU as the
Krylov preconditioner M = (J(u) − s)^{-1} of Newton, continuation and shift-invert.

On finite-volume (``fd``) grids the steady problem's Jacobian J(u) = L + N'(u)
(:mod:`.system`) is a sparse matrix: L = γ0Δ − γ2Δ² − a has the stencil of Δ², and the
models' N'(u)v (Eq. 43, Eq. 34: pointwise terms, products of central differences, the
divergence forms ∇·(w(u)T∇v) and ∇·(w'(u)v T∇u)) that of Δ. The linear part's inverse
(L − s)^{-1}, which is all :class:`~.system.SteadySystem` had there, leaves GMRES the
pattern's band to resolve (600 iterations, the cap, per Newton step on the 100k ellipsoid);
this module assembles J and factors it.

- **L** exactly from the finite-volume matrix of Δ (:meth:`WrinklingPDE.linear_matrix
  <sandbox.models.base.WrinklingPDE.linear_matrix>`, γ0 M − γ2 M² − a; it reproduces the
  grid's ``bilaplace`` to round-off).
- **N'(u)** by colored probing (Curtis, Powell & Reid, IMA J. Appl. Math. 13, 117 (1974)):
  its sparsity is that of S = I + Σ_T |D_T| (D_T the grid's matrices of ∇·(T∇·) for the
  tensors the model uses, M = D_metric that of Δ: their pole rows and the cells across the
  poles, the periodic seams, and the cross fluxes' fitted pole discs, whose rows reach the
  whole ring next to a pole, included: :func:`nonlinear_pattern`); the columns are
  colored so that no two columns of a color share a row of S (greedy distance-2 coloring
  of the column intersection graph SᵀS, :func:`column_colors`), and each color's sum of
  unit vectors is one exact JVP (the model's ``nonlinear_jvp``), whose value in row r is
  the entry of the one column of that color that has r. The ring next to a pole couples
  all its cells (the disc rows), so its n_θ1 columns take a color each.
- **Checked** at every build: J r of the assembled matrix against the JVP for a random r
  (relative :data:`CHECK_RTOL`); a model whose N' reaches beyond S is assembled again on S²
  and, where that fails too, gets the old preconditioner (None: the caller's fallback).
- **Phase conditions**: for s = None (Newton's and continuation's J itself) on a surface
  with continuous symmetries (the torus's and a surface of revolution's rotation, the
  plane's translations: :mod:`.symmetry`) J is singular along G u, so M is, as the band
  preconditioner of the spectral sphere (:mod:`.preconditioner`), the inverse of
  J − scale Σ_k g_k g_kᵀW (g_k the area-orthonormal directions, scale the linear part's
  size): with x, μ from the bordered system [[J, G], [GᵀW, 0]] [x; μ] = [f; 0] (one sparse
  LU of the bordered matrix), M f = x − Σ_k g_k ⟨g_k, f⟩/scale, exact where J g_k = 0 and
  WJ is symmetric (a gradient flow), and regular whatever the symmetry's discretisation.
  The triaxial ellipsoid has none; the ``ellipsoid`` plugin declares none either when a = b.
- The LU is scipy's SuperLU (:func:`scipy.sparse.linalg.splu`), ordering
  :data:`ORDERING`.

Measured (one thread, 2 shared cores at load 1–6):

- exactness: the assembled J equals J e_i column by column on 12 × 8 grids of every
  finite-volume surface (triaxial ellipsoid, spheroid, surface of revolution, fd sphere,
  bumpy sphere, torus, plane) for Eq. (43) and Eq. (34) to 6e-16 of max |J|, and J v on
  random v on 32 × 16 grids to 1e-13 (tests/test_sparse_jacobian.py). Colors: 7–9 on
  the torus and plane, 25–28 with the point-value pole blocks, n_θ1 + 7 to n_θ1 + 11
  with the cross fluxes' pole discs (ellipsoid, bumpy sphere);
- the 100k ellipsoid (40 : 50 : 60 h, 448 × 224, Table I at Σe = 0.3, compact scheme):
  pattern and coloring 0.9 s (455 colors, 1.30M entries of N'), assembly 20–27 s at load
  1–4 (455 JVPs of 45–60 ms), J 3.69M entries; the LU with COLAMD 13–15 s, 79.8M entries
  in L + U (0.96 GB), a solve 0.14 s (MMD_AT_PLUS_A: 65 s, 152M entries, 1.8 GB);
- Newton on the small ellipsoid of the tests (10 : 12.5 : 15 h, 48 × 24, Eq. 34), from
  a steady state perturbed by 2 %: GMRES iterations per step 1, 4, 4 (residual 1.1e-3,
  1.4e-5, 2.8e-8, 9.1e-12; one LU, built at the guess, serves all three steps) against
  10, 44, 41, 25 with (L − s)^{-1};
- the 100k run (benchmarks/ellipsoid_hexagons_100k.py, load 5.5–6.2) from its
  time-stepped state at t = 7000 (relative rate 9.7e-5): GMRES 1, 20, 1 on the first
  three Newton steps (600, the cap, with (L − s)^{-1}), but the line search cuts them to
  1/64, 1/128, 1/128 (the state is still coarsening, outside Newton's basin), then 1–6 per
  pseudo-transient step (τ = 26 → 1300, residual 9.6e-5 → 1.7e-4). Each build is 80–88 s
  there (probing 52–61 s, factoring 24–25 s; 36 s at load 3), one per shift level of the
  pseudo-time steps and after a slow solve: 5 builds took 365 s of Newton's 431 s, peak
  RSS 8.7 GB with the kept factors. The pole discs make 443 of the 455 colors: without
  the 896 rows of the two rings next to the poles the columns need 12 (the next step:
  those rows by another route).
"""

from __future__ import annotations

import time
import weakref
from dataclasses import dataclass, field

import numba as nb
import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from geometries.operators.base import TENSORS

Array = np.ndarray

CHECK_RTOL = 1e-8
"""The assembled J r must match the exact JVP to this relative (area-norm) error."""
_PROBING: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Patterns and colorings per operator family (grid)."""
ORDERING = "COLAMD"
"""SuperLU's column ordering."""


@dataclass
class SparseLU:
    """M f = (J(u) − s)^{-1} f by the sparse LU of the assembled J; ``info`` records the
    colors, the matrix's and the factors' entries, their memory and the build's times."""

    apply: object
    seconds: float
    info: dict = field(default_factory=dict)

    def __call__(self, f: Array) -> Array:
        return self.apply(f)


def applies(system) -> bool:
    """Whether the grid is a structured finite-volume one (``fd``): a sparse Δ, no
    projection (meshes, spectral grids: the old preconditioners)."""
    operators = system.grid.operators
    return (
        getattr(operators, "method", "") == "fd"
        and len(system.shape) == 2
        and hasattr(operators, "laplace_matrix")
    )


def nonlinear_pattern(system, power: int = 1) -> scipy.sparse.csr_matrix:
    """The sparsity S^power of N'(u) as 0/1: S = I + Σ_T |D_T|, D_T the grid's matrices of
    the divergence forms ∇·(T∇·) of the tensors the model has used (the metric's: Δ's;
    the curvature tensors' cross fluxes may vanish where the metric's do not)."""
    operators = system.grid.operators
    used = {"metric"} | (set(operators.built_tensors()) & set(TENSORS))
    one = scipy.sparse.identity(system.size, format="csr")
    for tensor in sorted(used):
        one = one + abs(operators.divergence_form_matrix(tensor))
    one = one.tocsr()
    one.data[:] = 1.0
    pattern = one
    for _ in range(power - 1):
        pattern = (pattern @ one).tocsr()
        pattern.data[:] = 1.0
    pattern.sort_indices()
    return pattern


@nb.njit(cache=True)
def _greedy(col_ptr, col_rows, row_ptr, row_cols):  # pragma: no cover (numba)
    """Greedy distance-2 coloring: column c takes the smallest color of no column that
    shares a row with it."""
    n = len(col_ptr) - 1
    colors = -np.ones(n, np.int64)
    forbidden = -np.ones(n + 1, np.int64)
    for c in range(n):
        for p in range(col_ptr[c], col_ptr[c + 1]):
            r = col_rows[p]
            for q in range(row_ptr[r], row_ptr[r + 1]):
                other = colors[row_cols[q]]
                if other >= 0:
                    forbidden[other] = c
        k = 0
        while forbidden[k] == c:
            k += 1
        colors[c] = k
    return colors


def column_colors(pattern: scipy.sparse.csr_matrix) -> Array:
    """A color per column such that no two columns of a color share a row of ``pattern``."""
    csc = pattern.tocsc()
    csc.sort_indices()
    return _greedy(
        csc.indptr.astype(np.int64),
        csc.indices.astype(np.int64),
        pattern.indptr.astype(np.int64),
        pattern.indices.astype(np.int64),
    )


def _probing(system, power: int) -> tuple[Array, Array, Array, list[Array]]:
    """(rows, columns, colors, entries of each color) of S^power, cached per grid family
    and tensors used (a continuation's systems, one per parameter value, share it)."""
    operators = system.grid.operators
    cache = _PROBING.setdefault(operators, {})
    key = (power, frozenset(set(operators.built_tensors()) & set(TENSORS)))
    if key not in cache:
        pattern = nonlinear_pattern(system, power).tocoo()
        colors = column_colors(pattern.tocsr())
        order = np.argsort(colors[pattern.col], kind="stable")
        rows, cols = pattern.row[order].astype(np.int64), pattern.col[order].astype(np.int64)
        bounds = np.searchsorted(colors[cols], np.arange(int(colors.max()) + 2))
        groups = [np.arange(bounds[k], bounds[k + 1]) for k in range(len(bounds) - 1)]
        cache[key] = (rows, cols, colors, groups)
    return cache[key]


def linear_matrix(system) -> scipy.sparse.csr_matrix:
    """L = γ0 M − γ2 M² − a of the system's model (cached per system)."""
    cache = system.__dict__
    if "_linear_matrix" not in cache:
        cache["_linear_matrix"] = system.pde.linear_matrix(system.grid).tocsr()
    return cache["_linear_matrix"]


def nonlinear_matrix(system, u: Array, power: int = 1) -> scipy.sparse.csr_matrix:
    """N'(u) as a sparse matrix on ``u.ravel()``, by one ``nonlinear_jvp`` per color of
    the pattern S^power (exact where N' lies in that pattern)."""
    u = np.asarray(u, dtype=float).reshape(system.shape)
    rows, cols, colors, groups = _probing(system, power)
    data = np.empty(len(rows))
    pde, grid = system.pde, system.grid
    for k, group in enumerate(groups):
        probe = (colors == k).astype(float).reshape(system.shape)
        value = np.asarray(pde.nonlinear_jvp(u, probe, grid), dtype=float).ravel()
        data[group] = value[rows[group]]
    matrix = scipy.sparse.csr_matrix((data, (rows, cols)), shape=(system.size, system.size))
    matrix.eliminate_zeros()
    return matrix


def jacobian_matrix(system, u: Array, rng: np.random.Generator | None = None):
    """(J(u) as a CSR matrix, the number of colors), checked against the exact JVP on a
    random vector; None where no pattern (S, then S²) reproduces it (module docstring)."""
    u = np.asarray(u, dtype=float).reshape(system.shape)
    rng = np.random.default_rng(0) if rng is None else rng
    probe = rng.standard_normal(system.shape)
    exact = system.jacobian(u)(probe)
    if not np.array_equal(system.project(probe), probe):  # a projection: not this J
        return None
    for power in (1, 2):
        matrix = (linear_matrix(system) + nonlinear_matrix(system, u, power)).tocsr()
        error = system.norm((matrix @ probe.ravel()).reshape(system.shape) - exact)
        if error <= CHECK_RTOL * system.norm(exact):
            colors = _probing(system, power)[2]
            return matrix, int(colors.max()) + 1
    return None


def build(system, u: Array, shift: float | None) -> SparseLU | None:
    """M ≈ (J(u) − s)^{-1} (s = ``shift``, 0 for None, with the phase conditions' term of
    the module docstring) by the sparse LU of the assembled J; None where the grid is not
    a finite-volume one, the assembly fails its check or the matrix is singular."""
    if not applies(system):
        return None
    started = time.perf_counter()
    u = np.asarray(u, dtype=float).reshape(system.shape)
    assembled = jacobian_matrix(system, u)
    if assembled is None:
        return None
    matrix, colors = assembled
    assembly = time.perf_counter() - started
    n = system.size
    s = 0.0 if shift is None else float(shift)
    matrix = (matrix - s * scipy.sparse.identity(n, format="csr")).tocsr()
    directions = np.zeros((0, *system.shape))
    if shift is None:
        from .symmetry import symmetry_directions

        directions, _ = symmetry_directions(system, u)
    k = len(directions)
    columns = directions.reshape(k, n).T  # g_k
    if k:  # the bordered matrix [[J, G], [ρ GᵀW, 0]] (ρ: rows on J's scale, never pivots)
        rows = (directions * system.weights).reshape(k, n)
        rho = 1e-6 * abs(matrix).max() / max(float(np.abs(rows).max()), 1e-300)
        matrix = scipy.sparse.bmat(
            [
                [matrix, scipy.sparse.csr_matrix(columns)],
                [rho * scipy.sparse.csr_matrix(rows), None],
            ]
        )
    factor_started = time.perf_counter()
    try:
        lu = scipy.sparse.linalg.splu(matrix.tocsc(), permc_spec=ORDERING)
    except RuntimeError:  # exactly singular (J − s at an eigenvalue)
        return None
    factor = time.perf_counter() - factor_started
    _, scale = system.linear_extent
    weights = system.weights.ravel()

    def apply(f: Array) -> Array:
        f = np.asarray(f, dtype=float).ravel()
        if not k:
            return lu.solve(f).reshape(system.shape)
        x = lu.solve(np.concatenate([f, np.zeros(k)]))[:n]
        x -= columns @ (columns.T @ (weights * f)) / scale
        return x.reshape(system.shape)

    entries = lu.L.nnz + lu.U.nnz
    info = {
        "colors": colors,
        "matrix_entries": int(matrix.nnz),
        "factor_entries": int(entries),
        "factor_bytes": int(entries * (8 + 4)),
        "assembly_s": assembly,
        "factor_s": factor,
        "border": k,
        "shift": s,
    }
    return SparseLU(apply, time.perf_counter() - started, info)
