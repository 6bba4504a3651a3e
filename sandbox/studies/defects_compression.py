"""Defects of a dimple lattice after slow compression (López Jiménez, Stoop, Lagrange,
Dunkel & Reis, PRL 116, 104301 (2016)): how many defects a curved crystal of wrinkles
keeps, against its size, on spheres, spheroids and tori.

Each run of the sweep ramps the excess stress Σe slowly (``protocol.ramp`` of
``model.material.sigma_e``) from the linear onset into the hexagon range and then holds
it, with ``trackers: {defects: true}`` (:mod:`sandbox.trackers.defects`), so that its last
frame is a dimple lattice analysed for defects (:mod:`sandbox.patterns.defects`). Per run:

- the size x = R/λc: R = sqrt(A/4π) (the sphere's radius; for other surfaces the radius
  of the sphere of the same area A = ∫ dω) over λc = 2π/k_c of Eq. (47b), k_c from Table I
  at the ramp's final Σe;
- the total number of defects N = the disclinations (sites with z ≠ 6), the bound 5–7
  pairs, the scars and the excess Σ|6 − z| − |6χ| of the last frame.

Fits (:func:`power_law_fit`: least squares of log N on log x, the slope's 95 % interval
from Student's t with n − 2 degrees of freedom), over all surfaces and over the spheres
alone: N ∝ x^α against α = 2 (the PRL's quadratic law: the defects fill the surface) and
the excess against α = 1 (the linear law of spherical colloidal crystals, Bausch et al.,
Science 299, 1716 (2003): excess dislocations per scar ∝ R/a). A fit needs counts at three
sizes or more (:data:`MIN_SIZES`), else a :class:`~sandbox.studies.ReportError` naming
the study.

Curvature: the net disclination charge of the last frames in bins of the scaled
curvature K·R² (1 on a sphere), against the continuum's ∫_bin K dA/(π/3) (the Gauss
curvature screened by the charge density, whose integral is 6χ); each chain's angle to
∇K (0°: along it) against the uniform distribution of random orientations (mean 45°;
Kolmogorov–Smirnov p value).

Rate (:func:`check`, :func:`compare_rates`): a rerun of the sweep at half the ramp rate
(twice the ramp's duration, the same hold after it) should change each surface's mean
final count by less than its spread over seeds (the sample standard deviation of the
reference over :data:`MIN_SEEDS` seeds or more): the ramp is then slow enough that the
count is the compression's, not the ramp's. Each run's ``n_disclinations_drift`` (the
count's change over the second half of the hold) says whether the lattice still anneals
when it is counted.

Lattice age (:func:`formation`, :func:`count_at_age`): a slower ramp with the same hold
after it counts an older lattice, since the pattern forms early in the ramp (t_f, where
U = max u − min u first reaches :data:`FORMATION_FRACTION` of the run's final U) and its
defects anneal from then on. The check therefore also compares the rerun's count at the
reference's lattice age t − t_f (its frame nearest the reference's median age at its
end) with the reference's final count (:data:`AGE_VERDICT`): the ramp is adiabatic in
this sense where the count of a lattice of a given age no longer depends on the rate at
which Σe was raised to form it (the count still falls with the age: the size law holds
at the stated age, ``lattice_age_efolds``, in e-folds of the final linear growth rate
σ(k_c) = γ0²/(4γ2) − a).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from .. import theory
from . import ReportError, Result, provenance, rerun_changes, run_files

__all__ = [
    "AGE_VERDICT",
    "CHECK_KEYS",
    "CHECK_VERDICT",
    "FORMATION_FRACTION",
    "LAWS",
    "MIN_SEEDS",
    "MIN_SIZES",
    "STUDY",
    "check",
    "compare_rates",
    "compute",
    "count_at_age",
    "finished_files",
    "formation",
    "formation_of",
    "growth_rate_of",
    "hold_drift",
    "left_out",
    "power_law_fit",
    "ramp_of",
    "rate_trend",
    "run_record",
    "run_table",
    "same_age_counts",
    "surface_of",
    "wavelength_of",
]

STUDY = "defects_compression"
MIN_SIZES = 3
"""A power law is fitted to counts at three distinct sizes or more."""
LAWS = {"n_disclinations": 2.0, "excess_defects": 1.0}
"""The exponent each count is held against: the PRL's quadratic law for the total number
of defects, the linear excess-dislocation law for the excess."""
MIN_SEEDS = 4
"""The rate check's verdict needs the reference's spread over this many seeds or more."""
CHECK_KEYS = ["surface"]
CHECK_VERDICT = "within spread"
"""A rate check's row is one surface (its label), its verdict: the mean final count moved
by less than its spread over seeds."""
AGE_VERDICT = "within spread at the same age"
"""The rate check's second verdict: the rerun's mean count at the reference's lattice age
(:func:`count_at_age`) moved by less than the reference's spread over seeds."""
FORMATION_FRACTION = 0.25
"""The pattern counts as formed where U = max u − min u reaches this share of the run's
final U."""
COUNTS = ("n_dimples", "n_disclinations", "n_dislocations", "n_scars", "excess_defects")
K_BINS = 8
"""Bins of K·R² per family of curved surfaces (spheres: one value, one bin)."""


