r"""Eq. (43) of the seed: the generalized Swift–Hohenberg equation on a sphere.

.. math::

    \partial_t u = \gamma_0 \Delta u - \gamma_2 \Delta^2 u - a u - b u^2 - c u^3
        + \Gamma_1 [(\nabla u)^2 + 2 u \Delta u] + \Gamma_2 [u (\nabla u)^2 + u^2 \Delta u]
    \qquad (43)

is the gradient flow ∂t u = −δE/δu of the energy (Eq. 37)

.. math::

    E = \int d\omega \Big[ \frac{\gamma_0}{2} (\nabla u)^2 + \frac{\gamma_2}{2} (\Delta u)^2
        + \frac{a}{2} u^2 + \frac{b}{3} u^3 + \frac{c}{4} u^4
        + \Gamma_1 (\nabla u)^2 u + \frac{\Gamma_2}{2} (\nabla u)^2 u^2 \Big],
    \qquad (37)

so that dE/dt = −∫(∂t u)² dω ≤ 0. The coefficients are constants (on the sphere
Γ1 = h(1+ν)/(2R) > 0, Γ2 = h(1+ν)/(2R²); Table I in :func:`sandbox.theory.table1`),
so the model runs on the grid of any geometry, with Δ and ∇ that grid's operators.

For stiff solvers the right-hand side splits as ∂t u = L u + N(u) with the linear part
L = γ0Δ − γ2Δ² − a (diagonal where Δ is, see :mod:`.spectral_basis`) and the rest
N(u) = −b u² − c u³ + Γ1[…] + Γ2[…] evaluated on the grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
import pde

from .base import WrinklingPDE
from .coefficients import Coefficients, coefficient

Array = np.ndarray

ILL_POSED = "with gamma2 <= 0 the equation is ill-posed: nothing damps short wavelengths"


@dataclass(frozen=True, kw_only=True)
class Eq43Coefficients(Coefficients):
    """Coefficients of Eq. (43), in its canonical order (lengths in h, times in τ_h)."""

    gamma0: float = coefficient(doc="γ0, coefficient of Δu (negative: wrinkling)")
    gamma2: float = coefficient(1 / 12, "γ2, coefficient of −Δ²u", greater_than=0.0, why=ILL_POSED)
    a: float = coefficient(doc="coefficient of −u")
    b: float = coefficient(0.0, "coefficient of −u²", units="1/h")
    c: float = coefficient(0.0, "coefficient of −u³", units="1/h²")
    Gamma1: float = coefficient(0.0, "Γ1, coefficient of (∇u)² + 2uΔu", units="1/h")
    Gamma2: float = coefficient(0.0, "Γ2, coefficient of u(∇u)² + u²Δu", units="1/h²")


COEFFICIENTS = Eq43Coefficients.names()
"""Names of the coefficients of Eq. (43), in the order of the constructor."""

# name of each term, the coefficient that switches it on, and its piece of the expression
_TERMS = (
    ("laplace", "gamma0", +1, "laplace(u)"),
    ("bilaplace", "gamma2", -1, "bilaplace(u)"),
    ("linear", "a", -1, "u"),
    ("quadratic", "b", -1, "u**2"),
    ("cubic", "c", -1, "u**3"),
    ("Gamma1", "Gamma1", +1, "(gradient_squared(u) + 2 * u * laplace(u))"),
    ("Gamma2", "Gamma2", +1, "(u * gradient_squared(u) + u**2 * laplace(u))"),
)


def in_memory_order(*arrays: Array) -> list[Array]:
    """The arrays (..., n1, n2), their last two axes swapped together where the first is
    stored column-major (as the transforms of spherical-harmonic grids give them): a
    pointwise kernel looping over the last index then runs through memory in order.
    Pointwise results are unchanged. Vertex values (n,) of a mesh come as (1, n) views
    (arrays (..., n) as (..., 1, n))."""
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    if arrays[0].ndim == 1:
        return [a.reshape(*a.shape[:-1], 1, a.shape[-1]) for a in arrays]
    if arrays[0].flags.f_contiguous and not arrays[0].flags.c_contiguous:
        return [a.swapaxes(-1, -2) for a in arrays]
    return arrays


@nb.njit(cache=True, parallel=True)
def _nonlinear_terms(u, laplace_u, grad2, out, b, c, gamma1, gamma2):  # pragma: no cover
    """out = −bu² − cu³ + Γ1[(∇u)² + 2uΔu] + Γ2 u[(∇u)² + uΔu] in one pass (rows in
    parallel: each value is computed by one thread, so the result does not depend on the
    thread count)."""
    n1, n2 = u.shape
    for i in nb.prange(n1):
        for j in range(n2):
            x, lap, g = u[i, j], laplace_u[i, j], grad2[i, j]
            out[i, j] = (
                -x * x * (b + c * x) + gamma1 * (g + 2.0 * x * lap) + gamma2 * x * (g + x * lap)
            )


@nb.njit(cache=True, fastmath=True)
def _stiffness_bounds(u, laplace_u, grad2, b, c, gamma1, gamma2):  # pragma: no cover
    """(min C, max D) of :meth:`SphereWrinklingPDE.nonlinear_stiffness` in one pass
    (branch-free, so that it vectorises; the arrays are finite: the solvers check u)."""
    min_c, max_d = 1e300, -1e300
    n1, n2 = u.shape
    for i in range(n1):
        for j in range(n2):
            x, lap = u[i, j], laplace_u[i, j]
            zeroth = (
                -x * (2 * b + 3 * c * x) + 2 * gamma1 * lap + gamma2 * (grad2[i, j] + 2 * x * lap)
            )
            min_c = min(min_c, zeroth)
            max_d = max(max_d, x * (2 * gamma1 + gamma2 * x))
    return min_c, max_d


class SphereWrinklingPDE(WrinklingPDE):
    """Eq. (43): ∂t u = γ0Δu − γ2Δ²u − au − bu² − cu³ + Γ1[(∇u)² + 2uΔu] + Γ2[u(∇u)² + u²Δu].

    A py-pde PDE for a :class:`~pde.ScalarField` u on any surface grid (the Γ terms are
    the sphere's constant-curvature couplings, but nothing here needs the sphere).
    Terms whose coefficient is zero cost nothing: with Γ1 = Γ2 = 0 neither Δu nor the
    gradient is computed, and the rest is one fused pass over the grid
    (:attr:`active_terms` names the terms in use).

    Args:
        gamma0: coefficient γ0 of Δu (negative in the wrinkling regime).
        gamma2: coefficient γ2 > 0 of −Δ²u (1/12 for a thin film). γ2 ≤ 0 is rejected:
            without a positive Δ² term the equation is ill-posed (short wavelengths grow
            without bound when γ0 < 0).
        a: coefficient of −u.
        b: coefficient of −u².
        c: coefficient of −u³.
        Gamma1: coefficient Γ1 of (∇u)² + 2uΔu.
        Gamma2: coefficient Γ2 of u(∇u)² + u²Δu.

    Raises:
        ValueError: a coefficient is not a finite real number, or γ2 ≤ 0; the message
            names the coefficient and its value.
    """

    equation: ClassVar[str] = "eq43"
    Coefficients: ClassVar[type[Coefficients]] = Eq43Coefficients
    takes_table1: ClassVar[bool] = True
    runs_on_meshes: ClassVar[bool] = True

    def __init__(
        self,
        gamma0: float,
        gamma2: float,
        a: float,
        b: float = 0.0,
        c: float = 0.0,
        Gamma1: float = 0.0,
        Gamma2: float = 0.0,
    ):
        super().__init__()
        self._coefficients = Eq43Coefficients(
            gamma0=gamma0, gamma2=gamma2, a=a, b=b, c=c, Gamma1=Gamma1, Gamma2=Gamma2
        )
        values = self._parameters = self._coefficients.as_dict()
        self.gamma0 = values["gamma0"]
        self.gamma2 = values["gamma2"]
        self.a = values["a"]
        self.b = values["b"]
        self.c = values["c"]
        self.Gamma1 = values["Gamma1"]
        self.Gamma2 = values["Gamma2"]

    @classmethod
    def build(cls, coefficients: Coefficients, geometry: Any) -> SphereWrinklingPDE:
        """Eq. (43) with constant coefficients: the geometry only provides the grid."""
        return cls(**coefficients.as_dict())

    # --- description ------------------------------------------------------------------------
    @property
    def coefficients(self) -> Eq43Coefficients:
        return self._coefficients

    @property
    def parameters(self) -> dict[str, float]:
        """The coefficients as a dict: ``SphereWrinklingPDE(**parameters)`` is a copy."""
        return dict(self._parameters)

    @property
    def active_terms(self) -> tuple[str, ...]:
        """Names of the terms with a nonzero coefficient, in the order of Eq. (43)."""
        return tuple(term for term, coeff, _, _ in _TERMS if self._parameters[coeff] != 0)

    @property
    def expression(self) -> str:
        """The right-hand side with only the active terms, in py-pde's expression syntax."""
        pieces = []
        for term, coeff, sign, body in _TERMS:
            value = sign * self._parameters[coeff]
            if term not in self.active_terms:
                continue
            operator = "-" if value < 0 else "+"
            pieces.append((operator, f"{abs(value)!r} * {body}"))
        first_operator, first = pieces[0]
        text = ("-" if first_operator == "-" else "") + first
        return " ".join([text] + [f"{op} {piece}" for op, piece in pieces[1:]])

    def __repr__(self) -> str:
        args = ", ".join(f"{name}={value!r}" for name, value in self._parameters.items())
        return f"{type(self).__name__}({args})"

    # --- the L + N split ----------------------------------------------------------------------
    @property
    def linear_coefficients(self) -> tuple[float, float, float]:
        """(γ0, γ2, a) of the linear part L = γ0Δ − γ2Δ² − a."""
        return self.gamma0, self.gamma2, self.a

    def nonlinear_uses_laplace(self) -> bool:
        return self.Gamma1 != 0 or self.Gamma2 != 0

    nonlinear_uses_gradient = nonlinear_uses_laplace

    def nonlinear_rate(
        self, state_array: Array, grid, laplace_u: Array | None = None, du: Array | None = None
    ) -> Array:
        """N(u) = −bu² − cu³ + Γ1[(∇u)² + 2uΔu] + Γ2[u(∇u)² + u²Δu] on grid values.

        ``L u + P N(u)`` equals :meth:`evolution_rate` (P: the grid's projection). One
        fused pass over the grid, in the layout of ``state_array``; Δu and (∇u)² are
        computed only when Γ1 or Γ2 ≠ 0 (pass ``laplace_u``, ``du`` to reuse them).
        """
        u = np.asarray(state_array, dtype=float)
        laplace_u, grad2 = self._gamma_fields(u, grid, laplace_u, du)
        out = np.empty_like(u)
        _nonlinear_terms(
            *in_memory_order(u, laplace_u, grad2, out),
            self.b,
            self.c,
            self.Gamma1,
            self.Gamma2,
        )
        return out

    def _gamma_fields(
        self, u: Array, grid, laplace_u: Array | None, du: Array | None
    ) -> tuple[Array, Array]:
        """(Δu, (∇u)²) for the Γ terms; with Γ1 = Γ2 = 0 u itself stands in for both (the
        terms vanish, nothing is computed)."""
        if self.Gamma1 == 0 and self.Gamma2 == 0:
            return u, u
        operators = grid.operators
        if laplace_u is None:
            laplace_u = operators.laplace(u)
        return laplace_u, operators.gradient_squared(u, du=du)

    def nonlinear_jvp(self, state_array: Array, direction: Array, grid) -> Array:
        """N'(u)v of N = −bu² − cu³ + Γ1[(∇u)² + 2uΔu] + Γ2[u(∇u)² + u²Δu]:

            N'(u)v = −(2bu + 3cu²)v + 2Γ1[∇u·∇v + vΔu + uΔv]
                     + Γ2[v(∇u)² + 2u∇u·∇v + 2uvΔu + u²Δv]

        (∇u·∇v = a^{αβ}∂_αu∂_βv), exact on grid values (Δ, ∇ the grid's operators)."""
        u = np.asarray(state_array, dtype=float)
        v = np.asarray(direction, dtype=float)
        jvp = -(u * (2.0 * self.b + 3.0 * self.c * u)) * v
        if self.Gamma1 == 0 and self.Gamma2 == 0:
            return jvp
        operators = grid.operators
        laplace_u, laplace_v = operators.laplace(u), operators.laplace(v)
        du, dv = operators.covariant_gradient(u), operators.covariant_gradient(v)
        metric = operators.tensor("metric")
        components = (metric[0, 0], metric[0, 1], metric[1, 1])
        cross = self.gradient_product(components, du, dv)
        if self.Gamma1 != 0:
            jvp += 2.0 * self.Gamma1 * (cross + v * laplace_u + u * laplace_v)
        if self.Gamma2 != 0:
            grad2 = operators.gradient_squared(u, du=du)
            jvp += self.Gamma2 * (v * grad2 + 2.0 * u * (cross + v * laplace_u) + u * u * laplace_v)
        return jvp

    def nonlinear_stiffness(
        self, state_array: Array, grid, laplace_u: Array | None = None, du: Array | None = None
    ) -> tuple[float, float]:
        """(max(0, −min C), max(0, max D)) of N'(u)v = DΔv + B·∇v + Cv, here

        C = −2bu − 3cu² + 2Γ1Δu + Γ2[(∇u)² + 2uΔu],   D = 2Γ1u + Γ2u²

        (one fused pass over the grid: the solvers call this at every step).
        """
        u = np.asarray(state_array, dtype=float)
        laplace_u, grad2 = self._gamma_fields(u, grid, laplace_u, du)
        min_c, max_d = _stiffness_bounds(
            *in_memory_order(u, laplace_u, grad2), self.b, self.c, self.Gamma1, self.Gamma2
        )
        return max(0.0, -min_c), max(0.0, max_d)

    # --- the energy ----------------------------------------------------------------------------
    def energy(self, state: pde.ScalarField) -> float:
        """E of Eq. (37): the surface integral with the grid's cell volumes.

        The γ0 term is evaluated as −(γ0/2)∫uΔu dω, equal to (γ0/2)∫(∇u)² dω on the closed
        and periodic surfaces of the sandbox, so that E is consistent with the discrete Δ
        of Eq. (43) and no gradient is computed when Γ1 = Γ2 = 0.
        """
        grid = state.grid
        operators = grid.operators
        u = np.asarray(state.data, dtype=float)
        laplace_u = operators.laplace(u)
        density = 0.5 * self.gamma2 * laplace_u**2
        if self.gamma0 != 0:
            density -= 0.5 * self.gamma0 * u * laplace_u
        if self.a != 0:
            density += 0.5 * self.a * u * u
        if self.b != 0:
            density += self.b / 3 * u * u * u
        if self.c != 0:
            density += 0.25 * self.c * (u * u) ** 2
        if self.Gamma1 != 0 or self.Gamma2 != 0:
            grad2 = operators.gradient_squared(u)
            density += grad2 * (self.Gamma1 * u + 0.5 * self.Gamma2 * u * u)
        return self.integrate(grid, density)
