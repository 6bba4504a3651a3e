"""Pattern analysis: "flat", "hexagons", "labyrinths" or "mixed" from independent measures.

:func:`classify` ``(u, grid, mask=None)`` returns a :class:`PatternReport` with the class
and every measure it rests on, computed over the surface or over a region (``mask``, e.g.
the torus's inner K < 0 and outer K > 0 regions). All averages are area averages with
the grid's cell volumes, so the small polar cells of a sphere weigh what they cover.
:func:`pattern_wavelength` is the pattern's wavelength, the one estimate that the
classifier and :func:`sandbox.analysis.wavelength` share. Trackers and ``sandbox.analysis``
come in here.

The measures (each scale-invariant except the amplitude), one module each:

1. **amplitude** max u − min u. Below :data:`FLAT_AMPLITUDE` the surface is "flat".
2. **skewness** of u (:mod:`.classify`): ≈ ∓0.82 for hexagons of dimples/bumps, ≈ 0 for
   stripes and labyrinths; its sign decides whether the spots are minima or maxima
   (:mod:`.dimples`).
3. **wavelength** 2π/k, k² = ∫(∇u)²/∫(u − ū)² (:mod:`.wavelength`): the scale of the
   measures below.
4. **Euler characteristic** of the spot set per hexagon cell (of the dimples' lattice
   spacing, else of the wavelength), ``euler_density`` (:mod:`.topology`): 1 for
   hexagons, 0 for stripes and labyrinths.
5. **dimples** (:mod:`.dimples`) and their triangulation (:mod:`.lattice`): coordination
   numbers, six-fold fraction, defect charge Σ(6 − z), spacing and the **hexagonal area
   fraction** covered by six-fold, isolated dimples; both fractions also relative to their
   attainable maximum (N − Q)/N, Q = (3/π)|∫K dω| the defects the curvature requires
   (12 on a sphere).
6. **elongation** of the spot components (:mod:`.topology`).

The decision (:mod:`.classify`) and its thresholds (:mod:`.thresholds`): "flat" below the
amplitude threshold; "hexagons" if skewness, Euler density and the relative hexagonal area
fraction all say hexagons; "labyrinths" if all three say stripes/labyrinths; "mixed" otherwise.
"""

from .classify import classify
from .report import PATTERNS, PatternReport
from .thresholds import FLAT_AMPLITUDE
from .wavelength import pattern_wavelength

__all__ = ["FLAT_AMPLITUDE", "PATTERNS", "PatternReport", "classify", "pattern_wavelength"]