# --- one run --------------------------------------------------------------------------
def surface_of(geometry: dict[str, Any]) -> dict[str, Any]:
    """The family, aspect ratio and label of a run's surface (its ``geometry`` section):
    ``sphere``; ``prolate``/``oblate`` for the spheroid profile r = a sin θ2, z = c cos θ2
    (aspect max(a, c)/min(a, c)); ``torus`` (aspect R1/R2); else the kind itself."""
    kind = str(geometry.get("kind"))
    if kind == "sphere":
        radius = float(geometry["radius"])
        return {"family": "sphere", "aspect": 1.0, "surface": f"sphere R={radius:g}"}
    if kind == "torus":
        r1, r2 = float(geometry["R1"]), float(geometry["R2"])
        return {"family": "torus", "aspect": r1 / r2, "surface": f"torus R1={r1:g} R2={r2:g}"}
    constants = geometry.get("constants") or {}
    r = str(geometry.get("r", "")).replace(" ", "")
    z = str(geometry.get("z", "")).replace(" ", "")
    if kind == "surface_of_revolution" and {"a", "c"} <= set(constants):
        if r == "a*sin(theta2)" and z == "c*cos(theta2)":
            a, c = float(constants["a"]), float(constants["c"])
            family = "prolate" if c > a else "oblate" if c < a else "sphere"
            label = f"{family} a={a:g} c={c:g}"
            return {"family": family, "aspect": max(a, c) / min(a, c), "surface": label}
    return {"family": kind, "aspect": math.nan, "surface": f"{kind} {sorted(constants.items())}"}


def ramp_of(scene: dict[str, Any], where: str) -> dict[str, float]:
    """The run's ramp of Σe (``from``, ``to``, ``duration``, ``rate`` = dΣe/dt)."""
    ramp = (scene.get("protocol") or {}).get("ramp")
    if not ramp or ramp.get("key") != "model.material.sigma_e":
        raise ReportError(f"{where}: not a ramp of model.material.sigma_e (protocol.ramp)")
    start, end, duration = float(ramp["from"]), float(ramp["to"]), float(ramp["duration"])
    return {"from": start, "to": end, "duration": duration, "rate": (end - start) / duration}


def wavelength_of(scene: dict[str, Any], sigma_e: float) -> tuple[float, float]:
    """(λc of Eq. (47b), ρκ²) of the scene's Table I material at ``sigma_e`` (κ = h/R on a
    sphere, else ``material.kappa``; ρ = 1/c1²)."""
    table, kappa, c1 = _table1_of(scene, sigma_e)
    return float(theory.critical_wavelength(table["gamma0"], table["gamma2"])), kappa**2 / c1**2


