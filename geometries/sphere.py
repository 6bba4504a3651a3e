"""The sphere of radius R: Θ = R (sin θ2 cos θ1, sin θ2 sin θ1, cos θ2).

θ1 ∈ [0, 2π) is the azimuth, θ2 ∈ (0, π) the polar angle. Closed forms of the seed:
metric (Eq. 35) diag((R sin θ2)², R²); with the outward normal (docs/seed_conventions.md: a1 × a2
points inward here and is flipped) b_{αβ} = −a_{αβ}/R, H = −1/R, K = 1/R², and
R = 2/R², S = −2/R³, T = 2/R⁴ (Eq. 36).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .base import Array, Geometry
from .validation import positive_length


class Sphere(Geometry):
    """Sphere of radius ``radius`` (in units of the film thickness h, so κ = 1/radius)."""

    kind: ClassVar[str] = "sphere"
    constant_curvature: ClassVar[bool] = True
    theta2_ends: ClassVar[str] = "poles"
    axisymmetric: ClassVar[bool] = True
    round: ClassVar[bool] = True

    def __init__(self, radius: float):
        self.radius = positive_length("sphere", "radius", radius)
        self.axes_bounds = ((0.0, 2 * np.pi), (0.0, np.pi))
        self.periodic = (True, False)

    def parameters(self) -> dict[str, Any]:
        return {"radius": self.radius}

    def embedding(self, theta1: Array, theta2: Array) -> Array:
        R, s2 = self.radius, np.sin(theta2)
        return R * np.array(
            np.broadcast_arrays(s2 * np.cos(theta1), s2 * np.sin(theta1), np.cos(theta2))
        )

    def tangents(self, theta1: Array, theta2: Array) -> Array:
        R = self.radius
        c1, s1, c2, s2 = np.broadcast_arrays(
            np.cos(theta1), np.sin(theta1), np.cos(theta2), np.sin(theta2)
        )
        zero = np.zeros_like(c1)
        return R * np.array([[-s2 * s1, s2 * c1, zero], [c2 * c1, c2 * s1, -s2]])

    def second_derivatives(self, theta1: Array, theta2: Array) -> Array:
        R = self.radius
        c1, s1, c2, s2 = np.broadcast_arrays(
            np.cos(theta1), np.sin(theta1), np.cos(theta2), np.sin(theta2)
        )
        zero = np.zeros_like(c1)
        d11 = [-s2 * c1, -s2 * s1, zero]
        d12 = [-c2 * s1, c2 * c1, zero]
        d22 = [-s2 * c1, -s2 * s1, -c2]
        return R * np.array([[d11, d12], [d12, d22]])

    def metric(self, theta1: Array, theta2: Array) -> Array:
        """Eq. (35): a_{αβ} = diag((R sin θ2)², R²)."""
        R = self.radius
        s2 = np.broadcast_arrays(np.sin(theta2), theta1)[0]
        zero = np.zeros_like(s2)
        return np.array([[(R * s2) ** 2, zero], [zero, np.full_like(s2, R**2)]])

    def christoffel(self, theta1: Array, theta2: Array) -> Array:
        """Γ^1_{12} = Γ^1_{21} = cot θ2, Γ^2_{11} = −sin θ2 cos θ2, all others 0."""
        c2, s2 = np.broadcast_arrays(np.cos(theta2), np.sin(theta2), theta1)[:2]
        gamma = np.zeros((2, 2, 2, *c2.shape))
        gamma[0, 0, 1] = gamma[0, 1, 0] = c2 / s2
        gamma[1, 0, 0] = -s2 * c2
        return gamma

    def curvature_tensor(self, theta1: Array, theta2: Array) -> Array:
        """b_{αβ} = −a_{αβ}/R with the outward normal."""
        return -self.metric(theta1, theta2) / self.radius

    def mean_curvature(self, theta1: Array, theta2: Array) -> Array:
        """H = −1/R."""
        return np.full(np.broadcast(theta1, theta2).shape, -1.0 / self.radius)

    def gaussian_curvature(self, theta1: Array, theta2: Array) -> Array:
        """K = 1/R²."""
        return np.full(np.broadcast(theta1, theta2).shape, 1.0 / self.radius**2)

    def spectral_family(self) -> type:
        """Spherical harmonics (ducc0), imported only when a spectral sphere grid is made."""
        from .operators.spherical_harmonics import SphericalHarmonicOperators

        return SphericalHarmonicOperators
