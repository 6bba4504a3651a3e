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

__all__ = ["RULE", "coarsest_spacing", "points_needed", "suggested_shape"]

RULE = {"spectral": (4.4, 5.9, 0.1), "fd": (6.0, 13.1, 3.0)}
"""method → (floor, slope, intercept) of points per λc ≥ max(floor, slope·B + intercept)."""


def points_needed(method: str, nonlinearity: float) -> float:
    """Fewest grid points per λc the rule asks for at the normal-form coefficient B."""
    floor, slope, intercept = RULE.get(method, RULE["fd"])
    return max(floor, slope * abs(nonlinearity) + intercept)


def coarsest_spacing(geometry, shape: tuple[int, int]) -> float:
    """Largest distance between neighbouring grid points (the coarsest spacing) in h."""
    (lo1, hi1), (lo2, hi2) = geometry.axes_bounds
    t2 = np.linspace(lo2, hi2, 257)[1:-1]
    t1 = np.zeros_like(t2)
    metric = geometry.metric(t1, t2)
    along1 = float(np.max(np.sqrt(metric[0, 0]))) * (hi1 - lo1) / shape[0]
    along2 = float(np.max(np.sqrt(metric[1, 1]))) * (hi2 - lo2) / shape[1]
    return max(along1, along2)


def suggested_shape(shape: tuple[int, int], points: float, needed: float) -> list[int]:
    """``shape`` scaled up (to even sizes) so that ``points`` per λc become ``needed``."""
    factor = math.ceil(needed / points * 8) / 8
    return [int(2 * math.ceil(n * factor / 2)) for n in shape]
