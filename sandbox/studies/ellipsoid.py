"""Hexagons on a triaxial ellipsoid (issue 23 item 4): where the five-fold defects of the
dimple lattice sit against the Gaussian curvature K, and where (at which Σe, in which
curvature region) the hexagons first give way as the excess stress goes up.

On the ellipsoid x²/a² + y²/b² + z²/c² = 1 the curvature varies in both directions,
K = 1/(a²b²c²(x²/a⁴ + y²/b⁴ + z²/c⁴)²) (:mod:`geometries.ellipsoid`): largest at the
tips of the longest axis (c/(ab))², smallest at the tips of the shortest (a/(bc))². A
triangular lattice on a closed surface needs a net disclination charge Σ(6 − z) = 6χ = 12
(:mod:`sandbox.patterns.defects`); the continuum theory of curved crystals puts the
positive charge where K is large, screening the curvature.

Each run of the sweep is one continuation of Σe (``protocol.continuation``) from random
data. Measured per run, from its stages' final states (``u_stage``):

- **Defects** of the first stage's lattice (:func:`~sandbox.patterns.defects.analyse_defects`
  of the final state; a state the classifier does not call "hexagons" has no lattice and
  no defects to place): every site with z ≠ 6 with its K, and every cluster of positive net
  charge (an isolated five-fold, a scar of net charge +1, …) with the K at its centre
  (:data:`CARRIERS`). The test (:func:`null_test`): the K of the carriers against
  the same number of points placed uniformly by area on the same surface. Its statistic is
  the mean area quantile q̄ of the carriers' K (q = the fraction of the surface's area
  with a smaller K: uniform on [0, 1] under the null, whatever the distribution of K), its
  p-value that of :data:`NULL_DRAWS` draws of as many cells picked with probability ∝
  their area (one-sided, high K: the fraction of draws with q̄ at least the observed),
  beside the Kolmogorov–Smirnov test of the carriers' K against the surface's area
  distribution of K (``scipy.stats.kstest``). Per run and pooled over the runs.
- **Where hexagons give way**: the surface cut into :data:`REGIONS`, the lower, middle and
  upper third of its area by K (:func:`curvature_terciles`); each region of each stage
  classified on its own (:func:`~sandbox.patterns.classify.classify` with a mask) with its
  measures (six-fold fraction of the dimples, relative hex area, skewness); per region the
  interval of Σe between its last hexagonal and its first non-hexagonal stage scanning up
  (:func:`sandbox.studies.transition`), and the region that leaves hexagons first. The
  local theory beside it: Eq. (75) in Σe (:func:`sandbox.theory.excess_stress_phase_boundaries`)
  at the region's κ = sqrt(K̄), both reductions.

:func:`check` sets a rerun of some seeds (a finer grid, a smaller dt) against the
reference: white noise per cell on another grid is another realisation, so it compares
the conclusions (the carriers' side of the K distribution and its significance, the first
region and its interval), not the positions.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from . import ReportError, Result, paired, provenance, rerun_changes, run_files, transition

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr

__all__ = [
    "CARRIERS",
    "CHECK_KEYS",
    "CHECK_PARTS",
    "CHECK_VERDICT",
    "NULL_DRAWS",
    "REGIONS",
    "SIGNIFICANCE",
    "area_quantile",
    "carriers",
    "check",
    "compute",
    "curvature_terciles",
    "defect_rows",
    "edge_words",
    "first_to_give_way",
    "give_way",
    "last_to_give_way",
    "measure_run",
    "null_test",
    "size",
    "tables_of",
]

CHECK_KEYS = ["seed"]
CHECK_VERDICT = "same conclusions"
"""What identifies a run of :func:`check`'s table, and its column saying that the rerun
keeps the run's conclusions (:func:`sandbox.studies.confirm`)."""

CHECK_PARTS = ("defects against K kept", "last to give way kept", "first give-way kept")
"""The conclusions :func:`check` compares one by one (a column each, confirmed one by one
by :func:`sandbox.studies.pages.page`): the verdict of the carriers' test (p against
:data:`SIGNIFICANCE`), the region whose hexagons give way last, and the first region to
give way with its Σe; None where the rerun's stages do not reach the reference's Σe.
:data:`CHECK_VERDICT` is all of them (a part not reached counts as kept there)."""

