r"""The discrete steady-state problem of a model on a grid: F(u) = 0 and its Jacobian.

A steady state of ∂t u = L u + N(u) is a zero of the discrete evolution rate

    F(u) = P(L u + N(u)),        J(u) v = P(L v + N'(u) v),

P the grid's projection (spherical harmonics: the band limit; identity elsewhere),
N'(u)v the model's exact linearisation (:meth:`~sandbox.models.base.WrinklingPDE.nonlinear_jvp`).
Unknowns live in the range of P (a band-limited u on the sphere): Newton's updates and
the eigenvectors of J are kept there, where J is regular up to the symmetries.

The preconditioner M ≈ (J(u) − s)^{-1} (:meth:`SteadySystem.preconditioner`, used by
Newton's and continuation's bordered steps with s = 0 and by the shift-invert of
:mod:`.stability` with its σ) is, on spherical-harmonic spheres, the two-level one of
:mod:`.preconditioner`: with N'(u)v = Cv + ∇·(D∇v) (C, D probed from the model),

    J_B = Galerkin matrix of J − s on the band B of degrees where N'(u)'s fluctuation is
          not small against the mean operator p(Δ) = L + ⟨C⟩ + ⟨D⟩Δ (dense LU),
    M   = symmetric multiplicative combination of J_B^{-1} on B and (p(μ) − s)^{-1} off B,

kept and reused over Newton steps while u moves by less than REUSE_RTOL and the solves
stay fast. On finite-volume grids it is the sparse LU of J(u) − s itself, J assembled
by colored probing (:mod:`.sparse_jacobian`). Elsewhere (the spectral plane and torus,
meshes), or for a model whose N' is not of that form (or beyond the probing pattern), it
is the inverse of the linear part, shifted,

    M_s = (L − s)^{-1},     s = max(σ_max, 0) + scale,
    σ_max = max_μ (γ0μ − γ2μ² − a) = γ0²/(4γ2) − a (γ0 < 0; −a else),
    scale = γ0²/(4γ2) + |a| (γ2 μ_1² where both vanish, μ_1 Δ's first nonzero eigenvalue),

exact and diagonal in the grid's eigenbasis of Δ (:func:`sandbox.solvers.linear.laplacian_basis`:
spherical harmonics, the plane's FFT, θ1 Fourier × θ2 eigenvectors on the torus, a sparse
LU of the finite volumes elsewhere): L − s ≤ −scale < 0 on every mode, and
J M_s = I + (N'(u) + s) M_s. M_s alone takes 4–26 Krylov iterations per Newton step on
the tests' SH boxes and small spheres (190 on the 128 × 40 torus), but on a Table I
pattern, where N'(u) (the Γ1 uΔ terms, −3cu²) is as large as L on the pattern's band
and J is indefinite there, it fails.

Measured, Krylov iterations per Newton step (one thread; Table I, Σe = 0.6; details in
``benchmarks/steady_newton.py`` and :mod:`.preconditioner`):

- R = 20 h, 128 × 64, hexagons at t = 2000: M_s 43–88, two-level 5–28, the same state
  (tests/test_steady.py);
- quickstart, R = 40 h, 192 × 96, t = 4000 from random data: M_s 600 (the cap) on the
  first two steps; two-level 9, 12, 35, 9, 21 on the damped steps (band l ≤ 72, 5329
  unknowns, two builds of 5 s quiet, 11 s loaded). Newton's line search then stalls at
  ‖F‖/‖u‖ ≈ 2e-4 with either: that state (and the t = 10000 one) is outside Newton's
  basin, which needs a globalisation (pseudo-transient continuation), not a
  preconditioner;
- the same scene from hexagons (t = 4000): M_s 57, 56, 31, 4; two-level 5, 5, 2; both
  stop at the rounding floor ‖F‖/‖u‖ ≈ 7e-10 of that grid (tol 1e-10 is not reached);
- R = 80 h, 576 × 288, hexagons at t = 2000: two-level 3, 6, 4, 5, 24, 12, 6 steps to
  5e-11 (band 24 ≤ l ≤ 80, 5985 unknowns); 121 s with the machine loaded (three builds
  of 25 s), 37 s on a quiet core before the rebuild rule (two builds of 9 s). M_s with
  the same forcing: 22, 23, 22, 21, 205, 100, 92 s loaded, the same state to 6e-6 (a
  point of the same rotation orbit): this state is mild enough for M_s; the two-level
  one saves Krylov iterations (54 against 393) but, loaded, not time.

Norms are the area-weighted ones, ‖f‖² = ∫f² dω with the grid's cell volumes; Krylov
methods work in the coordinates √w f, in which they are Euclidean.
"""