def growth_rate_of(scene: dict[str, Any], sigma_e: float) -> float:
    """σ(k_c) = γ0²/(4γ2) − a, the fastest linear growth rate of Eq. (43) about u = 0
    (:func:`sandbox.theory.linear_growth_rate` at k_c of Eq. (47a)) for the scene's Table I
    material at ``sigma_e``: the unit (one e-fold) of the ramps and the lattice's age."""
    table, _, _ = _table1_of(scene, sigma_e)
    k_c = theory.critical_wavenumber(table["gamma0"], table["gamma2"])
    return float(theory.linear_growth_rate(k_c, table["gamma0"], table["a"], table["gamma2"]))


def _table1_of(scene: dict[str, Any], sigma_e: float):
    material = scene["model"].get("material")
    if material is None:
        raise ReportError("the defect studies ramp Σe of Table I: the runs need model.material")
    geometry = scene["geometry"]
    kappa = material.get("kappa")
    if kappa is None and geometry.get("kind") == "sphere":
        kappa = 1.0 / float(geometry["radius"])
    kappa, c1 = float(kappa), float(material.get("c1", theory.C1))
    nu = float(material.get("nu", 0.5))
    return theory.table1(kappa, float(material["eta"]), nu, c1, sigma_e), kappa, c1


def run_record(path: str | Path, frames: str = "last") -> dict[str, Any]:
    """What the defect studies read of one run file: its scene, surface, ramp, area, the
    time series of amplitude, Σe and the defect counts, and (``frames="last"``: of the
    last frame only) the defect sites and chains of its last frame."""
    from ..analysis import grid_of, open_result, scene_of

    where = str(path)
    with open_result(path, frames=frames) as run:
        if "lattice" not in run:
            raise ReportError(f"{where}: no defect variables (run it with trackers.defects: true)")
        scene = scene_of(run)
        grid = grid_of(run)
        volumes = np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), grid.shape)
        K = np.asarray(run["K"].values, dtype=float) if "K" in run else np.zeros(grid.shape)
        last = run.isel(time=-1)
        record: dict[str, Any] = {
            "scene": scene,
            "file": where,
            "area": float(np.sum(volumes)),
            "cell_area": volumes,
            "K_field": K,
            "time": np.asarray(run["time"].values, dtype=float),
            "amplitude": np.asarray(run["amplitude"].values, dtype=float),
            "sigma_e": np.asarray(run["sigma_e"].values, dtype=float) if "sigma_e" in run else None,
            "lattice": np.asarray(run["lattice"].values, dtype=int),
            "pattern": [str(p) for p in np.asarray(run["pattern"].values)]
            if "pattern" in run
            else [],
            "counts": {name: np.asarray(run[name].values, dtype=float) for name in COUNTS},
            "sites_z": _integers(last["defect_z"]),
            "sites_K": np.asarray(last["defect_K"].values, dtype=float),
            "chain_size": _integers(last["chain_size"]),
            "chain_charge": _integers(last["chain_charge"]),
            "chain_angle": np.asarray(last["chain_angle"].values, dtype=float),
            "expected_charge": int(run["defect_charge"].attrs.get("expected", 0)),
        }
    record |= surface_of(scene["geometry"])
    record["ramp"] = ramp_of(scene, where)
    record["seed"] = int(scene["initial"].get("seed") or 0)
    record["lambda_c"], record["rho_kappa2"] = wavelength_of(scene, record["ramp"]["to"])
    record["growth_rate"] = growth_rate_of(scene, record["ramp"]["to"])
    record["R"] = math.sqrt(record["area"] / (4 * math.pi))
    return record


def _integers(variable) -> np.ndarray:
    """An integer table column as stored (its fill value −1 where xarray masked it)."""
    values = np.asarray(variable.values, dtype=float)
    return np.where(np.isfinite(values), values, -1).astype(int)


