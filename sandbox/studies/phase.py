"""The phase diagram on spheres (the seed's Fig. 3 analogue): Σe against κ from three starts.

Each run is a Table I sphere of radius R (κ = h/R) at Σe = r ρκ² (ρ = 1/c1²), started
from small random data, from hexagons or from stripes (``initial.kind``). Its final class
is set against four sets of boundaries, all in units of ρκ²:

* Eq. (76), the seed's leading order: −1/20, 1, 4 (:func:`sandbox.theory.phase_boundaries`);
* Eq. (75) with Table I's coefficients, not expanded in κ
  (:func:`sandbox.theory.excess_stress_phase_boundaries`);
* the resonant-triad projection (NOTES.md, "Found since"): −9/80, 9/4, 9
  (:func:`sandbox.theory.projected_phase_boundaries`), and its un-expanded Eq. (75).

What each theory predicts for a start (lower, b1, b2: the hexagon_lower, hexagon_bistable
and bistable_labyrinth boundaries):

=============  ===================================================================
start          prediction
=============  ===================================================================
hexagons       hexagons for lower < Σe < b2 (they survive to b2); labyrinths above
               b2; flat at or below lower
stripes        labyrinths for Σe > b1 (they survive down to b1); hexagons for
               lower < Σe ≤ b1 (stripes are unstable there); flat at or below lower
random         hexagons for 0 < Σe < b1, labyrinths above b2, flat for Σe ≤ 0 (76a);
               none in the bistable band [b1, b2] (either state may form)
=============  ===================================================================

The report gives, per start and predicted class, the fraction of points whose simulated
class agrees under each theory (the issue's three regions first: hexagons start below b2,
stripes start above b1, random start below b1 and above b2), which theory the simulations
follow best, and per radius the simulated boundaries — the interval of Σe between the last
point of one class and the first of the next — against each theory's. A class of "mixed"
never agrees. Random starts that are still small at their end (U < :data:`GROWN` × their
start) are reported apart as "not grown": their class says nothing of the pattern. So are
the points where Table I's a ≤ 0: there the uniform mode (k = 0, on a sphere ℓ = 0) of
Eq. (43) grows at the rate −a, the flat state is unstable at every scale, and the normal
form behind Eqs. (75), (76) (A = a/a_c > 0) does not apply. With c1 = 0.0188 this is
Σe ≳ 2.8 (the exact value depends on κ): beyond ρκ² for R ≲ 30 h and beyond 4ρκ² for
R ≲ 70 h, so at small radii the seed's bistable and labyrinth regions lie outside it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr

from .. import theory
from . import Report, ReportError, paired, provenance, run_files, run_shape, transition

__all__ = [
    "EDGES",
    "STARTS",
    "THEORIES",
    "boundaries",
    "check",
    "predicted",
    "report",
    "uniform_onset",
]

STARTS = ("hexagons", "stripes", "random")
"""The starts of the study (``initial.kind``), in the order of the report."""

THEORIES = ("Eq. (76)", "Eq. (75)", "triad (76)", "triad (75)")
"""The boundaries the classes are set against (see the module docstring)."""

EDGES = ("hexagon_lower", "hexagon_bistable", "bistable_labyrinth")

GROWN = 3.0
"""A random start counts as grown once its U exceeds GROWN × the U of its start."""


def uniform_onset(kappa: float, material: dict[str, float]) -> float:
    """Σe / (ρκ²) at which Table I's a vanishes: beyond it the uniform mode grows."""
    c1, eta, nu = material["c1"], material["eta"], material["nu"]
    table = theory.table1(kappa, eta, nu, c1, 0.0)
    sigma = theory.excess_stress_from_coefficients(0.0, table["gamma0"], table["c"], kappa, eta, nu)
    return float(sigma) / (float(theory.rho(c1)) * kappa**2)


