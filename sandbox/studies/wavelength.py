"""Wavelength against curvature on spheres: the measured pattern scale against Eqs. (47b), (57).

On a sphere of radius R the pattern's modes are spherical harmonics of degree l, with
k² = l(l+1)/R², so the linear theory picks the degree that maximises the growth rate of
Eq. (43) linearised about u = 0,

    σ_l = −γ0 k_l² − γ2 k_l⁴ − a,       k_l² = l(l+1)/R²,

whose continuous maximum is k_c = √(|γ0|/(2γ2)), λ_c = 2π/k_c (Eq. 47). With Table I's
γ0(κ) = −η^{2/3}/6 − [2(1+ν)/η^{2/3} − 1/3]κ² (Eq. 57 to O(κ²)) |γ0| grows with κ = h/R
and λ_c shrinks: by 8 % at R = 20 h, 0.08 % at R = 200 h (η = 0.329, ν = 0.5). Eq. (57)
itself gives γ0(κ) without the expansion.

The study measures the degree l* of most power in each run's last frame
(:func:`sandbox.analysis.dominant_degree`, the combined file's ``degree``) and reports per
radius, against the prediction from the γ0 each run used:

- ``degree``: l* (over the seeds: the most common), ``degree_linear``: the degree of
  largest σ_l, ``degree_planar``: the same with the planar γ0 of Eq. (49);
- ``wavelength_spectral`` 2πR/√(l*(l*+1)) with its quantisation half-width
  ``wavelength_step`` (half the change of 2πR/√(l(l+1)) between l* − 1 and l* + 1: a
  finite sphere cannot have a scale in between, whatever the grid), the Rayleigh-quotient
  ``wavelength`` of the combined file, and λ_c of Eqs. (47b) with Table I's γ0 and (57);
- ``uncertainty`` of a measured scale: the quantisation half-width plus half the spread
  of the scales over the seeds;
- ``shift``: λ_c(planar) − λ_spectral against ``shift_47b`` = λ_c(planar) − λ_c(κ); the
  shift is ``resolved`` where it exceeds its uncertainty with the sign of Eq. (47b), and
  ``agrees`` where it is within its uncertainty of Eq. (47b). Where the predicted shift is
  itself below the uncertainty no measurement on a sphere of that size can show it.

The spectral representation is exact in l on a spectral sphere, and grids made by
``grid.shape: auto`` resolve λ_c by the calibrated rule, so the grid adds nothing to the
quantisation; the report states the grids and the seeds used.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np
import xarray as xr

from .. import theory
from . import ReportError, Result, paired, provenance, rerun_changes, run_files

__all__ = ["CHECK_KEYS", "CHECK_VERDICT", "check", "compute", "linear_degree"]

CHECK_KEYS = ["radius"]
CHECK_VERDICT = "same degrees"
"""What identifies a radius of :func:`check`'s table, and its column saying that the
radius kept its degrees (:func:`sandbox.studies.confirm`)."""


def linear_degree(radius: float, gamma0: float, gamma2: float) -> int:
    """The degree l ≥ 1 of largest linear growth σ_l on a sphere of ``radius``."""
    k_c = float(theory.critical_wavenumber(gamma0, gamma2))
    l_c = math.sqrt(0.25 + (k_c * radius) ** 2) - 0.5  # l(l+1) = k_c² R²
    candidates = [max(1, math.floor(l_c)), math.floor(l_c) + 1]
    growth = [
        -gamma0 * ell * (ell + 1) / radius**2 - gamma2 * (ell * (ell + 1) / radius**2) ** 2
        for ell in candidates
    ]
    return candidates[int(np.argmax(growth))]


def _scale(radius: float, degree: float) -> float:
    return 2 * math.pi * radius / math.sqrt(degree * (degree + 1))


def _run_settings(ds: xr.Dataset) -> dict[float, dict[str, Any]]:
    """Per radius: the grid shape, γ0, γ2 and the material of its runs (from their files)."""
    import geometries

    from ..analysis import open_result, scene_of
    from ..plan import make_model
    from ..trackers.netcdf import ResultFileError

    settings: dict[float, dict[str, Any]] = {}
    for path in run_files(ds).values():
        try:
            run = open_result(path, frames="last")
        except ResultFileError:
            continue
        with run:
            scene = scene_of(run)
        geometry = scene["geometry"]
        if geometry.get("kind") != "sphere":
            raise ReportError(f"{path}: the wavelength study is for spheres, not {geometry}")
        radius = float(geometry["radius"])
        if radius in settings:
            continue
        parameters = {k: v for k, v in geometry.items() if k != "kind"}
        model = make_model(scene["model"], geometries.get("sphere", **parameters))
        gamma0, gamma2, _ = model.linear_coefficients
        settings[radius] = {
            "shape": tuple(scene["grid"]["shape"]),
            "gamma0": gamma0,
            "gamma2": gamma2,
            "material": scene["model"].get("material"),
            "seed": scene["initial"].get("seed"),
            "file": str(path),
        }
    return settings


def compute(ds: xr.Dataset) -> Result:
    """The wavelength study's table from its combined file (its page:
    :mod:`.pages.wavelength`)."""
    table = _table(ds)
    return Result("wavelength", table, provenance(ds, int(table["runs"].sum())))


def _table(ds: xr.Dataset):
    """One row per radius: the measured degree and scale against the theory's."""
    import pandas as pd

    if "radius" not in ds.dims or "degree" not in ds:
        raise ReportError("the wavelength study needs a sweep over geometry.radius (dim radius)")
    settings = _run_settings(ds)
    rows = []
    for radius in (float(r) for r in ds["radius"].values):
        point = ds.sel(radius=radius)
        ok = np.asarray(point["status"].values == "ok").ravel()
        degrees = np.asarray(point["degree"].values, dtype=float).ravel()[ok]
        degrees = degrees[np.isfinite(degrees)]
        if radius not in settings or degrees.size == 0:
            continue
        setting = settings[radius]
        material = setting["material"] or {}
        eta, nu = material.get("eta"), material.get("nu", 0.5)
        gamma0, gamma2 = setting["gamma0"], setting["gamma2"]
        degree = int(Counter(degrees.astype(int).tolist()).most_common(1)[0][0])
        measured = _scale(radius, degree)
        # half the mean spacing of the scales a sphere allows next to l*
        step = (_scale(radius, max(degree - 1, 1)) - _scale(radius, degree + 1)) / 4
        row = {
            "radius": radius,
            "kappa": 1 / radius,
            "shape": "x".join(str(n) for n in setting["shape"]),
            "file": setting["file"],
            "runs": int(degrees.size),
            "degree": degree,
            "degrees_seen": " ".join(str(int(d)) for d in sorted(set(degrees.astype(int)))),
            "degree_linear": linear_degree(radius, gamma0, gamma2),
            "wavelength_spectral": measured,
            "wavelength_step": step,
            "wavelength": float(np.nanmean(np.asarray(point["wavelength"].values)[...])),
            "lambda_47b": float(theory.critical_wavelength(gamma0, gamma2)),
        }
        seen = degrees.astype(int)
        spread = (_scale(radius, seen.min()) - _scale(radius, seen.max())) / 2
        row["uncertainty"] = step + spread
        if eta is not None:
            planar = float(theory.planar_gamma0(eta))
            exact = float(theory.curved_gamma0(1 / radius, eta, nu))
            row["lambda_57"] = float(theory.critical_wavelength(exact, gamma2))
            row["lambda_planar"] = float(theory.critical_wavelength(planar, gamma2))
            row["degree_planar"] = linear_degree(radius, planar, gamma2)
            row["shift"] = row["lambda_planar"] - measured
            row["shift_47b"] = row["lambda_planar"] - row["lambda_47b"]
            row["resolved"] = bool(
                abs(row["shift"]) > row["uncertainty"]
                and np.sign(row["shift"]) == np.sign(row["shift_47b"])
            )
            row["agrees"] = bool(abs(row["shift"] - row["shift_47b"]) <= row["uncertainty"])
        rows.append(row)
    if not rows:
        raise ReportError("no finished run with a degree: nothing to report")
    return pd.DataFrame(rows)