# --- fits -----------------------------------------------------------------------------
def power_law_fit(x, y, what: str, study: str = STUDY, level: float = 0.95) -> dict[str, Any]:
    """y = C x^α by least squares of log y on log x: α, its ``level`` interval (Student's
    t, n − 2 degrees of freedom), C, and the points used (finite and positive y). Raises
    ReportError naming the ``study`` and ``what`` where fewer than :data:`MIN_SIZES`
    distinct x remain."""
    from scipy import stats

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    sizes = len(np.unique(x[keep]))
    if sizes < MIN_SIZES or keep.sum() < MIN_SIZES:
        raise ReportError(
            f"the {study} study cannot fit {what}: a power law needs positive counts at "
            f"{MIN_SIZES} or more distinct values, got {sizes} ({int(keep.sum())} runs with "
            f"a count of {len(x)}); add sizes (or runs) to the sweep"
        )
    lx, ly = np.log(x[keep]), np.log(y[keep])
    n = len(lx)
    slope, intercept = np.polyfit(lx, ly, 1)
    residual = ly - (intercept + slope * lx)
    spread = float(np.sum((lx - lx.mean()) ** 2))
    dof = n - 2
    stderr = math.sqrt(float(np.sum(residual**2)) / dof / spread) if dof > 0 else math.inf
    half = float(stats.t.ppf(0.5 + level / 2, dof)) * stderr if dof > 0 else math.inf
    return {
        "what": what,
        "points": n,
        "sizes": sizes,
        "exponent": float(slope),
        "stderr": stderr,
        "low": float(slope) - half,
        "high": float(slope) + half,
        "prefactor": float(math.exp(intercept)),
    }


def _law(fit: dict[str, Any], law: float, name: str) -> dict[str, Any]:
    return fit | {
        "law": name,
        "law_exponent": law,
        "law_inside": bool(fit["low"] <= law <= fit["high"]),
    }


# --- the study ------------------------------------------------------------------------
def _runs(ds: xr.Dataset) -> list[dict[str, Any]]:
    """The records of the sweep's runs that finished ``ok`` (:func:`finished_files`)."""
    files = finished_files(ds, STUDY)
    return [run_record(files[index]) for index in sorted(files)]


def finished_files(ds: xr.Dataset, study: str = STUDY) -> dict[tuple[int, ...], Path]:
    """The run files of a defect study's sweep whose runs finished ``ok``, by index into
    its ``path`` (a run cut off and left ``pending`` by a stopped sweep holds a frame
    before its end: no result yet; a failed run none); every existing file where the
    combined file has no ``status``. ReportError naming the ``study`` where none is left."""
    files = run_files(ds)
    if "status" in ds:
        status = np.asarray(ds["status"].values)
        files = {index: path for index, path in files.items() if str(status[index]) == "ok"}
    if not files:
        raise ReportError(
            f"the {study} study: no run of the sweep finished ok (none found, or all pending "
            "or failed): nothing to report"
        )
    return files


def left_out(ds: xr.Dataset, kept: int) -> dict[str, str]:
    """The note on the runs of the sweep ``ds`` that are not among the ``kept`` ones read
    (:func:`finished_files`): ``{"runs left out": ...}``, or ``{}`` where none is."""
    total = int(np.asarray(ds["path"].values).size)
    left = total - kept
    if not left:
        return {}
    return {
        "runs left out": f"{left} of {total} not read: not finished ok (pending: not run or "
        "cut off, resumable; or failed) or their run file missing"
    }


def _row(run: dict[str, Any]) -> dict[str, Any]:
    lattice = bool(run["lattice"][-1] == 1)
    counts = {k: float(v[-1]) if lattice else math.nan for k, v in run["counts"].items()}
    counts["n_dimples"] = float(run["counts"]["n_dimples"][-1])
    ramp = run["ramp"]
    counts["n_disclinations_drift"] = hold_drift(
        run["time"], run["counts"]["n_disclinations"], run["lattice"], ramp["duration"]
    )
    t_f = formation_of(run)
    age = float(run["time"][-1]) - t_f
    return {
        "surface": run["surface"],
        "family": run["family"],
        "aspect": run["aspect"],
        "seed": run["seed"],
        "area": run["area"],
        "R": run["R"],
        "lambda_c": run["lambda_c"],
        "R_over_lambda_c": run["R"] / run["lambda_c"],
        **counts,
        "lattice": lattice,
        "pattern": run["pattern"][-1] if run["pattern"] else "",
        "sigma_e_end": ramp["to"],
        "sigma_e_end_over_rho_kappa2": ramp["to"] / run["rho_kappa2"],
        "ramp_duration": ramp["duration"],
        "ramp_rate": ramp["rate"],
        "ramp_efolds": ramp["duration"] * run["growth_rate"],
        "t_end": float(run["time"][-1]),
        "t_formation": t_f,
        "lattice_age": age,
        "lattice_age_efolds": age * run["growth_rate"],
        "growth_rate": run["growth_rate"],
        "file": run["file"],
    }


