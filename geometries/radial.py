"""Star-shaped surfaces Θ = r(θ1, θ2) e(θ1, θ2) over the unit sphere's polar coordinates.

e = (sin θ2 cos θ1, sin θ2 sin θ1, cos θ2), θ1 ∈ [0, 2π), θ2 ∈ (0, π), poles on the z
axis. With e_α = ∂_α e, e_{αβ} = ∂_α∂_β e (the unit sphere's) and r_α = ∂_α r (Eqs. 1–2):

    a_α = r_α e + r e_α,     a_{αβ} = r_{αβ} e + r_α e_β + r_β e_α + r e_{αβ},

so a_12 = r_1 r_2: the metric is not orthogonal wherever r varies along both angles. A
plugin gives r and its first and second derivatives (:meth:`RadialSurface.radius`);
everything else follows from :class:`~geometries.base.Geometry`. Near a pole the
coordinates are orthogonal where r_1 r_2 vanishes faster than θ2 (the finite volumes'
cross fluxes need √a a^{12} → 0 on the axis: :func:`~geometries.validation.check_regular_metric`
and the plugins check what they need).
"""

from __future__ import annotations

from abc import abstractmethod
from typing import ClassVar

import numpy as np

from .base import Array, Geometry


def unit_sphere(theta1: Array, theta2: Array) -> tuple[Array, Array, Array]:
    """e (3, ...), e_α (2, 3, ...) and e_{αβ} (2, 2, 3, ...) of the unit sphere."""
    c1, s1, c2, s2 = np.broadcast_arrays(
        np.cos(theta1), np.sin(theta1), np.cos(theta2), np.sin(theta2)
    )
    zero = np.zeros_like(c1)
    e = np.array([s2 * c1, s2 * s1, c2])
    de = np.array([[-s2 * s1, s2 * c1, zero], [c2 * c1, c2 * s1, -s2]])
    d12 = [-c2 * s1, c2 * c1, zero]
    dde = np.array([[[-s2 * c1, -s2 * s1, zero], d12], [d12, [-s2 * c1, -s2 * s1, -c2]]])
    return e, de, dde


class RadialSurface(Geometry):
    """A closed star-shaped surface r(θ1, θ2) e with poles on the z axis (r > 0)."""

    theta2_ends: ClassVar[str] = "poles"
    axes_bounds = ((0.0, 2 * np.pi), (0.0, np.pi))
    periodic = (True, False)

    @abstractmethod
    def radius(self, theta1: Array, theta2: Array) -> tuple[Array, ...]:
        """(r, r_1, r_2, r_11, r_12, r_22) at (θ1, θ2), broadcast to one shape."""

    def embedding(self, theta1: Array, theta2: Array) -> Array:
        r = self.radius(theta1, theta2)[0]
        return r * unit_sphere(theta1, theta2)[0]

    def tangents(self, theta1: Array, theta2: Array) -> Array:
        r, r1, r2, *_ = self.radius(theta1, theta2)
        e, de, _ = unit_sphere(theta1, theta2)
        return np.array([r1 * e + r * de[0], r2 * e + r * de[1]])

    def second_derivatives(self, theta1: Array, theta2: Array) -> Array:
        r, r1, r2, r11, r12, r22 = self.radius(theta1, theta2)
        e, de, dde = unit_sphere(theta1, theta2)
        first = (r1, r2)
        second = ((r11, r12), (r12, r22))
        return np.array(
            [
                [
                    second[i][j] * e + first[i] * de[j] + first[j] * de[i] + r * dde[i, j]
                    for j in range(2)
                ]
                for i in range(2)
            ]
        )