REGIONS = ("low K", "middle K", "high K")
"""The thirds of the surface's area by Gaussian curvature (:func:`curvature_terciles`)."""

CARRIERS = "clusters of positive net charge"
"""What the test places against K: every cluster of defect sites (an isolated
disclination, a dislocation, a scar) whose net charge Σ(6 − z) is positive, at its
centre, once per unit of charge (on a sphere-like surface their charges add to 12 plus
the negative clusters' charge)."""

NULL_DRAWS = 20000
"""Draws of the null model (uniform by area) per test."""

SIGNIFICANCE = 0.05
"""p below which a test's verdict is "the carriers sit at higher K than by chance"."""

MEASURES = ("six_fold_fraction", "hex_area_relative", "skewness", "euler_density")
"""The measures of each region and stage (:class:`sandbox.patterns.report.PatternReport`)."""


# --- the surface ---------------------------------------------------------------------------------
def _cells(grid) -> tuple[np.ndarray, np.ndarray]:
    """(K, area) of every cell, flattened."""
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    K = np.broadcast_to(np.asarray(grid.geometry.gaussian_curvature(t1, t2), float), grid.shape)
    area = np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), grid.shape)
    return K.ravel().copy(), area.ravel().copy()


def area_quantile(K: np.ndarray, K_cells: np.ndarray, area: np.ndarray) -> np.ndarray:
    """The area fraction of the surface with a Gaussian curvature below each of ``K``
    (cells ``K_cells`` of areas ``area``; half the area of cells of equal K counted):
    uniform on [0, 1] for points placed uniformly by area."""
    order = np.argsort(K_cells, kind="stable")
    k, w = K_cells[order], area[order] / np.sum(area)
    below = np.concatenate([[0.0], np.cumsum(w)])
    K = np.asarray(K, dtype=float)
    lower = below[np.searchsorted(k, K, side="left")]
    upper = below[np.searchsorted(k, K, side="right")]
    return 0.5 * (lower + upper)


def curvature_terciles(K_cells: np.ndarray, area: np.ndarray) -> np.ndarray:
    """The region (0, 1, 2: :data:`REGIONS`) of every cell: the lower, middle and upper
    third of the area by K (by the area quantile of the cell's K)."""
    q = area_quantile(K_cells, K_cells, area)
    return np.minimum((q * 3).astype(int), 2)


# --- the defects ---------------------------------------------------------------------------------
def defect_rows(analysis, K_cells: np.ndarray, area: np.ndarray) -> tuple[list, list]:
    """(one dict per defect site, one per cluster) of a lattice's
    :class:`~sandbox.patterns.defects.DefectAnalysis`: position (θ1, θ2, x, y, z), K and
    its area quantile; a cluster's kind, size, net charge and the K at its centre."""
    sites = []
    for index, site in enumerate(analysis.sites):
        x, y, z = analysis.positions[site]
        sites.append(
            {
                "z": int(analysis.z[site]),
                "charge": 6 - int(analysis.z[site]),
                "cluster": int(analysis.cluster[site]),
                "theta1": float(analysis.theta[site, 0]),
                "theta2": float(analysis.theta[site, 1]),
                "x": float(x),
                "y": float(y),
                "z_position": float(z),
                "K": float(analysis.K[index]),
            }
        )
    if sites:
        q = area_quantile(np.array([s["K"] for s in sites]), K_cells, area)
        for site, value in zip(sites, q, strict=True):
            site["K_quantile"] = float(value)
    clusters = []
    for label, cluster in enumerate(analysis.clusters):
        K_centre = _centre_K(analysis, cluster)
        clusters.append(
            {
                "cluster": label,
                "kind": cluster.kind,
                "size": cluster.size,
                "charge": cluster.charge,
                "theta1": cluster.centre[0],
                "theta2": cluster.centre[1],
                "K": K_centre,
                "K_quantile": float(area_quantile(np.array([K_centre]), K_cells, area)[0]),
                "extent": cluster.extent,
            }
        )
    return sites, clusters


