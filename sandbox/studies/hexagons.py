"""Hexagons on spheres against the planar solution (the seed's Fig. S1 validation) over R/h.

Each run is a Table I sphere of radius R (κ = h/R) in the hexagon range, from small random
data. The planar solution with the same coefficients is the hexagon of the normal form,
U_H = 9A_H/2 (79) with A_H of Eq. (78) and Bu* of the run's coefficients (Eq. 66, the seed's
averaged Γ terms, and the resonant-triad projection; ``sandbox.theory.normal_form``), at the
wavelength λc of Eq. (47b). A sphere cannot carry a perfect hexagonal lattice: Euler's
formula for a triangulated sphere forces Σ(6 − z) = 12 over its dimples (z: the number of
neighbours), twelve five-fold sites net of any others.

Reported per radius, from the combined file alone (the mean over the seeds, and the spread
where there are several): the class, U against both planar U_H, the wavelength of the
degree of most power against λc, the six-fold fraction, the defect charge Σ(6 − z)
against 12, and the time reached; per run that does not end as hexagons, the votes of the
classifier that it failed (:func:`sandbox.patterns.classify`).

The lattice's strain: a sphere of radius R holds N_d = 4πR²/((√3/2) d²) cells of the
hexagons of Eq. (71), d = 4π/(√3 k_c) = 2λc/√3. A lattice of N dimples has the
area-equivalent spacing d_N = d √(N_d/N), a strain d_N/d − 1 against λc. The phase
study's hexagons start is the geodesic lattice N = 10m² + 2 of the frequency m nearest
N_d (:func:`geodesic_start`), stretched or compressed by several per cent (+2.4 % at
R = 80 h, +4.5 % at 100 h, −1.5 % at 120 h); the report gives that strain per radius and,
per run, the strain of the lattice that formed from random data (its dimple count).

:func:`check` sets a rerun of the study (finer grids, longer times, or a tighter time
step) against it, run by run (radius and seed): does each keep its class, and by how much
do U, the wavelength and the lattice move?
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr

from .. import theory
from . import ReportError, Result, paired, provenance, rerun_changes, run_files, run_shape

__all__ = ["CHECK_KEYS", "CHECK_VERDICT", "GROWN", "check", "compute", "geodesic_start", "strain"]

CHECK_KEYS = ["radius", "seed"]
CHECK_VERDICT = "same class"
"""What identifies a run of :func:`check`'s table, and its column saying that the run
kept its class (:func:`sandbox.studies.confirm`)."""

GROWN = 0.5
"""A run counts as grown where U ≥ GROWN × U_H (78, 79); the others are still growing at
their end and are left out of the amplitude comparison."""


def ideal_dimples(radius: float, wavelength: float) -> float:
    """N_d = 4πR²/((√3/2) d²): the cells of Eq. (71)'s hexagons, d = 2λc/√3, that cover a
    sphere of radius R (not an integer)."""
    d = 2 * wavelength / math.sqrt(3)
    return 4 * math.pi * radius**2 / (math.sqrt(3) / 2 * d * d)


def strain(radius: float, wavelength: float, dimples: float) -> float:
    """The strain of a lattice of ``dimples`` on a sphere of ``radius`` against the
    hexagons of Eq. (71) at ``wavelength`` λc: its area-equivalent spacing over
    d = 2λc/√3, minus 1, i.e. √(N_d/N) − 1 (> 0: stretched, fewer and wider cells)."""
    if not dimples or dimples <= 0:
        return math.nan
    return math.sqrt(ideal_dimples(radius, wavelength) / dimples) - 1


def geodesic_start(radius: float, wavelength: float) -> dict[str, float]:
    """The geodesic lattice a hexagons start lays on a sphere
    (:func:`sandbox.patterns.synthetic.sphere_hexagons`): the frequency m nearest
    √((N_d − 2)/10), its N = 10m² + 2 dimples and its :func:`strain`."""
    n = ideal_dimples(radius, wavelength)
    frequency = max(1, round(math.sqrt(max(n - 2, 0) / 10)))
    dimples = 10 * frequency**2 + 2
    return {
        "frequency": frequency,
        "dimples": dimples,
        "strain": strain(radius, wavelength, dimples),
    }


def _coefficients(ds: xr.Dataset) -> dict[float, dict]:
    """Per radius: the Eq. (43) coefficients and Σe of its runs (from their files)."""
    from ..analysis import open_result, scene_of
    from ..models import TableI

    coefficients: dict[float, dict] = {}
    for path in run_files(ds).values():
        with open_result(path, frames="last") as run:
            scene = scene_of(run)
        radius = float(scene["geometry"]["radius"])
        material = dict(scene["model"].get("material") or {})
        if not material:
            raise ReportError(f"{path}: the hexagons study needs model.material (Table I)")
        material.setdefault("kappa", 1 / radius)
        coefficients[radius] = {
            "eq43": dict(TableI(**material).coefficients()),
            "sigma_e": float(material["sigma_e"]),
            "kappa": float(material["kappa"]),
            "shape": "x".join(str(n) for n in scene["grid"]["shape"]),
        }
    return coefficients


def _planar_U(eq43: dict, reduction: str) -> float:
    """U_H (78, 79) of the planar hexagon with these coefficients, in units of h (its Σe
    is the one the coefficients imply through Eq. 69: 1 − A = 3Σe/(4u*²))."""
    names = ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")
    form = theory.normal_form(**{k: eq43[k] for k in names}, reduction=reduction)
    # Eq. (78) in the normal form's units (u*), with Σe of Eq. (69): 1 − A = 3Σe/(4u*²)
    sigma_nf = 4 * (1 - form["A"]) / 3
    amplitude = theory.hexagon_amplitude_from_excess_stress(sigma_nf, form["B"])
    return float(theory.hexagon_peak_to_peak(amplitude)) * float(form["u_star"])


def compute(ds: xr.Dataset) -> Result:
    """The hexagons study's table (one row per radius) and its runs table (one row per
    run: ``tables["runs"]``) from its combined file (its page: :mod:`.pages.hexagons`)."""
    import pandas as pd

    if "radius" not in ds.dims:
        raise ReportError("the hexagons study needs a sweep over geometry.radius (dim radius)")
    settings = _coefficients(ds)
    rows = []
    for index, radius in enumerate(float(r) for r in ds["radius"].values):
        point = ds.isel(radius=index)
        ok = np.asarray(point["status"].values == "ok").ravel()
        if radius not in settings or not ok.any():
            continue
        setting = settings[radius]

        def values(name: str, point=point, ok=ok) -> np.ndarray:
            return np.asarray(point[name].values, dtype=float).ravel()[ok]

        degree = values("degree")
        patterns = np.asarray(point["pattern"].values).ravel()[ok]
        U = values("amplitude")
        eq43 = setting["eq43"]
        lambda_c = float(theory.critical_wavelength(eq43["gamma0"], eq43["gamma2"]))
        scales = [_spectral_wavelength(radius, d) for d in degree]
        rows.append(
            {
                "radius": radius,
                "kappa": setting["kappa"],
                "sigma_e": setting["sigma_e"],
                "shape": setting["shape"],
                "runs": int(ok.sum()),
                "hexagons": int(np.sum(patterns == "hexagons")),
                "U": float(np.mean(U)),
                "U_spread": float(np.ptp(U)),
                "U_H_averaged": _planar_U(eq43, "averaged"),
                "U_H_triad": _planar_U(eq43, "triad"),
                "wavelength_spectral": float(np.mean(scales)),
                "lambda_c": lambda_c,
                "six_fold_fraction": float(np.mean(values("sixfold_fraction"))),
                "defect_charge": float(np.mean(values("defect_charge"))),
                "defect_charges": " ".join(f"{v:g}" for v in values("defect_charge")),
                "t_reached": float(np.min(values("t_reached"))),
                "geodesic_frequency": geodesic_start(radius, lambda_c)["frequency"],
                "geodesic_strain": geodesic_start(radius, lambda_c)["strain"],
            }
        )
    if not rows:
        raise ReportError("no finished run: nothing to report")
    table = pd.DataFrame(rows)
    for reduction in ("averaged", "triad"):
        table[f"U_over_U_H_{reduction}"] = table["U"] / table[f"U_H_{reduction}"]
    # a pattern still growing at the end says nothing about the saturated amplitude
    table["grown"] = table["U"] >= GROWN * table["U_H_averaged"]
    notes = provenance(ds, int(table["runs"].sum()))
    runs = _runs(ds)
    if len(runs):
        wavelengths = dict(zip(table["radius"], table["lambda_c"], strict=True))
        runs["lattice_strain"] = [
            strain(r, wavelengths[r], n) if r in wavelengths else math.nan
            for r, n in zip(runs["radius"], runs["n_dimples"], strict=True)
        ]
    return Result("hexagons", table, notes, tables={"runs": runs})


def _runs(ds: xr.Dataset):
    """One row per finished run: radius, seed, class and the measures the class rests on,
    from the last frame of its run file (the classification is redone there, so that the
    votes are at hand; it must give the class the sweep recorded)."""
    import pandas as pd

    from ..analysis import open_result, pattern

    rows = []
    for index, path in sorted(run_files(ds).items()):
        point = ds.isel(dict(zip(ds["path"].dims, index, strict=True)))
        if str(point["status"].values) != "ok":
            continue
        with open_result(path, frames="last") as run:
            measured = pattern(run)
        if measured.pattern != str(point["pattern"].values):
            msg = (
                f"{path}: its last frame classifies as {measured.pattern!r}, the sweep "
                f"recorded {str(point['pattern'].values)!r}: the classifier has changed"
            )
            raise ReportError(msg)
        rows.append(
            {
                "radius": float(point["radius"].values),
                "seed": int(point["seed"].values) if "seed" in point.coords else 0,
                "shape": run_shape(path),
                "t_reached": float(point["t_reached"].values),
                "pattern": measured.pattern,
                "U": measured.amplitude,
                "wavelength_spectral": _spectral_wavelength(
                    float(point["radius"].values), float(point["degree"].values)
                ),
                "n_dimples": measured.n_dimples,
                "n_isolated": measured.n_isolated,
                "n_defects": measured.n_defects,
                "defect_charge": measured.defect_charge,
                "six_fold_fraction": measured.six_fold_fraction,
                "skewness": measured.skewness,
                "euler_density": measured.euler_density,
                "hex_area_relative": measured.hex_area_relative,
                "reason": measured.reason,
                "file": str(path),
            }
        )
    return pd.DataFrame(rows)


def _spectral_wavelength(radius: float, degree: float) -> float:
    """The wavelength 2πR/√(l(l+1)) of spherical-harmonic degree l on a sphere of R."""
    return 2 * math.pi * radius / math.sqrt(degree * (degree + 1))


def check(ds: xr.Dataset, reference: xr.Dataset) -> Any:
    """The runs of ``ds`` (a rerun: finer grids, longer times, or a tighter time step)
    against the same runs (radius, seed) of the ``reference`` hexagons sweep: does each
    keep its class, how far do U, the wavelength and the lattice move, and what did the
    rerun change (:func:`sandbox.studies.rerun_changes`)? One row per run."""
    import pandas as pd

    rows = []
    for run, old in paired(_runs(ds), _runs(reference), ["radius", "seed"], "run"):
        entry = {"radius": run["radius"], "seed": run["seed"]}
        measures = ("U", "wavelength_spectral", "n_defects", "six_fold_fraction")
        for name in ("shape", "t_reached", "pattern", *measures):
            entry[name] = old[name]
            entry[f"{name}_rerun"] = run[name]
        entry["same class"] = run["pattern"] == old["pattern"]
        entry["U change"] = run["U"] / old["U"] - 1
        entry["wavelength change"] = run["wavelength_spectral"] / old["wavelength_spectral"] - 1
        entry.update(rerun_changes(old["file"], run["file"]))
        rows.append(entry)
    return pd.DataFrame(rows)
