"""Dimples: the spots of a pattern, as local minima of the spot field w.

**Spot field.** The sign of the skewness of u decides which extrema are the *spots*:
minima (dimples, ``spot_sign = −1``) for a negative skewness, maxima (bumps, +1) for a
positive one. w = u for dimples and w = −u for bumps (:func:`spot_field`), so that spots
are always minima of w.

**Dimples** are local minima of w below mean − :data:`~.thresholds.DIMPLE_DEPTH` · std,
found on the grid with its neighbours (θ1 periodic; θ2 periodic on tori and planes, across
the pole on spheres: the neighbour of (i, 0) is (i + n1/2, 0); a pole itself is a
candidate), refined to sub-cell positions by a parabola per axis, and merged when closer
than :data:`~.thresholds.MERGE_DISTANCE` wavelengths. Their triangulation is in
:mod:`.lattice`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .surface import grid_info, pad

if TYPE_CHECKING:
    from geometries.grid import SurfaceGrid

__all__ = ["find_dimples", "merge_deepest", "spot_field"]


def spot_field(u: np.ndarray, spot_sign: int) -> np.ndarray:
    """w = u for dimples (spot_sign = −1), w = −u for bumps (+1): spots are minima of w."""
    return u if spot_sign < 0 else -u


def find_dimples(
    w: np.ndarray,
    grid: SurfaceGrid,
    threshold: np.ndarray | float,
    merge_distance: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local minima of ``w`` below ``threshold`` and their refined coordinates.

    A cell is a minimum when it is below its 8 neighbours (θ1 periodic; θ2 periodic or
    across the pole: the neighbour of (i, 0) is (i + n1/2, 0)); ties are broken by
    position, so that two equal neighbouring cells give one minimum and a plateau closed
    around the surface (a stripe trough, or the ring of cells around a pole) gives none.
    The position is refined by a parabola through the cell and its two neighbours, per
    axis. On sphere-like surfaces each pole is a candidate too, with the value
    1.5 w̄(ring 0) − 0.5 w̄(ring 1) extrapolated from the two rings around it, when that is
    below every cell of the first ring. Minima closer than ``merge_distance`` (on the
    surface) are merged into the deepest.

    Args:
        w: values on the grid, shape ``grid.shape``.
        grid: the surface grid.
        threshold: scalar or array of ``grid.shape``; a minimum must lie below it.
        merge_distance: merge minima closer than this (units of length; None: no merging).

    Returns:
        (i, j) cell indices of the minima (for a pole: the deepest cell of its ring), and
        their coordinates (θ1, θ2), shape (n, 2).
    """
    w = np.asarray(w, dtype=float)
    threshold = np.broadcast_to(np.asarray(threshold, dtype=float), w.shape)
    p = pad(w, grid, np.inf)
    i, j = _local_minima(p, threshold)
    t1, t2 = _refined(p, i, j, grid)
    values = w[i, j]
    _, _, poles = grid_info(grid)
    if poles:
        t1, t2 = _across_the_pole(t1, t2, grid)
        i, j, t1, t2, values = _with_poles(w, threshold, grid, (i, j, t1, t2, values))
    (lo1, hi1), (lo2, hi2) = grid.axes_bounds
    t1 = lo1 + np.mod(t1 - lo1, hi1 - lo1)
    if grid.periodic[1]:
        t2 = lo2 + np.mod(t2 - lo2, hi2 - lo2)
    theta = np.stack([t1, t2], axis=-1)
    if merge_distance is not None and merge_distance > 0 and len(theta) > 1:
        keep = _merge(theta, values, grid, merge_distance)
        i, j, theta = i[keep], j[keep], theta[keep]
    return i, j, theta