def _centre_K(analysis, cluster) -> float:
    """K at the cluster's centre (:attr:`~sandbox.patterns.defects.Cluster.centre`: the
    position of its site nearest the mean of its sites; the analysis stores K per defect
    site in index order)."""
    position = {int(site): k for k, site in enumerate(analysis.sites)}
    centre = np.array(cluster.centre)
    distance = np.sum((analysis.theta[cluster.members] - centre) ** 2, axis=1)
    nearest = int(cluster.members[int(np.argmin(distance))])
    return float(analysis.K[position[nearest]])


def carriers(clusters: list[dict]) -> np.ndarray:
    """The K of the :data:`CARRIERS` of one lattice, once per unit of positive charge."""
    return np.array([c["K"] for c in clusters if c["charge"] > 0 for _ in range(c["charge"])])


def null_test(
    K: np.ndarray, K_cells: np.ndarray, area: np.ndarray, draws: int = NULL_DRAWS, seed: int = 0
) -> dict[str, float]:
    """The K of ``K`` (points) against the same number placed uniformly by area (module
    docstring): n, the points' mean K and mean area quantile q̄, the null's mean K (the
    area mean) and the spread of q̄ over its draws, the Monte Carlo p-value of q̄ (one-sided,
    high K, with the +1 correction of a permutation test), the two-sided one, and the
    Kolmogorov–Smirnov statistic and p-value against the area distribution of K."""
    from scipy import stats

    K = np.asarray(K, dtype=float)
    n = len(K)
    if n == 0:
        raise ReportError("ellipsoid: no defect to test against K (no lattice in any run)")
    q = area_quantile(K, K_cells, area)
    rng = np.random.default_rng(seed)
    p_cell = area / np.sum(area)
    q_cells = area_quantile(K_cells, K_cells, area)
    drawn = rng.choice(len(K_cells), size=(draws, n), p=p_cell)
    q_null = q_cells[drawn].mean(axis=1)
    observed = float(q.mean())
    above = int(np.sum(q_null >= observed - 1e-12))
    centre = float(np.mean(q_null))
    far = int(np.sum(np.abs(q_null - centre) >= abs(observed - centre) - 1e-12))
    order = np.argsort(K_cells, kind="stable")
    k_sorted, cdf = K_cells[order], np.cumsum(p_cell[order])

    def area_cdf(x):
        return np.interp(x, k_sorted, cdf, left=0.0, right=1.0)

    ks = stats.kstest(K, area_cdf)
    return {
        "n": n,
        "mean_K": float(K.mean()),
        "mean_K_null": float(np.sum(p_cell * K_cells)),
        "mean_quantile": observed,
        "null_quantile_sd": float(np.std(q_null)),
        "p_high_K": (above + 1) / (draws + 1),
        "p_two_sided": (far + 1) / (draws + 1),
        "ks_statistic": float(ks.statistic),
        "ks_p": float(ks.pvalue),
        "draws": draws,
    }


# --- where hexagons give way ---------------------------------------------------------------------
def region_measures(u: np.ndarray, grid, regions: np.ndarray) -> dict[str, dict[str, Any]]:
    """Per region of :data:`REGIONS`: the class of ``u`` there and its :data:`MEASURES`."""
    from ..patterns.classify import classify

    masks = regions.reshape(grid.shape)
    measured = {}
    for k, name in enumerate(REGIONS):
        report = classify(u, grid, mask=masks == k)
        measured[name] = {"pattern": report.pattern}
        measured[name] |= {m: float(getattr(report, m)) for m in MEASURES}
    return measured


def give_way(stages: pd.DataFrame) -> dict[str, tuple[float, float] | None]:
    """Region -> (last Σe in hexagons, first Σe after it in another class) of one run's
    stages (columns ``sigma_e``, ``region``, ``pattern``), scanning Σe up; (NaN, first Σe)
    where the region is not hexagonal at the first stage already (its hexagons gave way
    at or below it); None where it never leaves them."""
    edges: dict[str, tuple[float, float] | None] = {}
    for region in REGIONS:
        rows = stages[stages["region"] == region].sort_values("sigma_e")
        if not len(rows):
            edges[region] = None
        elif rows["pattern"].iloc[0] != "hexagons":
            edges[region] = (math.nan, float(rows["sigma_e"].iloc[0]))
        else:
            edges[region] = transition(
                rows["sigma_e"].to_numpy(), rows["pattern"].tolist(), "hexagons", ascending=True
            )
    return edges