def boundaries(kappa: float, material: dict[str, float]) -> dict[str, dict[str, float]]:
    """Theory -> edge -> Σe / (ρκ²) at curvature ``kappa`` for a Table I ``material``."""
    c1, eta, nu = material["c1"], material["eta"], material["nu"]
    scale = float(theory.rho(c1)) * kappa**2
    sets = {
        "Eq. (76)": theory.phase_boundaries(kappa, c1),
        "Eq. (75)": theory.excess_stress_phase_boundaries(kappa=kappa, eta=eta, nu=nu, c1=c1),
        "triad (76)": theory.projected_phase_boundaries(kappa=kappa, c1=c1),
        "triad (75)": theory.excess_stress_phase_boundaries(
            kappa=kappa, eta=eta, nu=nu, c1=c1, reduction="triad"
        ),
    }
    return {name: {edge: float(b[edge]) / scale for edge in EDGES} for name, b in sets.items()}


def predicted(start: str, ratio: float, edges: dict[str, float]) -> str | None:
    """The class a theory predicts for ``start`` at Σe = ratio ρκ² (None: either)."""
    lower, b1, b2 = (edges[edge] for edge in EDGES)
    if start == "random":
        if ratio <= 0:
            return "flat"
        return "hexagons" if ratio < b1 else ("labyrinths" if ratio > b2 else None)
    if ratio <= lower:
        return "flat"
    if start == "hexagons":
        return "hexagons" if ratio < b2 else "labyrinths"
    if start == "stripes":
        return "labyrinths" if ratio > b1 else "hexagons"
    raise ValueError(f"start={start!r} is not one of {STARTS}")


REGIONS = (
    # (start, predicted class, the region?) in the order of the agreement table
    ("hexagons", "hexagons", True),
    ("stripes", "labyrinths", True),
    ("random", "hexagons", True),
    ("random", "labyrinths", True),
    ("hexagons", "labyrinths", False),
    ("stripes", "hexagons", False),
    ("hexagons", "flat", False),
    ("stripes", "flat", False),
    ("random", "flat", False),
)
WHERE = {
    ("hexagons", "hexagons"): "lower < Σe < b2",
    ("stripes", "labyrinths"): "Σe > b1",
    ("random", "hexagons"): "0 < Σe < b1",
    ("random", "labyrinths"): "Σe > b2",
    ("hexagons", "labyrinths"): "Σe ≥ b2",
    ("stripes", "hexagons"): "lower < Σe ≤ b1",
    ("hexagons", "flat"): "Σe ≤ lower",
    ("stripes", "flat"): "Σe ≤ lower",
    ("random", "flat"): "Σe ≤ 0",
}


def _settings(ds: xr.Dataset) -> tuple[dict[str, float], float]:
    """The Table I inputs of the runs (other than Σe and κ) and the base's t_end, from a
    run file."""
    from ..analysis import open_result, scene_of

    for path in run_files(ds).values():
        with open_result(path, frames="last") as run:
            scene = scene_of(run)
        material = scene["model"].get("material")
        if not material:
            raise ReportError(f"{path}: the phase study needs model.material (Table I)")
        if material.get("kappa") not in (None, 1 / float(scene["geometry"]["radius"])):
            raise ReportError(f"{path}: the phase study needs κ = h/R (model.material.kappa)")
        inputs = {key: float(material[key]) for key in ("eta", "nu", "c1")}
        return inputs, float(scene["time"]["t_end"])
    raise ReportError("no run file of the sweep exists: nothing to report")


