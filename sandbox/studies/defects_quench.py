"""Defects after a quench through onset: Kibble–Zurek scaling of the wrinkle lattice
(Stoop & Dunkel, Soft Matter 14, 2329 (2018)), on a sphere and a torus.

Each run ramps the excess stress linearly through the linear onset Σe = 0 of Table I
(``protocol.ramp`` of ``model.material.sigma_e``, from below onset to above it, then held)
with seeded noise (``model.noise``) and ``trackers: {defects: true}``. Per run:

- the quench time τQ = ρκ² / (dΣe/dt): the time the ramp takes to cross one width ρκ² of
  the hexagon range (Eq. 76; ρ = 1/c1², κ = h/R on a sphere, else ``material.kappa``), so
  that the distance from onset grows as ε(t) = (t − t_c)/τQ in units of ρκ²; t_c is the
  time the ramp crosses Σe = 0;
- the moment the pattern forms, t_f: where U = max u − min u first reaches
  :data:`FORMATION_FRACTION` (a quarter) of the run's final U (the lattice's amplitude at
  the held Σe; the noise below onset holds U ≲ 0.1 h of a lattice's ≈ 4 h), interpolated
  in log U between the two frames around it (the amplitude grows exponentially there);
  the onset delay t_f − t_c;
- the defect density at formation: the defects beyond the topological minimum per λc²
  of area, excess_defects · λc² / A (Σ|6 − z| − |6χ|: the 12 five-folds a sphere must
  hold do not count; the disclinations per λc², all of them, beside it), of the first
  frame at or after t_f that is a lattice (its lag after t_f is in the table), and after
  a fixed relaxation: at the frame nearest t_f + T, the same T for every run (the longest
  that every run of the sweep covers).

Fits (:func:`~.defects_compression.power_law_fit`) per surface over the runs whose pattern
formed, and over those whose pattern formed during the ramp (afterwards the quench has
ended: a pattern that forms at the held Σe no longer feels the rate) where they span three
τQ or more:
both densities ∝ τQ^α against the mean-field value of Swift–Hohenberg, ν = 1/2, z = 2:
α = −ν·2/(1 + νz) = −1/2 in two dimensions (the correlation length frozen at
ξ̂ ∝ τQ^{ν/(1+νz)} = τQ^{1/4}); the delay ∝ τQ^β against β = νz/(1 + νz) = 1/2.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr

from . import ReportError, Result, provenance
from .defects_compression import (
    FORMATION_FRACTION,
    finished_files,
    formation,
    left_out,
    power_law_fit,
    run_record,
)

__all__ = [
    "CHECK_KEYS",
    "CHECK_VERDICT",
    "FORMATION_FRACTION",
    "MEAN_FIELD",
    "RUNS",
    "STUDY",
    "check",
    "compute",
    "formation",
    "quench_of",
]

STUDY = "defects_quench"
MEAN_FIELD = {"density_formation": -0.5, "density_relaxed": -0.5, "delay": 0.5}
"""Mean-field Swift–Hohenberg exponents (ν = 1/2, z = 2) of what is fitted against τQ."""
CHECK_KEYS = ["surface", "tau_Q"]
CHECK_VERDICT = "within spread"
"""A check row: one surface and quench time; its verdict: the mean density at formation
moved by less than its spread over seeds."""


def quench_of(run: dict[str, Any]) -> dict[str, float]:
    """τQ = ρκ²/(dΣe/dt) and the crossing time t_c of Σe = 0 of a run's ramp."""
    ramp = run["ramp"]
    if not ramp["from"] < 0 < ramp["to"]:
        raise ReportError(
            f"{run['file']}: the ramp of Σe from {ramp['from']:g} to {ramp['to']:g} does not "
            "cross the onset Σe = 0 (protocol.ramp.from < 0 < protocol.ramp.to)"
        )
    tau = run["rho_kappa2"] / ramp["rate"]
    return {"tau_Q": tau, "t_cross": -ramp["from"] / ramp["rate"], "t_ramp_end": ramp["duration"]}


