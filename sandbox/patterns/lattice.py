"""The lattice of the dimples: triangulation, coordination numbers, defect charge, spacing.

The dimples, placed on the surface with the embedding, are triangulated
(:func:`.triangulation.triangulate`, shared with the defect analysis): closed surfaces
with poles by the convex hull of the points projected radially onto a sphere (on a sphere:
exactly the spherical Delaunay triangulation, Σ(6 − z) = 12); doubly periodic surfaces by a
periodic Delaunay triangulation in isothermal coordinates (θ1, ψ), ψ = ∫ sqrt(a22/a11) dθ2,
in which the metric is conformal, ds² = a11 (dθ1² + dψ²), so that the local metric scales
both axes alike (plane: x, y; torus and plane: Σ(6 − z) = 0). From it: coordination
numbers z, the fraction of six-fold dimples, the defect charge Σ(6 − z) over the dimples in
the region, the local spacing d_i of each dimple (mean length of its edges; ``spacing`` is
their median) and the **hexagonal area fraction**: the area covered by six-fold, isolated
dimples, Σ (√3/2) d_i², over the area of the region (1 for a perfect lattice: each cell of
a triangular lattice of spacing d has area (√3/2) d²). Which dimples are isolated is a
question of the spot set (:func:`.topology.isolated_dimples`).

**Defects the surface requires.** However well ordered, a lattice of N dimples on a closed
surface has Σ(6 − z) = 6χ (Gauss–Bonnet; in a region, the charge Q = (3/π)|∫K dω| that
screens its curvature, :func:`.surface.required_charge`): on a sphere at least Q = 12 dimples
are not six-fold, so the six-fold fraction and the hexagonal area fraction cannot exceed
(N − Q)/N — 0.87 for the ~95 dimples of a sphere of R = 24 h, 0.998 for R = 200 h. The
*relative* measures divide by that bound, so that a perfectly ordered lattice reads 1 on
every surface and one threshold holds from small spheres to planes. They can exceed 1 in a
region whose curvature is not screened inside it (a strained lattice without defects, as
Eq. 71 laid out on a whole torus: Q = 12 on its outer half, no defect there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .triangulation import triangulate

if TYPE_CHECKING:
    from geometries.grid import SurfaceGrid

__all__ = ["LatticeMeasures", "coordination_numbers", "lattice_measures"]

_Triangulation = tuple[np.ndarray, np.ndarray, np.ndarray]
"""(z, edges, lengths) as :func:`coordination_numbers` returns them."""


def coordination_numbers(theta: np.ndarray, grid: SurfaceGrid) -> _Triangulation:
    """Coordination number z of each point of a triangulation of the points on the surface.

    The triangulation is :func:`.triangulation.triangulate` (the one the defect analysis uses):
    surfaces with poles by the convex hull of the points projected radially onto a unit
    sphere (for a sphere the spherical Delaunay triangulation), Σ(6 − z) = 12; doubly
    periodic surfaces by a periodic Delaunay triangulation in isothermal coordinates
    (3 × 3 tiling), Σ(6 − z) = 0.

    Args:
        theta: coordinates (θ1, θ2) of the points, shape (n, 2).
        grid: the surface grid.

    Returns:
        z, shape (n,) (empty if fewer than 4 points or no triangulation exists), the
        edges as pairs of point indices, shape (m, 2) (each edge once), and their
        lengths on the surface, shape (m,).
    """
    triangulation = triangulate(theta, grid)
    return triangulation.z, triangulation.edges, triangulation.lengths


@dataclass
class LatticeMeasures:
    """The coordination measures over the dimples in a region (NaN where there are none)."""

    six_fold_fraction: float = math.nan
    six_fold_relative: float = math.nan
    """Six-fold fraction over its attainable maximum (N − Q)/N (see the module docstring)."""
    required_charge: float = 0.0
    """Q = (3/π)|∫K dω| over the region: the defects its curvature requires."""
    defect_charge: int = 0
    n_defects: int = 0
    spacing: float = math.nan
    hex_area_fraction: float = 0.0
    hex_area_relative: float = 0.0
    """Hexagonal area fraction over its attainable maximum (N − Q)/N."""
    coordination_counts: dict[int, int] = field(default_factory=dict)
    coordination: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))


def lattice_measures(
    triangulation: _Triangulation,
    in_region: np.ndarray,
    isolated: np.ndarray,
    area: float,
    required_charge: float = 0.0,
) -> LatticeMeasures:
    """Six-fold fraction, defect charge, spacing and hexagonal area fraction in a region,
    and the six-fold and hexagonal area fractions relative to their attainable maximum.

    Args:
        triangulation: (z, edges, lengths) of all dimples (:func:`coordination_numbers`),
            triangulated over the whole surface so that dimples at the region's edge keep
            their true neighbours.
        in_region: which dimples lie in the region.
        isolated: which dimples are isolated (:func:`.topology.isolated_dimples`).
        area: area of the region.
        required_charge: Q, the defects the region's curvature requires
            (:func:`.surface.required_charge`; 12 on a whole sphere, 0 on a plane).
    """
    z_all, edges, lengths = triangulation
    if not len(z_all):
        return LatticeMeasures(required_charge=required_charge)
    # mean length of each dimple's edges: the local lattice spacing
    total = np.bincount(edges.ravel(), weights=np.repeat(lengths, 2), minlength=len(z_all))
    local_spacing = total / np.maximum(z_all, 1)
    z = z_all[in_region]
    d = local_spacing[in_region]
    hexagonal = (z == 6) & isolated[in_region]
    six_fold = float(np.mean(z == 6)) if len(z) else math.nan
    hex_area = float(np.sum(math.sqrt(3) / 2 * d[hexagonal] ** 2)) / area
    attainable = (len(z) - required_charge) / len(z) if len(z) else 0.0
    return LatticeMeasures(
        six_fold_fraction=six_fold,
        six_fold_relative=six_fold / attainable if attainable > 0 else math.nan,
        required_charge=required_charge,
        defect_charge=int(np.sum(6 - z)),
        n_defects=int(np.sum(z != 6)),
        spacing=float(np.median(d)) if len(d) else math.nan,
        hex_area_fraction=hex_area,
        hex_area_relative=hex_area / attainable if attainable > 0 else 0.0,
        coordination_counts={
            int(k): int(v) for k, v in zip(*np.unique(z, return_counts=True), strict=True)
        },
        coordination=z,
    )
