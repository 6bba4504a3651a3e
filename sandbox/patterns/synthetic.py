"""Known patterns on surfaces: the starts from which the classifier is validated.

* :func:`geodesic_points`: the icosadeltahedral (class I geodesic) lattice of frequency m
  on the unit sphere, N = 10m² + 2 points: exactly 12 five-fold points (the icosahedron's
  vertices) and N − 12 six-fold ones, the best-ordered triangular lattice a sphere allows.
* :func:`dimple_lattice`: a dimple (a Gaussian of depth ``amplitude``) at each of a set of
  points on the surface; :func:`sphere_hexagons` puts them on the geodesic lattice whose
  spacing is closest to that of the hexagons of Eq. (71), d = 4π/(√3 k_c).
* :func:`triad_hexagons`: Eq. (71) laid out in the coordinates (ℓ1 θ1, ℓ2 θ2) of a doubly
  periodic surface (ℓα the mean length of a unit of θα: the plane's x, y; on a torus
  R1 and R2), with the triad k1 = (k_x, 0), k2,3 = (−k_x/2, ±k_y) rounded to the periods,
  so that it closes on itself (its spacing then varies with the metric, as on a torus).
* :func:`ring_lattice`: points in rows of constant θ2 on a doubly periodic surface (plane,
  torus), uniform in the isothermal coordinates (θ1, ψ) with ``counts[j]`` points in row
  j: a conformal image of a triangular lattice, without defects where the counts are
  equal; a row with fewer points beside one with more inserts bound 5–7 pairs
  (dislocations) at their seam, one per point of difference.
* :func:`zonal_stripes`: stripes cos(k_c s) along the arc length s of θ2 (rings around
  the axis of a surface of revolution; on a sphere, concentric about the poles).

They are starting states: relaxed by the model, they become its hexagons, stripes or
domains of both (``benchmarks/classifier_validation.py``, docs/classifier.md). A scene
starts from them with ``initial.kind: hexagons`` or ``stripes`` (:func:`known_pattern`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from geometries.grid import SurfaceGrid

__all__ = [
    "KNOWN_PATTERNS",
    "dimple_lattice",
    "geodesic_points",
    "hexagon_spacing",
    "hexagons_possible",
    "known_pattern",
    "ring_lattice",
    "sphere_hexagons",
    "triad_hexagons",
    "zonal_stripes",
]


def hexagon_spacing(k_c: float) -> float:
    """Nearest-neighbour distance d = 4π/(√3 k_c) of the dimples of Eq. (71)."""
    return 4 * math.pi / (math.sqrt(3) * k_c)


def _icosahedron() -> tuple[np.ndarray, np.ndarray]:
    """Vertices (12, 3) on the unit sphere and faces (20, 3) of the icosahedron."""
    p = (1 + math.sqrt(5)) / 2
    v = np.array(
        [
            *[(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p)],
            *[(0, -1, -p), (0, 1, -p), (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)],
        ],
        dtype=float,
    )
    faces = np.array(
        [
            *[(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4)],
            *[(11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8)],
            *[(3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)],
        ]
    )
    return v / np.linalg.norm(v, axis=1, keepdims=True), faces


def geodesic_points(frequency: int) -> np.ndarray:
    """The class I geodesic lattice of ``frequency`` m ≥ 1 on the unit sphere, shape (N, 3).

    Each icosahedron face is cut into m² triangles and its points projected radially;
    N = 10m² + 2, with 12 five-fold and N − 12 six-fold points.
    """
    m = int(frequency)
    if m < 1:
        raise ValueError(f"frequency must be an integer >= 1, got frequency={frequency!r}")
    vertices, faces = _icosahedron()
    points = []
    for a, b, c in vertices[faces]:
        for i in range(m + 1):
            for j in range(m + 1 - i):
                points.append(a + (b - a) * i / m + (c - a) * j / m)
    points = np.array(points)
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    # the points on shared edges and vertices appear on several faces: keep one of each
    _, first = np.unique(np.round(points, 9), axis=0, return_index=True)
    return points[np.sort(first)]


def dimple_lattice(
    grid: SurfaceGrid, points: np.ndarray, spacing: float, amplitude: float = 1.0
) -> np.ndarray:
    """Σ_i −amplitude · exp(−|Θ − p_i|²/(2 s²)), s = spacing/4, at the grid's cells.

    ``points`` are positions in R³ on (or radially close to) the surface; distances are
    chords in R³, which is the arc length to O((s/R)²).
    """
    from scipy.spatial import cKDTree

    from .surface import surface_points

    cells = surface_points(grid)  # a mesh: its vertices
    s = spacing / 4
    u = np.zeros(len(cells))
    tree = cKDTree(cells)
    for p in np.asarray(points, dtype=float):
        near = tree.query_ball_point(p, 4 * s)
        d2 = np.sum((cells[near] - p) ** 2, axis=1)
        u[near] -= amplitude * np.exp(-d2 / (2 * s * s))
    return u.reshape(grid.shape)


def sphere_hexagons(grid: SurfaceGrid, k_c: float, amplitude: float = 1.0) -> np.ndarray:
    """Dimples on the geodesic lattice whose spacing is nearest d = 4π/(√3 k_c) (Eq. 71).

    A sphere of radius R holds N ≈ 4πR²/((√3/2) d²) such cells; the frequency m is the
    integer nearest sqrt((N − 2)/10).
    """
    radius = float(grid.geometry.radius)
    d = hexagon_spacing(k_c)
    n = 4 * math.pi * radius**2 / (math.sqrt(3) / 2 * d * d)
    frequency = max(1, round(math.sqrt(max(n - 2, 0) / 10)))
    return dimple_lattice(grid, radius * geodesic_points(frequency), d, amplitude)


def _mean_lengths(grid: SurfaceGrid) -> tuple[float, float]:
    """Mean length on the surface of a unit of θ1 and of θ2 (sqrt a_αα averaged)."""
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    metric = np.asarray(grid.geometry.metric(t1, t2), dtype=float)
    return float(np.mean(np.sqrt(metric[0, 0]))), float(np.mean(np.sqrt(metric[1, 1])))


def triad_hexagons(grid: SurfaceGrid, k_c: float, amplitude: float = 1.0) -> np.ndarray:
    """Eq. (71) with a triad rounded to the periods of a doubly periodic surface.

    u = −amplitude [cos(k_x x) + 2 cos(k_x x/2) cos(k_y y)], x = ℓ1 θ1, y = ℓ2 θ2, with
    k_x = 2π n/P1 (n whole cells of 4π/k_x along x, P1 = 2πℓ1 the period) and
    k_y = 2π m/P2 nearest (√3/2) k_c: dimples (A < 0), closed on the surface.
    """
    l1, l2 = _mean_lengths(grid)
    (lo1, hi1), (lo2, hi2) = grid.axes_bounds
    period1, period2 = l1 * (hi1 - lo1), l2 * (hi2 - lo2)
    cells_x = max(1, round(period1 * k_c / (4 * math.pi)))
    kx = 4 * math.pi * cells_x / period1
    ky = 2 * math.pi * max(1, round(period2 * math.sqrt(3) / 2 * k_c / (2 * math.pi))) / period2
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    x, y = l1 * (t1 - lo1), l2 * (t2 - lo2)
    return -amplitude * (np.cos(kx * x) + 2 * np.cos(kx * x / 2) * np.cos(ky * y))


def ring_lattice(grid: SurfaceGrid, counts: list[int] | np.ndarray) -> np.ndarray:
    """Points (θ1, θ2), shape (Σ counts, 2), in rows of constant θ2 on a doubly periodic
    surface: row j at ψ_j = (j + ½) P_ψ/M (M = len(counts) rows, ψ the isothermal
    coordinate of :class:`~.surface.Isothermal`, P_ψ its period) with ``counts[j]`` points
    at θ1 = (k + ½[j odd]) P1/counts[j].

    With equal counts n and P1/n ≈ (2/√3) P_ψ/M it is a triangular lattice in (θ1, ψ) and,
    the map being conformal, locally one on the surface (its spacing scales with
    sqrt(a11): on a torus by (R1 + R2)/(R1 − R2) from the inner to the outer rim), with
    every point six-fold. Where counts differ by k between two neighbouring rows, k
    dislocations (bound 5–7 pairs) sit on their seam; periodicity needs them in pairs of
    seams (M even keeps the rows' alternating offsets consistent)."""
    from .surface import Isothermal

    iso = Isothermal(grid)
    period1, period2 = iso.periods
    lo1 = grid.axes_bounds[0][0]
    rows = len(counts)
    psi = (np.arange(rows) + 0.5) * period2 / rows
    theta2 = iso.theta2(psi)
    points = []
    for j, n in enumerate(int(c) for c in counts):
        t1 = lo1 + (np.arange(n) + 0.5 * (j % 2)) * period1 / n
        points.append(np.stack([t1, np.full(n, theta2[j])], axis=-1))
    return np.concatenate(points)


def zonal_stripes(grid: SurfaceGrid, k_c: float, amplitude: float = 1.0) -> np.ndarray:
    """amplitude · cos(k s): rings of constant θ2, s the arc length along θ2, with k nearest
    k_c that closes on a periodic θ2 (on a sphere: k = k_c, s = R θ2)."""
    _, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    metric = np.asarray(grid.geometry.metric(np.zeros_like(t2[0]), t2[0]), dtype=float)
    (lo2, hi2) = grid.axes_bounds[1]
    ds = np.sqrt(metric[1, 1]) * (hi2 - lo2) / grid.shape[1]
    s_centres = np.cumsum(ds) - 0.5 * ds
    k = k_c
    if grid.periodic[1]:
        length = float(np.sum(ds))
        k = 2 * math.pi * max(1, round(length * k_c / (2 * math.pi))) / length
    return amplitude * np.cos(k * np.broadcast_to(s_centres, t2.shape))


KNOWN_PATTERNS = ("hexagons", "stripes")
"""The known starts of a scene's ``initial.kind``."""


def hexagons_possible(geometry) -> bool:
    """Whether :func:`known_pattern` can lay hexagons on ``geometry``: a sphere (the
    geodesic lattice) or a doubly periodic surface (the closed triad)."""
    return getattr(geometry, "kind", None) == "sphere" or all(geometry.periodic)


def known_pattern(kind: str, grid: SurfaceGrid, k_c: float, amplitude: float) -> np.ndarray:
    """The start ``initial.kind: hexagons`` or ``stripes`` at wavenumber ``k_c``.

    hexagons: :func:`sphere_hexagons` (dimples of depth ``amplitude``) on a sphere,
    :func:`triad_hexagons` on a doubly periodic surface; stripes: :func:`zonal_stripes`.
    """
    if kind == "stripes":
        return zonal_stripes(grid, k_c, amplitude)
    if kind != "hexagons":
        raise ValueError(f"kind={kind!r} is not one of {KNOWN_PATTERNS}")
    if all(grid.periodic):
        return triad_hexagons(grid, k_c, amplitude)
    if not hexagons_possible(grid.geometry):
        msg = f"hexagons need a sphere or a doubly periodic surface, not {grid.geometry.kind!r}"
        raise ValueError(msg)
    return sphere_hexagons(grid, k_c, amplitude)