def _row(run: dict[str, Any]) -> dict[str, Any]:
    quench = quench_of(run)
    t, lattice = run["time"], run["lattice"]
    threshold = FORMATION_FRACTION * float(run["amplitude"][-1])
    t_f, k = formation(t, run["amplitude"], threshold)
    per_area = run["lambda_c"] ** 2 / run["area"]
    row: dict[str, Any] = {
        "surface": run["surface"],
        "family": run["family"],
        "seed": run["seed"],
        "noise_seed": int((run["scene"]["model"].get("noise") or {}).get("seed", -1)),
        "noise_strength": float((run["scene"]["model"].get("noise") or {}).get("strength", 0)),
        **quench,
        "R": run["R"],
        "lambda_c": run["lambda_c"],
        "U_threshold": threshold,
        "t_formation": t_f,
        "delay": t_f - quench["t_cross"] if math.isfinite(t_f) else math.nan,
        "formed_in_ramp": bool(math.isfinite(t_f) and t_f <= quench["t_ramp_end"]),
        "t_end": float(t[-1]),
        "file": run["file"],
    }
    j = next((m for m in range(max(k, 0), len(t)) if lattice[m] == 1), -1) if k >= 0 else -1
    row["lattice_lag"] = float(t[j] - t_f) if j >= 0 else math.nan
    counts = run["counts"]
    for name in ("n_dimples", "n_disclinations", "excess_defects"):
        row[f"{name}_formation"] = float(counts[name][j]) if j >= 0 else math.nan
    row["density_formation"] = row["excess_defects_formation"] * per_area
    row["disclination_density_formation"] = row["n_disclinations_formation"] * per_area
    return row


def _relaxed(rows, runs) -> float:
    """T: the longest relaxation after formation that every formed run covers."""
    spans = [r["t_end"] - r["t_formation"] for r in rows if math.isfinite(r["t_formation"])]
    if not spans:
        msg = f"the {STUDY} study: the pattern formed in no run: nothing to measure"
        raise ReportError(msg)
    span = min(spans)
    for row, run in zip(rows, runs, strict=True):
        row["relaxation"] = span
        if not math.isfinite(row["t_formation"]):
            row.update(excess_defects_relaxed=math.nan, density_relaxed=math.nan)
            row["t_relaxed"] = math.nan
            continue
        m = int(np.argmin(np.abs(run["time"] - (row["t_formation"] + span))))
        lattice = run["lattice"][m] == 1
        n = float(run["counts"]["excess_defects"][m]) if lattice else math.nan
        row["t_relaxed"] = float(run["time"][m])
        row["excess_defects_relaxed"] = n
        row["density_relaxed"] = n * run["lambda_c"] ** 2 / run["area"]
    return span


def _tables(ds: xr.Dataset):
    import pandas as pd

    files = finished_files(ds, STUDY)  # a run cut off by a stopped sweep is no result yet
    runs = [run_record(files[index], frames="all") for index in sorted(files)]
    rows = [_row(run) for run in runs]
    span = _relaxed(rows, runs)
    return pd.DataFrame(rows), span


RUNS = ("all formed", "formed during the ramp")
"""The runs each power law is fitted over: every run whose pattern formed, and those whose
pattern formed before the ramp ended (the Kibble–Zurek regime: a pattern that forms later
grows at the held Σe, whatever the ramp's rate was). A density needs a lattice: a run whose
frames stay "mixed" after formation has none to count (NaN)."""


def fits(table) -> list[dict[str, Any]]:
    """Per surface family and quantity of :data:`MEAN_FIELD`: the power law against τQ over
    each set of :data:`RUNS` that has measured values at three τQ or more (else a row
    without numbers and the reason: e.g. fast quenches whose patterns stay "mixed", no
    lattice to count); ReportError where no family has a single fit."""
    rows, reasons = [], []
    for family, group in table.groupby("family", sort=True):
        formed = group[np.isfinite(group["t_formation"].astype(float))]
        for runs, used in zip(RUNS, (formed, formed[formed["formed_in_ramp"]]), strict=True):
            for quantity, law in MEAN_FIELD.items():
                what = f"{quantity} against τQ ({family}, {runs})"
                row = {"family": family, "quantity": quantity, "runs": runs}
                try:
                    fit = power_law_fit(used["tau_Q"], used[quantity], what, study=STUDY)
                except ReportError as err:
                    reasons.append(str(err))
                    rows.append(
                        row | {"law_exponent": law, "law_inside": False, "reason": str(err)}
                    )
                    continue
                fit |= {"law_exponent": law, "law_inside": bool(fit["low"] <= law <= fit["high"])}
                rows.append(row | fit | {"reason": ""})
    if not any(not row["reason"] for row in rows):
        raise ReportError(reasons[0] if reasons else f"the {STUDY} study: no run to fit")
    return rows


