"""A bumpy sphere r(θ1, θ2) = R (1 + ε Y_l^m(θ1, θ2)): a star-shaped surface whose
curvature varies in both directions, with a non-orthogonal metric.

Θ = r e, e = (sin θ2 cos θ1, sin θ2 sin θ1, cos θ2) the unit sphere's point;

so a_12 = r_1 r_2 ≠ 0 wherever the bump varies along both angles (the formulas of
:class:`~geometries.radial.RadialSurface`). Near a pole Y ∝ sin^{|m|} θ2, so r_1 r_2 =
O(θ2^{2|m|−1}) and the coordinates meet at right angles on the axis for m = 0 and
|m| ≥ 2; |m| = 1 tilts the surface there and is refused. Y_l^m is the real,
orthonormal spherical harmonic (∫ Y² dΩ = 1 on the unit sphere),

    Y_l^m = N_l^{|m|} P_l^{|m|}(cos θ2) × {√2 cos(m θ1), m > 0;  1, m = 0;  √2 sin(|m| θ1), m < 0},

P_l^m without the Condon–Shortley phase, N_l^m = √((2l + 1)/(4π) (l − m)!/(l + m)!).
P_l^m(cos θ) = sin^m θ Q(cos θ) with the polynomial Q = d^m P_l/dx^m, so its θ2
derivatives are exact (products of powers of sin θ2 and polynomials in cos θ2).

r must stay positive: with |ε| max|Y_l^m| ≥ 1 the surface passes through its centre and
the metric is singular away from the poles (the plugin refuses it, naming ``epsilon``,
with the check of :func:`geometries.validation.check_regular_metric`).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from .radial import Array, RadialSurface
from .validation import check_regular_metric, positive_length, real_number

MAX_DEGREE = 64
"""Largest l accepted (a bump finer than that needs a finer grid than any scene uses)."""


def _integer(name: str, value: Any, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        msg = (
            f"bumpy_sphere: {name}={value!r} is not an integer; expected {low} <= {name} <= {high}"
        )
        raise ValueError(msg)
    if not low <= int(value) <= high:
        msg = f"bumpy_sphere: {name}={value!r} is invalid; expected {low} <= {name} <= {high}"
        raise ValueError(msg)
    return int(value)


class BumpySphere(RadialSurface):
    """Sphere of radius ``R`` with the bump ε Y_l^m: r = R (1 + ε Y_l^m) (lengths in h).

    Args:
        R: the radius of the undisturbed sphere.
        l, m: degree 0 ≤ l ≤ 64 and order −l ≤ m ≤ l of the real harmonic.
        epsilon: its amplitude, |ε| max|Y_l^m| < 1 (so that r > 0).
    """

    kind: ClassVar[str] = "bumpy_sphere"

    def __init__(self, R: float, l: int, m: int, epsilon: float):
        self.R = positive_length("bumpy_sphere", "R", R)
        self.l = _integer("l", l, 0, MAX_DEGREE)
        self.m = _integer("m", m, -self.l, self.l)
        self.epsilon = real_number("bumpy_sphere", "epsilon", epsilon)
        if abs(self.m) == 1 and self.epsilon != 0:
            msg = (
                f"bumpy_sphere: m={m!r} is invalid with epsilon={epsilon!r}: a bump of order "
                "|m| = 1 tilts the surface at the poles, where the coordinate lines then "
                "meet obliquely (the finite volumes need them orthogonal on the axis); "
                "expected m = 0 or 2 <= |m| <= l"
            )
            raise ValueError(msg)
        self.axisymmetric = self.m == 0 or self.epsilon == 0  # r depends on θ2 only
        self.round = self.epsilon == 0
        order = abs(self.m)
        legendre = np.polynomial.legendre.Legendre.basis(self.l).deriv(order)
        self._q = [legendre.convert(kind=np.polynomial.Polynomial)]
        self._q += [self._q[0].deriv(1), self._q[0].deriv(2)]
        norm = (2 * self.l + 1) / (4 * math.pi)
        norm *= math.exp(math.lgamma(self.l - order + 1) - math.lgamma(self.l + order + 1))
        self._norm = math.sqrt(norm) * (math.sqrt(2.0) if self.m else 1.0)
        largest = float(np.max(np.abs(self.harmonic(*self._samples())[0])))
        bound = 1.0 / largest
        check_regular_metric(
            "bumpy_sphere",
            "epsilon",
            epsilon,
            self,
            f"|epsilon| < 1/max|Y_l^m| = {bound:.4g} for l={self.l}, m={self.m} (r > 0)",
        )

    @staticmethod
    def _samples() -> tuple[Array, Array]:
        t1 = (np.arange(256) + 0.5) * 2 * np.pi / 256
        t2 = (np.arange(128) + 0.5) * np.pi / 128
        return tuple(np.meshgrid(t1, t2, indexing="ij"))

    def parameters(self) -> dict[str, Any]:
        return {"R": self.R, "l": self.l, "m": self.m, "epsilon": self.epsilon}

    # --- the harmonic and its derivatives ----------------------------------------------------
    def _legendre(self, theta2: Array) -> tuple[Array, Array, Array]:
        """P_l^{|m|}(cos θ2) and its first two θ2 derivatives (S = sin^m, G = Q(cos))."""
        m = abs(self.m)
        c, s = np.cos(theta2), np.sin(theta2)
        q, dq, ddq = (p(c) for p in self._q)
        sm = s**m
        ds = m * s ** (m - 1) * c if m >= 1 else np.zeros_like(s)
        dds = (m * (m - 1) * s ** (m - 2) * c**2 if m >= 2 else 0.0) - m * sm
        g, dg, ddg = q, -s * dq, -c * dq + s**2 * ddq
        return sm * g, ds * g + sm * dg, dds * g + 2 * ds * dg + sm * ddg

    def harmonic(
        self, theta1: Array, theta2: Array
    ) -> tuple[Array, Array, Array, Array, Array, Array]:
        """(Y, ∂1 Y, ∂2 Y, ∂11 Y, ∂12 Y, ∂22 Y) of the real Y_l^m."""
        theta1, theta2 = np.broadcast_arrays(np.asarray(theta1, float), np.asarray(theta2, float))
        p, dp, ddp = self._legendre(theta2)
        k = abs(self.m)
        if self.m > 0:
            f, df, ddf = np.cos(k * theta1), -k * np.sin(k * theta1), -(k**2) * np.cos(k * theta1)
        elif self.m < 0:
            f, df, ddf = np.sin(k * theta1), k * np.cos(k * theta1), -(k**2) * np.sin(k * theta1)
        else:
            f, df, ddf = np.ones_like(theta1), np.zeros_like(theta1), np.zeros_like(theta1)
        n = self._norm
        return n * p * f, n * p * df, n * dp * f, n * p * ddf, n * dp * df, n * ddp * f

    def radius(self, theta1: Array, theta2: Array) -> tuple[Array, ...]:
        """r = R (1 + ε Y_l^m) and its derivatives r_1, r_2, r_11, r_12, r_22."""
        y = self.harmonic(theta1, theta2)
        scale = self.R * self.epsilon
        return (self.R + scale * y[0], *(scale * v for v in y[1:]))
