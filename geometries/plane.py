"""The flat periodic plane [0, Lx) × [0, Ly): the κ → 0 limit of the seed's theory.

On the plane a_{αβ} = δ_{αβ}, b_{αβ} = c_{αβ} = 0 and Eq. (43) is the Swift–Hohenberg
equation with Γ terms. The normal is +z (an open surface has no outside).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .base import Array, Geometry
from .validation import positive_length


class Plane(Geometry):
    """Periodic rectangle of side lengths ``Lx``, ``Ly`` (in units of the film thickness)."""

    kind: ClassVar[str] = "plane"
    axes: ClassVar[tuple[str, str]] = ("x", "y")
    constant_curvature: ClassVar[bool] = True
    flat: ClassVar[bool] = True
    translations: ClassVar[tuple[int, ...]] = (0, 1)
    orientation = 1.0  # open surface: the normal is +z by convention

    def __init__(self, Lx: float, Ly: float):
        self.Lx = positive_length("plane", "Lx", Lx)
        self.Ly = positive_length("plane", "Ly", Ly)
        self.axes_bounds = ((0.0, self.Lx), (0.0, self.Ly))
        self.periodic = (True, True)

    def parameters(self) -> dict[str, Any]:
        return {"Lx": self.Lx, "Ly": self.Ly}

    def embedding(self, theta1: Array, theta2: Array) -> Array:
        x, y = np.broadcast_arrays(theta1, theta2)
        return np.array([x, y, np.zeros_like(x)])

    def tangents(self, theta1: Array, theta2: Array) -> Array:
        shape = np.broadcast(theta1, theta2).shape
        return np.broadcast_to(np.eye(2, 3).reshape((2, 3) + (1,) * len(shape)), (2, 3, *shape))

    def second_derivatives(self, theta1: Array, theta2: Array) -> Array:
        return np.zeros((2, 2, 3, *np.broadcast(theta1, theta2).shape))

    def metric(self, theta1: Array, theta2: Array) -> Array:
        """a_{αβ} = δ_{αβ}."""
        shape = np.broadcast(theta1, theta2).shape
        return np.broadcast_to(np.eye(2).reshape((2, 2) + (1,) * len(shape)), (2, 2, *shape))

    def curvature_tensor(self, theta1: Array, theta2: Array) -> Array:
        """b_{αβ} = 0."""
        return np.zeros((2, 2, *np.broadcast(theta1, theta2).shape))
