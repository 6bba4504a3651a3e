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

Where a theory predicts that a start persists (a hexagons start stays hexagons, a stripes
start stays labyrinths — the classifier's name for stripes —, a random start stays flat)
it predicts what the null model "the start never changes" predicts; only where it
predicts that the start must change does it say more. :func:`persistence` gives each
theory's agreement on the two apart, beside the null model's on the same points, and
every theory and the null model on one common set of points (those where each theory
makes a definite prediction).

The hexagons start is a geodesic lattice of N = 10m² + 2 dimples, m the frequency whose
spacing is nearest d = 4π/(√3 k_c) (Eq. 71); its area-equivalent spacing differs from d by
a strain of several per cent that changes sign with R
(:func:`sandbox.studies.hexagons.geodesic_start`). :func:`strain_edges` sets the
hexagons start's upper edge per radius beside that strain.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr

from .. import theory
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
from .hexagons import geodesic_start

__all__ = [
    "CHECK_KEYS",
    "CHECK_VERDICT",
    "EDGES",
    "NULL_MODEL",
    "STARTS",
    "START_CLASS",
    "THEORIES",
    "boundaries",
    "boundary_curves",
    "check",
    "common_points",
    "compute",
    "persistence",
    "predicted",
    "strain_edges",
    "uniform_onset",
]

STARTS = ("hexagons", "stripes", "random")
"""The starts of the study (``initial.kind``), in the order of the report."""

THEORIES = ("Eq. (76)", "Eq. (75)", "triad (76)", "triad (75)")
"""The boundaries the classes are set against (see the module docstring)."""

EDGES = ("hexagon_lower", "hexagon_bistable", "bistable_labyrinth")

GROWN = 3.0
"""A random start counts as grown once its U exceeds GROWN × the U of its start."""

START_CLASS = {"hexagons": "hexagons", "stripes": "labyrinths", "random": "flat"}
"""The class of each start as it begins (the classifier names stripes labyrinths; small
random data are flat): what the null model predicts for it at every point."""

NULL_MODEL = "null model (the start never changes)"

CHECK_KEYS = ["radius", "ratio", "start"]
CHECK_VERDICT = "same class"
"""What identifies a point of :func:`check`'s table, and its column saying that the point
kept its class (:func:`sandbox.studies.confirm`)."""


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
            row.update(_lattice(start, radius, kappa, sigma_e, material))
            rows.append(row)
    if not rows:
        raise ReportError("no finished run: nothing to report")
    return pd.DataFrame(rows)


def _lattice(
    start: str, radius: float, kappa: float, sigma_e: float, material: dict[str, float]
) -> dict[str, float]:
    """The geodesic lattice of a hexagons start (its frequency m, N = 10m² + 2 dimples
    and its strain against d of Eq. 71 at the model's λc, Eq. 47b); NaN for other
    starts."""
    if start != "hexagons":
        return {"lattice_frequency": math.nan, "lattice_dimples": math.nan, "strain": math.nan}
    table = theory.table1(kappa, material["eta"], material["nu"], material["c1"], sigma_e)
    wavelength = float(theory.critical_wavelength(table["gamma0"], table["gamma2"]))
    lattice = geodesic_start(radius, wavelength)
    return {
        "lattice_frequency": lattice["frequency"],
        "lattice_dimples": lattice["dimples"],
        "strain": lattice["strain"],
    }


def simulated_class(runs) -> Any:
    """The class of each run as the agreement counts it: its pattern, or flat for a
    random start that did not grow."""
    return runs["pattern"].where(runs["grown"], "flat")


def _eligible(runs, name: str) -> Any:
    """The runs a theory is scored on: inside the normal form, a definite prediction, and
    grown (a random start that did not grow counts only where flat is predicted)."""
    expected = runs[f"predicted {name}"]
    return runs["normal_form"] & (expected != "either") & (runs["grown"] | (expected == "flat"))


def common_points(runs) -> Any:
    """The runs every theory is scored on (:func:`_eligible` for each of
    :data:`THEORIES`): one set on which the theories and the null model are compared."""
    mask = runs["normal_form"].astype(bool)
    for name in THEORIES:
        mask = mask & _eligible(runs, name)
    return mask


def persistence(runs) -> Any:
    """Per theory (and the null model "the start never changes", :data:`START_CLASS`),
    per start and over all starts: agreement where the theory predicts that the start
    persists and where it predicts that the start must change, the null model's
    agreement on the theory's own points (and where the theory predicts a change: the
    runs whose start persisted against it), and every model on the common points
    (:func:`common_points`). Counts, one row per (model, start)."""
    import pandas as pd

    simulated = simulated_class(runs)
    persists_class = runs["start"].map(START_CLASS)
    null_agrees = simulated == persists_class
    common = common_points(runs)
    rows = []
    for name in (*THEORIES, NULL_MODEL):
        for start in ("all", *STARTS):
            mine = runs["start"] == start if start != "all" else runs["start"].notna()
            row: dict[str, Any] = {"model": name, "start": start}
            if name == NULL_MODEL:
                expected, eligible = persists_class, common
            else:
                expected, eligible = runs[f"predicted {name}"], _eligible(runs, name)
            agrees = simulated == expected
            own = mine & eligible
            stays = own & (expected == persists_class)
            changes = own & (expected != persists_class)
            shared = mine & common
            row.update(
                {
                    "points": int(own.sum()),
                    "agree": int((own & agrees).sum()),
                    "persists points": int(stays.sum()),
                    "persists agree": int((stays & agrees).sum()),
                    "must change points": int(changes.sum()),
                    "must change agree": int((changes & agrees).sum()),
                    "null model agree": int((own & null_agrees).sum()),
                    "null model agree where it must change": int((changes & null_agrees).sum()),
                    "common points": int(shared.sum()),
                    "common agree": int((shared & agrees).sum()),
                }
            )
            rows.append(row)
    return pd.DataFrame(rows)


def strain_edges(runs, edges, material: dict[str, float]) -> Any:
    """Per radius: the hexagons start's geodesic lattice (m, N, strain against Eq. 71's
    spacing) beside where it gave way going up in Σe (``edges``' bistable_labyrinth
    interval of :func:`simulated_edges`, in ρκ²), the largest Σe at which it was still
    hexagons and the smallest above the start at which it was not (any point, those
    outside the normal form included, marked by ``beyond_a_zero``), and whether the
    runs inside the normal form reach beyond Eq. (76)'s b2 = 4ρκ² (``tested``: only
    there can they show the upper edge)."""
    import pandas as pd

    rows = []
    hexagons = runs[(runs["start"] == "hexagons") & (runs["ratio"] > 0)]
    for radius, group in hexagons.groupby("radius"):
        group = group.sort_values("ratio")
        kept = group[group["pattern"] == "hexagons"]
        lost = group[group["pattern"] != "hexagons"]
        above = lost[lost["ratio"] > (kept["ratio"].max() if len(kept) else -math.inf)]
        edge = edges[
            (edges["radius"] == radius)
            & (edges["start"] == "hexagons")
            & (edges["edge"] == "bistable_labyrinth")
        ]
        top = kept["ratio"].max() if len(kept) else math.nan
        inside = group[group["normal_form"]]
        b2 = boundaries(1 / radius, material)["Eq. (76)"]["bistable_labyrinth"]
        reach = float(inside["ratio"].max()) if len(inside) else math.nan
        rows.append(
            {
                "radius": radius,
                "lattice_frequency": int(group["lattice_frequency"].iloc[0]),
                "lattice_dimples": int(group["lattice_dimples"].iloc[0]),
                "strain": float(group["strain"].iloc[0]),
                "edge_low": float(edge["low"].iloc[0]) if len(edge) else math.nan,
                "edge_high": float(edge["high"].iloc[0]) if len(edge) else math.nan,
                "edge_note": str(edge["note"].iloc[0]) if len(edge) else "",
                "hexagons_up_to": top,
                "beyond_a_zero": bool(
                    len(kept) and not kept.loc[kept["ratio"] == top, "normal_form"].iloc[0]
                ),
                "first_lost_at": float(above["ratio"].min()) if len(above) else math.nan,
                "largest_ratio_run": float(group["ratio"].max()),
                "largest_ratio_normal_form": reach,
                "tested": bool(reach > b2),
                "kept_to_normal_form_end": bool(
                    len(inside)
                    and inside.loc[inside["ratio"] == reach, "pattern"].iloc[0] == "hexagons"
                ),
            }
        )
    return pd.DataFrame(rows)


def strain_separates(table) -> dict[str, Any]:
    """Among the radii whose runs inside the normal form reach beyond b2 (``tested`` of
    :func:`strain_edges`): whether a threshold on the strain (signed, or its size) puts
    those whose hexagons start gave way there (``edge_low`` found) on one side and those
    that kept hexagons to the end of the normal form on the other; with the two groups'
    radii and strains, and the chance that a random assignment of the strains to the
    groups would be separated by some threshold, 2 / C(n, g) (n radii, g gave way)."""
    tested = table[table["tested"]]
    gave = tested[np.isfinite(tested["edge_low"])]
    kept = tested[~np.isfinite(tested["edge_low"]) & tested["kept_to_normal_form_end"]]

    def split(a, b) -> bool:
        return bool(len(a) and len(b) and (a.max() < b.min() or b.max() < a.min()))

    n, g = len(gave) + len(kept), len(gave)
    return {
        "gave way": gave["strain"].to_numpy(),
        "kept": kept["strain"].to_numpy(),
        "radii gave way": gave["radius"].to_numpy(),
        "radii kept": kept["radius"].to_numpy(),
        "signed": split(gave["strain"].to_numpy(), kept["strain"].to_numpy()),
        "size": split(np.abs(gave["strain"].to_numpy()), np.abs(kept["strain"].to_numpy())),
        "chance": 2 / math.comb(n, g) if 0 < g < n else math.nan,
    }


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


def compute(ds: xr.Dataset) -> Result:
    """The phase study's tables from its combined file: the agreement per start and
    predicted class, ``tables["runs"]`` (one row per run) and ``tables["edges"]`` (the
    simulated boundaries per radius), and the theories' curves (``data["curves"]``,
    :func:`boundary_curves`); its page: :mod:`.pages.phase`."""
    settings = _settings(ds)
    material = settings[0]
    runs = _runs(ds, settings)
    table = agreement(runs)
    edges = simulated_edges(runs[runs["normal_form"]], material)
    notes = provenance(ds, len(runs))
    notes.update(_budget(runs))
    tables = {
        "runs": runs,
        "edges": edges,
        "persistence": persistence(runs),
        "strain": strain_edges(runs, edges, material),
    }
    return Result("phase", table, notes, tables, data={"curves": boundary_curves(runs, material)})


def boundary_curves(runs, material: dict[str, float]) -> dict[str, Any]:
    """The theories' boundaries over the radii of ``runs`` (60 radii, 10 % beyond them):
    ``radius``, ``edges`` (theory -> edge -> Σe/ρκ² per radius) and ``uniform_onset``
    (Table I's a = 0 per radius), for the figure."""
    radii = np.geomspace(runs["radius"].min() * 0.9, runs["radius"].max() * 1.1, 60)
    curves = {name: {edge: [] for edge in EDGES} for name in THEORIES}
    for radius in radii:
        for name, values in boundaries(1 / radius, material).items():
            for edge in EDGES:
                curves[name][edge].append(values[edge])
    onset = [uniform_onset(1 / radius, material) for radius in radii]
    return {"radius": radii, "edges": curves, "uniform_onset": onset}


def check(ds: xr.Dataset, reference: xr.Dataset) -> Any:
    """Points of ``ds`` (a rerun: finer grids, longer times, or a tighter time step)
    against the same points (radius, Σe, start) of the ``reference`` phase sweep: does
    each keep its class, and what did its rerun change
    (:func:`sandbox.studies.rerun_changes`)? One row per point."""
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
                **rerun_changes(old["file"], run["file"]),
            }
        )
    return pd.DataFrame(rows)


def _budget(runs) -> dict[str, str]:
    """What the steady-state stop saved: runs that ended before t_end, τ not computed."""
    early = runs[runs["t_reached"] < runs["t_end"]]
    saved = 1 - runs["t_reached"].sum() / runs["t_end"].sum()
    return {
        "runs ended by the steady-state stop": f"{len(early)} of {len(runs)}",
        "time not computed (share of Σ t_end)": f"{saved:.0%}",
        "wall time of the stopped runs (s)": f"{early['wall_time'].sum():.0f}",
    }
