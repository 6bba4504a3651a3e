"""The study ``bifurcation`` (issue 21 item 5): the seed's phase boundaries on spheres as
bifurcation points of branches of steady states, beside the time-stepping studies' edges.

A bifurcation study is a study file (YAML, ``study: bifurcation``), not a sweep: it names
branch files of ``sandbox continue`` (:mod:`sandbox.steady.branch_file`), each with the
pattern its branch carries, and the tables of the time-stepping studies' reports whose
edges it compares::

    study: bifurcation
    branches:
      - {path: out/bif/R60_hex_down.nc, pattern: hexagons}
      - {path: out/bif/R60_stripes.nc, pattern: stripes}
    time_stepping:                       # optional, each optional
      hysteresis: docs/studies/hysteresis_realisations_sweep.hysteresis.spread.csv
      phase: docs/studies/phase_diagram_sphere_sweep.phase.edges.csv

Paths are relative to the current folder (as a scene's ``output.path``). Every branch is
a Σe branch (``model.material.sigma_e``) of Table I on a sphere. :func:`compute` reads
each branch with :func:`sandbox.studies.branch.compute` and finds its edges
(:func:`branch_edges`):

- ``hexagon_lower`` (a hexagons branch): the fold of lowest Σe where the branch turns
  back (the hexagons' lower edge; Eq. (76) −ρκ²/20, Eq. (78) −4(Bu*)²/45 with the
  hysteresis study's measured Bu*, triad −9ρκ²/80);
- ``hexagon_upper`` (hexagons): the first Σe above the branch's start where a stable
  stretch ends (a branch or Hopf point; b2 of Eq. (76): 4ρκ², triad 9ρκ²);
- ``labyrinth_lower`` (stripes: the axisymmetric ring state): the Σe below which the
  stable stretch of highest Σe ends (b1: ρκ², triad 9ρκ²/4).

An edge the branch does not reach is a bound ("stable to the end of the range at Σe = X",
"never stable"). Beside each edge the table puts Table I's a = 0 (past it the uniform mode
grows and the normal form behind Eqs. (75)–(82) does not hold), the seed's predictions
(Eq. 76 and Eq. 75 unexpanded, :func:`sandbox.theory.excess_stress_phase_boundaries`),
and the time-stepping edges: the hysteresis continuation's interval over its
realisations (lowest to highest end) and the phase diagram's interval for the same start
(both in Σe), with a verdict (:func:`verdict`): ``agrees`` (the interval holds the
bifurcation point), ``transient`` (the pattern survived in time past the point where it
is unstable or no longer exists: a slowly decaying state within a finite stage), or
``left early`` (the pattern changed while the branch there is still stable: a perturbation,
the time-stepping tolerance, or a different state than the branch's).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import ReportError, Result
from .branch import THEORIES, open_branch
from .branch import compute as compute_branch

STUDY = "bifurcation"
TITLE = "The seed's phase boundaries on spheres as bifurcation points (issue 21)"
PATTERNS = ("hexagons", "stripes")
"""What a branch of the study carries (its ``pattern``)."""
EDGES = {
    # edge: (pattern of its branch, seed's edge name of theory.phase_boundaries,
    #        hysteresis spread edge, phase-diagram start)
    "hexagon_lower": ("hexagons", "hexagon_lower", "pattern_down_to", "hexagons"),
    "hexagon_upper": ("hexagons", "bistable_labyrinth", "hexagons_up_to", "hexagons"),
    "labyrinth_lower": ("stripes", "hexagon_bistable", "labyrinths_down_to", "stripes"),
}
"""The edges a bifurcation study finds and the time-stepping edges they are compared with."""
STABLE_SIDE = {"hexagon_lower": +1, "hexagon_upper": -1, "labyrinth_lower": +1}
"""On which side in Σe of each edge its pattern is stable (+1: above)."""
KEY = "model.material.sigma_e"


def read_study(path: str | os.PathLike) -> dict[str, Any]:
    """The study file ``path``, checked: ``study: bifurcation``, ``branches`` (a list of
    ``{path, pattern}``), optional ``time_stepping`` (``hysteresis``, ``phase``).

    Raises:
        ReportError: naming the key, the value and what is valid.
    """
    from ..yamlio import YAMLError, read_yaml

    try:
        spec = read_yaml(Path(path).read_bytes())
    except (OSError, YAMLError) as err:
        raise ReportError(f"{path}: not a readable study file ({err})") from None
    if not isinstance(spec, dict) or spec.get("study") != STUDY:
        found = spec.get("study") if isinstance(spec, dict) else spec
        raise ReportError(f"{path}: study: {found!r} is not valid; a study file here is {STUDY!r}")
    unknown = sorted(set(spec) - {"study", "branches", "time_stepping"})
    if unknown:
        msg = f"{path}: {unknown[0]}: unknown key; valid: study, branches, time_stepping"
        raise ReportError(msg)
    branches = spec.get("branches")
    if not isinstance(branches, list) or not branches:
        msg = f"{path}: branches: {branches!r} is not valid; a list of {{path, pattern}}"
        raise ReportError(msg)
    for i, entry in enumerate(branches):
        where = f"{path}: branches[{i}]"
        if not isinstance(entry, dict) or set(entry) != {"path", "pattern"}:
            raise ReportError(f"{where}: {entry!r} is not valid; a mapping {{path, pattern}}")
        if entry["pattern"] not in PATTERNS:
            msg = f"{where}.pattern: {entry['pattern']!r} is not valid; choose one of {PATTERNS}"
            raise ReportError(msg)
        if not isinstance(entry["path"], str) or not entry["path"]:
            raise ReportError(f"{where}.path: {entry['path']!r} is not valid; a file name")
    stepping = spec.get("time_stepping") or {}
    if not isinstance(stepping, dict) or set(stepping) - {"hysteresis", "phase"}:
        msg = f"{path}: time_stepping: {stepping!r} is not valid; keys hysteresis, phase (paths)"
        raise ReportError(msg)
    for name, value in stepping.items():
        if not isinstance(value, str) or not value:
            msg = f"{path}: time_stepping.{name}: {value!r} is not valid; a file name"
            raise ReportError(msg)
    return {"branches": branches, "time_stepping": stepping}


SYMMETRY_FRACTION = 0.1
"""An eigenvalue below this fraction of the largest |λ| at its point counts as a symmetry
mode in :func:`approach` (on Gauss rings the sphere's rotations sit at 1e-7 … 6e-6, the
pattern's modes at ~1e-4)."""
REACH = 3
""":func:`approach` extrapolates at most this many of the last step beyond the last point."""


def approach(sigma: np.ndarray, eigenvalues: np.ndarray) -> dict[str, float]:
    """Where the least stable eigenvalue beyond the symmetry modes (real parts, one row
    per point, descending; :data:`SYMMETRY_FRACTION`) heads for zero at the branch's end:
    its value at the last point, how many eigenvalues sit within 10 % of it there
    (``multiplicity``), and Σe where the line through the last two points reaches zero
    (``sigma_e``; NaN where it moves away from zero, lies more than :data:`REACH` last
    steps beyond the last point, or the points do not give it)."""
    none = {"eigenvalue": math.nan, "multiplicity": 0, "sigma_e": math.nan}
    if eigenvalues is None or len(sigma) < 2:
        return none
    critical = []
    for row in np.asarray(eigenvalues, dtype=float)[-2:]:
        row = row[np.isfinite(row)]
        if not row.size:
            return none
        rest = row[np.abs(row) >= SYMMETRY_FRACTION * np.abs(row).max()]
        critical.append(rest.max() if rest.size else math.nan)
    (p0, p1), (l0, l1) = sigma[-2:], critical
    last = np.asarray(eigenvalues, dtype=float)[-1]
    last = last[np.isfinite(last)]
    multiplicity = int(np.sum(np.abs(last - l1) <= 0.1 * abs(l1))) if np.isfinite(l1) else 0
    found = {"eigenvalue": float(l1), "multiplicity": multiplicity, "sigma_e": math.nan}
    if np.isfinite([l0, l1]).all() and l1 < 0 and l1 > l0 and p1 != p0:
        zero = float(p1 - l1 * (p1 - p0) / (l1 - l0))
        if abs(zero - p1) <= REACH * abs(p1 - p0):  # farther: the line says nothing
            found["sigma_e"] = zero
    return found


def _stable(row: pd.Series) -> bool | None:
    return {"stable": True, "unstable": False}.get(row["stability"])


def stable_stretches(table: pd.DataFrame) -> list[tuple[float, float]]:
    """The (low, high) Σe of each run of consecutive stable points along the branch, in
    branch order (a located special point ends a run on the side where it is counted:
    its crossing mode sits at zero and is not unstable there)."""
    runs: list[list[float]] = []
    previous = None
    for _, row in table.iterrows():
        stable = _stable(row)
        if stable:
            if previous:
                runs[-1].append(float(row["sigma_e"]))
            else:
                runs.append([float(row["sigma_e"])])
        previous = stable
    return [(min(run), max(run)) for run in runs]


def branch_edges(table: pd.DataFrame, special: pd.DataFrame, pattern: str) -> dict[str, dict]:
    """The edges (:data:`EDGES`) one branch of ``pattern`` explores: ``table`` and
    ``special`` as :func:`sandbox.studies.branch.compute` gives them (parameter column
    ``sigma_e``). A hexagons branch that first goes down in Σe gives ``hexagon_lower``
    (the lower end of the stable stretch it starts on: its fold, or a branch point above
    the fold where it loses stability first), one that goes up ``hexagon_upper``; a
    stripes branch gives ``labyrinth_lower``.

    Each edge is a dict: ``sigma_e`` (NaN where the branch does not reach it), ``kind``
    (the special point's: fold, branch, hopf; "" for none), ``point`` (its index, −1
    without one) and ``bound`` (words where it is not reached, "" otherwise)."""
    sigma = table["sigma_e"].to_numpy(dtype=float)
    stable = [_stable(row) for _, row in table.iterrows()]
    computed = [s for s in stable if s is not None]

    def flanks(i: int) -> tuple[bool | None, bool | None]:
        """Stability just below and just above the special point i in Σe."""
        around = [j for j in (i - 1, i + 1) if 0 <= j < len(sigma) and stable[j] is not None]
        below = [stable[j] for j in around if sigma[j] < sigma[i]]
        above = [stable[j] for j in around if sigma[j] > sigma[i]]
        return (below[0] if below else None), (above[0] if above else None)

    def found(row: pd.Series) -> dict:
        return {
            "sigma_e": float(row["sigma_e"]),
            "kind": str(row["kind"]),
            "point": int(row["point"]),
            "bound": "",
        }

    def missing(bound: str) -> dict:
        return {"sigma_e": math.nan, "kind": "", "point": -1, "bound": bound}

    changes = special[special["kind"].isin(["branch", "hopf"])]
    where = f"sigma_e in {sigma.min():.4g} … {sigma.max():.4g}"
    if pattern == "stripes":
        gains = [row for _, row in changes.iterrows() if flanks(int(row["point"])) == (False, True)]
        if gains:
            return {"labyrinth_lower": found(max(gains, key=lambda row: row["sigma_e"]))}
        if computed and not any(computed):
            counts = table["unstable_modes"].to_numpy()
            return {
                "labyrinth_lower": missing(
                    f"never stable for {where} ({counts.min()}–{counts.max()} unstable modes)"
                )
            }
        if computed and all(computed):
            return {"labyrinth_lower": missing(f"stable for all {where}")}
        return {"labyrinth_lower": missing(f"no gain of stability found for {where}")}
    if len(sigma) < 2:
        raise ReportError("a hexagons branch of one point explores no edge")
    if sigma[1] < sigma[0]:
        folds = special[special["kind"] == "fold"]
        candidates = [
            row
            for _, row in changes.iterrows()
            if flanks(int(row["point"])) == (False, True)
            and (folds.empty or row["sigma_e"] > folds["sigma_e"].min())
        ]
        if candidates:
            return {"hexagon_lower": found(max(candidates, key=lambda row: row["sigma_e"]))}
        if folds.empty:
            return {"hexagon_lower": missing(f"no fold for {where}")}
        return {"hexagon_lower": found(folds.loc[folds["sigma_e"].idxmin()])}
    losses = [
        row
        for _, row in changes.iterrows()
        if row["sigma_e"] > sigma[0] and flanks(int(row["point"])) == (True, False)
    ]
    if losses:
        return {"hexagon_upper": found(min(losses, key=lambda row: row["sigma_e"]))}
    if computed and all(computed):
        return {"hexagon_upper": missing(f"stable for all {where}")}
    return {"hexagon_upper": missing(f"no loss of stability found for {where}")}


def verdict(point: float, low: float, high: float, stable_side: int) -> str:
    """How a time-stepping edge (the interval ``low`` … ``high`` of Σe where the pattern
    changed, in either order) stands to the bifurcation point ``point`` whose pattern is
    stable on ``stable_side`` (+1: above it): ``agrees`` (the interval holds it),
    ``transient`` (the pattern outlived the point), ``left early`` (it changed where the
    branch is still stable), or "" where either is unknown (NaN). An infinite end is an
    interval open on that side (a phase diagram's change beyond its last value)."""
    if np.isnan([point, low, high]).any() or not np.isfinite(point):
        return ""
    low, high = min(low, high), max(low, high)
    if low <= point <= high:
        return "agrees"
    beyond = high < point if stable_side > 0 else low > point
    return "transient" if beyond else "left early"


REFINEMENT_TOL = 1e-3
"""An edge on two grids agrees where the two Σe differ by at most this × ρκ²."""


def _unknowns(grid: str) -> int:
    return int(np.prod([int(n) for n in grid.split(" × ")]))


def refinement(table: pd.DataFrame) -> pd.DataFrame:
    """``table`` with, for each edge found on several grids of one radius, the finest
    grid (``refined_on``), its edge (``refined_sigma_e``; ``refined_bound``, its words
    where it is not reached) and whether this grid's edge survives it (``refinement``:
    ``agrees``, both Σe within :data:`REFINEMENT_TOL` × ρκ²; ``neither``, both grids'
    branches end without reaching it, each over its own range; ``differs`` else: this
    grid is too coarse for the edge); empty on the finest grid and where the edge has one
    grid."""
    table = table.copy()
    table["refined_on"], table["refinement"] = "", ""
    table["refined_sigma_e"], table["refined_bound"] = math.nan, ""
    for _, rows in table.groupby(["radius", "edge"], sort=False):
        if rows["grid"].nunique() < 2:
            continue
        finest = rows.loc[rows["grid"].map(_unknowns).idxmax()]
        for i, row in rows.iterrows():
            if row["grid"] == finest["grid"]:
                continue
            found = np.isfinite([row["sigma_e"], finest["sigma_e"]])
            verdict = "neither" if not found.any() else "differs"
            if found.all():
                shift = abs(row["sigma_e"] - finest["sigma_e"])
                verdict = "agrees" if shift <= REFINEMENT_TOL * row["rho_kappa2"] else verdict
            table.loc[i, "refined_on"] = finest["grid"]
            table.loc[i, "refinement"] = verdict
            table.loc[i, "refined_sigma_e"] = finest["sigma_e"]
            table.loc[i, "refined_bound"] = finest.get("bound", "")
    return table


def _read_table(path: str | None, name: str) -> pd.DataFrame | None:
    if path is None:
        return None
    try:
        return pd.read_csv(path)
    except (OSError, ValueError) as err:
        raise ReportError(f"time_stepping.{name}: {path}: not a readable table ({err})") from None


def _hysteresis_edge(table: pd.DataFrame | None, radius: float, edge: str) -> dict[str, Any]:
    """The hysteresis study's interval (lowest, highest end over its realisations) and
    how many realisations found it, for ``edge`` (an :data:`EDGES` hysteresis name)."""
    empty = {"low": math.nan, "high": math.nan, "found": "", "bu_star": math.nan}
    if table is None:
        return empty
    needed = {"radius", "edge", "lowest", "highest", "found", "realisations", "median"}
    if not needed <= set(table.columns):
        missing = sorted(needed - set(table.columns))
        raise ReportError(f"time_stepping.hysteresis: not a spread table (no {missing[0]!r})")
    rows = table[np.isclose(table["radius"].astype(float), radius)]
    found = dict(empty)
    bu = rows[rows["edge"] == "B_u_star_measured"]
    if len(bu):
        found["bu_star"] = float(bu["median"].iloc[0])
    row = rows[rows["edge"] == edge]
    if row.empty:
        return found
    row = row.iloc[0]
    found.update(
        low=float(row["lowest"]),
        high=float(row["highest"]),
        found=f"{int(row['found'])} of {int(row['realisations'])}",
    )
    return found


def _phase_edge(
    table: pd.DataFrame | None, radius: float, edge: str, start: str, rho_kappa2: float
) -> dict[str, Any]:
    """The phase diagram's interval in Σe (its edges table is in units of ρκ²) for the
    seed's ``edge`` from ``start``, and its note."""
    empty = {"low": math.nan, "high": math.nan, "note": ""}
    if table is None:
        return empty
    needed = {"radius", "start", "edge", "low", "high", "note"}
    if not needed <= set(table.columns):
        missing = sorted(needed - set(table.columns))
        raise ReportError(f"time_stepping.phase: not an edges table (no {missing[0]!r})")
    rows = table[
        np.isclose(table["radius"].astype(float), radius)
        & (table["start"] == start)
        & (table["edge"] == edge)
    ]
    if rows.empty:
        return empty
    row = rows.iloc[0]
    low, high = float(row["low"]) * rho_kappa2, float(row["high"]) * rho_kappa2
    return {"low": low, "high": high, "note": str(row["note"])}


def _material(ds, path: str) -> dict[str, float]:
    from ..received import read_config

    key = str(ds.attrs.get("continuation_key", ""))
    scene = read_config(ds.attrs.get("config"), path)
    geometry = scene.get("geometry", {})
    material = scene.get("model", {}).get("material")
    if key != KEY or geometry.get("kind") != "sphere" or not isinstance(material, dict):
        msg = (
            f"{path}: a branch in {key!r} on a {geometry.get('kind')!r}; the bifurcation "
            f"study needs Σe branches ({KEY}) of Table I on spheres"
        )
        raise ReportError(msg)
    radius = float(geometry["radius"])
    found = {"radius": radius, "kappa": float(material.get("kappa", 1 / radius))}
    for name, default in (("eta", None), ("nu", 0.5), ("c1", None)):
        value = material.get(name, default)
        if not isinstance(value, int | float):
            raise ReportError(f"{path}: model.material.{name}: {value!r}; the study needs a number")
        found[name] = float(value)
    found["rho_kappa2"] = found["kappa"] ** 2 / found["c1"] ** 2
    return found


def _a_zero(material: dict[str, float]) -> float:
    """Σe where Table I's a vanishes (a decreases with Σe), NaN if not below 100 ρκ²."""
    from scipy.optimize import brentq

    from ..theory import table1

    def a(sigma_e: float) -> float:
        return float(
            table1(material["kappa"], material["eta"], material["nu"], material["c1"], sigma_e)["a"]
        )

    top = 100 * material["rho_kappa2"]
    if a(0.0) <= 0 or a(top) > 0:
        return math.nan
    return float(brentq(a, 0.0, top, xtol=1e-12))


def _start_lattice(ds, material: dict[str, float], sigma_e: float) -> dict[str, Any]:
    """The first steady state's pattern (:func:`sandbox.patterns.classify`), and where it
    is hexagons its dimples and their strain against Eq. (71)'s hexagons at λc of
    Eq. (47b) (:func:`sandbox.studies.hexagons.strain`: √(N_d/N) − 1); a ring state's
    stray minima (the R = 80 h rings count one) are no lattice (0 dimples, no strain)."""
    from ..analysis import grid_of
    from ..patterns import classify
    from ..theory import critical_wavelength, table1
    from .hexagons import strain

    report = classify(np.asarray(ds["u_point"].values[0], dtype=float), grid_of(ds))
    if report.pattern != "hexagons":
        return {"start_pattern": report.pattern, "start_dimples": 0, "start_strain": math.nan}
    t = table1(material["kappa"], material["eta"], material["nu"], material["c1"], sigma_e)
    wavelength = float(critical_wavelength(t["gamma0"], t["gamma2"]))
    dimples = int(report.n_dimples)
    return {
        "start_pattern": report.pattern,
        "start_dimples": dimples,
        "start_strain": strain(material["radius"], wavelength, dimples),
    }


def compute(spec: dict[str, Any]) -> Result:
    """The study's tables from a checked study file (:func:`read_study`): ``table`` one
    row per radius and edge; ``tables["branches"]`` one row per branch (its start, range,
    points, stability at the start, Newton and Krylov counts)."""
    from ..theory import excess_stress_phase_boundaries

    stepping = spec["time_stepping"]
    hysteresis = _read_table(stepping.get("hysteresis"), "hysteresis")
    phase = _read_table(stepping.get("phase"), "phase")
    rows, branches = [], []
    diagrams: list[dict[str, Any]] = []
    for entry in spec["branches"]:
        path, pattern = entry["path"], entry["pattern"]
        with open_branch(path) as ds:
            if not ds.sizes["point"]:
                raise ReportError(f"{path}: the branch has no point yet (drop it from branches)")
            material = _material(ds, path)
            grid = " × ".join(str(ds.sizes[d]) for d in ds["u_point"].dims[1:])
            result = compute_branch(ds)
            seconds = float(ds.attrs.get("seconds", math.nan))
            lattice = _start_lattice(ds, material, float(result.table["sigma_e"].iloc[0]))
            eigenvalues = (
                np.asarray(ds["eigenvalues_real_point"].values, dtype=float)
                if "eigenvalues_real_point" in ds.variables
                else None
            )
        heading = approach(result.table["sigma_e"].to_numpy(dtype=float), eigenvalues)
        table, special = result.table, result.tables["special"]
        radius, rho_kappa2 = material["radius"], material["rho_kappa2"]
        branches.append(
            {
                "radius": radius,
                "pattern": pattern,
                "grid": grid,
                "file": path,
                "points": len(table),
                "start": float(table["sigma_e"].iloc[0]),
                "low": float(table["sigma_e"].min()),
                "high": float(table["sigma_e"].max()),
                "start_unstable_modes": int(table["unstable_modes"].iloc[0]),
                **lattice,
                "newton_per_point": float(table["newton_iterations"].mean()),
                "krylov_per_newton": (
                    float(table["krylov_total"].sum() / table["newton_iterations"].sum())
                    if "krylov_total" in table and table["newton_iterations"].sum()
                    else math.nan
                ),
                "krylov_max": (int(table["krylov_max"].max()) if "krylov_max" in table else -1),
                "largest_residual": float(table["residual"].max()),
                "stable_stretches": "; ".join(
                    f"{low:.4g} … {high:.4g}" for low, high in stable_stretches(table)
                ),
                "seconds": seconds,
                "ended": result.data["ended"],
            }
        )
        diagrams.append(
            {
                "radius": radius,
                "pattern": pattern,
                "table": table,
                "special": special,
                "rho_kappa2": rho_kappa2,
            }
        )
        a_zero = _a_zero(material)
        theory = {
            reduction: excess_stress_phase_boundaries(
                kappa=material["kappa"],
                eta=material["eta"],
                nu=material["nu"],
                c1=material["c1"],
                reduction=reduction,
            )
            for reduction in ("averaged", "triad")
        }
        factors = {name: f for name, _, f in THEORIES}
        for edge, found in branch_edges(table, special, pattern).items():
            _, seed, hysteresis_edge, start = EDGES[edge]
            stepped = _hysteresis_edge(hysteresis, radius, hysteresis_edge)
            diagram = _phase_edge(phase, radius, seed, start, rho_kappa2)
            value = found["sigma_e"]
            heading_to = heading["sigma_e"] if found["bound"] else math.nan
            compared = value if np.isfinite(value) else heading_to  # else: the extrapolation
            row = {
                "radius": radius,
                "edge": edge,
                "pattern": pattern,
                "grid": grid,
                "rho_kappa2": rho_kappa2,
                "sigma_e": value,
                "sigma_e_rho_kappa2": value / rho_kappa2,
                "kind": found["kind"],
                "bound": found["bound"],
                # where the branch ends short of the edge: the least stable eigenvalue's
                # approach to zero (approach), its zero by the last two points' line
                "end_eigenvalue": heading["eigenvalue"] if found["bound"] else math.nan,
                "end_multiplicity": heading["multiplicity"] if found["bound"] else 0,
                "end_extrapolated": heading_to,
                "compared_with": (
                    "branch"
                    if np.isfinite(value)
                    else "extrapolation"
                    if np.isfinite(compared)
                    else ""
                ),
                "eq76": factors[seed]["averaged"] * rho_kappa2,
                "eq75": float(theory["averaged"][seed]),
                "triad76": factors[seed]["triad"] * rho_kappa2,
                "triad75": float(theory["triad"][seed]),
                "eq78_measured_Bu": (
                    -4 * stepped["bu_star"] ** 2 / 45 if edge == "hexagon_lower" else math.nan
                ),
                "a_zero": a_zero,
                "beyond_a_zero": bool(np.isfinite(value) and value > a_zero),
                "hysteresis_low": stepped["low"],
                "hysteresis_high": stepped["high"],
                "hysteresis_found": stepped["found"],
                "hysteresis_verdict": verdict(
                    compared, stepped["low"], stepped["high"], STABLE_SIDE[edge]
                ),
                "phase_low": diagram["low"],
                "phase_high": diagram["high"],
                "phase_note": diagram["note"],
                "phase_verdict": verdict(
                    compared, diagram["low"], diagram["high"], STABLE_SIDE[edge]
                ),
            }
            rows.append(row)
    table = pd.DataFrame(rows).sort_values(["radius", "edge"], kind="stable").reset_index(drop=True)
    # an edge on several grids (a refinement check): in the study file's order, each
    # against the finest
    table = refinement(table)
    notes = {
        "branches": len(branches),
        "radii": ", ".join(f"{r:g}" for r in sorted({b["radius"] for b in branches})),
        "time-stepping tables": ", ".join(f"{k}: {v}" for k, v in stepping.items()) or "none",
    }
    return Result(
        STUDY,
        table,
        notes=notes,
        tables={"branches": pd.DataFrame(branches)},
        data={"diagrams": diagrams},
    )