def hold_drift(time, count, lattice, ramp_end: float) -> float:
    """The change of ``count`` over the second half of the hold after the ramp (the last
    frame's minus that of the frame nearest the hold's middle, both lattices); NaN where
    there is no hold or either frame is no lattice. Near 0: the lattice has relaxed when
    it is counted; negative: its defects still anneal away."""
    time, count = np.asarray(time, dtype=float), np.asarray(count, dtype=float)
    lattice = np.asarray(lattice)
    if not len(time) or time[-1] <= ramp_end:
        return math.nan
    middle = int(np.argmin(np.abs(time - (ramp_end + time[-1]) / 2)))
    if middle == len(time) - 1 or lattice[middle] != 1 or lattice[-1] != 1:
        return math.nan
    return float(count[-1] - count[middle])


def formation(time, amplitude, threshold: float) -> tuple[float, int]:
    """(t_f, the first frame with U ≥ ``threshold``): t_f interpolated in log U between
    that frame and the one before; (NaN, −1) where U never reaches it."""
    time, amplitude = np.asarray(time, dtype=float), np.asarray(amplitude, dtype=float)
    above = np.flatnonzero(amplitude >= threshold)
    if not len(above):
        return math.nan, -1
    k = int(above[0])
    if k == 0:
        return float(time[0]), 0
    u0, u1 = amplitude[k - 1], amplitude[k]
    if not (u0 > 0 and u1 > u0):
        return float(time[k]), k
    s = (math.log(threshold) - math.log(u0)) / (math.log(u1) - math.log(u0))
    return float(time[k - 1] + s * (time[k] - time[k - 1])), k


def formation_of(run: dict[str, Any]) -> float:
    """A run's t_f (:func:`formation` at :data:`FORMATION_FRACTION` of its final U)."""
    threshold = FORMATION_FRACTION * float(run["amplitude"][-1])
    return formation(run["time"], run["amplitude"], threshold)[0]


def count_at_age(time, count, lattice, t_formation: float, age: float) -> float:
    """``count`` at the frame whose lattice age t − t_f is nearest ``age``; NaN where t_f or
    ``age`` is NaN, that frame is no lattice, or it lies more than half a frame spacing
    (of the frames around it) from ``age`` (the run is too young or too old for it)."""
    time, count = np.asarray(time, dtype=float), np.asarray(count, dtype=float)
    if not (math.isfinite(t_formation) and math.isfinite(age)) or not len(time):
        return math.nan
    target = t_formation + age
    k = int(np.argmin(np.abs(time - target)))
    gaps = np.diff(time)
    if len(gaps):
        near = gaps[max(k - 1, 0) : k + 1]
        if abs(time[k] - target) > 0.5 * float(near.max()) + 1e-9 * abs(target):
            return math.nan
    elif time[k] != target:
        return math.nan
    return float(count[k]) if np.asarray(lattice)[k] == 1 else math.nan


def fits(table) -> list[dict[str, Any]]:
    """The power laws of :data:`LAWS` over all surfaces and over the spheres alone (the
    spheres only where there are runs of other surfaces too)."""
    groups = [("all surfaces", table)]
    if (table["family"] != "sphere").any() and (table["family"] == "sphere").any():
        groups.append(("spheres", table[table["family"] == "sphere"]))
    rows = []
    for name, group in groups:
        for count, law in LAWS.items():
            words = "quadratic (PRL)" if law == 2 else "linear (excess dislocations)"
            what = f"{count} against R/λc ({name})"
            fit = power_law_fit(group["R_over_lambda_c"], group[count], what)
            rows.append({"surfaces": name, "count": count} | _law(fit, law, words))
    return rows


