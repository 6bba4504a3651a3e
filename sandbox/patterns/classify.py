"""The decision: "flat", "hexagons", "labyrinths" or "mixed" from independent measures.

"flat" if the amplitude is below :data:`~.thresholds.FLAT_AMPLITUDE`; "hexagons" if the
skewness, the Euler density and the hexagonal area fraction (relative to its attainable
maximum (N − Q)/N, Q the defects the curvature requires: :mod:`.lattice`) all say hexagons;
"labyrinths" if all three say stripes/labyrinths; "mixed" otherwise (coexisting domains, or
a measure that disagrees). The thresholds are in :mod:`.thresholds`.

**Skewness** of u: hexagons of dimples, u = A[cos k1·r + cos k2·r + cos k3·r] with A < 0
(Eq. 71), have a one-sided distribution: deep isolated minima (3A) and a broad shallow top
(−3A/2); their skewness is −2/√6 ≈ −0.82 (+0.82 for bumps). Stripes and labyrinths are
symmetric under u → −u up to small terms: skewness ≈ 0. Its sign picks the spots
(:func:`~.dimples.spot_field`).

:func:`classify` runs the measures in steps: the statistics of u in the region, the pattern
wavelength (:mod:`.wavelength`), the topology of the spot set (:mod:`.topology`), the
dimples and their lattice (:mod:`.dimples`, :mod:`.lattice`), then :func:`_decide`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from . import on_mesh
from .dimples import find_dimples, spot_field
from .lattice import LatticeMeasures, coordination_numbers, lattice_measures
from .report import PatternReport
from .surface import cell_weights, required_charge
from .thresholds import (
    DIMPLE_DEPTH,
    EULER_HEXAGONS,
    EULER_LABYRINTHS,
    FLAT_AMPLITUDE,
    HEX_AREA_HEXAGONS,
    HEX_AREA_LABYRINTHS,
    MERGE_DISTANCE,
    SKEW_HEXAGONS,
    SKEW_LABYRINTHS,
)
from .topology import SpotTopology, isolated_dimples, spot_topology
from .wavelength import pattern_wavelength

if TYPE_CHECKING:
    import pde

    from geometries.grid import SurfaceGrid

__all__ = ["classify"]


def classify(
    u: np.ndarray | pde.ScalarField,
    grid: SurfaceGrid | None = None,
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
        ValueError: u is not finite, or its shape or the mask do not fit the grid, or the
            grid has neither (θ1, θ2) rings nor triangles (a mesh's vertices: the
            measures look at its edges and triangles, :mod:`.on_mesh`).
    """
    grid, data, region = _validated(u, grid, mask)
    if data.ndim != 2 and not on_mesh.is_mesh_grid(grid):
        raise ValueError(f"classify: a grid of shape {data.shape} has no (θ1, θ2) rings")
    weights = cell_weights(grid)
    values = data[region]
    area = float(np.sum(weights[region]))
    amplitude = float(values.max() - values.min())
    mean, std, skewness = _moments(values, weights[region])
    spot_sign = 1 if skewness > 0 else -1
    statistics = dict(area=area, amplitude=amplitude, mean=mean, std=std, spot_sign=spot_sign)
    if std <= 0:  # a constant: nothing but "flat" to report
        decision = _decide(amplitude, flat_amplitude, 0.0, math.nan, 0.0)
        return PatternReport(*decision, skewness=0.0, **statistics)
    w = spot_field(data, spot_sign)
    wavelength = pattern_wavelength(data, grid, region)
    level, depth = _levels(w, region, weights)
    if on_mesh.is_mesh_grid(grid):
        spots = on_mesh.spot_topology(w, level, grid, region, area, wavelength)
        dimples = _mesh_dimples(w, grid, depth, region, wavelength, spots, area)
    else:
        spots = spot_topology(w, level, grid, region, area, wavelength)
        dimples = _dimples(w, grid, depth, region, wavelength, spots, area)
    euler_density = _euler_density(spots, dimples.lattice, area)
    decision = _decide(
        amplitude, flat_amplitude, skewness, euler_density, dimples.lattice.hex_area_relative
    )
    return _report(decision, statistics, skewness, wavelength, spots, dimples, euler_density)