def summary(table):
    """Per surface and τQ: seeds, formed runs, and mean ± sample deviation of the delay
    and of both densities."""
    import pandas as pd

    rows = []
    for (surface, tau), group in table.groupby(["surface", "tau_Q"], sort=True):
        row = {"surface": surface, "family": group["family"].iloc[0], "tau_Q": tau}
        row["seeds"] = len(group)
        row["formed"] = int(np.isfinite(group["t_formation"]).sum())
        row["formed_in_ramp"] = int(group["formed_in_ramp"].sum())
        for name in ("delay", "density_formation", "density_relaxed"):
            values = group[name].dropna()
            row[f"{name}_mean"] = float(values.mean()) if len(values) else math.nan
            row[f"{name}_spread"] = float(values.std(ddof=1)) if len(values) > 1 else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def compute(ds: xr.Dataset) -> Result:
    """The quench study's tables: one row per run, ``summary`` per surface and τQ,
    ``fits`` (:func:`fits`); its page: :mod:`.pages.defects_quench`."""
    import pandas as pd

    table, span = _tables(ds)
    notes = provenance(ds, len(table)) | left_out(ds, len(table))
    thresholds = table["U_threshold"]
    notes["formation"] = (
        f"U = max u − min u ≥ {FORMATION_FRACTION:g} × the run's final U "
        f"({thresholds.min():.3g} … {thresholds.max():.3g} h), log-interpolated between frames"
    )
    notes["relaxation T after formation"] = f"{span:g} τ_h"
    notes["density"] = "defects beyond the topological minimum, Σ|6 − z| − |6χ|, per λc² of area"
    tables = {"summary": summary(table), "fits": pd.DataFrame(fits(table))}
    pictures = {}
    for family, group in table.groupby("family", sort=True):
        slowest = group.sort_values(["tau_Q", "seed"]).iloc[-1]
        pictures[family] = str(slowest["file"])
    return Result(STUDY, table, notes, tables, {"pictures": pictures})


def check(ds: xr.Dataset, reference: xr.Dataset):
    """The quench runs of ``ds`` (a rerun: other seeds, a finer grid, a smaller step)
    against the ``reference`` sweep, per surface and τQ: the mean density at formation
    and the delay of both, and whether the density moved by less than the reference's
    spread over seeds."""
    import pandas as pd

    from . import rerun_changes

    files_new, files_old = _tables(ds)[0], _tables(reference)[0]
    new, old = summary(files_new), summary(files_old)
    before = old.set_index(CHECK_KEYS)
    rows = []
    for row in new.to_dict("records"):
        key = (row["surface"], row["tau_Q"])
        if key not in before.index:
            continue
        ref = before.loc[key]
        entry = {"surface": row["surface"], "tau_Q": row["tau_Q"]}
        for name in ("delay", "density_formation", "density_relaxed"):
            entry[f"{name}_mean"] = float(ref[f"{name}_mean"])
            entry[f"{name}_spread"] = float(ref[f"{name}_spread"])
            entry[f"{name}_mean_rerun"] = row[f"{name}_mean"]
        change = entry["density_formation_mean_rerun"] - entry["density_formation_mean"]
        entry[CHECK_VERDICT] = bool(
            math.isfinite(change) and abs(change) < entry["density_formation_spread"]
        )
        pick = (files_old["surface"] == key[0]) & (files_old["tau_Q"] == key[1])
        pick_new = (files_new["surface"] == key[0]) & (files_new["tau_Q"] == key[1])
        entry.update(
            rerun_changes(files_old[pick]["file"].iloc[0], files_new[pick_new]["file"].iloc[0])
        )
        rows.append(entry)
    if not rows:
        raise ReportError(f"the {STUDY} check: no surface and τQ of the rerun is in the reference")
    return pd.DataFrame(rows)