def _local_minima(p: np.ndarray, threshold: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cells of the padded ``p`` below ``threshold`` and their 8 neighbours, ties by position."""
    n1, n2 = p.shape[0] - 2, p.shape[1] - 2
    centre = p[1:-1, 1:-1]
    is_min = centre < threshold
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            nb = p[1 + di : n1 + 1 + di, 1 + dj : n2 + 1 + dj]
            # strict towards later neighbours, non-strict towards earlier ones: of two equal
            # cells exactly one is a minimum, and a closed plateau has none
            is_min &= (centre < nb) if (di, dj) > (0, 0) else (centre <= nb)
    return np.nonzero(is_min)


def _parabola_offset(minus: np.ndarray, zero: np.ndarray, plus: np.ndarray) -> np.ndarray:
    """Vertex of the parabola through three neighbouring values, in cells (within ±1/2)."""
    curvature = minus - 2 * zero + plus
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = np.where(
            np.isfinite(curvature) & (curvature > 0), 0.5 * (minus - plus) / curvature, 0.0
        )
    return np.clip(np.nan_to_num(delta), -0.5, 0.5)


def _refined(
    p: np.ndarray, i: np.ndarray, j: np.ndarray, grid: SurfaceGrid
) -> tuple[np.ndarray, np.ndarray]:
    """Sub-cell coordinates (θ1, θ2) of the minima (i, j) of the padded field ``p``."""
    (lo1, hi1), (lo2, hi2) = grid.axes_bounds
    n1, n2 = p.shape[0] - 2, p.shape[1] - 2
    d1, d2 = (hi1 - lo1) / n1, (hi2 - lo2) / n2
    c1, c2 = grid.axes_coords
    w0 = p[i + 1, j + 1]
    t1 = c1[i] + d1 * _parabola_offset(p[i, j + 1], w0, p[i + 2, j + 1])
    t2 = c2[j] + d2 * _parabola_offset(p[i + 1, j], w0, p[i + 1, j + 2])
    return t1, t2


def _across_the_pole(
    t1: np.ndarray, t2: np.ndarray, grid: SurfaceGrid
) -> tuple[np.ndarray, np.ndarray]:
    """A refined point beyond a pole lies on the other side of it: reflect θ2, turn θ1 by π."""
    (lo1, hi1), (lo2, hi2) = grid.axes_bounds
    over = (t2 < lo2) | (t2 > hi2)
    t2 = np.where(t2 < lo2, 2 * lo2 - t2, np.where(t2 > hi2, 2 * hi2 - t2, t2))
    t1 = np.where(over, t1 + 0.5 * (hi1 - lo1), t1)
    return t1, t2


def _with_poles(
    w: np.ndarray, threshold: np.ndarray, grid: SurfaceGrid, found: tuple[np.ndarray, ...]
) -> tuple[np.ndarray, ...]:
    """``found`` = (i, j, θ1, θ2, w) of the minima, with the poles that are minima appended.

    A pole is no cell, so the neighbour test cannot see a dimple centred on it (the ring of
    cells around it is a plateau, which has no minimum): its value is extrapolated from
    the two rings around it.
    """
    n2 = w.shape[1]
    if n2 < 2:
        return found
    (lo1, _), (lo2, hi2) = grid.axes_bounds
    extra = []
    for ring, next_ring, t_pole in ((0, 1, lo2), (n2 - 1, n2 - 2, hi2)):
        value = 1.5 * np.mean(w[:, ring]) - 0.5 * np.mean(w[:, next_ring])
        deepest = int(np.argmin(w[:, ring]))
        if value < w[deepest, ring] and value < np.mean(threshold[:, ring]):
            extra.append((deepest, ring, lo1, t_pole, value))
    if not extra:
        return found
    i, j, t1, t2, values = found
    ei, ej, e1, e2, ev = (np.array(x) for x in zip(*extra, strict=True))
    i, j = np.concatenate([i, ei]).astype(int), np.concatenate([j, ej]).astype(int)
    return i, j, np.concatenate([t1, e1]), np.concatenate([t2, e2]), np.concatenate([values, ev])


def _merge(theta: np.ndarray, values: np.ndarray, grid: SurfaceGrid, distance: float) -> np.ndarray:
    """Indices of the points kept when points closer than ``distance`` merge into the deepest."""
    from scipy.spatial import cKDTree

    geometry = grid.geometry
    if getattr(geometry, "flat", False) and all(grid.periodic):
        (lo1, hi1), (lo2, hi2) = grid.axes_bounds
        points = np.stack([theta[:, 0] - lo1, theta[:, 1] - lo2], axis=-1)
        box = np.array([hi1 - lo1, hi2 - lo2])
        tree = cKDTree(np.mod(points, box), boxsize=box)
        points = np.mod(points, box)
    else:  # the embedding in R³ is periodic where the surface is
        points = np.asarray(geometry.embedding(theta[:, 0], theta[:, 1]), dtype=float).T
        tree = cKDTree(points)
    return merge_deepest(points, values, distance, tree)


def merge_deepest(
    points: np.ndarray, values: np.ndarray, distance: float, tree: Any = None
) -> np.ndarray:
    """Indices (ascending) of the points kept when points closer than ``distance`` merge
    into the deepest (lowest ``values``); ``tree``: a ``cKDTree`` of ``points`` (built
    from them in R³ if None)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points) if tree is None else tree
    taken = np.zeros(len(points), dtype=bool)
    kept = []
    for k in np.argsort(values, kind="stable"):
        if taken[k]:
            continue
        kept.append(k)
        taken[tree.query_ball_point(points[k], distance)] = True
    return np.sort(np.array(kept, dtype=int))
