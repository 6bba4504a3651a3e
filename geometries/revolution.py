"""Surfaces of revolution Θ = (r(θ2) cos θ1, r(θ2) sin θ1, z(θ2)) from a profile curve.

The profile (r, z) is given as two expressions in ``theta2`` with named constants, so a
surface is serialisable and comparable. The expressions are data: they are parsed by the
whitelist of :mod:`geometries.expressions` (numbers, ``theta2``, the constants, + − * /
**, a fixed set of functions) and differentiated symbolically there, never evaluated
as Python; everything else follows from the generic machinery of :class:`Geometry`.
With r' = dr/dθ2 etc.:

    a_1 = (−r sin θ1, r cos θ1, 0),           a_2 = (r' cos θ1, r' sin θ1, z'),
    a_{1,1} = (−r cos θ1, −r sin θ1, 0),      a_{1,2} = (−r' sin θ1, r' cos θ1, 0),
    a_{2,2} = (r'' cos θ1, r'' sin θ1, z'').

A periodic θ2 range gives a torus-like surface; otherwise both ends of the profile must
lie on the axis (r = 0), which closes the surface at two poles (sphere-like surfaces:
spheroids, capsules). The sphere and the torus are instances (:meth:`sphere`,
:meth:`torus`) that reproduce the dedicated :class:`Sphere` and :class:`Torus`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from .base import Array, Geometry
from .expressions import Expression, ExpressionError
from .expressions import parse as parse_expression
from .validation import LENGTHS, REGULAR, real_number


class SurfaceOfRevolution(Geometry):
    """Surface swept by rotating the profile (r(θ2), z(θ2)) about the z axis.

    Args:
        r, z: the profile as expressions in ``theta2``, e.g. ``"R*sin(theta2)"``.
        constants: values of the other symbols in ``r`` and ``z``.
        theta2_range: the parameter interval of the profile.
        periodic: whether the profile is a closed curve over ``theta2_range``.
    """

    kind: ClassVar[str] = "surface_of_revolution"
    axisymmetric: ClassVar[bool] = True

    def __init__(
        self,
        r: str,
        z: str,
        constants: dict[str, float] | None = None,
        theta2_range: tuple[float, float] = (0.0, math.pi),
        periodic: bool = False,
    ):
        owner = "surface_of_revolution"
        if not isinstance(constants, Mapping | None):
            msg = f"{owner}: constants={constants!r} must be a mapping of names to numbers"
            raise ValueError(msg)
        self.constants = {
            str(k): real_number(owner, f"constants.{k}", v) for k, v in (constants or {}).items()
        }
        if not (isinstance(theta2_range, list | tuple) and len(theta2_range) == 2):
            msg = f"{owner}: theta2_range={theta2_range!r} must be two numbers [start, end]"
            raise ValueError(msg)
        lo, hi = (real_number(owner, "theta2_range", v) for v in theta2_range)
        if not hi > lo:
            msg = f"{owner}: theta2_range={theta2_range!r} must be increasing"
            raise ValueError(msg)
        if not isinstance(periodic, bool):
            msg = f"{owner}: periodic={periodic!r} must be true or false"
            raise ValueError(msg)
        self.r, self.z = str(r), str(z)
        self.theta2_range = (lo, hi)
        self.periodic = (True, periodic)
        self.axes_bounds = ((0.0, 2 * math.pi), self.theta2_range)
        self.theta2_ends = "periodic" if periodic else "poles"

        profile = []
        for name, text in (("r", r), ("z", z)):
            try:  # the derivatives too: one that cannot be formed names its profile
                expression = parse_expression(text, ("theta2",), self.constants)
                first = expression.derivative("theta2")
                profile.append([expression, first, first.derivative("theta2")])
            except ExpressionError as err:
                raise ValueError(f"{owner}: {name}={text!r}: {err}") from None
        self._r, self._z = profile
        with np.errstate(all="ignore"):
            self._check_profile()

    def _check_profile(self) -> None:
        lo, hi = self.theta2_range
        t = np.linspace(lo, hi, 257)[1:-1]
        for name, derivatives in (("r", self._r), ("z", self._z)):
            for order, expression in enumerate(derivatives):
                values = self._eval(expression, t)
                if not np.all(np.isfinite(values)):
                    where = float(t[np.argmin(np.isfinite(values))])
                    what = ("value", "first derivative", "second derivative")[order]
                    msg = (
                        f"surface_of_revolution: the {what} of {name}={getattr(self, name)!r} "
                        f"is not finite at theta2={where:.6g} (the profile must be smooth "
                        "inside theta2_range)"
                    )
                    raise ValueError(msg)
        if np.any(self._eval(self._r[0], t) <= 0):
            msg = f"surface_of_revolution: r={self.r!r} must be > 0 inside theta2_range"
            raise ValueError(msg)
        self._check_size(t)
        self._check_regular(t)
        if self.theta2_ends == "poles":
            ends = np.abs(self._eval(self._r[0], np.array([lo, hi])))
            scale = np.max(self._eval(self._r[0], t))
            if np.any(ends > 1e-12 * scale):
                msg = (
                    f"surface_of_revolution: a non-periodic profile must meet the axis at "
                    f"both ends, but r={self.r!r} is {ends.tolist()} at theta2={[lo, hi]}"
                )
                raise ValueError(msg)

    def _speed(self, theta2: Array) -> Array:
        """|(r', z')| at ``theta2``: the length of a_2, √g22."""
        return np.hypot(self._eval(self._r[1], theta2), self._eval(self._z[1], theta2))

    def _check_size(self, t: Array) -> None:
        """The surface's size (the largest |r|, |z| and |(r', z')|) within the lengths a
        geometry may have (:data:`~geometries.validation.LENGTHS`): the metric holds
        r² and r'² + z'², which over- or underflow float64 beyond them."""
        low, high = LENGTHS
        sizes = [np.max(np.abs(self._eval(e[k], t))) for e in (self._r, self._z) for k in (0, 1)]
        size = float(max(sizes))
        if not low <= size <= high:
            given = f"constants={self.constants!r} make " if self.constants else ""
            msg = (
                f"surface_of_revolution: {given}the profile r={self.r!r}, z={self.z!r} "
                f"{'reach' if given else 'reaches'} a size of {size:.3g} h; expected sizes from "
                f"{low:g} to {high:g} h (in units of the film thickness h: beyond them the "
                "metric over- or underflows float64)"
            )
            raise ValueError(msg)

    def _check_regular(self, t: Array) -> None:
        """The metric regular inside the range: (r', z') nowhere (numerically) zero, so
        that g22 = r'² + z'² > 0 (down to :data:`~geometries.validation.REGULAR` of its
        largest: z = a cos³θ2 with r = a sin θ2 stops at θ2 = π/2); the smallest
        |(r', z')| is looked for between the samples too (a bounded minimisation around
        the smallest sample)."""
        speed = self._speed(t)
        top = float(np.max(speed))
        k = int(np.argmin(speed))
        where, smallest = float(t[k]), float(speed[k])
        if smallest > 1e-3 * top:
            return
        from scipy.optimize import minimize_scalar

        lo, hi = t[max(k - 1, 0)], t[min(k + 1, len(t) - 1)]
        found = minimize_scalar(
            lambda x: float(self._speed(np.array([x]))[0]),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-12},
        )
        if found.success and np.isfinite(found.fun) and found.fun < smallest:
            where, smallest = float(found.x), float(found.fun)
        if smallest <= REGULAR * top:
            msg = (
                f"surface_of_revolution: r={self.r!r}, z={self.z!r}: the metric is singular "
                f"at theta2={where:.6g} inside theta2_range: |(dr/dtheta2, dz/dtheta2)| = "
                f"{smallest:.3g} there (up to {top:.3g} elsewhere), so g22 = r'^2 + z'^2 "
                "vanishes; give a regular profile, whose derivative is nowhere zero inside "
                "the range (e.g. r: a*sin(theta2), z: a*cos(theta2))"
            )
            raise ValueError(msg)

    @staticmethod
    def _eval(expression: Expression, theta2: Array) -> Array:
        theta2 = np.asarray(theta2, dtype=float)
        return np.broadcast_to(np.asarray(expression(theta2=theta2), dtype=float), theta2.shape)

    def parameters(self) -> dict[str, Any]:
        return {
            "r": self.r,
            "z": self.z,
            "constants": dict(self.constants),
            "theta2_range": list(self.theta2_range),
            "periodic": self.periodic[1],
        }

    @classmethod
    def sphere(cls, radius: float) -> SurfaceOfRevolution:
        """The sphere of :class:`~geometries.sphere.Sphere` as a profile."""
        return cls("R*sin(theta2)", "R*cos(theta2)", {"R": radius})

    @classmethod
    def torus(cls, R1: float, R2: float) -> SurfaceOfRevolution:
        """The torus of :class:`~geometries.torus.Torus` as a profile."""
        return cls(
            "R1 + R2*cos(theta2)",
            "R2*sin(theta2)",
            {"R1": R1, "R2": R2},
            theta2_range=(0.0, 2 * math.pi),
            periodic=True,
        )

    def _profile(self, theta1: Array, theta2: Array, order: int) -> tuple[Array, ...]:
        c1, s1, t2 = np.broadcast_arrays(np.cos(theta1), np.sin(theta1), theta2)
        return c1, s1, self._eval(self._r[order], t2), self._eval(self._z[order], t2)

    def embedding(self, theta1: Array, theta2: Array) -> Array:
        c1, s1, r, z = self._profile(theta1, theta2, 0)
        return np.array([r * c1, r * s1, z])

    def tangents(self, theta1: Array, theta2: Array) -> Array:
        c1, s1, r, _ = self._profile(theta1, theta2, 0)
        _, _, dr, dz = self._profile(theta1, theta2, 1)
        return np.array([[-r * s1, r * c1, np.zeros_like(r)], [dr * c1, dr * s1, dz]])

    def second_derivatives(self, theta1: Array, theta2: Array) -> Array:
        c1, s1, r, _ = self._profile(theta1, theta2, 0)
        _, _, dr, _ = self._profile(theta1, theta2, 1)
        _, _, ddr, ddz = self._profile(theta1, theta2, 2)
        zero = np.zeros_like(r)
        d12 = [-dr * s1, dr * c1, zero]
        return np.array([[[-r * c1, -r * s1, zero], d12], [d12, [ddr * c1, ddr * s1, ddz]]])