def first_to_give_way(edges: dict[str, tuple[float, float] | None]) -> str:
    """The region (or regions, joined by " and ") whose hexagons give way at the lowest
    Σe (a region not hexagonal at the first stage: at that stage's Σe); "none" where no
    region leaves them."""
    left = {r: e[1] for r, e in edges.items() if e is not None}
    if not left:
        return "none"
    lowest = min(left.values())
    return " and ".join(r for r in REGIONS if left.get(r) == lowest)


def last_to_give_way(edges: dict[str, tuple[float, float] | None]) -> str:
    """The region (or regions, joined by " and ") whose hexagons give way at the highest
    Σe, a region that never leaves them counting as the highest; "none" without edges."""
    if not edges:
        return "none"
    left = {r: (math.inf if e is None else e[1]) for r, e in edges.items()}
    highest = max(left.values())
    return " and ".join(r for r in REGIONS if left.get(r) == highest)


def edge_words(stages: pd.DataFrame, region: str) -> str:
    """A region's give-way in words: "a → b" (the last hexagonal Σe, the first after it
    in another class), "kept to b" (hexagons at every stage), or "≤ a: not hexagons at a
    (class)" (the scan does not start in hexagons)."""
    rows = stages[stages["region"] == region].sort_values("sigma_e")
    edge = give_way(stages)[region]
    if edge is None:
        return f"kept to {rows['sigma_e'].max():g}"
    if math.isnan(edge[0]):
        return f"≤ {edge[1]:g}: not hexagons at {edge[1]:g} ({rows['pattern'].iloc[0]})"
    return f"{edge[0]:g} → {edge[1]:g}"


# --- the runs ------------------------------------------------------------------------------------
def _run(path) -> dict[str, Any]:
    """One continuation's defects (first stage) and regional classes (every stage)."""
    from ..analysis import grid_of, open_result, scene_of

    with open_result(path, frames="last") as run:
        scene = scene_of(run)
        if "stage" not in run.dims or "u_stage" not in run:
            raise ReportError(f"{path}: not a continuation (no stage dimension)")
        names = [c for c in run.coords if run[c].dims == ("stage",) and c != "stage"]
        key = next((c for c in names if run[c].attrs.get("key") == "model.material.sigma_e"), None)
        if key is None:
            raise ReportError(f"{path}: the continuation is not one of model.material.sigma_e")
        if scene["geometry"]["kind"] not in ("ellipsoid", "sphere"):
            raise ReportError(f"{path}: the ellipsoid study needs an ellipsoid (or a sphere)")
        grid = grid_of(run)
        sigma = np.asarray(run[key].values, dtype=float)
        finished = np.isfinite(np.asarray(run["t_stage"].values, dtype=float))
        finished &= np.isfinite(np.asarray(run["checksum_stage"].values, dtype=float))
        steady = np.asarray(run["steady_stage"].values).astype(int)
        t_stage = np.asarray(run["t_stage"].values, dtype=float)
        states = {
            k: np.asarray(run["u_stage"].isel(stage=k).values) for k in np.flatnonzero(finished)
        }
    if 0 not in states:
        raise ReportError(f"{path}: the first stage has not finished")
    stages = {k: (float(sigma[k]), float(t_stage[k]), bool(steady[k] == 1)) for k in states}
    return measure_run(scene, grid, states, stages) | {"file": str(path)}


