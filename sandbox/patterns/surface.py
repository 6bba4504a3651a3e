"""How the measures see the surface grid: its ends, neighbours across a pole, cell areas,
the disclination charge its curvature requires, and isothermal coordinates.

θ1 is periodic on every surface; θ2 is periodic on tori and planes and ends at the poles on
sphere-like surfaces, where the neighbour of cell (i, 0) is (i + n1/2, 0) across the pole.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from geometries.grid import SurfaceGrid

__all__ = ["Isothermal", "cell_weights", "grid_info", "pad", "required_charge", "surface_points"]


def grid_info(grid: SurfaceGrid) -> tuple[bool, bool, bool]:
    """(periodic θ1, periodic θ2, poles at the θ2 ends)."""
    periodic = tuple(bool(p) for p in grid.periodic)
    poles = getattr(grid.geometry, "theta2_ends", "periodic") == "poles"
    return periodic[0], periodic[1], poles and not periodic[1]


def pad(a: np.ndarray, grid: SurfaceGrid, fill: float) -> np.ndarray:
    """``a`` with one ghost cell per side: periodic wrap, or the cell across the pole."""
    per1, per2, poles = grid_info(grid)
    n1, n2 = a.shape
    p = np.full((n1 + 2, n2 + 2), fill, dtype=a.dtype)
    p[1:-1, 1:-1] = a
    if per2:
        p[1:-1, 0], p[1:-1, -1] = a[:, -1], a[:, 0]
    elif poles:  # neighbour of (i, 0) across the pole is (i + n1/2, 0)
        p[1:-1, 0] = np.roll(a[:, 0], n1 // 2)
        p[1:-1, -1] = np.roll(a[:, -1], n1 // 2)
    if per1:
        p[0, :], p[-1, :] = p[-2, :], p[1, :]
    return p


def surface_points(grid: SurfaceGrid) -> np.ndarray:
    """The grid's points in R³, shape (number of cells, 3): the embedding of the cell
    centres (a mesh: its vertices)."""
    if len(grid.shape) == 1 and hasattr(grid, "points"):  # a mesh's vertices
        return np.asarray(grid.points, dtype=float)
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    return np.asarray(grid.geometry.embedding(t1, t2), dtype=float).reshape(3, -1).T


def cell_weights(grid: SurfaceGrid) -> np.ndarray:
    """Area of every cell, shape ``grid.shape``: the weights of all area averages."""
    return np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), grid.shape)


def required_charge(grid: SurfaceGrid, region: np.ndarray) -> float:
    """Net disclination charge Σ(6 − z) that the curvature requires of a triangular lattice
    in ``region``: Q = (3/π) |∫_region K dω|.

    By Gauss–Bonnet a triangulation of a closed surface has Σ(6 − z) = 6χ = (3/π)∫K dω:
    12 on a sphere (at least 12 dimples that are not six-fold, however well ordered the
    lattice), 0 on a torus and a plane. In a region the same count holds for the charge
    that screens its integrated curvature (the outer, K > 0 half of a torus: 12; its inner
    half: −12). Flat surfaces need none.
    """
    if getattr(grid.geometry, "flat", False):
        return 0.0
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    K = np.asarray(grid.geometry.gaussian_curvature(t1, t2), dtype=float)
    K = np.broadcast_to(K, grid.shape)
    inside = np.asarray(region, dtype=bool)
    return float(3 / np.pi * abs(np.sum(K[inside] * cell_weights(grid)[inside])))


class Isothermal:
    """Coordinates (θ1, ψ(θ2)) of a doubly periodic surface in which ds² ≈ ρ²(dθ1² + dψ²).

    Exact where the metric is diagonal and depends on θ2 only (plane, torus, surfaces of
    revolution): ψ = ∫ sqrt(a22/a11) dθ2, ρ = sqrt(a11). Otherwise each axis is scaled by
    its mean sqrt(a_αα) (a global approximation).
    """

    def __init__(self, grid: SurfaceGrid):
        geometry = grid.geometry
        (lo1, hi1), (lo2, hi2) = grid.axes_bounds
        self.lo1, self.lo2 = lo1, lo2
        t2 = np.linspace(lo2, hi2, 4097)
        m = np.asarray(geometry.metric(np.zeros_like(t2), t2), dtype=float)
        m_shift = np.asarray(geometry.metric(np.full_like(t2, lo1 + 0.377 * (hi1 - lo1)), t2))
        scale = float(np.max(np.abs(m)))
        conformal = np.allclose(m, m_shift, rtol=1e-9, atol=1e-12 * scale) and (
            np.max(np.abs(m[0, 1])) <= 1e-12 * scale
        )
        self._t2 = t2
        if conformal:
            f = np.sqrt(m[1, 1] / m[0, 0])
            psi = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(t2))])
            self._psi = psi
            self._rho = np.sqrt(m[0, 0])
            self.periods = np.array([hi1 - lo1, psi[-1]])
        else:
            g1 = float(np.mean(np.sqrt(m[0, 0])))
            g2 = float(np.mean(np.sqrt(m[1, 1])))
            self._psi = (t2 - lo2) * g2 / g1
            self._rho = np.full_like(t2, g1)
            self.periods = np.array([hi1 - lo1, (hi2 - lo2) * g2 / g1])

    def coordinates(self, theta: np.ndarray) -> np.ndarray:
        """(θ1 − lo1, ψ(θ2)) for coordinates of shape (n, 2)."""
        s1 = theta[:, 0] - self.lo1
        s2 = np.interp(theta[:, 1], self._t2, self._psi)
        return np.stack([s1, s2], axis=-1)

    def theta2(self, psi: np.ndarray) -> np.ndarray:
        """θ2 at the isothermal coordinate ψ (the inverse of :meth:`coordinates`' second
        axis, within one period)."""
        return np.interp(psi, self._psi, self._t2)

    def rho(self, theta2: np.ndarray) -> np.ndarray:
        """Conformal factor sqrt(a11) at θ2."""
        return np.interp(theta2, self._t2, self._rho)