def charge_against_K(runs: list[dict[str, Any]]):
    """Per family and bin of K·R²: the defect sites of +1 and −1 charge, their net charge,
    the bin's share of the area and the continuum's charge ∫_bin K dA/(π/3), summed over
    the runs whose last frame is a lattice."""
    import pandas as pd

    rows = []
    by_family: dict[str, list[dict[str, Any]]] = {}
    for run in runs:
        if run["lattice"][-1] == 1:
            by_family.setdefault(run["family"], []).append(run)
    for family, members in sorted(by_family.items()):
        scaled = [run["K_field"] * run["R"] ** 2 for run in members]
        # the bins span the cells' K and the sites' K: a site between cell centres may
        # lie just beyond the extreme cell (the torus's outer equator), and its charge
        # must count
        sites = [run["sites_K"][run["sites_z"] >= 0] * run["R"] ** 2 for run in members]
        low = min(float(np.min(k)) for k in [*scaled, *[s for s in sites if len(s)]])
        high = max(float(np.max(k)) for k in [*scaled, *[s for s in sites if len(s)]])
        if math.isclose(low, high, rel_tol=1e-9, abs_tol=1e-12):
            edges = np.array([low - 1e-9 * abs(low) - 1e-12, high + 1e-9 * abs(high) + 1e-12])
        else:
            edges = np.linspace(low, high, K_BINS + 1)
            edges[-1] += 1e-12 * (high - low)
        for b in range(len(edges) - 1):
            plus = minus = net = 0
            area = expected = total = 0.0
            for run, k in zip(members, scaled, strict=True):
                z = run["sites_z"]
                valid = z >= 0
                sk = run["sites_K"][valid] * run["R"] ** 2
                q = 6 - z[valid]
                inside = (sk >= edges[b]) & (sk < edges[b + 1])
                plus += int(np.sum(q[inside] > 0))
                minus += int(np.sum(q[inside] < 0))
                net += int(np.sum(q[inside]))
                cells = (k >= edges[b]) & (k < edges[b + 1])
                area += float(np.sum(run["cell_area"][cells]))
                total += run["area"]
                expected += float(np.sum((run["K_field"] * run["cell_area"])[cells])) / (
                    math.pi / 3
                )
            rows.append(
                {
                    "family": family,
                    "KR2_low": float(edges[b]),
                    "KR2_high": float(edges[b + 1]),
                    "runs": len(members),
                    "plus_sites": plus,
                    "minus_sites": minus,
                    "net_charge": net,
                    "continuum_charge": expected,
                    "area_fraction": area / total if total else math.nan,
                }
            )
    return pd.DataFrame(rows)


def orientation(runs: list[dict[str, Any]]):
    """(one row per chain of two or more sites with a defined angle to ∇K, one row per
    family: chains, mean and median angle, share below 30° and above 60°, and the
    Kolmogorov–Smirnov p value against uniform angles on [0°, 90°])."""
    import pandas as pd
    from scipy import stats

    chains = []
    for run in runs:
        if run["lattice"][-1] != 1:
            continue
        for size, charge, angle in zip(
            run["chain_size"], run["chain_charge"], run["chain_angle"], strict=True
        ):
            if size >= 2 and math.isfinite(angle):
                chains.append(
                    {
                        "surface": run["surface"],
                        "family": run["family"],
                        "seed": run["seed"],
                        "size": int(size),
                        "charge": int(charge),
                        "angle": float(angle),
                    }
                )
    chain_table = pd.DataFrame(
        chains, columns=["surface", "family", "seed", "size", "charge", "angle"]
    )
    rows = []
    for family, group in chain_table.groupby("family", sort=True):
        angles = group["angle"].to_numpy()
        p = (
            float(stats.kstest(angles, stats.uniform(0, 90).cdf).pvalue)
            if len(angles)
            else math.nan
        )
        rows.append(
            {
                "family": family,
                "chains": len(angles),
                "mean_angle": float(np.mean(angles)),
                "median_angle": float(np.median(angles)),
                "below_30": float(np.mean(angles < 30)),
                "above_60": float(np.mean(angles > 60)),
                "ks_p_uniform": p,
            }
        )
    return chain_table, pd.DataFrame(rows)


