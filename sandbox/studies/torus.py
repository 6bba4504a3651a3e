"""The torus of Fig. S2: the pattern of each curvature region against the coefficient a.

On a torus the Gaussian curvature K is positive on the outer half (θ2 near 0) and
negative on the inner, saddle-shaped half. The seed (Fig. S2, Eq. 34 on R1 = 80 h,
R2 = 16 h with γ0 = −0.079, c = 0.075) shows hexagons everywhere at a = 0.017
(Σe = 0.25), labyrinths in the inner region while the outer keeps hexagons at a = 0.016
(Σe = 0.5), and labyrinths everywhere at a = 0.007 (Σe = 2.0): lowering a (raising the
excess stress) takes the inner region out of hexagons first.

The study sweeps a (``model.coefficients.a``) and reports per value, from the combined
file and each run's result file (:func:`sandbox.analysis.regional_statistics`, with the
classifier of the report's version: the classes and the measures are computed together):
the class of each region and the measures behind it (six-fold fraction of the dimple lattice,
skewness of u, Euler density, amplitude), and where each region leaves hexagons — the
interval of a between the last hexagonal and the first non-hexagonal value, scanning
from large to small a — against the seed's three panels.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from . import (
    ReportError,
    Result,
    paired,
    provenance,
    rerun_changes,
    run_files,
    run_shape,
    transition,
)

__all__ = [
    "CHECK_KEYS",
    "CHECK_VERDICT",
    "CLASS_MEASURES",
    "REGIONS",
    "SEED",
    "check",
    "compute",
    "hexagon_edges",
]

CHECK_KEYS = ["a"]
CHECK_VERDICT = "same classes"
"""What identifies a value of :func:`check`'s table, and its column saying that both
regions kept their classes (:func:`sandbox.studies.confirm`)."""

SEED = {
    0.017: ("hexagons", "hexagons"),
    0.016: ("hexagons", "labyrinths"),
    0.007: ("labyrinths", "labyrinths"),
}
"""The seed's Fig. S2: a -> (outer, inner) class of its panels (a), (b), (c)."""

REGIONS = ("outer", "inner")
MEASURES = ("six_fold_fraction", "skewness", "euler_density", "hex_area_relative", "amplitude")
"""The measures of each region in the table (:class:`sandbox.patterns.report.PatternReport`;
the classifier's three votes are the skewness, the Euler density and the relative hex
area)."""
CLASS_MEASURES = ("six_fold_fraction", "skewness", "euler_density", "hex_area_relative")
"""The measures :func:`check` gives before and after a rerun, per region."""


def _regional(path) -> dict[str, dict[str, float]]:
    from ..analysis import open_result, regional_statistics

    with open_result(path, frames="last") as run:
        statistics = regional_statistics(run)
    return {
        region.split()[0]: {  # "outer (K > 0)" -> "outer"
            "pattern": str(values["pattern"]),
            "six_fold_fraction": float(values["report"].six_fold_fraction),
            "skewness": float(values["report"].skewness),
            "euler_density": float(values["report"].euler_density),
            "hex_area_relative": float(values["report"].hex_area_relative),
            "amplitude": float(values["amplitude"]),
        }
        for region, values in statistics.items()
    }


def _table(ds: xr.Dataset):
    """One row per finished run: a, the class and measures of each region, the seed's."""
    import pandas as pd

    if "a" not in ds.dims or "pattern_inner" not in ds:
        raise ReportError("the torus study needs a sweep over model.coefficients.a on a torus")
    files = run_files(ds)
    rows = []
    for index, a in enumerate(float(v) for v in ds["a"].values):
        point = ds.isel(a=index)
        if str(point["status"].values) != "ok" or (index,) not in files:
            continue
        regional = _regional(files[(index,)])
        row = {
            "a": a,
            "t_reached": float(point["t_reached"].values),
            "shape": run_shape(files[(index,)]),
            "pattern": str(point["pattern"].values),
            "pattern_outer": regional["outer"]["pattern"],
            "pattern_inner": regional["inner"]["pattern"],
            "file": str(files[(index,)]),
        }
        for region in REGIONS:
            for name in MEASURES:
                row[f"{name}_{region}"] = regional.get(region, {}).get(name, np.nan)
        seed = SEED.get(round(a, 6))
        row["seed_outer"], row["seed_inner"] = seed if seed else ("", "")
        rows.append(row)
    if not rows:
        raise ReportError("no finished run: nothing to report")
    return pd.DataFrame(rows).sort_values("a", ascending=False, ignore_index=True)


def compute(ds: xr.Dataset) -> Result:
    """The torus study's table from its combined file, and where each region leaves
    hexagons (``data["edges"]``, :func:`hexagon_edges`); its page: :mod:`.pages.torus`."""
    table = _table(ds)
    data = {"edges": hexagon_edges(table)}
    return Result("torus", table, provenance(ds, len(table)), data=data)


def hexagon_edges(table) -> dict[str, tuple[float, float] | None]:
    """Region -> (last a in hexagons, first a after it in another class), scanning a down
    (:func:`sandbox.studies.transition`); None where the region does not start in hexagons
    at the largest a or never leaves them."""
    a = table["a"].to_numpy()
    return {
        region: transition(a, table[f"pattern_{region}"].tolist(), "hexagons", ascending=False)
        for region in REGIONS
    }


def check(ds: xr.Dataset, reference: xr.Dataset):
    """The values of a of ``ds`` (a rerun: finer grid, longer time, or a tighter time
    step) against the same a of the ``reference`` torus sweep: does each region keep its
    class, its :data:`CLASS_MEASURES` before and after (``<measure>_<region>`` and
    ``<measure>_<region>_rerun``), and what did the rerun change
    (:func:`sandbox.studies.rerun_changes`)? (One row per value.)"""
    import pandas as pd

    rows = []
    for row, old in paired(_table(ds), _table(reference), ["a"], "value of a"):
        entry = {"a": row["a"], "shape": old["shape"], "t_reached": old["t_reached"]}
        entry.update(shape_rerun=row["shape"], t_reached_rerun=row["t_reached"])
        for region in REGIONS:
            entry[f"pattern_{region}"] = old[f"pattern_{region}"]
            entry[f"pattern_{region}_rerun"] = row[f"pattern_{region}"]
            for name in CLASS_MEASURES:
                entry[f"{name}_{region}"] = old[f"{name}_{region}"]
                entry[f"{name}_{region}_rerun"] = row[f"{name}_{region}"]
        entry["same classes"] = all(
            entry[f"pattern_{r}"] == entry[f"pattern_{r}_rerun"] for r in REGIONS
        )
        entry["seed_outer"], entry["seed_inner"] = row["seed_outer"], row["seed_inner"]
        entry.update(rerun_changes(old["file"], row["file"]))
        rows.append(entry)
    return pd.DataFrame(rows)