def _runs(ds: xr.Dataset, settings: tuple[dict[str, float], float]):
    """One row per finished run: its point, start, class and each theory's prediction."""
    import pandas as pd

    material, base_t_end = settings
    if "sigma_e" not in ds.dims or "kind" not in ds.dims or "radius" not in ds.coords:
        raise ReportError(
            "the phase study needs a sweep over model.material.sigma_e zipped with "
            "geometry.radius (dim sigma_e) and crossed with initial.kind (dim kind)"
        )
    # t_end along sigma_e where the horizon grows with R, else the base's
    t_end = ds["t_end"].values if "t_end" in ds.coords else np.full(ds.sizes["sigma_e"], base_t_end)
    files = run_files(ds)
    rows = []
    for i, sigma_e in enumerate(float(v) for v in ds["sigma_e"].values):
        radius = float(ds["radius"].values[i])
        kappa = 1 / radius
        ratio = sigma_e / (float(theory.rho(material["c1"])) * kappa**2)
        bounds = boundaries(kappa, material)
        a = float(
            theory.table1(kappa, material["eta"], material["nu"], material["c1"], sigma_e)["a"]
        )
        for j, start in enumerate(str(v) for v in ds["kind"].values):
            point = ds.isel(sigma_e=i, kind=j)
            if str(point["status"].values) != "ok":
                continue
            start_amplitude = float(ds["initial_amplitude"].values[j])
            U = float(point["amplitude"].values)
            reached = float(point["t_reached"].values)
            row: dict[str, Any] = {
                "radius": radius,
                "kappa": kappa,
                "sigma_e": sigma_e,
                "ratio": round(ratio, 6),
                "start": start,
                "pattern": str(point["pattern"].values),
                "U": U,
                "t_reached": reached,
                "t_end": float(t_end[i]),
                "wall_time": float(point["wall_time"].values),
                "a": a,
                # a ≤ 0: the uniform mode grows, A = a/a_c ≤ 0 is outside the normal form
                "normal_form": a > 0,
                "file": str(files.get((i, j), "")),
                # random noise of amplitude A has U ≈ 8A: compare with what it started as
                "grown": start != "random" or U > GROWN * 8 * start_amplitude,
            }
            for name in THEORIES:
                row[f"predicted {name}"] = predicted(start, ratio, bounds[name]) or "either"
            rows.append(row)
    if not rows:
        raise ReportError("no finished run: nothing to report")
    return pd.DataFrame(rows)


def agreement(runs) -> Any:
    """Per (start, predicted class) and theory: points that agree / points predicted.

    Points outside the normal form are left out, and so are random starts that did not
    grow where a theory predicts a pattern (they count as flat where it predicts flat)."""
    import pandas as pd

    rows = []
    for start, expected, asked in REGIONS:
        row: dict[str, Any] = {
            "start": start,
            "prediction": f"{expected} ({WHERE[start, expected]})",
            "asked by the issue": asked,
        }
        for name in THEORIES:
            mine = runs[
                runs["normal_form"]
                & (runs["start"] == start)
                & (runs[f"predicted {name}"] == expected)
                & (runs["grown"] | (expected == "flat"))
            ]
            classes = mine["pattern"].where(mine["grown"], "flat")
            row[f"{name} agree"] = int(np.sum(classes == expected))
            row[f"{name} points"] = len(mine)
        rows.append(row)
    return pd.DataFrame(rows)


def simulated_edges(runs, material: dict[str, float]):
    """Per radius and start: the Σe interval (units of ρκ²) where the class changes,
    against the boundary each theory puts there."""
    import pandas as pd

    scans = (
        # start, the theories' edge there, the class kept, scanning Σe > 0 up (or down)
        ("hexagons", "bistable_labyrinth", "hexagons", True),
        ("stripes", "hexagon_bistable", "labyrinths", False),
        ("random", "hexagon_bistable", "hexagons", True),
    )
    rows = []
    for radius, group in runs.groupby("radius"):
        bounds = boundaries(1 / radius, material)
        for start, edge, keep, ascending in scans:
            # random starts that did not grow say nothing of the pattern: left out
            mine = group[(group["start"] == start) & (group["ratio"] > 0) & group["grown"]]
            change = transition(mine["ratio"].to_numpy(), mine["pattern"].tolist(), keep, ascending)
            row: dict[str, Any] = {"radius": radius, "start": start, "edge": edge}
            if change is None:
                classes = sorted(set(mine["pattern"]))
                row.update(low=math.nan, high=math.nan, note=f"no change ({', '.join(classes)})")
            else:
                low, high = sorted(change)
                after = mine[mine["ratio"] == change[1]]["pattern"].iloc[0]
                row.update(low=low, high=high, note=f"{keep} → {after}")
            for name in THEORIES:
                value = bounds[name][edge]
                row[name] = value
                row[f"{name} off by"] = _off_by(value, row["low"], row["high"])
            rows.append(row)
        negative = group[(group["start"] == "hexagons") & (group["ratio"] < 0)]
        for ratio, pattern in zip(negative["ratio"], negative["pattern"], strict=True):
            lower = {name: bounds[name]["hexagon_lower"] for name in THEORIES}
            survived = pattern == "hexagons"
            low, high = (-math.inf, ratio) if survived else (ratio, 0.0)
            row = {"radius": radius, "start": "hexagons", "edge": "hexagon_lower"}
            row.update(low=low, high=high, note=f"{pattern} at {ratio:g}")
            for name in THEORIES:
                row[name] = lower[name]
                row[f"{name} off by"] = _off_by(lower[name], low, high)
            rows.append(row)
    return pd.DataFrame(rows)