def pictures(table) -> dict[str, str]:
    """A run file per family (sphere, a spheroid, torus) whose last frame is a lattice:
    the largest surface of each, for the 3-D pictures of the page."""
    chosen = {}
    lattices = table[table["lattice"]]
    for family, group in lattices.groupby("family", sort=True):
        chosen[family] = str(group.sort_values(["R", "seed"]).iloc[-1]["file"])
    return chosen


def compute(ds: xr.Dataset) -> Result:
    """The compression study's tables: one row per run; ``fits`` (:func:`fits`),
    ``charge_K`` (:func:`charge_against_K`), ``chains`` and ``orientation``
    (:func:`orientation`); its page: :mod:`.pages.defects_compression`."""
    import pandas as pd

    runs = _runs(ds)
    table = pd.DataFrame([_row(run) for run in runs])
    chain_table, summary = orientation(runs)
    tables = {
        "fits": pd.DataFrame(fits(table)),
        "charge_K": charge_against_K(runs),
        "chains": chain_table,
        "orientation": summary,
    }
    notes = provenance(ds, len(runs)) | left_out(ds, len(runs))
    notes["runs with a lattice at the end"] = f"{int(table['lattice'].sum())} of {len(table)}"
    notes["size"] = "R/λc: R = sqrt(A/4π), λc of Eq. (47b) at the ramp's final Σe"
    return Result(STUDY, table, notes, tables, {"pictures": pictures(table)})


def _per_surface(table):
    return {surface: group for surface, group in table.groupby("surface", sort=True)}


def compare_rates(old, new):
    """The rate check's rows from two run tables (:func:`compute`'s, one row per run):
    per surface in both, the mean final number of disclinations (and excess) over seeds
    of each, their sample standard deviations (the spread), the change of the mean, the
    seeds of each, ``rate_ratio`` (the new ramp rate over the old), and the verdict
    (``within spread``): the change is smaller than the reference's spread, with
    :data:`MIN_SEEDS` or more reference seeds whose last frame is a lattice (fewer:
    False, ``enough seeds`` False). Where the rerun's table has
    ``n_disclinations_same_age`` (its count at the reference's lattice age,
    :func:`same_age_counts`), the same for that count against the reference's final one:
    its mean, spread and change, the median ages (t − t_f, in e-folds of σ(k_c)) of
    both, and :data:`AGE_VERDICT`."""
    import pandas as pd

    before = _per_surface(old)
    rows = []
    for surface, group in _per_surface(new).items():
        if surface not in before:
            continue
        ref = before[surface]
        row: dict[str, Any] = {"surface": surface, "seeds": len(ref), "seeds_rerun": len(group)}
        row["rate_ratio"] = float(group["ramp_rate"].mean() / ref["ramp_rate"].mean())
        for count in ("n_disclinations", "excess_defects"):
            a, b = ref[count].dropna(), group[count].dropna()
            row[f"{count}_mean"] = float(a.mean()) if len(a) else math.nan
            row[f"{count}_spread"] = float(a.std(ddof=1)) if len(a) > 1 else math.nan
            row[f"{count}_mean_rerun"] = float(b.mean()) if len(b) else math.nan
            row[f"{count}_spread_rerun"] = float(b.std(ddof=1)) if len(b) > 1 else math.nan
            row[f"{count}_change"] = row[f"{count}_mean_rerun"] - row[f"{count}_mean"]
        for name, part in (("", ref), ("_rerun", group)):
            drift = part["n_disclinations_drift"] if "n_disclinations_drift" in part else []
            drift = pd.Series(drift, dtype=float).dropna()
            row[f"n_disclinations_drift{name}"] = float(drift.mean()) if len(drift) else math.nan
        change, spread = row["n_disclinations_change"], row["n_disclinations_spread"]
        row["enough seeds"] = bool(ref["n_disclinations"].notna().sum() >= MIN_SEEDS)
        row[CHECK_VERDICT] = bool(
            row["enough seeds"] and math.isfinite(change) and abs(change) < spread
        )
        if "n_disclinations_same_age" in group:
            row["lattice_age_efolds"] = float(ref["lattice_age_efolds"].median())
            row["lattice_age_efolds_rerun"] = float(group["lattice_age_efolds"].median())
            aged = group["n_disclinations_same_age"].dropna()
            row["n_disclinations_same_age_seeds"] = len(aged)
            row["n_disclinations_same_age_rerun"] = float(aged.mean()) if len(aged) else math.nan
            row["n_disclinations_same_age_spread_rerun"] = (
                float(aged.std(ddof=1)) if len(aged) > 1 else math.nan
            )
            aged_change = row["n_disclinations_same_age_rerun"] - row["n_disclinations_mean"]
            row["n_disclinations_same_age_change"] = aged_change
            row[AGE_VERDICT] = bool(
                row["enough seeds"]
                and len(aged) >= MIN_SEEDS
                and math.isfinite(aged_change)
                and abs(aged_change) < spread
            )
        rows.append(row)
    return pd.DataFrame(rows)