def check(ds: xr.Dataset, reference: xr.Dataset) -> Any:
    """The radii of ``ds`` (a rerun: finer grids, longer times) against the same radii of
    the ``reference`` wavelength sweep: the same degrees of most power, and the same
    verdict on the curvature shift (resolved, agrees with Eq. 47b)? A random start is a
    new realisation on another grid, so the degrees are compared as the sets seen over
    the seeds, not run by run. One row per radius."""
    import pandas as pd

    rows = []
    for row, old in paired(_table(ds), _table(reference), ["radius"], "radius"):
        entry = {"radius": row["radius"]}
        for name in ("shape", "degree", "degrees_seen", "shift", "uncertainty"):
            entry[name] = old[name]
            entry[f"{name}_rerun"] = row[name]
        entry["same degrees"] = row["degrees_seen"] == old["degrees_seen"]
        entry["degree change"] = int(row["degree"] - old["degree"])
        entry.update(rerun_changes(old["file"], row["file"]))
        if "resolved" in row:
            entry["shift_47b"] = row["shift_47b"]
            for verdict in ("resolved", "agrees"):
                entry[verdict] = bool(old[verdict])
                entry[f"{verdict}_rerun"] = bool(row[verdict])
        rows.append(entry)
    return pd.DataFrame(rows)
