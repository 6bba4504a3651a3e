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
  all its cells (the disc rows), so on S its n_θ1 columns would take a color each.
- **The rings** (grids whose pole discs carry cross fluxes: the ellipsoid, the bumpy
  sphere; :func:`ring_nonlinear_matrix`): a ring row's entries in its ring beyond
  :data:`RING_REACH` cells (of the cell, or of the one across the pole) come through the
  disc only, i.e. through K ≤ 2 + (calls) functionals of v over the ring: the disc rows of
  P and Q (rank 2, the fitted gradient at the pole: ``pole_discs`` of the operators) and
  the ring means of the cross fluxes' weights' parts φ v (φ read off the weights the
  operators record during the color probes: ``recording_cross_weights``). So the columns
  are colored on S_loc, S without those entries (26 colors at 448 × 224, not 455), the
  rows off the rings read as before, and each ring row's S_loc entries and K
  coefficients solve a least-squares problem over the color probes and a few random ones
  (:data:`EXTRA_PROBES` beyond the unknowns), which must fit to :data:`RING_RTOL`; else,
  or where the check below fails, the full coloring of S is used.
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
  The triaxial ellipsoid has none; a spheroid (a = b) has the rotation, a = b = c the
  three (each geometry declares its own: :func:`.symmetry.generators`).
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
  RSS 8.7 GB with the kept factors. The pole discs made 443 of the 455 colors of S;
