"""The triaxial ellipsoid x²/a² + y²/b² + z²/c² = 1, a plugin with a non-orthogonal metric.

Parametrised radially (:class:`~geometries.radial.RadialSurface`): Θ = ρ e with the unit
sphere's point e = (sin θ2 cos θ1, sin θ2 sin θ1, cos θ2) and

    ρ = s^{-1/2},  s = eᵀ D e = e_x²/a² + e_y²/b² + e_z²/c²,  D = diag(1/a², 1/b², 1/c²),
    ρ_α = −½ s^{-3/2} s_α,  ρ_{αβ} = ¾ s^{-5/2} s_α s_β − ½ s^{-3/2} s_{αβ},
    s_α = 2 eᵀ D e_α,  s_{αβ} = 2 (e_αᵀ D e_β + eᵀ D e_{αβ}).

a_12 = ρ_1 ρ_2 ≠ 0 unless a = b (a spheroid: ρ depends on θ2 only, the surface of
revolution of the profile (ρ sin θ2, ρ cos θ2)). Near a pole ρ depends on θ2² (c_1²/a² +
s_1²/b²), so ρ_1 = O(θ2²), ρ_2 = O(θ2) and the coordinates meet at right angles on the
axis, as the finite volumes need. (The "geographic" Θ = (a s2 c1, b s2 s1, c c2) does not:
its rings near a pole are ellipses crossed obliquely by the meridians.) Everything else
(b^{αβ}, c^{αβ}, H, K of Eq. 26) follows from :class:`~geometries.base.Geometry`; the
closed form

    K = 1 / (a² b² c² (x²/a⁴ + y²/b⁴ + z²/c⁴)²)

is :meth:`Ellipsoid.gaussian_curvature_closed_form`, which the tests check the derived K
against.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .radial import Array, RadialSurface, unit_sphere
from .validation import positive_length


class Ellipsoid(RadialSurface):
    """Ellipsoid of semi-axes ``a``, ``b`` (in the equatorial plane, along x and y) and
    ``c`` (along the polar axis z), in units of the film thickness h."""

    kind: ClassVar[str] = "ellipsoid"

    def __init__(self, a: float, b: float, c: float):
        self.a = positive_length("ellipsoid", "a", a)
        self.b = positive_length("ellipsoid", "b", b)
        self.c = positive_length("ellipsoid", "c", c)
        self.constant_curvature = self.a == self.b == self.c
        self.axisymmetric = self.a == self.b  # a spheroid: ρ depends on θ2 only
        self.round = self.constant_curvature  # ρ = a: the sphere's polar coordinates

    def parameters(self) -> dict[str, Any]:
        return {"a": self.a, "b": self.b, "c": self.c}

    def radius(self, theta1: Array, theta2: Array) -> tuple[Array, ...]:
        e, de, dde = unit_sphere(theta1, theta2)
        d = np.array([self.a**-2, self.b**-2, self.c**-2]).reshape((3,) + (1,) * (e.ndim - 1))
        s = np.sum(d * e * e, axis=0)
        s1, s2 = (2 * np.sum(d * e * de[k], axis=0) for k in range(2))

        def second(i: int, j: int) -> Array:
            return 2 * np.sum(d * (de[i] * de[j] + e * dde[i, j]), axis=0)

        first = (s1, s2)
        rho = s**-0.5

        def rho2(i: int, j: int) -> Array:
            return 0.75 * s**-2.5 * first[i] * first[j] - 0.5 * s**-1.5 * second(i, j)

        return rho, -0.5 * s**-1.5 * s1, -0.5 * s**-1.5 * s2, rho2(0, 0), rho2(0, 1), rho2(1, 1)

    def gaussian_curvature_closed_form(self, theta1: Array, theta2: Array) -> Array:
        """K = 1 / (a²b²c² (x²/a⁴ + y²/b⁴ + z²/c⁴)²) at Θ(θ1, θ2)."""
        x, y, z = self.embedding(theta1, theta2)
        a, b, c = self.a, self.b, self.c
        return 1.0 / ((a * b * c) ** 2 * (x**2 / a**4 + y**2 / b**4 + z**2 / c**4) ** 2)
