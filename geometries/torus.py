"""The torus of major radius R1 and minor radius R2 (seed Eqs. 83–85).

Θ = ((R1 + R2 cos θ2) cos θ1, (R1 + R2 cos θ2) sin θ1, R2 sin θ2), θ1 toroidal and θ2
poloidal, both in [0, 2π); θ2 = 0 is the outer equator (K > 0), θ2 = π the inner one
(K < 0). With ρ = R1 + R2 cos θ2:
metric (83) diag(ρ², R2²); curvature tensor (84) diag(−ρ cos θ2, −R2);
H = −(cos θ2/ρ + 1/R2)/2 (85a), K = cos θ2/(R2 ρ) (85b). a1 × a2 is already outward.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .base import Array, Geometry
from .validation import positive_length


class Torus(Geometry):
    """Ring torus with R1 > R2 > 0 (lengths in units of the film thickness)."""

    kind: ClassVar[str] = "torus"
    axisymmetric: ClassVar[bool] = True

    def __init__(self, R1: float, R2: float):
        self.R1 = positive_length("torus", "R1", R1)
        self.R2 = positive_length("torus", "R2", R2)
        if self.R2 >= self.R1:
            msg = (
                f"torus: R2={R2!r} must be smaller than R1={R1!r}; R2 >= R1 is a "
                "self-intersecting (horn or spindle) torus"
            )
            raise ValueError(msg)
        self.axes_bounds = ((0.0, 2 * np.pi), (0.0, 2 * np.pi))
        self.periodic = (True, True)

    def parameters(self) -> dict[str, Any]:
        return {"R1": self.R1, "R2": self.R2}

    def _rho(self, theta2: Array) -> Array:
        return self.R1 + self.R2 * np.cos(theta2)

    def embedding(self, theta1: Array, theta2: Array) -> Array:
        rho = self._rho(theta2)
        return np.array(
            np.broadcast_arrays(
                rho * np.cos(theta1), rho * np.sin(theta1), self.R2 * np.sin(theta2)
            )
        )

    def tangents(self, theta1: Array, theta2: Array) -> Array:
        R2 = self.R2
        c1, s1, c2, s2 = np.broadcast_arrays(
            np.cos(theta1), np.sin(theta1), np.cos(theta2), np.sin(theta2)
        )
        rho, zero = self.R1 + R2 * c2, np.zeros_like(c1)
        return np.array([[-rho * s1, rho * c1, zero], [-R2 * s2 * c1, -R2 * s2 * s1, R2 * c2]])

    def second_derivatives(self, theta1: Array, theta2: Array) -> Array:
        R2 = self.R2
        c1, s1, c2, s2 = np.broadcast_arrays(
            np.cos(theta1), np.sin(theta1), np.cos(theta2), np.sin(theta2)
        )
        rho, zero = self.R1 + R2 * c2, np.zeros_like(c1)
        d11 = [-rho * c1, -rho * s1, zero]
        d12 = [R2 * s2 * s1, -R2 * s2 * c1, zero]
        d22 = [-R2 * c2 * c1, -R2 * c2 * s1, -R2 * s2]
        return np.array([[d11, d12], [d12, d22]])

    def metric(self, theta1: Array, theta2: Array) -> Array:
        """Eq. (83): a_{αβ} = diag((R1 + R2 cos θ2)², R2²)."""
        rho = np.broadcast_arrays(self._rho(theta2), theta1)[0]
        zero = np.zeros_like(rho)
        return np.array([[rho**2, zero], [zero, np.full_like(rho, self.R2**2)]])

    def christoffel(self, theta1: Array, theta2: Array) -> Array:
        """Γ^1_{12} = Γ^1_{21} = −R2 sin θ2/ρ, Γ^2_{11} = ρ sin θ2/R2, all others 0."""
        s2, rho = np.broadcast_arrays(np.sin(theta2), self._rho(theta2), theta1)[:2]
        gamma = np.zeros((2, 2, 2, *s2.shape))
        gamma[0, 0, 1] = gamma[0, 1, 0] = -self.R2 * s2 / rho
        gamma[1, 0, 0] = rho * s2 / self.R2
        return gamma

    def curvature_tensor(self, theta1: Array, theta2: Array) -> Array:
        """Eq. (84): b_{αβ} = diag(−cos θ2 (R1 + R2 cos θ2), −R2)."""
        c2, rho = np.broadcast_arrays(np.cos(theta2), self._rho(theta2), theta1)[:2]
        zero = np.zeros_like(rho)
        return np.array([[-c2 * rho, zero], [zero, np.full_like(rho, -self.R2)]])

    def mean_curvature(self, theta1: Array, theta2: Array) -> Array:
        """Eq. (85a): H = −(cos θ2/(R1 + R2 cos θ2) + 1/R2)/2."""
        c2 = np.broadcast_arrays(np.cos(theta2), theta1)[0]
        return -0.5 * (c2 / (self.R1 + self.R2 * c2) + 1 / self.R2)

    def gaussian_curvature(self, theta1: Array, theta2: Array) -> Array:
        """Eq. (85b): K = cos θ2/(R1 R2 + R2² cos θ2)."""
        c2 = np.broadcast_arrays(np.cos(theta2), theta1)[0]
        return c2 / (self.R1 * self.R2 + self.R2**2 * c2)
