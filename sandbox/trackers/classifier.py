"""Pattern classifier: "flat", "hexagons", "labyrinths" or "mixed" from independent measures.

:func:`classify` ``(u, grid, mask=None)`` returns a :class:`PatternReport` with the class
and every measure it rests on, computed over the surface or over a region (``mask``, e.g.
the torus's inner K < 0 and outer K > 0 regions). All averages are area averages with
the grid's cell volumes, so the small polar cells of a sphere weigh what they cover.

The measures (each scale-invariant except the amplitude):

1. **amplitude** max u − min u. Below :data:`FLAT_AMPLITUDE` the surface is "flat".
2. **skewness** of u. Hexagons of dimples, u = A[cos k1·r + cos k2·r + cos k3·r] with
   A < 0 (Eq. 71), have a one-sided distribution: deep isolated minima (3A) and a broad
   shallow top (−3A/2); their skewness is −2/√6 ≈ −0.82 (+0.82 for bumps). Stripes
   and labyrinths are symmetric under u → −u up to small terms: skewness ≈ 0.
   The sign of the skewness decides which extrema are the *spots*: minima (dimples,
   ``spot_sign = −1``) for a negative skewness, maxima (bumps, +1) for a positive one.
   Below, w = u for dimples and w = −u for bumps (:func:`spot_field`), so that spots
   are always minima of w.
3. **Euler characteristic** χ of the spot set S = {w < mean w} (pixels as vertices,
   4-neighbour edges, 2×2 squares as faces; across the poles a polar vertex closes the
   cap; see :class:`CellComplex`), counted per hexagon cell of the pattern's wavenumber k
   (Rayleigh quotient k² = ∫(∇u)²/∫(u − ū)², cell area 8π²/(√3 k²)): ``euler_density``.
   Every spot of a hexagon pattern is a disk (χ = 1 per cell: density 1); stripes are
   bands closed around the surface (χ = 0); a labyrinth is a branched, perforated cluster
   with χ ≈ 0 (the Euler characteristic density of a Gaussian field vanishes at its mean
   level). In a region, χ is the sum of the local Euler characteristic of its cells (the
   set is not cut at the region's edge, which would turn bands into disks).
4. **dimples**: local minima of w below mean − :data:`DIMPLE_DEPTH` · std, found on the
   grid with its neighbours (θ1 periodic; θ2 periodic on tori and planes, across the pole
   on spheres: the neighbour of (i, 0) is (i + n1/2, 0); a pole itself is a candidate),
   refined to sub-cell positions by a parabola per axis, merged when closer than
   :data:`MERGE_DISTANCE` wavelengths, placed on the surface with the embedding, and
   triangulated: closed surfaces with poles by the convex hull of the points projected
   radially onto a sphere (on a sphere: exactly the spherical Delaunay triangulation,
   Σ(6 − z) = 12); doubly periodic surfaces by a periodic Delaunay triangulation in
   isothermal coordinates (θ1, ψ), ψ = ∫ sqrt(a22/a11) dθ2, in which the metric is
   conformal, ds² = a11 (dθ1² + dψ²), so that the local metric scales both axes alike
   (plane: x, y; torus and plane: Σ(6 − z) = 0). From it: coordination numbers z, the
   fraction of six-fold dimples, the defect charge Σ(6 − z) over the dimples in the
   region, the local spacing d_i of each dimple (mean length of its edges; ``spacing`` is
   their median) and the **hexagonal area fraction**: the area covered by six-fold,
   isolated dimples, Σ (√3/2) d_i², over the area of the region (1 for a perfect lattice:
   each cell of a triangular lattice of spacing d has area (√3/2) d²). A dimple is
   isolated when its spot component holds no other dimple and is round (elongation <
   :data:`ELONGATION_DIMPLE`): minima along a stripe's trough do not count.
5. **elongation** of the spot components: sqrt(λ1/λ2) of their second-moment tensor on
   the surface (1 for round dimples; ∞ for bands that wrap around the surface).

Decision (thresholds are the module constants below): "flat" if the amplitude is below
:data:`FLAT_AMPLITUDE`; "hexagons" if the skewness, the Euler density and the hexagonal
area fraction all say hexagons; "labyrinths" if all three say stripes/labyrinths;
"mixed" otherwise (coexisting domains, or a measure that disagrees).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "DIMPLE_DEPTH",
    "ELONGATION_DIMPLE",
    "ELONGATION_MIN_CELLS",
    "EULER_HEXAGONS",
    "EULER_LABYRINTHS",
    "FLAT_AMPLITUDE",
    "HEX_AREA_HEXAGONS",
    "HEX_AREA_LABYRINTHS",
    "MERGE_DISTANCE",
    "PATTERNS",
    "SKEW_HEXAGONS",
    "SKEW_LABYRINTHS",
    "CellComplex",
    "PatternReport",
    "cell_complex",
    "classify",
    "coordination_numbers",
    "euler_characteristic",
    "find_dimples",
    "spot_field",
]

PATTERNS: tuple[str, str, str, str] = ("flat", "hexagons", "labyrinths", "mixed")
"""The classes :func:`classify` returns."""

# ----------------------------------------------------------------------------- thresholds
FLAT_AMPLITUDE: float = 0.1
"""Peak-to-peak amplitude (units of h) below which a surface is "flat". Developed wrinkles
have U ~ 1–2 h (U_H = 9A/2 ≈ 1.8 for Fig. S1, U_L = 2√Σe); the seeded noise of a random
start (amplitude 0.01) and a decaying pattern in the flat phase stay far below 0.1 h.
Pass ``flat_amplitude`` to :func:`classify` for data in other units."""

DIMPLE_DEPTH: float = 1.0
"""A dimple is a local minimum of w at least this many standard deviations below the mean
of w (per region). Dimples of Eq. (71) lie 2.45 σ below the mean; the depth test drops
shallow minima of noise and of nearly flat regions."""

SKEW_HEXAGONS: float = 0.4
"""|skewness| at or above which the distribution of u says hexagons. Ideal hexagons
(Eq. 71) have 0.82; a hexagon domain covering a fraction f of a stripe background has
roughly f·0.82 (0.4 ≈ half the surface)."""

SKEW_LABYRINTHS: float = 0.3
"""|skewness| below which u is symmetric enough for stripes or labyrinths (0 ideally; the
sampling scatter of a random labyrinth of ~100 wavelengths² is ≈ 0.1)."""

EULER_HEXAGONS: float = 0.75
"""Euler density (χ of the spot set per hexagon cell of the pattern's wavenumber) at or
above which the spots are isolated disks, one per cell: 1 for hexagons, ≈ 0.5 for a
hexagon domain over half the surface."""

EULER_LABYRINTHS: float = 0.35
"""Euler density below which the spot set is made of bands and branched, perforated
clusters: 0 for stripes, 0 on average for a random (Gaussian) labyrinth at its mean level,
whose sampling scatter is ≈ 0.1."""

ELONGATION_DIMPLE: float = 2.0
"""A dimple counts towards the hexagonal area only if its spot component holds no other
dimple and has an elongation sqrt(λ1/λ2) below this (round dimples: ≈ 1; a minimum in a
stripe's trough lies in a band: elongation ≫ 2)."""

HEX_AREA_HEXAGONS: float = 0.65
"""Hexagonal area fraction at or above which six-fold dimples tile the region (1 for a
perfect lattice; ≈ 0.8–0.95 for simulated hexagons with defect scars; ≈ 0.5 for a
hexagon domain over half the surface)."""

HEX_AREA_LABYRINTHS: float = 0.35
"""Hexagonal area fraction below which no hexagon domain of note exists (0 for stripes:
they have no dimples)."""

MERGE_DISTANCE: float = 0.35
"""Minima closer than this many wavelengths 2π/k are one dimple (the deepest): neighbours
in a hexagon lattice are 1.15 wavelengths apart, and noise on a flat-bottomed dimple
(or on the ring of cells around a pole) makes several minima within one dimple."""

ELONGATION_MIN_CELLS: int = 3
"""Spot components of fewer grid cells are left out of the elongation statistics."""


# ----------------------------------------------------------------------------- the report
@dataclass
class PatternReport:
    """Class and measures of one pattern (see the module docstring for the measures).

    Scalars are NaN where a measure is undefined (e.g. no dimples). Arrays (positions in
    R³, coordination numbers) cover the dimples in the region only.
    """

    pattern: str
    reason: str
    area: float
    amplitude: float
    mean: float
    std: float
    skewness: float
    spot_sign: int
    # the measures below default to "undefined" (a flat field has none of them)
    wavenumber: float = math.nan
    wavelength: float = math.nan
    euler_characteristic: float = 0
    n_components: int = 0
    euler_density: float = math.nan
    elongation: float = math.nan
    n_dimples: int = 0
    n_isolated: int = 0
    six_fold_fraction: float = math.nan
    defect_charge: int = 0
    n_defects: int = 0
    spacing: float = math.nan
    hex_area_fraction: float = 0.0
    coordination_counts: dict[int, int] = field(default_factory=dict)
    dimple_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    dimple_theta: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    coordination: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)

    def as_dict(self) -> dict[str, Any]:
        """Scalar measures (and the coordination histogram) as a plain dict."""
        data = asdict(self)
        for key in ("dimple_positions", "dimple_theta", "coordination"):
            data.pop(key)
        return data


# ----------------------------------------------------------------------------- grid helpers
def _grid_info(grid) -> tuple[bool, bool, bool]:
    """(periodic θ1, periodic θ2, poles at the θ2 ends)."""
    periodic = tuple(bool(p) for p in grid.periodic)
    poles = getattr(grid.geometry, "theta2_ends", "periodic") == "poles"
    return periodic[0], periodic[1], poles and not periodic[1]


def _pad(a: np.ndarray, grid, fill: float) -> np.ndarray:
    """``a`` with one ghost cell per side: periodic wrap, or the cell across the pole."""
    per1, per2, poles = _grid_info(grid)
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


def _weights(grid) -> np.ndarray:
    return np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), grid.shape)