def _off_by(value: float, low: float, high: float) -> float:
    """0 where ``value`` lies in [low, high], else its distance to the nearer end."""
    if math.isnan(low):
        return math.nan
    return 0.0 if low <= value <= high else min(abs(value - low), abs(value - high))


def report(ds: xr.Dataset) -> Report:
    """The phase study's tables, figure and findings from its combined file."""
    import matplotlib.pyplot as plt

    settings = _settings(ds)
    material = settings[0]
    runs = _runs(ds, settings)
    table = agreement(runs)
    edges = simulated_edges(runs[runs["normal_form"]], material)
    notes = provenance(ds, len(runs))
    notes.update(_budget(runs))
    findings = _findings(runs, table, edges)
    return Report(
        "phase",
        table,
        findings,
        _figure(runs, material, plt),
        notes,
        tables={"runs": runs, "edges": edges},
    )


def check(ds: xr.Dataset, reference: xr.Dataset) -> tuple[Any, list[str]]:
    """Points of ``ds`` (a rerun: finer grids, longer times) against the same points
    (radius, Σe, start) of the ``reference`` phase sweep: does each keep its class?"""
    import pandas as pd

    rows = []
    keys = ["radius", "ratio", "start"]
    runs, before = _runs(ds, _settings(ds)), _runs(reference, _settings(reference))
    for run, old in paired(runs, before, keys, "point"):
        rows.append(
            {
                "radius": run["radius"],
                "ratio": run["ratio"],
                "start": run["start"],
                "pattern": old["pattern"],
                "shape": run_shape(old["file"]),
                "t_reached": old["t_reached"],
                "pattern rerun": run["pattern"],
                "shape rerun": run_shape(run["file"]),
                "t_reached rerun": run["t_reached"],
                "same class": run["pattern"] == old["pattern"],
                "Eq. (76)": run["predicted Eq. (76)"],
                "triad (76)": run["predicted triad (76)"],
            }
        )
    table = pd.DataFrame(rows)
    same = int(table["same class"].sum())
    factor_t = float(np.median(table["t_reached rerun"] / table["t_reached"]))

    def listed(rows) -> str:
        return "; ".join(
            f"{r['start']} at R = {r['radius']:g}, Σe = {r['ratio']:g} ρκ²: {r['pattern']} on "
            f"{r['shape']}"
            + ("" if r["same class"] else f" → {r['pattern rerun']} on {r['shape rerun']}")
            for r in rows.to_dict("records")
        )

    findings = [
        f"Rerun on finer grids for longer (t × {factor_t:g}): {same} of {len(table)} points "
        "keep their class."
    ]
    if same < len(table):
        findings.append("Changed on the rerun: " + listed(table[~table["same class"]]) + ".")
    if same:
        findings.append("Kept on the rerun: " + listed(table[table["same class"]]) + ".")
    confirmed = table[
        table["same class"]
        & (table["Eq. (76)"] != "either")
        & (table["pattern"] != table["Eq. (76)"])
    ]
    if len(confirmed):
        triad = int(np.sum(confirmed["pattern"] == confirmed["triad (76)"]))
        findings.append(
            f"Disagreements with Eq. (76) the rerun confirms: {len(confirmed)} ("
            + "; ".join(
                f"{r['start']} at R = {r['radius']:g}, Σe = {r['ratio']:g} ρκ²: {r['pattern']}, "
                f"Eq. (76) {r['Eq. (76)']}"
                for r in confirmed.to_dict("records")
            )
            + f"); the triad's boundaries predict {triad} of them."
        )
    return table, findings


