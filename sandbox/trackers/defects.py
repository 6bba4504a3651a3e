"""The defect variables of a result file (``trackers: {defects: true}``).

:class:`~.netcdf.NetCDFWriter` with ``defects=True`` analyses every saved frame with
:func:`sandbox.patterns.defects.analyse_defects` (from the frame's classification, which
it computes anyway) and stores, per frame::

    dimensions   defect (fixed: ``capacity`` slots), chain (the same)
    variables    n_dimples(time)          dimples found (also without a lattice)
                 n_disclinations(time)    sites with z ≠ 6 (charge 6 − z)
                 n_dislocations(time)     bound 5–7 pairs (maximum matching, scars included)
                 n_scars(time)            clusters of ≥ 3 neighbouring defect sites
                 defect_charge(time)      Σ(6 − z); attribute ``expected`` = 6χ
                 excess_defects(time)     Σ|6 − z| − |6χ|
                 lattice(time)            1: a lattice, analysed (Σ(6 − z) = 6χ checked),
                                          0: no lattice (flat, labyrinths, mixed, < 4
                                          dimples): every count above −1 but n_dimples
                 defect_theta1, defect_theta2(time, defect)   position of each defect site
                 defect_z(time, defect)       its coordination number
                 defect_K(time, defect)       Gaussian curvature K there
                 defect_cluster(time, defect) the chain (cluster) it belongs to
                 chain_size, chain_charge(time, chain)     sites and net charge Σ(6 − z)
                 chain_extent(time, chain)   largest chord between two of its sites (h)
                 chain_angle(time, chain)    angle of its principal axis to ∇K (degrees,
                                             0–90; NaN: one site, or ∇K = 0)
    (unused slots: NaN, −1; a frame with more defects than slots stores the first
    ``capacity``; its counts are complete)

The table of the run's last frame (``ds.isel(time=-1)``) is the run's table of defect
positions with their K and each chain's orientation against ∇K; the earlier frames give
their history.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..patterns.defects import SCALARS, DefectAnalysis

__all__ = ["COUNT_VARIABLES", "capacity_for", "create_defect_variables", "write_defect_frame"]

COUNT_VARIABLES: dict[str, str] = {
    "n_dimples": "dimples found (sandbox.patterns.dimples)",
    "n_disclinations": "dimples with coordination z != 6 (disclinations, charge 6 - z)",
    "n_dislocations": "bound 5-7 pairs (dislocations; those inside scars included)",
    "n_scars": "scars: clusters of 3 or more neighbouring disclinations",
    "defect_charge": "total topological charge sum(6 - z); 6 chi on a closed surface",
    "excess_defects": "sum |6 - z| - |6 chi|: defect charge beyond the topological minimum",
}
_SITE = {
    "defect_theta1": ("f8", "radian", "theta1 of the defect site"),
    "defect_theta2": ("f8", "radian", "theta2 of the defect site"),
    "defect_z": ("i4", "1", "coordination number z of the defect site"),
    "defect_K": ("f8", "1/h^2", "Gaussian curvature K at the defect site"),
    "defect_cluster": ("i4", "1", "the chain (cluster) of the defect site"),
}
_CHAIN = {
    "chain_size": ("i4", "1", "number of defect sites of the chain (its length)"),
    "chain_charge": ("i4", "1", "net charge sum(6 - z) of the chain"),
    "chain_extent": ("f8", "h", "largest chord between two sites of the chain"),
    "chain_angle": ("f8", "degree", "angle between the chain's axis and grad K (0-90)"),
}


def capacity_for(grid: Any) -> int:
    """Slots of the defect table: an eighth of the cells, within [64, 4096] (a dimple
    spans tens of cells at the resolutions the rule asks for)."""
    cells = int(np.prod(grid.shape))
    return int(min(4096, max(64, cells // 8)))


def create_defect_variables(ds, grid: Any, capacity: int) -> None:
    """The defect dimensions and variables (those missing, so that a resumed file without
    them gets them), unwritten frames holding the fill values."""
    from ..patterns.defects import euler_characteristic

    if "defect" not in ds.dimensions:
        ds.createDimension("defect", capacity)
        ds.createDimension("chain", capacity)
    for name, long_name in COUNT_VARIABLES.items():
        if name not in ds.variables:
            var = ds.createVariable(name, "i4", ("time",), fill_value=-1)
            var.long_name = long_name
            var.comment = "-1 where the frame has no lattice (lattice = 0)"
            if name == "defect_charge":
                var.expected = 6 * euler_characteristic(grid)
    if "lattice" not in ds.variables:
        var = ds.createVariable("lattice", "i1", ("time",), fill_value=-1)
        var.long_name = "whether the frame is a dimple lattice, analysed for defects"
        var.flag_values = np.array([0, 1], dtype="i1")
        var.flag_meanings = "no_lattice lattice"
    for table, dimension in ((_SITE, "defect"), (_CHAIN, "chain")):
        for name, (kind, units, long_name) in table.items():
            if name not in ds.variables:
                fill = np.nan if kind == "f8" else -1
                var = ds.createVariable(name, kind, ("time", dimension), fill_value=fill)
                var.units, var.long_name = units, long_name


def write_defect_frame(ds, n: int, analysis: DefectAnalysis | None) -> None:
    """Frame ``n``'s counts, flag and tables (None: not analysed, e.g. not finite)."""
    capacity = len(ds.dimensions["defect"])
    if analysis is None:
        for name in (*SCALARS, "lattice"):
            ds[name][n] = -1
        return
    for name, value in analysis.scalars().items():
        ds[name][n] = value
    ds["lattice"][n] = 1 if analysis.lattice else 0
    sites = analysis.sites[:capacity]
    k = len(sites)
    columns = {
        "defect_theta1": analysis.theta[sites, 0] if k else [],
        "defect_theta2": analysis.theta[sites, 1] if k else [],
        "defect_z": analysis.z[sites] if k else [],
        "defect_K": analysis.K[:k],
        "defect_cluster": analysis.cluster[sites] if k else [],
    }
    for name, values in columns.items():
        row = np.full(capacity, np.nan if _SITE[name][0] == "f8" else -1)
        row[:k] = values
        ds[name][n, :] = row
    chains = analysis.clusters[:capacity]
    c = len(chains)
    values = {
        "chain_size": [x.size for x in chains],
        "chain_charge": [x.charge for x in chains],
        "chain_extent": [x.extent for x in chains],
        "chain_angle": [x.angle if math.isfinite(x.angle) else np.nan for x in chains],
    }
    for name, column in values.items():
        row = np.full(capacity, np.nan if _CHAIN[name][0] == "f8" else -1)
        row[:c] = column
        ds[name][n, :] = row