def measure_run(
    scene: dict[str, Any],
    grid,
    states: dict[int, np.ndarray],
    stages: dict[int, tuple[float, float, bool]],
) -> dict[str, Any]:
    """What the study measures of one continuation: the defects of its first stage's
    final state ``states[0]`` and the regional classes of every stage's (``stages``:
    stage -> (Σe, t at its end, ended steady)), on ``grid`` of the run's ``scene``."""
    from ..patterns.defects import analyse_defects

    K_cells, area = _cells(grid)
    regions = curvature_terciles(K_cells, area)
    analysis = analyse_defects(states[0], grid)
    sites, clusters = defect_rows(analysis, K_cells, area) if analysis.lattice else ([], [])
    rows = []
    for k, u in sorted(states.items()):
        sigma, t, steady = stages[k]
        stage = {"stage": int(k), "sigma_e": sigma, "t": t, "steady": steady}
        for region, values in region_measures(u, grid, regions).items():
            rows.append(stage | {"region": region} | values)
    return {
        "scene": scene,
        "grid": grid,
        "seed": int(scene["initial"].get("seed") or 0),
        "shape": "x".join(str(n) for n in grid.shape),
        "analysis": analysis,
        "sites": sites,
        "clusters": clusters,
        "stages": rows,
        "K_cells": K_cells,
        "area": area,
        "regions": regions,
        "steady_first": stages[0][2],
        "t_first": stages[0][1],
        "file": "",
    }


def _region_table(run: dict[str, Any]) -> pd.DataFrame:
    """Per region: its K range and area, its share of ∫K dω (the share of the charge 12
    that a continuum screening of the curvature puts there, Q = (3/π)∫K dω:
    :func:`sandbox.patterns.surface.required_charge`), κ = sqrt(mean K), and Eq. (75)
    there in Σe."""
    import pandas as pd

    from ..theory import excess_stress_phase_boundaries

    material = run["scene"]["model"].get("material") or {}
    rows = []
    for k, name in enumerate(REGIONS):
        inside = run["regions"] == k
        K, w = run["K_cells"][inside], run["area"][inside]
        kappa = math.sqrt(float(np.sum(K * w) / np.sum(w)))
        row = {
            "region": name,
            "K_min": float(K.min()),
            "K_max": float(K.max()),
            "area_fraction": float(np.sum(w) / np.sum(run["area"])),
            "curvature_share": float(np.sum(K * w) / np.sum(run["K_cells"] * run["area"])),
            "kappa_region": kappa,
        }
        if material:
            inputs = {
                "eta": float(material.get("eta", 0.329)),
                "nu": float(material.get("nu", 0.5)),
                "c1": float(material.get("c1", 0.0188)),
            }
            for reduction in ("averaged", "triad"):
                bounds = excess_stress_phase_boundaries(kappa=kappa, **inputs, reduction=reduction)
                row[f"hexagon_bistable_{reduction}"] = float(bounds["hexagon_bistable"])
                row[f"bistable_labyrinth_{reduction}"] = float(bounds["bistable_labyrinth"])
        rows.append(row)
    return pd.DataFrame(rows)


def _tables(ds: xr.Dataset) -> tuple[pd.DataFrame, dict[str, pd.DataFrame], dict[str, Any]]:
    """The study's tables from the run files of a combined file: every run that finished
    (``ok``) and every interrupted one (``pending``: ``--resume`` continues it) whose first
    stage has finished, with the stages it has (``stages finished``)."""
    if "initial_seed" not in ds.dims:
        raise ReportError("the ellipsoid study needs a sweep over initial.seed")
    files = run_files(ds)
    runs = []
    for index in sorted(files):
        point = ds.isel(dict(zip(ds["status"].dims, index, strict=True)))
        status = str(point["status"].values)
        if status not in ("ok", "pending"):
            continue
        try:
            runs.append(_run(files[index]) | {"status": status})
        except ReportError:
            if status == "ok":
                raise
    if not runs:
        raise ReportError("no run with a finished first stage: nothing to report")
    return tables_of(runs)