def _budget(runs) -> dict[str, str]:
    """What the steady-state stop saved: runs that ended before t_end, τ not computed."""
    early = runs[runs["t_reached"] < runs["t_end"]]
    saved = 1 - runs["t_reached"].sum() / runs["t_end"].sum()
    return {
        "runs ended by the steady-state stop": f"{len(early)} of {len(runs)}",
        "time not computed (share of Σ t_end)": f"{saved:.0%}",
        "wall time of the stopped runs (s)": f"{early['wall_time'].sum():.0f}",
    }


def _findings(runs, table, edges) -> list[str]:
    n = len(runs)
    findings = [
        f"{n} runs at {runs[['radius', 'ratio']].drop_duplicates().shape[0]} (κ, Σe) points "
        f"from {runs['start'].nunique()} starts, R = {runs['radius'].min():g} … "
        f"{runs['radius'].max():g} h; classes: "
        + ", ".join(f"{c} {k}" for c, k in runs["pattern"].value_counts().items())
        + "."
    ]
    asked = table[table["asked by the issue"]]
    scores = {}
    for name in THEORIES:
        agree, points = int(asked[f"{name} agree"].sum()), int(asked[f"{name} points"].sum())
        scores[name] = agree / points if points else math.nan
        parts = ", ".join(
            f"{row['start']} → {row['prediction']}: {row[f'{name} agree']}/{row[f'{name} points']}"
            for row in asked.to_dict("records")
        )
        findings.append(f"{name}: {agree} of {points} agree ({scores[name]:.0%}) — {parts}.")
    best = max(scores, key=lambda k: -1 if math.isnan(scores[k]) else scores[k])
    overall = {
        name: int(table[f"{name} agree"].sum()) / max(1, int(table[f"{name} points"].sum()))
        for name in THEORIES
    }
    findings.append(
        f"The simulations follow {best} best ({scores[best]:.0%} of the issue's regions; "
        + ", ".join(f"{k} {v:.0%}" for k, v in scores.items() if k != best)
        + "). Over every predicted class of the table (stripes below b1, hexagons above "
        "b2 and below the lower edge included): "
        + ", ".join(f"{k} {v:.0%}" for k, v in overall.items())
        + "."
    )
    for start, edge, words in (
        ("hexagons", "bistable_labyrinth", "hexagons started give way to labyrinths"),
        ("stripes", "hexagon_bistable", "stripes started give way to hexagons"),
        ("random", "hexagon_bistable", "random starts give labyrinths instead of hexagons"),
    ):
        mine = edges[(edges["start"] == start) & (edges["edge"] == edge)]
        found = mine.dropna(subset=["low"])
        if not len(found):
            findings.append(f"Nowhere do {words}.")
            continue
        inside = {name: int(np.sum(found[f"{name} off by"] == 0)) for name in THEORIES}
        findings.append(
            f"The {words} between Σe/ρκ² = "
            + ", ".join(f"{r.low:g}–{r.high:g} (R = {r.radius:g})" for r in found.itertuples())
            + "; the boundary lies inside on "
            + ", ".join(f"{name} {k}/{len(found)}" for name, k in inside.items())
            + "; off by at most "
            + ", ".join(f"{name} {found[f'{name} off by'].max():.2g}" for name in THEORIES)
            + " ρκ²."
        )
    lower = edges[edges["edge"] == "hexagon_lower"]
    if len(lower):
        findings.append(
            "Hexagons below onset: "
            + ", ".join(f"R = {r.radius:g}: {r.note}" for r in lower.itertuples())
            + f" (lower edge: Eq. (76) {lower['Eq. (76)'].iloc[0]:.3g}, triad "
            f"{lower['triad (76)'].iloc[0]:.3g} ρκ²)."
        )
    outside = runs[~runs["normal_form"]]
    if len(outside):
        points = outside[["radius", "ratio"]].drop_duplicates()
        findings.append(
            f"Outside the normal form (a ≤ 0, the uniform mode grows; left out of the "
            f"agreement): {len(points)} points, "
            + "; ".join(
                f"R = {r.radius:g} at Σe = {r.ratio:g} ρκ² ("
                + ", ".join(
                    f"{row.start}: {row.pattern}"
                    for row in outside[
                        (outside.radius == r.radius) & (outside.ratio == r.ratio)
                    ].itertuples()
                )
                + ")"
                for r in points.itertuples()
            )
            + "."
        )
    young = runs[~runs["grown"] & (runs["ratio"] > 0)]
    if len(young):
        findings.append(
            f"Not grown by their end (random starts with U < {GROWN:g} × their start at "
            "Σe > 0; left out where a pattern is predicted): "
            + ", ".join(f"R = {r.radius:g}, Σe = {r.ratio:g} ρκ²" for r in young.itertuples())
            + "."
        )
    mixed = runs[(runs["pattern"] == "mixed") & runs["normal_form"]]
    if len(mixed):
        findings.append(
            f"{len(mixed)} runs inside the normal form end 'mixed' (domains of both, or a "
            "state the classifier cannot name), counted as disagreeing: "
            + ", ".join(
                f"{r.start} at R = {r.radius:g}, Σe = {r.ratio:g} ρκ²" for r in mixed.itertuples()
            )
            + "."
        )
    return findings