def run_table(ds: xr.Dataset):
    """(the run records of a sweep's combined file, their table: :func:`compute`'s rows),
    what the rate check and :func:`rate_trend` read."""
    import pandas as pd

    runs = _runs(ds)
    return runs, pd.DataFrame([_row(run) for run in runs])


def same_age_counts(runs: list[dict[str, Any]], table, reference) -> list[float]:
    """Per run of ``runs`` (rows of ``table``, :func:`compute`'s): its number of
    disclinations at the lattice age (t − t_f) that the ``reference`` table's runs of the
    same surface have at their end (their median; :func:`count_at_age`); NaN for a surface
    the reference lacks."""
    ages = reference.groupby("surface")["lattice_age"].median()
    counts = []
    for run, row in zip(runs, table.to_dict("records"), strict=True):
        age = float(ages.get(row["surface"], math.nan))
        n = run["counts"]["n_disclinations"]
        counts.append(count_at_age(run["time"], n, run["lattice"], row["t_formation"], age))
    return counts


def rate_trend(table) -> list[dict[str, Any]]:
    """Per surface of a table of runs at several ramp rates (:func:`compute`'s rows of
    sweeps that differ in the ramp only, concatenated): the final number of disclinations
    ∝ F^β against the ramp's length F in e-folds of σ(k_c) (``ramp_efolds``), β with its
    95 % interval (:func:`power_law_fit`, three ramp lengths or more); β's interval
    holding 0 is what a count independent of the rate (an adiabatic ramp) would give."""
    rows = []
    for surface, group in table.groupby("surface", sort=True):
        what = f"n_disclinations against the ramp's e-folds ({surface})"
        fit = power_law_fit(group["ramp_efolds"], group["n_disclinations"], what)
        efolds = group["ramp_efolds"]
        rows.append(
            {"surface": surface, "efolds_low": efolds.min(), "efolds_high": efolds.max()}
            | _law(fit, 0.0, "rate-independent")
        )
    return rows


def check(ds: xr.Dataset, reference: xr.Dataset):
    """The rate check: the runs of ``ds`` (the sweep at another ramp rate, e.g. half of
    it) against the ``reference`` sweep, per surface (:func:`compare_rates`), with what
    the rerun changed besides (:func:`~sandbox.studies.rerun_changes`)."""
    import pandas as pd

    runs, new = run_table(ds)
    old = run_table(reference)[1]
    new["n_disclinations_same_age"] = same_age_counts(runs, new, old)
    rows = compare_rates(old, new)
    if not len(rows):
        raise ReportError(f"the {STUDY} check: no surface of the rerun is in the reference")
    first = {surface: group["file"].iloc[0] for surface, group in _per_surface(old).items()}
    rerun = {surface: group["file"].iloc[0] for surface, group in _per_surface(new).items()}
    changes = [rerun_changes(first[s], rerun[s]) for s in rows["surface"]]
    return pd.concat([rows, pd.DataFrame(changes)], axis=1)
