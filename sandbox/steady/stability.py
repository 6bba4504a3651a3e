r"""Stability of a steady state: the leading eigenvalues of J(u), matrix-free.

The models are gradient flows, so J(u) = −Hess E is self-adjoint for the area inner
product (up to the grid's aliasing): its eigenvalues are real, bounded above, and
unbounded below (−γ2μ² on short scales). The leading (rightmost) ones decide stability.
Two eigensolvers, both on vectors kept in the range of the grid's projection P (where J
acts; on the sphere the grid holds more values than coefficients, and rounding outside
that range would grow into a spurious null space):

- **Davidson** (:func:`_davidson`; the default where it applies): a block of k + guard vectors,
  Rayleigh–Ritz on VᵀJV, expanded each round by M r, r = Jx − θx the residuals of the
  unconverged Ritz pairs and M ≈ (J − σ)^{-1} the two-level preconditioner of
  :mod:`.preconditioner` at a shift σ right of the spectrum. M r is the shift-invert
  direction without its inner solve: each round costs one M and one J per vector, where
  shift-invert Arnoldi needs a GMRES solve to 1e-11 (20–40 of each). Started from the
  eigenvectors of a nearby state (the previous point of a branch), it converges in a few
  rounds, and σ is placed from the start's Ritz values (a kept M whose shift is close
  enough serves: :func:`_shift_right_of`). Rayleigh–Ritz needs J self-adjoint in the
  grid's weights, which holds on Gauss rings, Fourier grids and finite volumes, not on
  the sphere's uniform rings (:func:`self_adjoint`).
- **Arnoldi** (ARPACK through scipy.sparse.linalg.eigs) on the shift-invert transform

      T = (J − σ)^{-1} P,   ν = 1/(λ − σ),

  with σ to the right of the spectrum: the eigenvalues closest to σ are then the
  rightmost, they are the largest |ν|, and the stiff short-scale modes map to ν ≈ 0
  (a Cayley transform would map them to |C| ≈ 1, among the marginal modes; exp(τJ)
  would be exact only to the time steps' error). Each application of T is a GMRES solve
  of (J − σ)x = b preconditioned by M, to ``inner_tol``. It is exact at once on the flat
  state (M = (L − σ)^{-1} there), and serves where Davidson does not apply or stalls.

Arnoldi's σ starts at the preconditioner's shift s = max(σ_max, 0) + scale (above the
spectrum of L by the linear part's size); if an eigenvalue is found within scale/2 of σ,
σ moves to it + scale. Davidson's σ lies :data:`MARGIN` × scale right of the largest
Ritz value (0 at first), close enough to separate the leading eigenvalues.

Measured (one BLAS thread, load 8–10 on 2 cores, k = 8, the same eigenvalues to 1e-8
× scale from both):

| state | Arnoldi | Davidson |
| --- | --- | --- |
| SH hexagons, R = 8 sphere, 64 × 32 Gauss rings | 4.5 s, 9783 products with J | 0.2 s, 682 |
| Table I hexagons, R = 40 h, Σe = 0.3, 192 × 96 Gauss rings | 316 s, 12530 | 16.7 s, 404 |
| quickstart hexagons, Σe = 0.6, same grid (benchmark, load 3–5) | 439 s, 11277 | 24.5 s, 839 |
| flat R = 7.5 sphere, k = 20 (multiplicities 15 and 13) | 1.0 s | 0.56 s |

Accuracy: every eigenvalue comes with the residual ‖Jv − λv‖/‖v‖ of its eigenvector
(area norms, exact J), against which |λ| can be read.

Symmetry modes are eigenvalues with |λ| ≤ max(``zero_tol`` × scale, twice the spread
the grid gives the symmetry directions, :func:`symmetry_spread`) whose eigenvector lies
in span{G_k u} (:mod:`.symmetry`) to ``symmetry_tol``, the nearest ones, one per
direction of the span (:func:`_symmetry_modes`); they are reported apart, and the
unstable count excludes them. An eigenvalue counts as unstable where Re λ exceeds its own
residual (the bound on its error), and at least :data:`RESOLVED_TOL` × scale.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pde
import scipy.linalg
import scipy.sparse.linalg

from .newton import bordered_solve
from .symmetry import symmetry_directions
from .system import SteadySystem, one_blas_thread

Array = np.ndarray
logger = logging.getLogger(__name__)

ZERO_TOL = 1e-5
"""|λ| below this × the linear scale may be a symmetry mode's (with its eigenvector in
span{G u}: :data:`SYMMETRY_TOL`)."""
RESOLVED_TOL = 1e-9
"""An eigenvalue counts as unstable where Re λ exceeds its residual ‖Jv − λv‖/‖v‖ and
this × the linear scale (Davidson's default accuracy). J is self-adjoint in the area
inner product, so the residual bounds the eigenvalue's error: such a λ is positive beyond
doubt. The count used ZERO_TOL × scale before, which at R = 80 h is 3.3e-7: the ring
state on 576 × 288 then counted as stable at Σe = 0.820 with its pair at +8.6e-8 (resolved
to ~1e-11), and the window where that pair is negative (within ±3e-7 of zero) could not be
told from the points on each side of it."""
SYMMETRY_TOL = 0.3
"""An eigenvector within this (relative distance) of span{G u}, with |λ| ≤ max(ZERO_TOL ×
scale, 2 × :func:`symmetry_spread`), may be a symmetry mode; of those, the ones nearest
span{G u}, one per direction of it, are (:func:`_symmetry_modes`). Aliasing moves the
rotation modes' eigenvectors off span{G u} as the pattern grows: 1.5 % at R = 40 h on
192 × 96 at Σe = 0.3, 5.7–11.7 % at Σe = 2.9 (amplitude 3.3 h), while the lattice's soft
modes beside them lie at distance 1.000; at 0.05 two rotation modes counted as unstable
there and made a spurious branch point at Σe = 2.55."""


class DavidsonError(RuntimeError):
    """Davidson did not converge (``method="auto"`` then runs Arnoldi). ``leading``: how
    many of the rightmost wanted Ritz pairs had converged, in order, when it stopped;
    ``ritz``: the block's Ritz vectors then (grid values), from which a wider block starts
    (:func:`_davidson_widening`), and ``values`` their Ritz values (rightmost first)."""

    def __init__(
        self,
        message: str,
        leading: int = 0,
        ritz: Array | None = None,
        values: Array | None = None,
    ):
        super().__init__(message)
        self.leading = leading
        self.ritz = ritz
        self.values = values


@dataclass
class Stability:
    """The leading eigenvalues of J at a steady state.

    Attributes:
        eigenvalues: the k leading eigenvalues, real part descending.
        residuals: ‖Jv − λv‖/‖v‖ of each.
        eigenvectors: the eigenvectors (grid values, complex), ``(k, n1, n2)``.
        symmetry: True where the eigenpair is a symmetry mode.
        multiplicities: (eigenvalue, count) of the clusters of equal eigenvalues.
        unstable_modes: eigenvalues with Re λ > 0 beyond its error that are not
            symmetry modes (:meth:`counted`).
        symmetry_modes: eigenpairs identified as symmetry modes.
        complete: False where every computed eigenvalue is unstable (the count is then a
            lower bound: ask for more).
        sigma: the shift σ of the transform.
        scale: the linear part's size (what zero is measured against).
        method: the eigensolver that ran (``davidson`` or ``arnoldi``).
        products: its products with J (those inside the preconditioner not counted).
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
    method: str = ""
    products: int = 0

    def counted(self) -> Array:
        """Which eigenpairs the unstable count holds: Re λ above max(residual,
        :data:`RESOLVED_TOL` × scale), and not a symmetry mode."""
        bound = np.maximum(self.residuals, RESOLVED_TOL * self.scale)
        return (self.eigenvalues.real > bound) & ~self.symmetry


def clusters(values: Array, tol: float) -> list[tuple[complex, int]]:
    """(mean, count) of groups of values within ``tol`` of their neighbours (ordered)."""
    groups: list[list[complex]] = []
    for value in values:
        if groups and abs(value - groups[-1][-1]) <= tol:
            groups[-1].append(value)
        else:
            groups.append([value])
    return [(complex(np.mean(g)), len(g)) for g in groups]


METHODS = ("auto", "davidson", "arnoldi")
"""Eigensolvers of :func:`stability` (module docstring); "auto" is Davidson where the
linear part is self-adjoint in the grid's weights (:func:`self_adjoint`), and Arnoldi
elsewhere or where Davidson stalls for k and for a wider block (:func:`_davidson_widening`)."""
STALL_ROUNDS = 40
"""Davidson stops (:class:`DavidsonError`) where this many rounds did not halve its
largest wanted residual. That happens where k cuts a tight cluster: the quickstart
hexagons with k = 6 (five eigenvalues within 1.3e-4 × scale from the 4th on), where
Davidson then asks for as many as its block held (:func:`_davidson_widening`; with k = 8
it converges at once: 24.5 s against Arnoldi's 439 s)."""
SELF_ADJOINT_TOL = 1e-10
"""|⟨x, Ly⟩ − ⟨Lx, y⟩| / (‖x‖ ‖Ly‖) below this: the grid's weights make L self-adjoint."""


@one_blas_thread
def stability(
    pde_model,
    state: pde.ScalarField,
    k: int = 6,
    *,
    system: SteadySystem | None = None,
    method: str = "auto",
    start: Array | None = None,
    inner_tol: float = 1e-11,
    tol: float | None = None,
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
        method: ``"davidson"`` (block Davidson preconditioned by M ≈ (J − σ)^{-1}),
            ``"arnoldi"`` (ARPACK on the shift-invert transform) or ``"auto"`` (Davidson
            where :func:`self_adjoint`, else Arnoldi).
        start: eigenvectors of a nearby state (grid values, ``(m, n1, n2)``, complex
            allowed) to start from: along a branch the previous point's (Davidson only).
        inner_tol: GMRES tolerance of each shift-invert solve (Arnoldi).
        tol: Davidson: the eigenpairs' residual ‖Jv − λv‖/‖v‖ relative to the linear
            scale (default 1e-9); Arnoldi: ARPACK's tolerance on the Ritz values of T
            (default 1e-10).
        zero_tol, symmetry_tol: see :data:`ZERO_TOL`, :data:`SYMMETRY_TOL`.
        seed: of the random start vectors.
    """
    if method not in METHODS:
        msg = f"method: {method!r} is not one of {', '.join(METHODS)}"
        raise ValueError(msg)
    system = system or SteadySystem(pde_model, state.grid)
    u = system.project(state.data)
    exact = system.jacobian(u)
    products = [0]

    def jacobian(v: Array) -> Array:
        products[0] += 1
        return exact(v)

    _, scale = system.linear_extent
    n = system.size
    k = int(min(k, n - 2))
    rng = np.random.default_rng(seed)
    fallback = method == "auto"
    if method == "auto":
        method = "davidson" if self_adjoint(system) else "arnoldi"
    if method == "davidson":
        wanted = (1e-9 if tol is None else tol) * scale
        try:
            eigenvalues, vectors, sigma = _davidson_widening(
                system, u, jacobian, k, start, wanted, rng
            )
        except DavidsonError:
            if not fallback:
                raise
            method = "arnoldi"
    if method == "arnoldi":
        wanted = 1e-10 if tol is None else tol
        eigenvalues, vectors, sigma = _arnoldi(
            system, u, jacobian, k, start, inner_tol, wanted, rng
        )
    order = np.argsort(-eigenvalues.real, kind="stable")
    eigenvalues, vectors = eigenvalues[order], vectors[order]
    count = products[0]
    residuals = np.array(
        [_residual(system, exact, lam, v) for lam, v in zip(eigenvalues, vectors, strict=True)]
    )
    directions, _ = symmetry_directions(system, u)
    zero = max(zero_tol * scale, 2 * symmetry_spread(system, exact, directions))
    symmetric = _symmetry_modes(system, eigenvalues, vectors, directions, zero, symmetry_tol)
    found = Stability(
        eigenvalues=eigenvalues,
        residuals=residuals,
        eigenvectors=vectors,
        symmetry=symmetric,
        multiplicities=clusters(eigenvalues, 1e-6 * scale),
        symmetry_modes=int(symmetric.sum()),
        sigma=float(sigma),
        scale=float(scale),
        method=method,
        products=count,
    )
    found.unstable_modes = int(np.sum(found.counted()))
    found.complete = found.unstable_modes < len(eigenvalues)
    return found


def _symmetry_modes(system, eigenvalues, vectors, directions, zero, tol) -> Array:
    """Which eigenpairs are symmetry modes: |λ| ≤ ``zero``, the eigenvector within ``tol`` of
    span{G u}, and at most as many as span{G u} has directions, the nearest ones (a
    rotation mode mixed with a soft mode of the pattern shows as two vectors near the span;
    the span holds only its own number of modes)."""
    distances = np.array([_distance(system, v, directions) for v in vectors])
    candidates = [
        i for i, lam in enumerate(eigenvalues) if abs(lam) <= zero and distances[i] <= tol
    ]
    chosen = sorted(candidates, key=lambda i: distances[i])[: len(directions)]
    symmetric = np.zeros(len(eigenvalues), dtype=bool)
    symmetric[chosen] = True
    return symmetric


def self_adjoint(system: SteadySystem, seed: int = 0) -> bool:
    """Whether the linear part P L P is self-adjoint in the grid's weights (to
    :data:`SELF_ADJOINT_TOL`), probed with two random vectors of the range of P: true
    where the weights integrate products of represented fields exactly (Gauss–Legendre
    rings, Fourier grids, the finite volumes), false on the sphere's uniform (Fejér)
    rings, where products of degree above n_θ2 are not integrated exactly and J is
    self-adjoint only to about 1e-4 (Davidson's Rayleigh–Ritz then stagnates near that
    level; Arnoldi does not need the symmetry)."""
    rng = np.random.default_rng(seed)
    linear = system.jacobian(np.zeros(system.shape))
    x, y = (system.project(rng.standard_normal(system.shape)) for _ in range(2))
    image = linear(y)
    defect = abs(system.inner(x, image) - system.inner(linear(x), y))
    return defect <= SELF_ADJOINT_TOL * system.norm(x) * system.norm(image)


def _arnoldi(system, u, jacobian, k, start, inner_tol, tol, rng) -> tuple[Array, Array, float]:
    """ARPACK on T = (J − σ)^{-1}P (module docstring): eigenvalues and grid eigenvectors.
    ARPACK starts from one vector: the sum of the ``start`` eigenvectors (normalised) and
    a random one a thousandth of its size, or a random one."""
    _, scale = system.linear_extent
    sigma = system.shift
    n = system.size
    noise = system.to_krylov(system.project(rng.standard_normal(system.shape)))
    start_vector = noise
    if start is not None and len(start):
        parts = [system.to_krylov(system.project(v.real)) for v in start]
        combined = sum(p / (np.linalg.norm(p) or 1.0) for p in parts)
        start_vector = combined + 1e-3 * noise * np.linalg.norm(combined) / np.linalg.norm(noise)
    for _ in range(4):
        preconditioner = system.preconditioner(u, sigma)

        def shifted(v: Array, sigma: float = sigma) -> Array:
            return jacobian(v) - sigma * v

        def inverse(b: Array, shifted=shifted, preconditioner=preconditioner) -> Array:
            rhs = system.project(system.from_krylov(b))  # T = (J − σ)^{-1} P
            x = bordered_solve(system, shifted, rhs, None, inner_tol, preconditioner).delta
            return system.to_krylov(x)

        nu, vectors = _deflated_eigs(inverse, n, k, start_vector, tol)
        eigenvalues = sigma + 1.0 / nu
        top = float(np.max(eigenvalues.real))
        if top < sigma - 0.5 * scale:
            break
        sigma = top + scale
    grid_vectors = np.array([_grid_vector(system, vectors[:, i]) for i in range(len(nu))])
    return eigenvalues, grid_vectors, sigma


def _grid_vector(system: SteadySystem, x: Array) -> Array:
    """A complex Krylov-coordinate vector as complex grid values."""
    return system.from_krylov(x.real) + 1j * system.from_krylov(x.imag)


def _davidson(system, u, jacobian, k, start, tol, rng) -> tuple[Array, Array, float]:
    """Block Davidson for the k rightmost eigenvalues of J (module docstring).

    The basis V (Krylov coordinates, orthonormal, in the range of P) starts from ``start``
    and random vectors, k + :data:`GUARD` columns in all (a block holds as many copies of
    a multiple eigenvalue as it has columns); W = JV. Each round takes the Ritz pairs of
    VᵀW (not symmetric: J is self-adjoint only up to the grid's aliasing), and expands V by
    M r of the unconverged wanted ones (r = Jx − θx, M ≈ (J − σ)^{-1} the preconditioner
    at a shift σ right of the spectrum: the shift-invert direction without an inner
    solve). Above :data:`MAX_BASIS` blocks V restarts from the Ritz vectors (W follows
    without new products). Converged: every wanted residual ≤ ``tol``."""
    _, scale = system.linear_extent
    block = _block(k)
    sigma = precondition = None  # σ from the first round's Ritz values (a warm start's)

    def krylov(f: Array) -> Array:
        return system.to_krylov(system.project(f))

    def krylov_project(x: Array) -> Array:
        return krylov(system.from_krylov(x))

    def apply(columns: Array) -> Array:
        return np.stack([system.to_krylov(jacobian(system.from_krylov(c))) for c in columns.T], 1)

    seeds = [] if start is None else [krylov(p) for v in start for p in (v.real, v.imag)]
    seeds = [s for s in seeds if np.any(s)]
    count = max(block, len(seeds) + GUARD)  # a warm start still gets fresh directions
    seeds += [krylov(rng.standard_normal(system.shape)) for _ in range(count - len(seeds))]
    basis = _orthonormal(np.stack(seeds, 1), None, krylov_project)
    image = apply(basis)
    projected = basis.T @ image
    history: list[float] = []
    for _ in range(MAX_ROUNDS):
        theta, coefficients = _ritz(projected, block)
        ritz, images = basis @ coefficients, image @ coefficients
        wanted = theta[:k]
        residuals = images[:, :k] - ritz[:, :k] * wanted
        norms = np.linalg.norm(residuals, axis=0) / np.linalg.norm(ritz[:, :k], axis=0)
        if np.all(norms <= tol):
            break
        history.append(float(np.max(norms)))
        logger.debug(
            "Davidson round %d: basis %d, leading %s, residuals/scale %s",
            len(history),
            basis.shape[1],
            np.array2string(wanted.real / scale, formatter={"float_kind": "{:.4e}".format}),
            np.array2string(norms / scale, formatter={"float_kind": "{:.1e}".format}),
        )
        if len(history) > STALL_ROUNDS and history[-1] > 0.5 * history[-1 - STALL_ROUNDS]:
            break
        top = max(float(np.max(wanted.real)), 0.0)  # J ≤ 0 on a stable state
        if sigma is None or top > sigma - 0.5 * MARGIN * scale:
            sigma = _shift_right_of(system, top)  # σ stays right of the spectrum, and close
            precondition = system.preconditioner(u, sigma)
        corrections = []
        for i in np.flatnonzero(norms > tol):
            for part in (residuals[:, i].real, residuals[:, i].imag):
                if np.any(part):
                    corrections.append(krylov(precondition(system.from_krylov(part))))
        if basis.shape[1] + len(corrections) > MAX_BASIS * block:
            # thick restart: V ← V Q, Q an orthonormal basis of the Ritz coefficients (real
            # and imaginary parts), so that W = JV and VᵀW follow without products with J
            kept = _orthonormal(_real_columns(coefficients), None)
            basis, image, projected = basis @ kept, image @ kept, kept.T @ projected @ kept
        added = _orthonormal(np.stack(corrections, 1), basis, krylov_project)
        more = apply(added)
        projected = np.block([[projected, basis.T @ more], [added.T @ image, added.T @ more]])
        basis = np.concatenate([basis, added], 1)
        image = np.concatenate([image, more], 1)
    if not np.all(norms <= tol):
        msg = (
            f"Davidson did not converge in {len(history)} rounds (eigenpair residuals "
            f"{np.max(norms) / scale:.2g} × scale, wanted {tol / scale:.2g}); "
            "use method='arnoldi'"
        )
        order = np.argsort(-wanted.real, kind="stable")
        leading = int(np.argmin(np.append(norms[order] <= tol, False)))
        block_vectors = np.array([_grid_vector(system, ritz[:, i]) for i in range(ritz.shape[1])])
        raise DavidsonError(msg, leading, block_vectors, theta)
    vectors = np.array([_grid_vector(system, ritz[:, i]) for i in range(k)])
    if sigma is None:  # converged on the start: no correction needed a shift
        sigma = _shift_right_of(system, max(float(np.max(theta[:k].real)), 0.0))
    return theta[:k], vectors, sigma


def _shift_right_of(system: SteadySystem, top: float) -> float:
    """Davidson's σ for the rightmost Ritz value ``top``: a kept preconditioner's shift
    between top + MARGIN/2 and top + :data:`SHIFT_WINDOW` × MARGIN (× scale), which
    costs no build, else top + MARGIN × scale. Along an unstable branch the rightmost
    eigenvalue moves by about MARGIN/4 × scale a point, beyond a kept shift's
    :data:`.system.SHIFT_RTOL`: each point rebuilt Davidson's M (at R = 60 h, 288 × 144, a
    2.5 s band build; products 35 ms each, 69–77 a point before and after)."""
    _, scale = system.linear_extent
    wanted = top + MARGIN * scale
    low, high = top + 0.5 * MARGIN * scale, top + SHIFT_WINDOW * MARGIN * scale
    kept = [s for s in system.preconditioners if s is not None and low <= s <= high]
    return min(kept, key=lambda s: abs(s - wanted)) if kept else wanted


def _davidson_widening(system, u, jacobian, k, start, tol, rng) -> tuple[Array, Array, float]:
    """:func:`_davidson` for k, and where it stalls with its leading pairs converged, for
    k′ > k (the k rightmost of those): a k that cuts a cluster of nearly equal eigenvalues
    (the icosahedral lattices' multiplets of 3, 4 and 5, split by 1e-4 of their value on
    Gauss rings) leaves the cut cluster's Ritz vectors unconverged, while a block that
    ends where the cluster ends holds all of it. k′ is the end of the stalled pair's
    cluster among the stalled block's Ritz values (:func:`_cluster_end`), or as many as
    the block held where that cluster ends within k: asking for the whole block can cut
    the next cluster (at the R = 60 h unstable hexagons, Σe = 0.0398, k = 8 cut a
    quadruplet at 0.018252 × scale and k′ = 12 the multiplet after it at 0.017636: both
    stalled, and Arnoldi took 28,700 products, 340 s). The wider block starts from the
    stalled block's Ritz vectors: the converged pairs and the cut cluster's are nearly
    there (at the R = 60 h hexagons' branch point, Σe = −0.1021: 373 products from the
    branch's previous eigenvectors). Raises DavidsonError where both stall, or where no pair
    converged (the flat state, where M is the exact (L − σ)^{-1} and the corrections add
    nothing new: Arnoldi's case)."""
    try:
        return _davidson(system, u, jacobian, k, start, tol, rng)
    except DavidsonError as error:
        wider = min(_block(k), system.size - 2)  # as many as the stalled block held
        if error.values is not None and error.leading < len(error.values):
            _, scale = system.linear_extent
            end = _cluster_end(error.values, error.leading, scale)
            wider = end if end > k else wider
        if wider <= k or error.leading == 0:  # nothing converged: not a cut cluster
            raise
        start = error.ritz
    eigenvalues, vectors, sigma = _davidson(system, u, jacobian, wider, start, tol, rng)
    order = np.argsort(-eigenvalues.real, kind="stable")[:k]
    return eigenvalues[order], vectors[order], sigma


CLUSTER_RTOL = 1e-3
"""Ritz values within this × their size (plus 1e-6 × the linear scale) of the stalled one
belong to its cluster: a lattice's multiplets are split by about 1e-4 of their value on
Gauss rings, neighbouring multiplets lie 3 % apart (0.018252 and 0.017636 × scale at
R = 60 h)."""


def _cluster_end(values: Array, index: int, scale: float) -> int:
    """One past the last of ``values`` (rightmost first) in the cluster of ``values[index]``:
    the count that holds that whole cluster."""
    values = np.asarray(values)
    centre = values[index]
    near = np.abs(values - centre) <= CLUSTER_RTOL * abs(centre) + 1e-6 * scale
    end = index
    while end < len(values) and near[end]:
        end += 1
    return int(end)


def _block(k: int) -> int:
    """Davidson's block for k wanted pairs: k + max(:data:`GUARD`, k/2)."""
    return k + max(GUARD, k // 2)


MARGIN = 0.003
"""Davidson's shift σ lies this × the linear scale right of the largest Ritz value (0 at
first): close, so that M r separates the leading eigenvalues. A hexagon lattice's
spectrum is dense just below its symmetry modes (its soft lattice modes: at R = 60 h,
Σe = 0.393, multiplets of 5 at −9.76e-4 × scale with more within 1e-4 of them); a σ far
from them leaves each round a nearly uniform filter. Measured there (k = 8, one thread,
load 4; cold start / started from the eigenvectors of the branch's previous point):
MARGIN 0.2: 66 s, 1429 products / stalled (Arnoldi then took > 5 min); 0.03: 25 s, 456;
0.01: 21 s, 283 / 17 s, 157; 0.003: 15 s, 210 / 11 s, 124 (the same eigenvalues to 1e-9
× scale). At the Arnoldi shift, max(σ_max, 0) + scale, Davidson stalled at residuals of
3e-3 × scale on the R = 40 h hexagons."""
SHIFT_WINDOW = 2.0
"""A kept preconditioner's shift up to this × MARGIN × scale right of the spectrum still
serves Davidson (:func:`_shift_right_of`; MARGIN 0.003 against 0.01 cost 210 against 283
products at R = 60 h, so twice MARGIN costs far less than a build)."""
GUARD = 4
"""Davidson's block holds this many Ritz pairs beyond the k wanted (at least k/2)."""
MAX_BASIS = 6
"""Davidson's basis restarts above this many blocks."""
MAX_ROUNDS = 300
"""Davidson's most expansion rounds."""
DROP = 1e-8
"""A new direction keeping less than this of its norm after orthogonalisation is dropped."""


def _ritz(projected: Array, count: int) -> tuple[Array, Array]:
    """The ``count`` rightmost Ritz values of ``projected`` = VᵀW (real part descending)
    and their coefficients y (unit: the Ritz vectors V y are unit too)."""
    theta, y = np.linalg.eig(projected)
    order = np.argsort(-theta.real, kind="stable")[:count]
    theta, y = theta[order], y[:, order]
    return theta, y / np.linalg.norm(y, axis=0)


def _real_columns(columns: Array) -> Array:
    """Real and imaginary parts of complex columns, side by side (real ones once)."""
    imaginary = [i for i in range(columns.shape[1]) if np.any(columns.imag[:, i])]
    return np.concatenate([columns.real, columns.imag[:, imaginary]], 1)


def _orthonormal(columns: Array, against: Array | None, project=None) -> Array:
    """An orthonormal basis of ``columns`` (mapped by ``project``: onto the range of P,
    where a direction off it is a spurious null space of J), orthogonal to the orthonormal
    ``against``: Gram–Schmidt against it twice, then a column-pivoted QR of what is left,
    each new direction kept only where more than :data:`DROP` of its norm remains (the
    rest is rounding, which normalising would blow up into a direction not orthogonal to
    ``against``), and the kept ones orthogonalised once more, ``project`` applied after
    every pass. Without the pivoting and the projections, a correction dependent on the
    others (the real and imaginary parts of a complex pair's) left its normalised rounding
    in every later direction: directions up to 65 % off the range, at the ring state of
    R = 40 h, Σe = 2.21, a Ritz pair at 0 with Jv ≈ 0 taken for the leading eigenvalue,
    whose sign then steered the location of the crossing before it."""

    def in_range(block: Array) -> Array:
        return block if project is None else np.stack([project(c) for c in block.T], 1)

    columns = in_range(columns)
    against = np.zeros((columns.shape[0], 0)) if against is None else against
    sizes = np.linalg.norm(columns, axis=0)
    for _ in range(2):
        columns = in_range(columns - against @ (against.T @ columns))
    keep = np.linalg.norm(columns, axis=0) > DROP * sizes
    columns, sizes = columns[:, keep], sizes[keep]
    # pivoted: the dependent columns come last, so dropping them leaves the kept ones as
    # they are (unpivoted, a dropped column's normalised rounding was subtracted from
    # every later one)
    q, r, order = scipy.linalg.qr(columns, mode="economic", pivoting=True)
    q = q[:, np.abs(np.diag(r)) > DROP * sizes[order]]
    q = in_range(q - against @ (against.T @ q))
    return np.linalg.qr(q)[0]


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


def symmetry_spread(system: SteadySystem, jacobian, directions: Array) -> float:
    """The largest |eigenvalue| of GᵀJG (G the orthonormal symmetry directions): how far
    from zero the grid puts the symmetry modes. Zero for exact symmetries; on Gauss rings
    the rotations about x and y are symmetries of the continuous equation only (products
    alias): Table I hexagons at R = 40 h on 192 × 96 give 1.5e-4 × scale, their rotation
    eigenvalues 1.9e-5, −5.8e-6, −2.5e-5 × scale (beyond ZERO_TOL: the positive one was
    counted as unstable) with eigenvectors 0.6–1.5 % off span{G u}."""
    if len(directions) == 0:
        return 0.0
    images = [jacobian(g) for g in directions]
    projected = np.array([[system.inner(g, image) for image in images] for g in directions])
    return float(np.max(np.abs(np.linalg.eigvalsh(0.5 * (projected + projected.T)))))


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