MARKERS = {
    "hexagons": ("h", "tab:blue"),
    "labyrinths": ("s", "tab:red"),
    "mixed": ("X", "tab:purple"),
    "flat": ("o", "0.6"),
}


def _figure(runs, material: dict[str, float], plt):
    figure, axes = plt.subplots(1, len(STARTS), figsize=(13, 4.2), sharey=True)
    radii = np.geomspace(runs["radius"].min() * 0.9, runs["radius"].max() * 1.1, 60)
    curves = {name: {edge: [] for edge in EDGES} for name in THEORIES}
    for radius in radii:
        for name, values in boundaries(1 / radius, material).items():
            for edge in EDGES:
                curves[name][edge].append(values[edge])
    styles = {
        "Eq. (76)": ("k", "-"),
        "Eq. (75)": ("k", "--"),
        "triad (76)": ("tab:green", "-"),
        "triad (75)": ("tab:green", "--"),
    }
    for axis, start in zip(axes, STARTS, strict=True):
        mine = runs[runs["start"] == start]
        for pattern, (marker, color) in MARKERS.items():
            chosen = mine[mine["pattern"] == pattern]
            faded = chosen[~chosen["grown"]]
            axis.scatter(chosen["radius"], chosen["ratio"], marker=marker, c=color, label=pattern)
            if len(faded):
                axis.scatter(
                    faded["radius"],
                    faded["ratio"],
                    marker="o",
                    facecolors="none",
                    edgecolors="k",
                    s=90,
                )
        for name, (color, style) in styles.items():
            for k, edge in enumerate(EDGES):
                axis.plot(
                    radii,
                    curves[name][edge],
                    color=color,
                    ls=style,
                    lw=0.9,
                    label=name if k == 0 else None,
                )
        axis.plot(
            radii,
            [uniform_onset(1 / radius, material) for radius in radii],
            color="tab:orange",
            ls=":",
            lw=1.2,
            label="a = 0 (above: uniform mode grows)",
        )
        axis.set_xscale("log")
        ticks = sorted(set(runs["radius"]))
        axis.set_xticks(ticks, [f"{t:g}" for t in ticks], fontsize=7)
        axis.minorticks_off()
        axis.set_yscale("symlog", linthresh=1.0)
        axis.set_ylim(-0.3, 1.5 * runs["ratio"].max())
        axis.set_xlabel("R / h = 1/κ")
        axis.set_title(f"start: {start}", fontsize=9)
    axes[0].set_ylabel("Σe / (ρκ²)")
    handles, labels = axes[-1].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=5, fontsize=7, frameon=False)
    figure.suptitle(
        "phase diagram on spheres: simulated classes against Eqs. (76), (75) and the triad "
        "(open circles: not grown by t_end)",
        fontsize=9,
    )
    figure.tight_layout(rect=(0, 0.1, 1, 1))
    return figure
