"""The pattern's wavelength: the one estimate that the classifier and the analysis share.

λ = 2π/k, with k² the Rayleigh quotient of the surface gradient of the mean-free field
over the surface or over a region R::

    k² = ∫_R |∇(u − ū)|² dω / ∫_R (u − ū)² dω,      ū = ∫_R u dω / ∫_R dω

(k is the root-mean-square wavenumber of the pattern's power). Both users want the same
quantity, the length scale of the pattern: :func:`sandbox.analysis.wavelength` reports it,
and :func:`~sandbox.patterns.classify` sets with it the scale of dimple detection (minima
closer than :data:`~.thresholds.MERGE_DISTANCE` wavelengths merge) and the hexagon cell
(2/√3) λ² by which the Euler characteristic is counted. The Rayleigh quotient is the right
definition for both because

* it needs no basis, only the grid's gradient: it works alike on the plane, sphere, torus
  and surfaces of revolution, spectral or finite-volume, where a spectral peak would need
  a transform per geometry (and a finite-volume surface of revolution has none);
* it restricts to a region by restricting the integrals (the torus's K < 0 and K > 0
  halves get their own scale), where the spectrum of a masked field is smeared by the mask;
* it is exact for the patterns whose scale the measures are calibrated on: stripes
  cos(k·r), and the hexagons of Eq. (71), whose three modes all have |k| = k_c. Weak
  harmonics of saturated patterns raise it by their share of the power only.

The two uses differ only in the domain (the analysis: the whole surface; the classifier:
its region), hence the ``region`` parameter rather than two routines. The gradient is
taken on the whole surface, so that it is exact at the region's edge.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from geometries.grid import SurfaceGrid

__all__ = ["pattern_wavelength"]


def pattern_wavelength(u: np.ndarray, grid: SurfaceGrid, region: np.ndarray | None = None) -> float:
    """Pattern wavelength 2π/k of ``u`` from the Rayleigh quotient (see the module docstring).

    Args:
        u: values of shape ``grid.shape``.
        grid: the surface grid (its operators give the gradient, its cells the areas).
        region: boolean array of ``grid.shape`` to measure in (None: the whole surface).

    Returns:
        λ in the units of the grid (h); NaN for a constant ``u``, which has no wavelength.
    """
    data = np.asarray(u, dtype=float)
    weights = np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), data.shape)
    inside = np.ones(data.shape, dtype=bool) if region is None else np.asarray(region, bool)
    w = weights[inside]
    fluctuation = data - np.sum(w * data[inside]) / np.sum(w)  # the mean carries no wavelength
    power = float(np.sum(w * fluctuation[inside] ** 2))
    if power <= 0:
        return math.nan
    grad2 = np.asarray(grid.operators.gradient_squared(fluctuation), dtype=float)
    k2 = float(np.sum(w * grad2[inside])) / power
    return 2 * math.pi / math.sqrt(k2) if k2 > 0 else math.nan