def tables_of(
    runs: list[dict[str, Any]],
) -> tuple[pd.DataFrame, dict[str, pd.DataFrame], dict[str, Any]]:
    """The study's table (one row per run), its further tables (defects, clusters, null
    tests, stages, regions) and the figure's data, from runs measured by
    :func:`measure_run`."""
    import pandas as pd

    rows, site_rows, cluster_rows, stage_rows = [], [], [], []
    for run in runs:
        seed, analysis = run["seed"], run["analysis"]
        K = carriers(run["clusters"])
        test = null_test(K, run["K_cells"], run["area"], seed=seed) if len(K) else {}
        stages = pd.DataFrame(run["stages"])
        edges = give_way(stages)
        row = {
            "seed": seed,
            "shape": run["shape"],
            "status": run.get("status", "ok"),
            "stages finished": int(stages["stage"].nunique()),
            "sigma_e reached": float(stages["sigma_e"].max()),
            "t_first_stage": run["t_first"],
            "steady_first_stage": run["steady_first"],
            "lattice": bool(analysis.lattice),
            "n_dimples": int(analysis.n_dimples),
            "n_disclinations": int(analysis.n_disclinations),
            "n_fivefold": int(np.sum(analysis.z == 5)) if analysis.lattice else -1,
            "n_sevenfold": int(np.sum(analysis.z == 7)) if analysis.lattice else -1,
            "n_scars": int(analysis.n_scars),
            "defect_charge": int(analysis.defect_charge),
            "carriers": len(K),
            "mean_K_quantile": test.get("mean_quantile", math.nan),
            "p_high_K": test.get("p_high_K", math.nan),
            "ks_p": test.get("ks_p", math.nan),
        }
        for region in REGIONS:
            row[f"give_way {region}"] = edge_words(stages, region)
        row["first to give way"] = first_to_give_way(edges)
        first = [e[1] for e in edges.values() if e is not None]
        row["sigma_e first non-hexagonal"] = min(first) if first else math.nan
        row["last to give way"] = last_to_give_way(edges)
        every = len(first) == len(edges)  # the last one leaves within the scan
        row["sigma_e last non-hexagonal"] = max(first) if first and every else math.nan
        row["file"] = run["file"]
        rows.append(row)
        site_rows += [{"seed": seed} | s for s in run["sites"]]
        cluster_rows += [{"seed": seed} | c for c in run["clusters"]]
        stage_rows += [{"seed": seed} | s for s in run["stages"]]
    table = pd.DataFrame(rows).sort_values("seed", ignore_index=True)
    lattices = [run for run in runs if len(carriers(run["clusters"]))]
    tests = []
    for run in lattices:
        test = null_test(carriers(run["clusters"]), run["K_cells"], run["area"], seed=run["seed"])
        tests.append({"runs": f"seed {run['seed']}"} | test)
    if len(lattices) > 1:  # pooled: every run's carriers against one draw of as many points
        reference = lattices[0]
        pooled = np.concatenate([carriers(run["clusters"]) for run in lattices])
        tests.append(
            {"runs": "pooled"} | null_test(pooled, reference["K_cells"], reference["area"])
        )
    tables = {
        "defects": pd.DataFrame(site_rows),
        "clusters": pd.DataFrame(cluster_rows),
        "null": pd.DataFrame(tests),
        "stages": pd.DataFrame(stage_rows),
        "regions": _region_table(runs[0]),
    }
    data = {"map": _map(runs[0]), "null_K": _null_sample(runs[0]), "size": size(runs[0])}
    return table, tables, data


def size(run: dict[str, Any]) -> dict[str, float]:
    """The surface's size against the pattern's: R = sqrt(A/4π) (the sphere of the same
    area), λc = 2π/k_c of Eq. (47b) with the first stage's γ0 (Table I at the run's κ, η,
    ν, c1 and Σe), and R/λc (empty without a Table I material)."""
    from ..theory import table1

    material = run["scene"]["model"].get("material") or {}
    if not material or "kappa" not in material:
        return {}
    radius = math.sqrt(float(np.sum(run["area"])) / (4 * math.pi))
    sigma = float(run["stages"][0]["sigma_e"])
    nu, c1 = float(material.get("nu", 0.5)), float(material.get("c1", 0.0188))
    table = table1(float(material["kappa"]), float(material.get("eta", 0.329)), nu, c1, sigma)
    wavelength = 2 * math.pi / math.sqrt(-float(table["gamma0"]) / (2 * float(table["gamma2"])))
    return {"R": radius, "lambda_c": wavelength, "R_over_lambda_c": radius / wavelength}


def _map(run: dict[str, Any], stride: int = 4) -> dict[str, np.ndarray]:
    """K on every ``stride``-th cell of the first run's grid (the figure's background)."""
    t1, t2 = np.broadcast_arrays(*run["grid"].coordinate_arrays)
    t1, t2 = np.asarray(t1)[:, 0], np.asarray(t2)[0, :]
    K = run["K_cells"].reshape(run["grid"].shape)
    return {"theta1": t1[::stride], "theta2": t2[::stride], "K": K[::stride, ::stride]}