def _validated(
    u: np.ndarray | pde.ScalarField, grid: SurfaceGrid | None, mask: np.ndarray | None
) -> tuple[SurfaceGrid, np.ndarray, np.ndarray]:
    """(grid, values, region) of the input, or a ValueError naming what does not fit."""
    if grid is None:
        grid = u.grid
    data = np.asarray(getattr(u, "data", u), dtype=float)
    if data.shape != tuple(grid.shape):
        msg = f"u has shape {data.shape}, the grid {tuple(grid.shape)}"
        raise ValueError(msg)
    if not np.all(np.isfinite(data)):
        raise ValueError("u is not finite: nothing to classify")
    if mask is None:
        return grid, data, np.ones(data.shape, dtype=bool)
    region = np.asarray(mask, dtype=bool)
    if region.shape != data.shape:
        msg = f"mask has shape {region.shape}, the grid {data.shape}"
        raise ValueError(msg)
    if not region.any():
        raise ValueError("mask selects no grid cell")
    return grid, data, region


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


def _levels(
    w: np.ndarray, region: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Spot level (mean of w) and dimple depth (mean − DIMPLE_DEPTH · std) of every cell.

    Both are taken per part, the region and the rest of the surface, so that the spots and
    dimples of the region do not depend on the pattern outside it.
    """
    level = np.empty(w.shape)
    depth = np.empty(w.shape)
    for part in (region, ~region):
        if not part.any():
            continue
        m, s, _ = _moments(w[part], weights[part])
        level[part] = m
        depth[part] = m - DIMPLE_DEPTH * s
    return level, depth


@dataclass
class _Dimples:
    """The dimples in the region: coordinates, positions in R³, isolated ones, lattice
    (on a mesh θ is NaN and ``vertices`` the dimples' vertices)."""

    theta: np.ndarray
    positions: np.ndarray
    n_isolated: int
    lattice: LatticeMeasures
    vertices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))


def _dimples(
    w: np.ndarray,
    grid: SurfaceGrid,
    depth: np.ndarray,
    region: np.ndarray,
    wavelength: float,
    spots: SpotTopology,
    area: float,
) -> _Dimples:
    """Dimples (depth per region), triangulated over the whole surface."""
    merge = MERGE_DISTANCE * wavelength if math.isfinite(wavelength) else None
    i, j, theta = find_dimples(w, grid, depth, merge)
    triangulation = coordination_numbers(theta, grid)
    in_region = region[i, j]
    theta_r = theta[in_region]
    positions = np.asarray(grid.geometry.embedding(theta_r[:, 0], theta_r[:, 1]), dtype=float)
    isolated = isolated_dimples(spots, i, j)
    charge = required_charge(grid, region)
    return _Dimples(
        theta=theta_r,
        positions=positions.reshape(3, -1).T,
        n_isolated=int(np.sum(isolated[in_region])),
        lattice=lattice_measures(triangulation, in_region, isolated, area, charge),
    )


def _mesh_dimples(
    w: np.ndarray,
    grid: Any,
    depth: np.ndarray,
    region: np.ndarray,
    wavelength: float,
    spots: SpotTopology,
    area: float,
) -> _Dimples:
    """Dimples on a mesh's vertices (:mod:`.on_mesh`), triangulated over the whole surface."""
    merge = MERGE_DISTANCE * wavelength if math.isfinite(wavelength) else None
    vertices, positions = on_mesh.find_dimples(w, grid, depth, merge)
    triangulation = on_mesh.triangulate(vertices, positions, grid)
    in_region = region[vertices]
    isolated = isolated_dimples(spots, vertices)
    charge = on_mesh.required_charge(grid, region)
    z_edges_lengths = (triangulation.z, triangulation.edges, triangulation.lengths)
    return _Dimples(
        theta=np.full((int(in_region.sum()), 2), np.nan),
        positions=positions[in_region],
        n_isolated=int(np.sum(isolated[in_region])),
        lattice=lattice_measures(z_edges_lengths, in_region, isolated, area, charge),
        vertices=vertices[in_region],
    )