from __future__ import annotations

import functools
import math
from functools import cached_property

import numpy as np
from threadpoolctl import threadpool_limits

from sandbox.solvers.linear import laplacian_basis

Array = np.ndarray

REUSE_RTOL = 0.1
"""A kept preconditioner serves states within this relative RMS of the one it was built at
where no Krylov solve counts its applications (Davidson's corrections: a stale M there
only slows the eigensolver down, unseen) ..."""
KRYLOV_REUSE_RTOL = 0.5
"""... and within this one for a Krylov solve, whose slow solve rebuilds it anyway (the
budget below). At 0.1, a continuation corrector's Newton steps (each moving u by 13–37 %
from the tangent's prediction at R = 60 h) rebuilt the 3 s band preconditioner at every
step, six builds a point; at 0.5 their GMRES counts were the same."""
REBUILD_BASE, REBUILD_PER_DECADE = 6, 4
"""... and only while the Krylov solve since the last request applied it (once per
iteration) at most REBUILD_BASE + REBUILD_PER_DECADE × the decades of residual reduction
it was asked for (its ``tol``): one slow solve rebuilds it. A fresh two-level M takes 7,
17, 30 and 36 iterations to 1e-2, 1e-5, 1e-9 and 1e-10 on the R = 60 h hexagons (budgets
14, 26, 42, 46). The rule was a flat 20, which rebuilt it after every tight solve: five
4.5 s builds per continuation point there, against 15–20 ms an iteration. (A looser
10 + 6 per decade let Newton on the R = 20 h hexagons reach 32 iterations a step.) Not
counting the solve right after a build (it runs at the state M was built at) was tried:
along the R = 60 h unstable hexagons a fresh M takes 55–58 iterations to the tangent's
1e-10 (budget 46) and 29 to a corrector's 3e-6 (28), each rebuilding M for the next
solve; without those rebuilds 7 points there (one thread, resumed from a file) took 45
builds against 62 but 270 CPU s against 259, the kept M's solves slower by as much
(one of 204 iterations)."""
BUILD_SHARE = 0.5
"""... plus this share of the build's own cost in Krylov iterations, where the preconditioner
counts it (:attr:`.sparse_jacobian.SparseLU.build_iterations`: probing colors, the
factorisation's multiply-adds and the solves' factor entries against a JVP, counted, not
timed): a stale M is rebuilt only once one solve has spent half a build on it. The 100k
ellipsoid's LU (39.7G multiply-adds, 80M factor entries: about 250 iterations with
455 probing colors, 95 with the 26 of the pole rings' least-squares probing) is kept
through a 20-iteration solve (the flat rule rebuilt it after 14, an
80 s build); the band preconditioner of the spectral sphere reports none (its rule is the
flat one, unchanged)."""
SHIFT_RTOL = 3e-4
"""A kept preconditioner for a shift s serves shifts within this × the linear scale of it
(Davidson's σ sits 0.003 × scale right of the spectrum and moves with the parameter)."""