- with the rings probed by least squares (26 JVPs: the colors of S_loc, the v = 0 probe
  and the random ones), load 4.1–4.3: probing 1.8 s CPU / 3.5 s wall instead of 24.2 /
  50.8, the same N' to 7e-15 of its largest entry, a build 16.6 s CPU / 30.2 s wall;
  the 100k Newton rerun from t = 7000 (load 1.5–2.8, the cost-weighted rebuild rule):
  7 builds of 17–23 s wall, 26 damped and pseudo-time steps (τ up to 1e6; GMRES 1–178)
  in 278 s CPU, residual 9.6e-5 → 3.0e-5–1.5e-3, not converged (outside the basin),
  peak RSS 9.9 GB (out/ellipsoid36/newton.log). With at most :data:`MAX_FACTORS` = 2
  factors kept (the older ones dropped and collected before each build) the same Newton
  run, stopped after 240 s wall: 6 builds, the same residuals, peak RSS 4.6 GB against
  9.9 GB (5 builds, each level's factors kept, up to :data:`.preconditioner.MAX_KEPT`)
  and 6.9 GB (3 builds) before (load 1–4.5; out/helper37/mem_*.log).
"""

from __future__ import annotations

import gc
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
FACTOR_WORK = 5.9e-4
"""The cost of one multiply-add of the factorisation (Σ_k |L_{:k}| |U_{k:}| of them) in
units of a Jacobian-vector product's cost per unknown: a build's counted cost is
colors + 1 JVPs (probing, the check) + FACTOR_WORK × flops / n. Calibrated once on
the 100k ellipsoid (448 × 224, load 2: a JVP 49.5 ms = 494 ns per unknown, the
factorisation 11.5 s for 39.7G of them, 0.29 ns each); a constant, so that the rebuild
rule it feeds (:func:`.system.rebuild_budget`) is deterministic."""
MAX_FACTORS = 2
"""Most sparse LU factors one preconditioner cache (:class:`.system.PreconditionerCache`)
holds, the last built: before a build the older ones are dropped from it (:func:`make_room`).
Each holds L and U, 0.96 GB on the 100k ellipsoid, and pseudo-time steps ask for one per
shift level: kept for every level (four, :data:`.preconditioner.MAX_KEPT`), the 100k Newton
run peaked at 9.9 GB RSS. Two serve pseudo-time steps that alternate between two levels."""
SOLVE_WORK = 2.2e-3
"""The cost of one factor entry in the two triangular solves of an application, in the
same units (87 ms for 79.8M entries there: 1.09 ns each)."""


@dataclass
class SparseLU:
    """M f = (J(u) − s)^{-1} f by the sparse LU of the assembled J; ``info`` records the
    colors, the matrix's and the factors' entries, their memory and the build's times."""

    apply: object
    seconds: float
    info: dict = field(default_factory=dict)
    build_iterations: float = 0.0
    """The build's counted cost in Krylov iterations (one JVP and one application of
    M each): ``info["build_work"] / (1 + info["apply_work"])``, the weight the rebuild
    rule gives it (:func:`.system.rebuild_budget`)."""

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


RING_REACH = 2
"""Cells of a ring next to a pole within this many θ1 steps of a cell, or of the cell
across the pole from it, are its local neighbours (the stencils of Δ and of the central
differences across the pole); the rest of the ring reaches it through the disc only."""
EXTRA_PROBES = 4
"""Random probes beyond the unknowns of the ring rows' least squares (module docstring)."""
RING_RTOL = 1e-10
"""A ring row's least squares must fit its probes to this relative residual."""


@dataclass
class _Rings:
    """The probing of :func:`_ring_probing`: S_loc's entries by color (as :func:`_probing`),
    the ring rows' local columns, and the rings with their disc functionals."""

    rows: Array
    cols: Array
    colors: Array
    groups: list
    ring_rows: Array  # flat indices of the rows of both rings
    ring_pole: Array  # the pole (0, 1) of each
    local: list  # the S_loc columns of each ring row
    discs: list  # per pole: (ring cells, disc rows of P and Q)
    widest: int  # the most S_loc columns of a ring row


def _local_pattern(system, discs) -> scipy.sparse.csr_matrix:
    """S with the ring rows' entries in their own ring kept only within RING_REACH of the
    cell or of the cell across the pole (S_loc: what the ring couples by stencils)."""
    pattern = nonlinear_pattern(system).tocoo()
    n1 = system.shape[0]
    ring_of = -np.ones(system.size, np.int64)
    for pole, (cells, _) in enumerate(discs):
        ring_of[cells] = pole
    same = (ring_of[pattern.row] >= 0) & (ring_of[pattern.row] == ring_of[pattern.col])
    n2 = system.shape[1]
    offset = (pattern.col // n2 - pattern.row // n2) % n1  # θ1 steps (C order: i n2 + j)
    near = np.minimum(offset, n1 - offset) <= RING_REACH
    across = (offset - n1 // 2) % n1
    near |= np.minimum(across, n1 - across) <= RING_REACH
    keep = ~same | near
    local = scipy.sparse.csr_matrix(
        (np.ones(int(keep.sum())), (pattern.row[keep], pattern.col[keep])), shape=pattern.shape
    )
    local.sort_indices()
    return local


def _ring_probing(system) -> _Rings | None:
    """The probing of the pole-disc grids (None where the grid has no such disc): S_loc
    colored (the rings' columns no longer a color each), cached per grid family."""
    operators = system.grid.operators
    used = {"metric"} | (set(operators.built_tensors()) & set(TENSORS))
    if not hasattr(operators, "pole_discs"):
        return None
    discs = operators.pole_discs(sorted(used))
    if not discs:
        return None
    cache = _PROBING.setdefault(operators, {})
    key = ("rings", frozenset(used))
    if key not in cache:
        local = _local_pattern(system, discs)
        colors = column_colors(local)
        coo = local.tocoo()
        order = np.argsort(colors[coo.col], kind="stable")
        rows, cols = coo.row[order].astype(np.int64), coo.col[order].astype(np.int64)
        bounds = np.searchsorted(colors[cols], np.arange(int(colors.max()) + 2))
        groups = [np.arange(bounds[k], bounds[k + 1]) for k in range(len(bounds) - 1)]
        ring_rows = np.concatenate([cells for cells, _ in discs])
        ring_pole = np.concatenate([np.full(len(c), k) for k, (c, _) in enumerate(discs)])
        columns = [local.indices[local.indptr[r] : local.indptr[r + 1]] for r in ring_rows]
        widest = max(len(c) for c in columns)
        cache[key] = _Rings(
            rows, cols, colors, groups, ring_rows, ring_pole, columns, discs, widest
        )
    return cache[key]


def _orthonormal_rows(rows: Array) -> Array:
    """An orthonormal basis (rows) of the span of ``rows`` (each scaled to unit length
    first; directions below 1e-12 of the largest dropped)."""
    norms = np.linalg.norm(rows, axis=1)
    rows = rows[norms > 0] / norms[norms > 0, None]
    if not len(rows):
        return rows
    _, values, right = np.linalg.svd(rows, full_matrices=False)
    return right[values > 1e-12 * values[0]]


def ring_nonlinear_matrix(system, u: Array) -> scipy.sparse.csr_matrix | None:
    """N'(u) on a grid whose pole discs couple the rings next to the poles, by
    C + m JVPs instead of n_θ1 + C (module docstring, "The rings"); None where the grid
    has no such discs or a ring row's least squares does not fit its probes."""
    rings = _ring_probing(system)
    if rings is None:
        return None
    u = np.asarray(u, dtype=float).reshape(system.shape)
    pde, grid, n = system.pde, system.grid, system.size
    operators = grid.operators

    def jvp(v: Array) -> tuple[Array, list]:
        with operators.recording_cross_weights() as records:
            value = np.asarray(pde.nonlinear_jvp(u, v.reshape(system.shape), grid), dtype=float)
        return value.ravel(), records

    _, base = jvp(np.zeros(n))  # the weights at v = 0
    count = int(rings.colors.max()) + 1
    # unknowns of a ring row: its S_loc entries and ≤ 2 + len(base) functionals' weights
    extra = max(0, rings.widest + 2 + len(base) - count) + EXTRA_PROBES
    probes = [(rings.colors == k).astype(float) for k in range(count)]
    rng = np.random.default_rng(20231)
    probes += [rng.standard_normal(n) for _ in range(extra)]
    values, weights = [], np.zeros((len(base), n))
    for k, probe in enumerate(probes):
        value, records = jvp(probe)
        if len(records) != len(base):
            return None
        if k < count:  # w(v) − w(0) = φ v on the cells of this color: φ there
            mask = rings.colors == k
            for q, ((_, w), (_, w0)) in enumerate(zip(records, base, strict=True)):
                if w is not None:
                    weights[q, mask] = (w - (0.0 if w0 is None else w0)).ravel()[mask]
        values.append(value)
    values = np.array(values)  # (probes, n)
    data = np.empty(len(rings.rows))
    for k, group in enumerate(rings.groups):
        data[group] = values[k, rings.rows[group]]
    outside = ~np.isin(rings.rows, rings.ring_rows)
    rows, cols, entries = [rings.rows[outside]], [rings.cols[outside]], [data[outside]]
    stack = np.array(probes)  # (probes, n)
    for pole, (cells, disc) in enumerate(rings.discs):
        basis = _orthonormal_rows(np.vstack([disc, weights[:, cells]]))
        functionals = stack[:, cells] @ basis.T  # (probes, K)
        for index in np.flatnonzero(rings.ring_pole == pole):
            r, local = rings.ring_rows[index], rings.local[index]
            design = np.hstack([stack[:, local], functionals])
            target = values[:, r]
            x, *_ = np.linalg.lstsq(design, target, rcond=None)
            if np.linalg.norm(design @ x - target) > RING_RTOL * max(
                np.linalg.norm(target), 1e-300
            ):
                return None
            rows += [np.full(len(local) + len(cells), r)]
            cols += [local, cells]
            entries += [x[: len(local)], basis.T @ x[len(local) :]]
    matrix = scipy.sparse.csr_matrix(
        (np.concatenate(entries), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)
    )
    matrix.eliminate_zeros()
    return matrix, count + extra + 1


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
    ringed = ring_nonlinear_matrix(system, u)
    if ringed is not None:
        matrix = (linear_matrix(system) + ringed[0]).tocsr()
        error = system.norm((matrix @ probe.ravel()).reshape(system.shape) - exact)
        if error <= CHECK_RTOL * system.norm(exact):
            return matrix, ringed[1]
    for power in (1, 2):
        matrix = (linear_matrix(system) + nonlinear_matrix(system, u, power)).tocsr()
        error = system.norm((matrix @ probe.ravel()).reshape(system.shape) - exact)
        if error <= CHECK_RTOL * system.norm(exact):
            colors = _probing(system, power)[2]
            return matrix, int(colors.max()) + 1
    return None


_BUILT: list = []
"""(weak reference to the cache, its key, weak reference to the SparseLU) of every build,
oldest first (:func:`make_room`)."""


def make_room(cache) -> None:
    """Drop from ``cache`` (a :class:`.system.PreconditionerCache`) the sparse LU factors
    built for it but the :data:`MAX_FACTORS` − 1 last ones, so that with the one about to
    be built it holds at most :data:`MAX_FACTORS`; other preconditioners stay. The garbage
    collector then frees them (a kept preconditioner may refer to itself, so dropping it
    frees nothing until a collection), and the ones the cache replaced since."""
    gc.collect()
    _BUILT[:] = [entry for entry in _BUILT if entry[0]() is not None and entry[2]() is not None]
    mine = [entry for entry in _BUILT if entry[0]() is cache]
    for entry in mine[: max(0, len(mine) - (MAX_FACTORS - 1))]:
        cache.pop(entry[1], None)
        _BUILT.remove(entry)
    gc.collect()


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
    cache = getattr(system, "preconditioners", None)
    if cache is not None:
        make_room(cache)  # older factors go before this build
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

    lower = lu.L  # (copies: one at a time)
    column_counts = np.diff(lower.indptr).astype(float)
    entries = lower.nnz
    del lower
    upper = lu.U
    row_counts = np.bincount(upper.indices, minlength=upper.shape[0]).astype(float)
    entries += upper.nnz
    del upper
    flops = float(column_counts @ row_counts)  # Σ_k |L_{:k}| |U_{k:}|
    build_work = colors + 1 + FACTOR_WORK * flops / n
    apply_work = SOLVE_WORK * entries / n
    info = {
        "colors": colors,
        "matrix_entries": int(matrix.nnz),
        "factor_entries": int(entries),
        "factor_bytes": int(entries * (8 + 4)),
        "assembly_s": assembly,
        "factor_s": factor,
        "border": k,
        "shift": s,
        "factor_flops": flops,
        "build_work": build_work,
        "apply_work": apply_work,
    }
    iterations = build_work / (1.0 + apply_work)
    built = SparseLU(apply, time.perf_counter() - started, info, iterations)
    if cache is not None:  # the key the cache keeps it under (.system.SteadySystem)
        _BUILT.append((weakref.ref(cache), None if shift is None else s, weakref.ref(built)))
    return built