def _euler_density(spots: SpotTopology, lattice: LatticeMeasures, area: float) -> float:
    """χ of the spot set per hexagon cell: the cell (√3/2) d² of the dimples' own lattice
    spacing d where they have one, else the cell (2/√3) λ² of the pattern wavelength
    (:func:`~.topology.spot_topology`; stripes have no dimples).

    The lattice cell is the hexagon cell itself; the wavelength is its proxy, and the
    Rayleigh quotient behind it counts the harmonics of strongly nonlinear dimples: on a
    Table I sphere of R = 20 h (B = 1.37) λ = 0.78 λc, so that hexagons read χ 0.72 per
    wavelength cell and 1.03 per lattice cell (R = 24 h: 0.84 and 1.02; R = 40 h: 0.96 and
    1.00; docs/classifier.md).
    """
    if math.isfinite(lattice.spacing):
        return spots.euler_characteristic * math.sqrt(3) / 2 * lattice.spacing**2 / area
    return spots.euler_density


def _decide(
    amplitude: float,
    flat_amplitude: float,
    skewness: float,
    euler_density: float,
    hex_area: float,
) -> tuple[str, str]:
    """(pattern, reason): the class, and the votes it rests on (``hex_area``: the
    hexagonal area fraction relative to its attainable maximum)."""
    if amplitude < flat_amplitude:
        return "flat", f"amplitude {amplitude:.3g} < {flat_amplitude:g}"
    skew = abs(skewness)
    euler = 0.0 if math.isnan(euler_density) else euler_density
    hexagon_votes = {
        f"|skewness| {skew:.2f} >= {SKEW_HEXAGONS}": skew >= SKEW_HEXAGONS,
        f"euler density {euler:.2f} >= {EULER_HEXAGONS}": euler >= EULER_HEXAGONS,
        f"relative hex area {hex_area:.2f} >= {HEX_AREA_HEXAGONS}": hex_area >= HEX_AREA_HEXAGONS,
    }
    labyrinth_votes = {
        f"|skewness| {skew:.2f} < {SKEW_LABYRINTHS}": skew < SKEW_LABYRINTHS,
        f"euler density {euler:.2f} < {EULER_LABYRINTHS}": euler < EULER_LABYRINTHS,
        f"relative hex area {hex_area:.2f} < {HEX_AREA_LABYRINTHS}": hex_area < HEX_AREA_LABYRINTHS,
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


def _report(
    decision: tuple[str, str],
    statistics: dict[str, Any],
    skewness: float,
    wavelength: float,
    spots: SpotTopology,
    dimples: _Dimples,
    euler_density: float,
) -> PatternReport:
    """The report of a pattern that is not constant."""
    lattice = dimples.lattice
    return PatternReport(
        *decision,
        skewness=skewness,
        **statistics,
        wavenumber=2 * math.pi / wavelength,
        wavelength=wavelength,
        euler_characteristic=spots.euler_characteristic,
        n_components=int(spots.n_components),
        euler_density=float(euler_density),
        elongation=spots.elongation,
        n_dimples=len(dimples.theta),
        n_isolated=dimples.n_isolated,
        six_fold_fraction=lattice.six_fold_fraction,
        six_fold_relative=lattice.six_fold_relative,
        required_charge=lattice.required_charge,
        defect_charge=lattice.defect_charge,
        n_defects=lattice.n_defects,
        spacing=lattice.spacing,
        hex_area_fraction=float(lattice.hex_area_fraction),
        hex_area_relative=float(lattice.hex_area_relative),
        coordination_counts=lattice.coordination_counts,
        dimple_positions=dimples.positions,
        dimple_theta=dimples.theta,
        dimple_vertices=dimples.vertices,
        coordination=lattice.coordination,
    )