def rebuild_budget(tol: float, build_iterations: float = 0.0) -> float:
    """Applications of a kept preconditioner by a solve to ``tol`` that do not rebuild it:
    REBUILD_BASE + REBUILD_PER_DECADE × decades of ``tol`` + BUILD_SHARE ×
    ``build_iterations`` (the build's counted cost in Krylov iterations; 0 where the
    preconditioner reports none)."""
    decades = max(0.0, -math.log10(tol))
    return REBUILD_BASE + REBUILD_PER_DECADE * decades + BUILD_SHARE * build_iterations


class PreconditionerCache(dict):
    """The kept preconditioners, shift ↦ (state, uses, counted M, budget, build cost in
    Krylov iterations); one may
    serve several systems (a continuation's, one per parameter value: M only has to
    approximate J, and J moves little from one step to the next)."""


def one_blas_thread(function):
    """``function`` run with one BLAS thread. The steady-state solvers' dense work is
    vector norms and dot products (GMRES, Gram–Schmidt), tall-skinny products and LU
    solves of at most a few thousand unknowns, where OpenBLAS's threads mostly wait for
    each other: on this 2-core machine under load a 10⁵-vector norm took 30 ms with two
    threads, and a Davidson eigensolve ran 8× slower than with one."""

    @functools.wraps(function)
    def wrapped(*args, **kwargs):
        with threadpool_limits(1, user_api="blas"):
            return function(*args, **kwargs)

    return wrapped


