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

from . import Report, ReportError, provenance, run_files, transition

__all__ = ["SEED", "report"]

SEED = {
    0.017: ("hexagons", "hexagons"),
    0.016: ("hexagons", "labyrinths"),
    0.007: ("labyrinths", "labyrinths"),
}
"""The seed's Fig. S2: a -> (outer, inner) class of its panels (a), (b), (c)."""

REGIONS = ("outer", "inner")
MEASURES = ("six_fold_fraction", "skewness", "euler_density", "amplitude")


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
            "amplitude": float(values["amplitude"]),
        }
        for region, values in statistics.items()
    }


def report(ds: xr.Dataset) -> Report:
    """The torus study's table, figure and findings from its combined file."""
    import matplotlib.pyplot as plt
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
            "pattern": str(point["pattern"].values),
            "pattern_outer": regional["outer"]["pattern"],
            "pattern_inner": regional["inner"]["pattern"],
        }
        for region in REGIONS:
            for name in MEASURES:
                row[f"{name}_{region}"] = regional.get(region, {}).get(name, np.nan)
        seed = SEED.get(round(a, 6))
        row["seed_outer"], row["seed_inner"] = seed if seed else ("", "")
        rows.append(row)
    if not rows:
        raise ReportError("no finished run: nothing to report")
    table = pd.DataFrame(rows).sort_values("a", ascending=False, ignore_index=True)
    notes = provenance(ds, len(rows))
    return Report("torus", table, _findings(table), _figure(table, plt), notes)


def _findings(table) -> list[str]:
    a = table["a"].to_numpy()
    findings = []
    edges = {}
    for region, words in (("outer", "outer (K > 0)"), ("inner", "inner (K < 0)")):
        classes = table[f"pattern_{region}"].tolist()
        edge = transition(a, classes, "hexagons", ascending=False)
        edges[region] = edge
        if edge is None:
            findings.append(
                f"The {words} region is {classes[0]} at the largest a = {a.max():g} and "
                f"does not leave hexagons in between: "
                + ", ".join(f"a = {v:g}: {c}" for v, c in zip(a, classes, strict=True))
                + "."
            )
        else:
            findings.append(
                f"The {words} region leaves hexagons between a = {edge[0]:g} and "
                f"{edge[1]:g} (there: {classes[list(a).index(edge[1])]})."
            )
    if edges["outer"] and edges["inner"]:
        first = (
            "inner"
            if edges["inner"][1] > edges["outer"][1]
            else ("outer" if edges["outer"][1] > edges["inner"][1] else "both at once")
        )
        findings.append(
            f"First to leave hexagons as a decreases: {first} (the seed: inner, between "
            f"a = 0.017 and 0.016; outer between 0.016 and 0.007)."
        )
    seeded = table[table["seed_outer"] != ""]
    if len(seeded):
        same = [
            (row.a, row.pattern_outer == row.seed_outer, row.pattern_inner == row.seed_inner)
            for row in seeded.itertuples()
        ]
        findings.append(
            "At the seed's panels: "
            + "; ".join(
                f"a = {v:g}: outer {'as' if o else 'unlike'} the seed, inner "
                f"{'as' if i else 'unlike'} the seed"
                for v, o, i in same
            )
            + "."
        )
    return findings


def _figure(table, plt):
    figure, axes = plt.subplots(1, 2, figsize=(9.6, 3.8), sharex=True)
    for region, marker in (("outer", "o"), ("inner", "s")):
        axes[0].plot(table["a"], table[f"six_fold_fraction_{region}"], marker, ls="-", label=region)
        axes[1].plot(table["a"], table[f"skewness_{region}"], marker, ls="-", label=region)
    axes[0].set_ylabel("six-fold fraction of the dimples")
    axes[1].set_ylabel("skewness of u")
    for axis in axes:
        axis.set_xlabel("a")
        axis.invert_xaxis()  # decreasing a: increasing excess stress
        for a in SEED:
            axis.axvline(a, color="grey", ls=":", lw=0.8)
        axis.legend(fontsize=8)
    figure.suptitle("torus regions against a (dotted: the seed's Fig. S2 panels)", fontsize=9)
    figure.tight_layout()
    return figure
