"""How fine a grid a pattern needs: the calibrated rule behind ``grid.shape`` checks.

The pattern wavelength λc = 2π/k_c (Eq. 47) sets the scale; how many grid points per λc
a run needs depends on how nonlinear the pattern is: the quadratic couplings (b, and
Γ1 ∝ κ of the curvature) make harmonics of k_c and sharpen the dimples. Their measure is
the normal-form coefficient B of Eq. (66) (models report it:
:meth:`~sandbox.models.base.WrinklingPDE.nonlinearity`; on curved surfaces with the
largest principal curvature in the role of κ). The rule,

    spectral:  points per λc ≥ max(4.4, 5.9 B + 0.1)
    fd:        points per λc ≥ max(6.0, 13.1 B + 3.0)

counted on the coarsest grid spacing, comes from ``benchmarks/resolution_calibration.py``
(benchmarks/results/resolution_calibration.csv: 365 runs of Table I spheres R = 20–120 h,
Σe = 0.3–1.2, the Fig. S2 torus, fd spheres R = 24–80 h): a grid counts as resolved where
the amplitude of the final pattern is within 2 % of the finest grid's and the class is
the same. The spectral slope and intercept are fixed by the three sharpest edges
(B = 1.37, 1.14, 0.92: 7.98, 6.59, 5.20 points fail; 9.97, 7.15, 5.57 pass), the floor
4.4 by R = 80, 120 at 4.0 points (+9 % and +4 %) and Fig. S1 passing at 4.6; the fd
line by R = 24, 40, 80 (16.0, 10.0, 7.0 fail; 20.0, 12.0, 8.0 pass). Below the edge the
coarse grids jump to a spurious state (U 1.3–3× too large, spectral tail ≥ 0.2), which
the run-time guard (:mod:`sandbox.trackers.resolution`) catches where validation cannot
know the pattern in advance. What the rule does not see: Σe (a larger Σe at R = 40 needs
5.6 points, the rule asks 4.4), and a class flip between hexagons and mixed at R ≤ 30.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "AUTO_MARGIN",
    "RULE",
    "auto_shape",
    "coarsest_spacing",
    "friendly_shape",
    "points_needed",
    "suggested_shape",
]

RULE = {"spectral": (4.4, 5.9, 0.1), "fd": (6.0, 13.1, 3.0)}
"""method → (floor, slope, intercept) of points per λc ≥ max(floor, slope·B + intercept)."""


def points_needed(method: str, nonlinearity: float) -> float:
    """Fewest grid points per λc the rule asks for at the normal-form coefficient B."""
    floor, slope, intercept = RULE.get(method, RULE["fd"])
    return max(floor, slope * abs(nonlinearity) + intercept)


AUTO_MARGIN = 1.5
"""``grid.shape: auto`` asks this many times the rule's points per λc: the rule marks the
edge where a grid jumps to a spurious state, and the amplitude U = max u − min u read off
the grid points still under-samples the dimples near it (a Table I sphere of R = 40 h
from one smooth start, t = 3000, against 320 × 160: 1.4 % low at 1.25× (160 × 80), 0.1 %
at 1.5× (192 × 96); R = 24 h: 0.1 % at 160 × 80)."""


def _lengths(geometry) -> tuple[float, float]:
    """The longest coordinate line along θ1 and along θ2 (max √a_αα × the axis' span)."""
    (lo1, hi1), (lo2, hi2) = geometry.axes_bounds
    t2 = np.linspace(lo2, hi2, 257)[1:-1]
    metric = geometry.metric(np.zeros_like(t2), t2)
    return (
        float(np.max(np.sqrt(metric[0, 0]))) * (hi1 - lo1),
        float(np.max(np.sqrt(metric[1, 1]))) * (hi2 - lo2),
    )


def coarsest_spacing(geometry, shape: tuple[int, int]) -> float:
    """Largest distance between neighbouring grid points (the coarsest spacing) in h; on a
    geometry with a spacing of its own (a mesh: its mean edge length), that one."""
    own = getattr(geometry, "grid_spacing", None)
    if callable(own):
        return float(own())
    length1, length2 = _lengths(geometry)
    return max(length1 / shape[0], length2 / shape[1])


def _friendly(n: float) -> int:
    """The smallest even m ≥ n whose prime factors are 2, 3 and 5 (fast FFT lengths)."""
    m = max(4, math.ceil(n))
    while True:
        rest = m
        for prime in (2, 3, 5):
            while rest % prime == 0:
                rest //= prime
        if rest == 1 and m % 2 == 0:
            return m
        m += 1


def auto_shape(geometry, wavelength: float, points: float) -> tuple[int, int]:
    """The smallest transform-friendly shape with ``points`` per λc on its coarsest spacing
    along both axes; surfaces with poles get n_theta1 = 2 n_theta2 (the spherical-harmonic
    grid of lmax = n_theta2 − 1; finite volumes there need an even n_theta1)."""
    length1, length2 = _lengths(geometry)
    return friendly_shape(geometry, length1 * points / wavelength, length2 * points / wavelength)


def friendly_shape(geometry, n1: float, n2: float) -> tuple[int, int]:
    """The smallest shape of at least ``n1`` × ``n2`` points that keeps the grid rules:
    even sizes with prime factors 2, 3 and 5, and n_theta1 = 2 n_theta2 on surfaces with
    poles."""
    if getattr(geometry, "theta2_ends", None) == "poles":
        n2 = _friendly(max(n2, n1 / 2))
        while _friendly(2 * n2) != 2 * n2:
            n2 = _friendly(n2 + 1)
        return 2 * n2, n2
    return _friendly(n1), _friendly(n2)


SUGGESTION_MARGIN = 1e-9
"""Relative headroom of a suggested shape over the points it must reach (a size that
meets the need exactly is not lost to rounding)."""


def suggested_shape(
    shape: tuple[int, int], points: float, needed: float, geometry=None
) -> list[int]:
    """``shape`` scaled up so that ``points`` per λc (on the coarsest spacing) become at
    least ``needed``, kept to the grid rules of :func:`friendly_shape` (of ``geometry``;
    None: a surface without poles): scaling every axis by needed/points scales the
    coarsest spacing by points/needed, and rounding up only refines it."""
    factor = needed / points * (1 + SUGGESTION_MARGIN)
    return list(friendly_shape(geometry, shape[0] * factor, shape[1] * factor))