class SteadySystem:
    """F(u) = P(Lu + N(u)), J(u)v and M_s = (L − s)^{-1} of ``pde`` on ``grid``.

    Args:
        pde: a :class:`~sandbox.models.base.WrinklingPDE` with ``nonlinear_jvp``.
        grid: the surface grid.
    """

    def __init__(self, pde, grid, preconditioners: PreconditionerCache | None = None):
        if getattr(pde, "explicit_time_dependence", False):
            msg = f"{type(pde).__name__} depends on time: it has no steady states"
            raise ValueError(msg)
        self.pde = pde
        self.grid = grid
        self.shape = tuple(grid.shape)
        self.size = int(np.prod(self.shape))
        self.weights = np.asarray(grid.cell_volumes, dtype=float) * np.ones(self.shape)
        self.root_weights = np.sqrt(self.weights)
        self.area = float(np.sum(self.weights))
        self.basis = laplacian_basis(grid)
        self.preconditioners = PreconditionerCache() if preconditioners is None else preconditioners

    # --- the problem ------------------------------------------------------------------------
    def project(self, u: Array) -> Array:
        """P u: the part of grid values the discretisation represents."""
        u = np.asarray(u, dtype=float).reshape(self.shape)
        return np.asarray(self.grid.operators.project(u), dtype=float)

    def rate(self, u: Array) -> Array:
        """F(u) = P(L u + N(u)), the model's evolution rate."""
        return self.pde._rate_array(np.asarray(u, dtype=float).reshape(self.shape), self.grid)

    def jacobian(self, u: Array):
        """v ↦ J(u)v = P(L v + N'(u)v) (a function of grid values)."""
        u = np.asarray(u, dtype=float).reshape(self.shape)
        pde, grid = self.pde, self.grid

        def apply(v: Array) -> Array:
            v = np.asarray(v, dtype=float).reshape(self.shape)
            linear = pde.linear_rate(v, grid) + pde.nonlinear_jvp(u, v, grid)
            return self.project(linear)

        return apply

    # --- norms ------------------------------------------------------------------------------
    def inner(self, f: Array, g: Array) -> float:
        """∫ f g dω."""
        return float(np.sum(self.weights * f * g))

    def norm(self, f: Array) -> float:
        """‖f‖ = (∫ f² dω)^{1/2}."""
        return float(np.sqrt(self.inner(f, f)))

    def rms(self, f: Array) -> float:
        """The area-weighted RMS (∫ f² dω / ∫ dω)^{1/2}."""
        return self.norm(f) / np.sqrt(self.area)

    def residual(self, u: Array, rate: Array) -> float:
        """‖F(u)‖/‖u‖ (area-weighted; ‖F‖'s RMS itself where u = 0)."""
        size = self.norm(u)
        return self.norm(rate) / size if size > 0 else self.rms(rate)

    def to_krylov(self, f: Array) -> Array:
        """Grid values → Krylov coordinates √w f (flat)."""
        return (self.root_weights * np.asarray(f, dtype=float).reshape(self.shape)).ravel()

    def from_krylov(self, x: Array) -> Array:
        """Krylov coordinates → grid values f = x/√w."""
        return np.asarray(x, dtype=float).reshape(self.shape) / self.root_weights

    # --- the linear part and its shifted inverse --------------------------------------------
    @cached_property
    def linear_extent(self) -> tuple[float, float]:
        """(σ_max, scale) of the module docstring: L's largest symbol over the grid's
        modes and the linear part's size at the pattern scale."""
        gamma0, gamma2, a = self.pde.linear_coefficients
        if gamma0 < 0:
            top = gamma0**2 / (4 * gamma2) - a
        else:
            top = -a
        scale = gamma0**2 / (4 * gamma2) + abs(a)
        if scale == 0:
            mu1 = self.first_laplacian_eigenvalue()
            scale = gamma2 * mu1**2
        return float(top), float(scale)

    def first_laplacian_eigenvalue(self) -> float:
        """|μ_1|: the smallest nonzero |eigenvalue| of Δ (a bound from the grid's extent
        where the basis has no eigenvalues at hand)."""
        eigenvalues = getattr(self.basis, "eigenvalues", None)
        if eigenvalues is not None:
            magnitudes = np.abs(np.asarray(eigenvalues)).ravel()
            nonzero = magnitudes[magnitudes > 1e-12 * max(float(np.max(magnitudes)), 1e-300)]
            if nonzero.size:
                return float(np.min(nonzero))
        return float((2 * np.pi) ** 2 / self.area)

    @cached_property
    def shift(self) -> float:
        """s of M_s = (L − s)^{-1}: L − s ≤ −scale on every mode."""
        top, scale = self.linear_extent
        return max(top, 0.0) + scale

    def kept_preconditioner(
        self, u: Array, shift: float | None = None, *, tol: float, through=None
    ):
        """(M, refresh) for a Krylov solve to ``tol`` at u: M = :meth:`preconditioner`, and
        where it is a kept one, ``refresh()`` rebuilds it at u (None where M was just built
        here: a rebuild could not help), for :func:`.newton.bordered_solve`'s patience.
        ``through``: a map of linear maps (a subspace's restriction) applied to both."""
        restrict = through or (lambda linear: linear)

        def passed(counted):
            wrapped = restrict(counted)
            if wrapped is not counted:  # a new map: its uncounted M restricted alike
                wrapped.uncounted = restrict(counted.uncounted)
            return wrapped

        # the kept M's themselves, not their ids: a replaced one freed during the call
        # could leave its address (and id) to the new one
        kept = [entry[2] for entry in self.preconditioners.values()]
        counted = self.preconditioner(u, shift, tol=tol)
        if not any(counted is old for old in kept):
            return passed(counted), None
        return passed(counted), lambda: passed(self.preconditioner(u, shift, tol=tol, rebuild=True))

    def preconditioner(
        self,
        u: Array,
        shift: float | None = None,
        *,
        tol: float | None = None,
        rebuild: bool = False,
    ):
        """f ↦ M f ≈ (J(u) − shift)^{-1} f, the preconditioner of every Krylov solve at u
        (Newton's steps and continuation's bordered steps with ``shift`` None, i.e. J
        itself, the shift-invert of :mod:`.stability` with its σ); ``tol``: the relative
        residual the Krylov solve that uses it is asked for (None: not a Krylov solve's,
        Davidson's corrections).

        On a spherical-harmonic sphere the two-level preconditioner of
        :mod:`.preconditioner` (exact Galerkin solve of J − shift on the pattern's band of
        degrees, the mean operator's inverse off it); on finite-volume grids the sparse
        LU of J(u) − shift assembled by colored probing (:mod:`.sparse_jacobian`);
        elsewhere, or where the model's N'(u) is not of the form C v + ∇·(D∇v) (sphere)
        or leaves the probing pattern (fd), the shifted inverse of the linear part
        (L − s)^{-1} (s = :attr:`shift` where ``shift`` is None).

        Building costs (seconds at 576 × 288), so the last one per shift is kept in
        :attr:`preconditioners` (shared by a continuation's systems) and reused while u
        stays within :data:`REUSE_RTOL` (:data:`KRYLOV_REUSE_RTOL` for a Krylov solve;
        relative RMS) of the state it was built at, the
        shift within :data:`SHIFT_RTOL`, and the Krylov solve since the last request
        applied it at most :func:`rebuild_budget` of its ``tol`` and its build's counted
        cost times (an expensive build is kept through slower solves):
        M only has to approximate J(u), and a stale one shows as a slow Krylov solve,
        after which it is rebuilt. ``rebuild``: build it at u whatever is kept."""
        from . import preconditioner as band
        from . import sparse_jacobian

        cache = self.preconditioners
        key = None if shift is None else self._kept_shift(float(shift))
        u = np.asarray(u, dtype=float).reshape(self.shape)
        kept = cache.get(key)
        if kept is not None and not rebuild:
            reference, uses, counted, allowed, cost = kept
            reuse = REUSE_RTOL if tol is None else KRYLOV_REUSE_RTOL
            close = self.rms(u - reference) <= reuse * self.rms(reference)
            if close and uses[0] <= allowed:
                uses[0] = 0
                budget = math.inf if tol is None else rebuild_budget(tol, cost)
                cache[key] = (reference, uses, counted, budget, cost)
                return counted
        built = band.build(self, u, shift)
        if built is None:  # finite volumes: the sparse LU of the assembled J
            built = sparse_jacobian.build(self, u, shift)
        if built is None:  # (L − s)^{-1} is regular only for s ≥ the system's own shift
            built = self.shifted_inverse(None if shift is None else max(shift, self.shift))
        uses = [0]
        cost = float(getattr(built, "build_iterations", 0.0))
        budget = math.inf if tol is None else rebuild_budget(tol, cost)

        def counted(f: Array, built=built, uses=uses) -> Array:
            uses[0] += 1
            return built(f)

        # M itself, uncounted: for the applications that say nothing of its staleness
        # (a bordered solve's M C, :func:`.newton.bordered_solve`)
        counted.uncounted = built

        cache.pop(key, None)  # a near shift's, replaced
        key = None if shift is None else float(shift)
        cache[key] = (u.copy(), uses, counted, budget, cost)
        band.remember(cache, key)
        return counted

    def _kept_shift(self, shift: float) -> float:
        """The kept shift within :data:`SHIFT_RTOL` × scale of ``shift`` (itself if none)."""
        _, scale = self.linear_extent
        kept = [k for k in self.preconditioners if k is not None]
        near = [k for k in kept if abs(k - shift) <= SHIFT_RTOL * scale]
        return min(near, key=lambda k: abs(k - shift)) if near else shift

    def shifted_inverse(self, shift: float | None = None):
        """f ↦ (L − s)^{-1} f on grid values (s: :attr:`shift` if None); the result lies in
        the range of P (the basis keeps only represented modes)."""
        shift = self.shift if shift is None else float(shift)
        gamma0, gamma2, a = self.pde.linear_coefficients
        polynomial = (-a - shift, gamma0, -gamma2)  # p(Δ) = L − s
        basis = self.basis

        def apply(f: Array) -> Array:
            f = np.asarray(f, dtype=float).reshape(self.shape)
            solved = basis.backward(basis.solve(polynomial, basis.forward(f)))
            return np.asarray(np.real(solved), dtype=float).reshape(self.shape)

        return apply