def _moments(u: np.ndarray, weights: np.ndarray) -> tuple[float, float, float]:
    """Area-weighted mean, standard deviation and skewness."""
    total = float(np.sum(weights))
    mean = float(np.sum(weights * u) / total)
    d = u - mean
    var = float(np.sum(weights * d * d) / total)
    std = math.sqrt(max(var, 0.0))
    if std <= 1e-14 * max(1.0, abs(mean)):
        return mean, std, 0.0
    return mean, std, float(np.sum(weights * d**3) / total) / std**3


def spot_field(u: np.ndarray, spot_sign: int) -> np.ndarray:
    """w = u for dimples (spot_sign = −1), w = −u for bumps (+1): spots are minima of w."""
    return u if spot_sign < 0 else -u


# ----------------------------------------------------------------------------- dimples
def find_dimples(
    w: np.ndarray,
    grid,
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
    n1, n2 = w.shape
    threshold = np.broadcast_to(np.asarray(threshold, dtype=float), w.shape)
    p = _pad(w, grid, np.inf)
    centre = p[1:-1, 1:-1]
    is_min = centre < threshold
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            nb = p[1 + di : n1 + 1 + di, 1 + dj : n2 + 1 + dj]
            is_min &= (centre < nb) if (di, dj) > (0, 0) else (centre <= nb)
    i, j = np.nonzero(is_min)
    (lo1, hi1), (lo2, hi2) = grid.axes_bounds
    d1, d2 = (hi1 - lo1) / n1, (hi2 - lo2) / n2
    c1, c2 = grid.axes_coords

    def offset(minus: np.ndarray, zero: np.ndarray, plus: np.ndarray) -> np.ndarray:
        curvature = minus - 2 * zero + plus
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = np.where(
                np.isfinite(curvature) & (curvature > 0), 0.5 * (minus - plus) / curvature, 0.0
            )
        return np.clip(np.nan_to_num(delta), -0.5, 0.5)

    w0 = p[i + 1, j + 1]
    t1 = c1[i] + d1 * offset(p[i, j + 1], w0, p[i + 2, j + 1])
    t2 = c2[j] + d2 * offset(p[i + 1, j], w0, p[i + 1, j + 2])
    values = w[i, j]
    _, _, poles = _grid_info(grid)
    if poles:  # a refined point beyond a pole lies on the other side of it
        over = (t2 < lo2) | (t2 > hi2)
        t2 = np.where(t2 < lo2, 2 * lo2 - t2, np.where(t2 > hi2, 2 * hi2 - t2, t2))
        t1 = np.where(over, t1 + 0.5 * (hi1 - lo1), t1)
        if n2 >= 2:
            extra = []
            for ring, next_ring, t_pole in ((0, 1, lo2), (n2 - 1, n2 - 2, hi2)):
                value = 1.5 * np.mean(w[:, ring]) - 0.5 * np.mean(w[:, next_ring])
                deepest = int(np.argmin(w[:, ring]))
                if value < w[deepest, ring] and value < np.mean(threshold[:, ring]):
                    extra.append((deepest, ring, lo1, t_pole, value))
            if extra:
                ei, ej, e1, e2, ev = (np.array(x) for x in zip(*extra, strict=True))
                i, j = np.concatenate([i, ei]).astype(int), np.concatenate([j, ej]).astype(int)
                t1, t2 = np.concatenate([t1, e1]), np.concatenate([t2, e2])
                values = np.concatenate([values, ev])
    t1 = lo1 + np.mod(t1 - lo1, hi1 - lo1)
    if grid.periodic[1]:
        t2 = lo2 + np.mod(t2 - lo2, hi2 - lo2)
    theta = np.stack([t1, t2], axis=-1)
    if merge_distance is not None and merge_distance > 0 and len(theta) > 1:
        keep = _merge(theta, values, grid, merge_distance)
        i, j, theta = i[keep], j[keep], theta[keep]
    return i, j, theta


def _merge(theta: np.ndarray, values: np.ndarray, grid, distance: float) -> np.ndarray:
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
    taken = np.zeros(len(theta), dtype=bool)
    kept = []
    for k in np.argsort(values, kind="stable"):
        if taken[k]:
            continue
        kept.append(k)
        taken[tree.query_ball_point(points[k], distance)] = True
    return np.sort(np.array(kept, dtype=int))


class _Isothermal:
    """Coordinates (θ1, ψ(θ2)) of a doubly periodic surface in which ds² ≈ ρ²(dθ1² + dψ²).

    Exact where the metric is diagonal and depends on θ2 only (plane, torus, surfaces of
    revolution): ψ = ∫ sqrt(a22/a11) dθ2, ρ = sqrt(a11). Otherwise each axis is scaled by
    its mean sqrt(a_αα) (a global approximation).
    """

    def __init__(self, grid):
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
            self._s1 = 1.0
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

    def rho(self, theta2: np.ndarray) -> np.ndarray:
        """Conformal factor sqrt(a11) at θ2."""
        return np.interp(theta2, self._t2, self._rho)


def coordination_numbers(theta: np.ndarray, grid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coordination number z of each point of a triangulation of the points on the surface.

    Surfaces with poles (sphere-like): convex hull of the embedded points projected
    radially onto a unit sphere about the surface's centroid (for a sphere this is the
    spherical Delaunay triangulation); Σ(6 − z) = 12. Doubly periodic surfaces: periodic
    Delaunay triangulation in isothermal coordinates (3 × 3 tiling); Σ(6 − z) = 0.
    Points get a deterministic jitter of 1e-9 of their spacing so that degenerate (e.g.
    cocircular) configurations are triangulated consistently in every periodic copy.

    Args:
        theta: coordinates (θ1, θ2) of the points, shape (n, 2).
        grid: the surface grid.

    Returns:
        z, shape (n,) (empty if fewer than 4 points or no triangulation exists), the
        edges as pairs of point indices, shape (m, 2) (each edge once), and their
        lengths on the surface, shape (m,).
    """
    from scipy.spatial import ConvexHull, Delaunay, QhullError

    theta = np.asarray(theta, dtype=float).reshape(-1, 2)
    n = len(theta)
    empty = np.zeros(0, dtype=int), np.zeros((0, 2), dtype=int), np.zeros(0)
    if n < 4:
        return empty
    rng = np.random.default_rng(12345)
    geometry = grid.geometry
    _, _, poles = _grid_info(grid)
    if poles:
        points = np.asarray(geometry.embedding(theta[:, 0], theta[:, 1]), dtype=float).T
        t1, t2 = grid.coordinate_arrays
        cells = np.asarray(geometry.embedding(t1, t2), dtype=float).reshape(3, -1)
        weights = _weights(grid).ravel()
        centre = cells @ weights / weights.sum()
        radial = points - centre
        radial /= np.linalg.norm(radial, axis=1, keepdims=True)
        radial += rng.normal(scale=1e-9 / math.sqrt(n), size=radial.shape)
        try:
            hull = ConvexHull(radial)
        except QhullError:
            return empty
        simplices = hull.simplices
        edges = np.concatenate([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [2, 0]]])
        edges = np.unique(np.sort(edges, axis=1), axis=0)
        z = np.bincount(edges.ravel(), minlength=n)
        lengths = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
        return z, edges, lengths
    iso = _Isothermal(grid)
    s = iso.coordinates(theta)
    periods = iso.periods
    spacing = math.sqrt(periods[0] * periods[1] / n)
    s = s + rng.normal(scale=1e-9 * spacing, size=s.shape)
    shifts = np.array([(k1, k2) for k1 in (-1, 0, 1) for k2 in (-1, 0, 1)], dtype=int)
    tiled = (s[None, :, :] + shifts[:, None, :] * periods).reshape(-1, 2)
    try:
        tri = Delaunay(tiled)
    except QhullError:
        return empty
    indptr, indices = tri.vertex_neighbor_vertices
    central = 4 * n + np.arange(n)  # shifts[4] == (0, 0): the copies in the original cell
    z = (indptr[central + 1] - indptr[central]).astype(int)
    src = np.repeat(np.arange(n), z)
    neighbours = np.concatenate([indices[indptr[v] : indptr[v + 1]] for v in central])
    dst = neighbours % n
    shift = shifts[neighbours // n]
    # every periodic edge (k, m, shift) is also seen from m as (m, k, −shift): keep one
    forward = (shift[:, 0] > 0) | ((shift[:, 0] == 0) & (shift[:, 1] > 0))
    keep = (src < dst) | ((src == dst) & forward)
    d = tiled[neighbours[keep]] - tiled[central[src[keep]]]
    rho = 0.5 * (iso.rho(theta[src[keep], 1]) + iso.rho(theta[dst[keep], 1]))
    edges = np.stack([src[keep], dst[keep]], axis=-1)
    return z, edges, rho * np.linalg.norm(d, axis=1)


# ----------------------------------------------------------------------------- topology
@dataclass
class CellComplex:
    """The cell complex of a set of grid cells, with its Euler characteristic.

    Vertices are the cells of the set (plus a polar vertex per capped pole), edges join
    4-neighbours in the set (θ1 periodic; θ2 periodic, or joined to the polar vertex on
    sphere-like surfaces), faces are the 2×2 blocks (and polar triangles) in the set.
    ``local`` splits χ among the vertices: each vertex counts 1, each edge −1/2 to both
    ends, each k-gon +1/k to each corner; summed over a region it is the Euler
    characteristic of the set attributed to that region, without the spurious disks and
    bands that cutting the set along the region's edge would create.
    """

    chi: int
    n_components: int
    labels: np.ndarray
    """Component of every cell (−1 outside the set), shape ``grid.shape``."""
    local: np.ndarray
    """Local Euler characteristic of every cell, shape ``grid.shape`` (0 outside)."""
    pole_local: np.ndarray
    """Local Euler characteristic of the two polar vertices (0 where not in the set)."""
    pole_labels: np.ndarray
    """Component of the two polar vertices (−1 where not in the set)."""


def cell_complex(
    inside: np.ndarray, grid, pole_inside: tuple[bool, bool] = (False, False)
) -> CellComplex:
    """Euler characteristic, components and local Euler characteristic of a set of cells.

    Args:
        inside: boolean array of ``grid.shape``.
        grid: the surface grid.
        pole_inside: whether the polar vertices (first, last θ2 end) belong to the set
            (sphere-like surfaces only).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    inside = np.asarray(inside, dtype=bool)
    per1, per2, poles = _grid_info(grid)
    n1, n2 = inside.shape
    n = inside.size
    index = np.arange(n).reshape(n1, n2)
    local = np.zeros(n + 2)
    local[:n] = inside.ravel()

    def shifted(a: np.ndarray, axis: int, periodic: bool) -> np.ndarray:
        """a[i + 1] along ``axis`` (False beyond a non-periodic end)."""
        if periodic:
            return np.roll(a, -1, axis=axis)
        out = np.zeros_like(a)
        if axis == 0:
            out[:-1] = a[1:]
        else:
            out[:, :-1] = a[:, 1:]
        return out

    src, dst = [], []
    for axis, periodic in ((0, per1), (1, per2)):
        both = inside & shifted(inside, axis, periodic)
        ia = index[both]
        ib = shifted(index, axis, periodic)[both]
        src.append(ia)
        dst.append(ib)
    # 2×2 blocks fully inside, with corners (i, j), (i+1, j), (i, j+1), (i+1, j+1)
    right = shifted(inside, 0, per1)
    up = shifted(inside, 1, per2)
    block = inside & right & up & shifted(up, 0, per1)
    corners = [index, shifted(index, 0, per1), shifted(index, 1, per2)]
    corners.append(shifted(corners[2], 0, per1))
    for corner in corners:
        np.add.at(local, corner[block], 0.25)
    faces = int(block.sum())
    vertices = int(inside.sum())
    if poles:
        for k, (column, on) in enumerate(((0, pole_inside[0]), (n2 - 1, pole_inside[1]))):
            if not on:
                continue
            pole = n + k
            vertices += 1
            local[pole] += 1
            ring = inside[:, column]
            src.append(np.full(int(ring.sum()), pole))
            dst.append(index[ring, column])
            triangle = ring & np.roll(ring, -1)
            faces += int(triangle.sum())
            local[pole] += triangle.sum() / 3
            np.add.at(local, index[triangle, column], 1 / 3)
            np.add.at(local, np.roll(index[:, column], -1)[triangle], 1 / 3)
    src_all = np.concatenate(src).astype(int)
    dst_all = np.concatenate(dst).astype(int)
    np.add.at(local, src_all, -0.5)
    np.add.at(local, dst_all, -0.5)
    chi = vertices - len(src_all) + faces
    graph = coo_matrix((np.ones(len(src_all)), (src_all, dst_all)), shape=(n + 2, n + 2))
    _, labels = connected_components(graph, directed=False)
    member = np.concatenate([inside.ravel(), np.asarray(pole_inside, dtype=bool) & poles])
    cell_labels = np.full(n + 2, -1)
    n_components = 0
    if member.any():
        _, compact = np.unique(labels[member], return_inverse=True)
        cell_labels[member] = compact
        n_components = int(compact.max() + 1)
    return CellComplex(
        chi=int(chi),
        n_components=n_components,
        labels=cell_labels[:n].reshape(n1, n2),
        local=local[:n].reshape(n1, n2),
        pole_local=local[n:],
        pole_labels=cell_labels[n:],
    )


def euler_characteristic(
    inside: np.ndarray, grid, pole_inside: tuple[bool, bool] = (False, False)
) -> tuple[int, int]:
    """Euler characteristic χ and number of connected components of a set of cells.

    χ of a disk is 1, of a band closed around a torus 0, of the whole sphere 2 (with
    ``pole_inside=(True, True)``); see :class:`CellComplex` for the complex.
    """
    complex_ = cell_complex(inside, grid, pole_inside)
    return complex_.chi, complex_.n_components


def _elongations(labels: np.ndarray, grid, n_components: int) -> np.ndarray:
    """sqrt(λ1/λ2) of the area-weighted second moments of each component on the surface."""
    if n_components == 0:
        return np.zeros(0)
    geometry = grid.geometry
    inside = labels >= 0
    lab = labels[inside]
    w = _weights(grid)[inside]
    _, _, poles = _grid_info(grid)
    t1, t2 = (np.broadcast_to(c, grid.shape)[inside] for c in grid.coordinate_arrays)
    total = np.bincount(lab, weights=w, minlength=n_components)
    if poles:
        x = np.asarray(geometry.embedding(t1, t2), dtype=float)  # (3, m)
        mean = np.array([np.bincount(lab, weights=w * xi, minlength=n_components) for xi in x])
        mean /= total
        d = x - mean[:, lab]
        cov = np.empty((n_components, 3, 3))
        for a in range(3):
            for b in range(a, 3):
                m = np.bincount(lab, weights=w * d[a] * d[b], minlength=n_components) / total
                cov[:, a, b] = cov[:, b, a] = m
        eig = np.linalg.eigvalsh(cov)[:, ::-1]
        wrapped = np.zeros(n_components, dtype=bool)
    else:
        iso = _Isothermal(grid)
        s = iso.coordinates(np.stack([t1, t2], axis=-1))
        rho = iso.rho(t2)
        deltas = []
        wrapped = np.zeros(n_components, dtype=bool)
        for axis in range(2):
            period = iso.periods[axis]
            angle = 2 * np.pi * s[:, axis] / period
            c = np.bincount(lab, weights=w * np.cos(angle), minlength=n_components)
            sn = np.bincount(lab, weights=w * np.sin(angle), minlength=n_components)
            centre = np.arctan2(sn, c) * period / (2 * np.pi)
            delta = np.mod(s[:, axis] - centre[lab] + 0.5 * period, period) - 0.5 * period
            extent = np.zeros(n_components)
            np.maximum.at(extent, lab, np.abs(delta))
            wrapped |= extent > 0.45 * period
            deltas.append(delta * rho)
        mean = np.array([np.bincount(lab, weights=w * d, minlength=n_components) for d in deltas])
        mean /= total
        d = np.array(deltas) - mean[:, lab]
        cov = np.empty((n_components, 2, 2))
        for a in range(2):
            for b in range(a, 2):
                m = np.bincount(lab, weights=w * d[a] * d[b], minlength=n_components) / total
                cov[:, a, b] = cov[:, b, a] = m
        eig = np.linalg.eigvalsh(cov)[:, ::-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.sqrt(np.where(eig[:, 1] > 0, eig[:, 0] / eig[:, 1], np.inf))
    ratio[wrapped] = np.inf
    return ratio


# ----------------------------------------------------------------------------- classify
def _wavenumber(data: np.ndarray, grid, region: np.ndarray, weights: np.ndarray) -> float:
    """k from the Rayleigh quotient k² = ∫(∇u)² dω / ∫(u − ū)² dω over the region."""
    operators = getattr(grid, "operators", None)
    if operators is not None and hasattr(operators, "gradient_squared"):
        grad2 = np.asarray(operators.gradient_squared(data), dtype=float)
    else:  # a plain py-pde grid
        import pde

        grad2 = pde.ScalarField(grid, data).gradient_squared("auto_periodic_neumann").data
    u = data[region]
    w = weights[region]
    mean = np.sum(w * u) / np.sum(w)
    power = float(np.sum(w * (u - mean) ** 2))
    if power <= 0:
        return math.nan
    k2 = float(np.sum(w * grad2[region])) / power
    return math.sqrt(k2) if k2 > 0 else math.nan


def _decide(
    amplitude: float,
    flat_amplitude: float,
    skewness: float,
    euler_density: float,
    hex_area: float,
) -> tuple[str, str]:
    if amplitude < flat_amplitude:
        return "flat", f"amplitude {amplitude:.3g} < {flat_amplitude:g}"
    skew = abs(skewness)
    euler = 0.0 if math.isnan(euler_density) else euler_density
    hexagon_votes = {
        f"|skewness| {skew:.2f} >= {SKEW_HEXAGONS}": skew >= SKEW_HEXAGONS,
        f"euler density {euler:.2f} >= {EULER_HEXAGONS}": euler >= EULER_HEXAGONS,
        f"hex area {hex_area:.2f} >= {HEX_AREA_HEXAGONS}": hex_area >= HEX_AREA_HEXAGONS,
    }
    labyrinth_votes = {
        f"|skewness| {skew:.2f} < {SKEW_LABYRINTHS}": skew < SKEW_LABYRINTHS,
        f"euler density {euler:.2f} < {EULER_LABYRINTHS}": euler < EULER_LABYRINTHS,
        f"hex area {hex_area:.2f} < {HEX_AREA_LABYRINTHS}": hex_area < HEX_AREA_LABYRINTHS,
    }
    if all(hexagon_votes.values()):
        return "hexagons", "; ".join(hexagon_votes)
    if all(labyrinth_votes.values()):
        return "labyrinths", "; ".join(labyrinth_votes)
    hexagon_yes = [k for k, v in hexagon_votes.items() if v]
    labyrinth_yes = [k for k, v in labyrinth_votes.items() if v]
    return "mixed", (
        f"hexagon evidence: {', '.join(hexagon_yes) or 'none'}; "
        f"labyrinth evidence: {', '.join(labyrinth_yes) or 'none'}"
    )


def classify(
    u,
    grid=None,
    mask: np.ndarray | None = None,
    *,
    flat_amplitude: float = FLAT_AMPLITUDE,
) -> PatternReport:
    """Classify the pattern u (on the whole surface, or in the region ``mask``).

    Args:
        u: values of shape ``grid.shape``, or a :class:`pde.ScalarField`.
        grid: the surface grid (taken from ``u`` when it is a field).
        mask: boolean array of ``grid.shape`` selecting a region (e.g. ``K < 0``); the
            statistics are computed over the region, the triangulation of the dimples
            over the whole surface (so that dimples at the region's edge keep their true
            neighbours), and the coordination measures over the dimples in the region.
        flat_amplitude: peak-to-peak amplitude below which the region is "flat".

    Returns:
        A :class:`PatternReport`; ``report.pattern`` is one of :data:`PATTERNS`.

    Raises:
        ValueError: u is not finite, or its shape or the mask do not fit the grid.
    """
    if grid is None:
        grid = u.grid
    data = np.asarray(getattr(u, "data", u), dtype=float)
    if data.shape != tuple(grid.shape):
        msg = f"u has shape {data.shape}, the grid {tuple(grid.shape)}"
        raise ValueError(msg)
    if not np.all(np.isfinite(data)):
        raise ValueError("u is not finite: nothing to classify")
    if mask is None:
        region = np.ones(data.shape, dtype=bool)
    else:
        region = np.asarray(mask, dtype=bool)
        if region.shape != data.shape:
            msg = f"mask has shape {region.shape}, the grid {data.shape}"
            raise ValueError(msg)
        if not region.any():
            raise ValueError("mask selects no grid cell")
    weights = _weights(grid)
    area = float(np.sum(weights[region]))
    values = data[region]
    amplitude = float(values.max() - values.min())
    mean, std, skewness = _moments(values, weights[region])
    spot_sign = 1 if skewness > 0 else -1
    nan = math.nan
    if std <= 0:  # a constant: nothing but "flat" to report
        pattern, reason = _decide(amplitude, flat_amplitude, 0.0, nan, 0.0)
        return PatternReport(
            pattern=pattern,
            reason=reason,
            area=area,
            amplitude=amplitude,
            mean=mean,
            std=std,
            skewness=0.0,
            spot_sign=spot_sign,
        )
    w = spot_field(data, spot_sign)
    wavenumber = _wavenumber(data, grid, region, weights)
    wavelength = 2 * math.pi / wavenumber if wavenumber > 0 else nan
    # area of one cell of a hexagonal lattice of wavenumber k: (√3/2) d², d = 4π/(√3 k)
    cell_area = 8 * math.pi**2 / (math.sqrt(3) * wavenumber**2) if wavenumber > 0 else nan

    # the spot set {w < mean w} (mean per region), its topology attributed to the region
    parts = [part for part in (region, ~region) if part.any()]
    level = np.empty(data.shape)
    depth = np.empty(data.shape)
    for part in parts:
        m, s, _ = _moments(w[part], weights[part])
        level[part] = m
        depth[part] = m - DIMPLE_DEPTH * s
    spots = w < level
    _, _, poles = _grid_info(grid)
    pole_inside = (False, False)
    pole_in_region = np.zeros(2, dtype=bool)
    if poles:
        pole_inside = tuple(bool(np.mean(w[:, c]) < np.mean(level[:, c])) for c in (0, -1))
        pole_in_region = np.array([np.mean(region[:, c]) > 0.5 for c in (0, -1)])
    cx = cell_complex(spots, grid, pole_inside)
    chi = float(np.sum(cx.local[region]) + np.sum(cx.pole_local[pole_in_region]))
    euler_density = chi * cell_area / area if math.isfinite(cell_area) else nan
    in_region_labels = np.unique(
        np.concatenate([cx.labels[region & spots], cx.pole_labels[pole_in_region]])
    )
    in_region_labels = in_region_labels[in_region_labels >= 0]
    n_comp = len(in_region_labels)
    elongations = _elongations(cx.labels, grid, cx.n_components)
    sizes = np.bincount(cx.labels[cx.labels >= 0], minlength=cx.n_components)
    chosen = in_region_labels[sizes[in_region_labels] >= ELONGATION_MIN_CELLS]
    elongation = float(np.median(elongations[chosen])) if len(chosen) else nan

    # dimples (depth per region), triangulated over the whole surface
    merge = MERGE_DISTANCE * wavelength if math.isfinite(wavelength) else None
    i, j, theta = find_dimples(w, grid, depth, merge)
    z_all, edges, lengths = coordination_numbers(theta, grid)
    in_region = region[i, j]
    theta_r = theta[in_region]
    positions = np.asarray(grid.geometry.embedding(theta_r[:, 0], theta_r[:, 1]), dtype=float)
    positions = positions.reshape(3, -1).T
    # a dimple is isolated when its spot component holds no other dimple and is round
    dimple_label = cx.labels[i, j]
    valid = dimple_label >= 0
    per_component = np.bincount(dimple_label[valid], minlength=cx.n_components)
    isolated = np.zeros(len(dimple_label), dtype=bool)
    isolated[valid] = (per_component[dimple_label[valid]] == 1) & (
        elongations[dimple_label[valid]] < ELONGATION_DIMPLE
    )
    if len(z_all):
        # mean length of each dimple's edges: the local lattice spacing
        total = np.bincount(edges.ravel(), weights=np.repeat(lengths, 2), minlength=len(z_all))
        local_spacing = total / np.maximum(z_all, 1)
        z = z_all[in_region]
        d = local_spacing[in_region]
        spacing = float(np.median(d)) if len(d) else nan
        six = float(np.mean(z == 6)) if len(z) else nan
        charge = int(np.sum(6 - z))
        n_defects = int(np.sum(z != 6))
        hexagonal = (z == 6) & isolated[in_region]
        hex_area = float(np.sum(math.sqrt(3) / 2 * d[hexagonal] ** 2)) / area
        counts = {int(k): int(v) for k, v in zip(*np.unique(z, return_counts=True), strict=True)}
    else:
        z = np.zeros(0, dtype=int)
        spacing, six, charge, n_defects, hex_area, counts = nan, nan, 0, 0, 0.0, {}
    pattern, reason = _decide(amplitude, flat_amplitude, skewness, euler_density, hex_area)
    return PatternReport(
        pattern=pattern,
        reason=reason,
        area=area,
        amplitude=amplitude,
        mean=mean,
        std=std,
        skewness=skewness,
        spot_sign=spot_sign,
        wavenumber=wavenumber,
        wavelength=wavelength,
        euler_characteristic=chi,
        n_components=int(n_comp),
        euler_density=float(euler_density),
        elongation=elongation,
        n_dimples=int(np.sum(in_region)),
        n_isolated=int(np.sum(isolated[in_region])),
        six_fold_fraction=six,
        defect_charge=charge,
        n_defects=n_defects,
        spacing=spacing,
        hex_area_fraction=float(hex_area),
        coordination_counts=counts,
        dimple_positions=positions,
        dimple_theta=theta_r,
        coordination=z,
    )
