"""The thresholds of the measures and of the decision, tuned together (units noted per value).

Each value says what it separates and why it sits where it does; :func:`~.classify.classify`
reads them, and ``flat_amplitude`` overrides :data:`FLAT_AMPLITUDE` for data in other units.
"""

from __future__ import annotations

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
    "SKEW_HEXAGONS",
    "SKEW_LABYRINTHS",
]

FLAT_AMPLITUDE: float = 0.1
"""Peak-to-peak amplitude (units of h) below which a surface is "flat". Developed wrinkles
have U ~ 1–2 h (U_H = 9A/2 ≈ 1.8 for Fig. S1, U_L = 2√Σe); the seeded noise of a random
start (amplitude 0.01) and a decaying pattern in the flat phase stay far below 0.1 h.
Pass ``flat_amplitude`` to :func:`~.classify.classify` for data in other units."""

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
"""Hexagonal area fraction, relative to its attainable maximum (N − Q)/N, at or above which
six-fold dimples tile the region (1 for a perfect lattice, also on a sphere with its 12
required five-fold dimples; ≈ 0.8–0.95 for simulated hexagons with defect scars; ≈ 0.5 for
a hexagon domain over half the surface). Relative, because Q/N of the area cannot be
six-fold: 13 % on a sphere of R = 24 h (95 dimples), where relaxed hexagons read 0.63–0.81
raw and 0.72–0.93 relative (docs/classifier.md)."""

HEX_AREA_LABYRINTHS: float = 0.35
"""Relative hexagonal area fraction below which no hexagon domain of note exists (0 for
stripes: they have no dimples)."""

MERGE_DISTANCE: float = 0.35
"""Minima closer than this many wavelengths 2π/k are one dimple (the deepest): neighbours
in a hexagon lattice are 1.15 wavelengths apart, and noise on a flat-bottomed dimple
(or on the ring of cells around a pole) makes several minima within one dimple."""

ELONGATION_MIN_CELLS: int = 3
"""Spot components of fewer grid cells are left out of the elongation statistics."""
