r"""The discrete steady-state problem of a model on a grid: F(u) = 0 and its Jacobian.

A steady state of ∂t u = L u + N(u) is a zero of the discrete evolution rate

    F(u) = P(L u + N(u)),        J(u) v = P(L v + N'(u) v),

P the grid's projection (spherical harmonics: the band limit; identity elsewhere),
N'(u)v the model's exact linearisation (:meth:`~sandbox.models.base.WrinklingPDE.nonlinear_jvp`).
Unknowns live in the range of P (a band-limited u on the sphere): Newton's updates and
the eigenvectors of J are kept there, where J is regular up to the symmetries.

The preconditioner is the inverse of the linear part, shifted,

    M_s = (L − s)^{-1},     s = max(σ_max, 0) + scale,
    σ_max = max_μ (γ0μ − γ2μ² − a) = γ0²/(4γ2) − a (γ0 < 0; −a else),
    scale = γ0²/(4γ2) + |a| (γ2 μ_1² where both vanish, μ_1 Δ's first nonzero eigenvalue),

exact and diagonal in the grid's eigenbasis of Δ (:func:`sandbox.solvers.linear.laplacian_basis`:
spherical harmonics, the plane's FFT, θ1 Fourier × θ2 eigenvectors on the torus, a sparse
LU of the finite volumes elsewhere). L itself is singular or nearly so (its symbol
crosses 0 at the onset band, and a = 0 makes the constant a null vector), so it is
shifted to the right of its spectrum by the linear part's own size at the pattern scale:
L − s ≤ −scale < 0 on every mode, and J M_s = I + (N'(u) + s) M_s. Measured: 4–26
Krylov iterations per Newton step on the tests' SH boxes and small spheres (up to 61 for
the last, tight step; 190 on the 128 × 40 torus), but at the quickstart's Table I sphere
(R = 40 h, 192 × 96, a t = 4000 state from random data) GMRES reaches its 600-iteration
cap: there N'(u) (the Γ1 uΔ terms, −3cu²) is as large as L on the pattern's band, and a
preconditioner with N's mean coefficients is still to be built.

Norms are the area-weighted ones, ‖f‖² = ∫f² dω with the grid's cell volumes; Krylov
methods work in the coordinates √w f, in which they are Euclidean.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from sandbox.solvers.linear import laplacian_basis

Array = np.ndarray


class SteadySystem:
    """F(u) = P(Lu + N(u)), J(u)v and M_s = (L − s)^{-1} of ``pde`` on ``grid``.

    Args:
        pde: a :class:`~sandbox.models.base.WrinklingPDE` with ``nonlinear_jvp``.
        grid: the surface grid.
    """

    def __init__(self, pde, grid):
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

    def preconditioner(self, u: Array, shift: float | None = None):
        """f ↦ M f ≈ (J(u) − shift)^{-1} f, the preconditioner of every Krylov solve at u
        (Newton's steps with ``shift`` None, the shift-invert of :mod:`.stability` with its
        σ, continuation's bordered steps). Here the shifted inverse of the linear part,
        (L − s)^{-1} with s = :attr:`shift` where ``shift`` is None."""
        return self.shifted_inverse(shift)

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