def _null_sample(run: dict[str, Any], size: int = 20000) -> np.ndarray:
    """K of ``size`` cells drawn uniformly by area (the null's K distribution)."""
    rng = np.random.default_rng(0)
    p = run["area"] / np.sum(run["area"])
    return run["K_cells"][rng.choice(len(p), size=size, p=p)]


def compute(ds: xr.Dataset) -> Result:
    """The ellipsoid study's tables from its combined file (module docstring); its page:
    :mod:`.pages.ellipsoid`."""
    table, tables, data = _tables(ds)
    notes = provenance(ds, len(table))
    notes["defects tested"] = f"{CARRIERS}, at the centre, once per unit of charge"
    notes["null model"] = (
        f"as many cells drawn with probability ∝ area, {NULL_DRAWS} draws; p one-sided "
        "(higher mean area quantile of K)"
    )
    notes["regions"] = "thirds of the area by K: " + ", ".join(REGIONS)
    if data["size"]:
        notes["size"] = (
            f"R = sqrt(A/4π) = {data['size']['R']:.4g} h, λc = {data['size']['lambda_c']:.4g} h "
            f"(Eq. 47b), R/λc = {data['size']['R_over_lambda_c']:.3g}"
        )
    return Result("ellipsoid", table, notes, tables, data)


def check(ds: xr.Dataset, reference: xr.Dataset) -> pd.DataFrame:
    """The seeds of ``ds`` (a rerun: finer grid, longer, or a tighter time step) against
    the same seeds of the ``reference`` sweep: the carriers' mean K quantile and p-value,
    the first region to give way and its Σe before and after; ``same conclusions`` where
    the significance verdict (p < :data:`SIGNIFICANCE`) is kept and, where the rerun's
    finished stages reach the reference's first non-hexagonal Σe (``give-way compared``;
    an interrupted rerun may not), the first region and that Σe, and where they reach
    the reference's last (``last compared``), the region that gives way last; each of
    them also as its own column (:data:`CHECK_PARTS`; one row per seed)."""
    import pandas as pd

    new, _, _ = _tables(ds)
    old, _, _ = _tables(reference)
    rows = []
    for row, before in paired(new, old, CHECK_KEYS, "seed"):
        entry = {"seed": row["seed"], "shape": before["shape"], "shape_rerun": row["shape"]}
        names = ("n_disclinations", "mean_K_quantile", "p_high_K", "first to give way")
        names += ("last to give way", "sigma_e first non-hexagonal", "sigma_e last non-hexagonal")
        for name in names:
            entry[name], entry[f"{name}_rerun"] = before[name], row[name]
        entry["sigma_e reached_rerun"] = row["sigma_e reached"]
        significant = (before["p_high_K"] < SIGNIFICANCE, row["p_high_K"] < SIGNIFICANCE)
        first, first_rerun = (
            entry["sigma_e first non-hexagonal"],
            entry["sigma_e first non-hexagonal_rerun"],
        )
        target = first if np.isfinite(first) else before["sigma_e reached"]
        compared = bool(row["sigma_e reached"] >= target * (1 - 1e-9))
        same_sigma = (
            math.isclose(first, first_rerun) if np.isfinite(first) else not np.isfinite(first_rerun)
        )
        same_region = entry["first to give way"] == entry["first to give way_rerun"]
        last = before["sigma_e last non-hexagonal"]
        last = last if np.isfinite(last) else before["sigma_e reached"]
        last_compared = bool(row["sigma_e reached"] >= last * (1 - 1e-9))
        same_last = entry["last to give way"] == entry["last to give way_rerun"]
        entry["give-way compared"], entry["last compared"] = compared, last_compared
        parts = dict(
            zip(
                CHECK_PARTS,
                (
                    significant[0] == significant[1],
                    same_last if last_compared else None,
                    (same_region and same_sigma) if compared else None,
                ),
                strict=True,
            )
        )
        entry.update(parts)
        entry[CHECK_VERDICT] = all(kept is not False for kept in parts.values())
        entry.update(rerun_changes(before["file"], row["file"]))
        rows.append(entry)
    return pd.DataFrame(rows)
