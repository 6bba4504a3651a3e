"""A branch of steady states (``sandbox continue``) read off its file: the bifurcation
diagram's numbers.

A branch file (:mod:`sandbox.steady.branch_file`) is not a sweep's combined file and not a
study of :data:`sandbox.studies.STUDIES` (no sweep names it); ``sandbox report`` and
``sandbox plot`` recognise it by its ``point`` dimension (:func:`is_branch`) and report it
through the same page machinery (:mod:`sandbox.studies.pages.branch`). :func:`compute`
gives

- ``table``: one row per point: the parameter, max|u|, the energy (Eq. 37), the residual
  ‖F‖/‖u‖, Newton's steps (and GMRES's: the most of one step, all of them, where the
  file has them), the unstable modes (symmetry modes apart), the stability, the
  largest real part of the leading eigenvalues, and the special point's kind there;
- ``tables["special"]``: folds, branch and Hopf points with the eigenvalues crossing
  (a lower bound where the computed spectrum did not reach past them);
- ``tables["stability"]``: the intervals of consecutive points of one stability and one
  unstable count, each with its parameter range;
- ``tables["theory"]`` for a branch in Σe (``model.material.sigma_e``) of Table I on a
  sphere: the seed's predictions of where hexagons end and begin, in Σe and in units of
  ρκ² (ρ = 1/c1²): the hexagons' lower edge (a fold: −ρκ²/20 by Eqs. 76/82, −9ρκ²/80 by
  the resonant triad), the labyrinths' lower stability limit b1 (ρκ²; triad 9ρκ²/4) and
  the hexagons' upper one b2 (4ρκ²; triad 9ρκ²), each to leading order in κ (Eq. 76) and
  from Eq. (75) with Table I's coefficients not expanded
  (:func:`sandbox.theory.excess_stress_phase_boundaries`), beside the nearest special
  point of the branch of the matching kind.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr

from ..steady.branch_file import SPECIAL_KINDS  # the codes of special_point, as written
from . import ReportError, Result

STUDY = "branch"
STABILITY = {1: "stable", 0: "unstable", -1: "not computed"}


def is_branch(ds: xr.Dataset) -> bool:
    """Whether ``ds`` is a branch file (a ``point`` dimension and a ``parameter``)."""
    return "point" in ds.dims and "parameter" in ds.variables


def is_branch_path(path: str | os.PathLike) -> bool:
    """Whether the file ``path`` is a readable branch file (False for anything else: the
    reader of other files gives their errors)."""
    try:
        with xr.open_dataset(path) as ds:
            return is_branch(ds)
    except (OSError, ValueError, TypeError):
        return False


def open_branch(path: str | os.PathLike) -> xr.Dataset:
    """The branch file ``path``, its header verified (:func:`sandbox.received.verify_header`).

    Raises:
        ResultFileError: not readable, not a branch file, or a header that was changed.
    """
    from ..received import RUN_HEADER, ResultFileError, open_dataset, verify_header

    ds = open_dataset(path)
    if not is_branch(ds):
        ds.close()
        raise ResultFileError(f"{path}: not a branch file (no 'point' dimension)")
    try:
        verify_header(ds.attrs, RUN_HEADER, str(path))
    except ResultFileError:
        ds.close()
        raise
    return ds


def _column(ds: xr.Dataset, name: str, kind: type = float) -> np.ndarray:
    if name not in ds.variables:
        source = ds.encoding.get("source", "<dataset>")
        msg = f"{source}: the branch file has no {name!r} variable (not one sandbox continue wrote)"
        raise ReportError(msg)
    return np.asarray(ds[name].values).astype(kind)


def compute(ds: xr.Dataset) -> Result:
    """The numbers of the bifurcation diagram of the branch file ``ds``."""
    parameter = _column(ds, "parameter")
    stable = _column(ds, "stable_point", int)
    unstable = _column(ds, "unstable_modes_point", int)
    codes = _column(ds, "special_point", int)
    if np.any((codes < 0) | (codes >= len(SPECIAL_KINDS))):
        raise ReportError(f"special_point holds codes outside 0..{len(SPECIAL_KINDS) - 1}")
    leading = np.full(parameter.shape, np.nan)
    if "eigenvalues_real_point" in ds.variables:
        real = np.asarray(ds["eigenvalues_real_point"].values, dtype=float)
        has = np.any(np.isfinite(real), axis=1)
        leading[has] = np.nanmax(real[has], axis=1)
    key = str(ds.attrs.get("continuation_key", "parameter"))
    name = key.rsplit(".", 1)[-1]
    table = pd.DataFrame(
        {
            "point": np.arange(parameter.size),
            name: parameter,
            "amplitude": _column(ds, "amplitude_point"),
            "energy": _column(ds, "energy_point"),
            "residual": _column(ds, "residual_point"),
            "newton_iterations": _column(ds, "newton_iterations_point", int),
            "unstable_modes": unstable,
            "stability": [STABILITY.get(int(s), "not computed") for s in stable],
            "leading_eigenvalue": leading,
            "special": [SPECIAL_KINDS[c] if c else "" for c in codes],
        }
    )
    if "krylov_max_point" in ds.variables:  # branch files written before them have none
        table.insert(6, "krylov_max", _column(ds, "krylov_max_point", int))
        table.insert(7, "krylov_total", _column(ds, "krylov_total_point", int))
    multiplicity = _column(ds, "multiplicity_point", int)
    exact = _column(ds, "multiplicity_exact_point", int)
    critical = _column(ds, "critical_real_point") + 1j * _column(ds, "critical_imag_point")
    special = pd.DataFrame(
        [
            {
                "kind": SPECIAL_KINDS[codes[i]],
                name: parameter[i],
                "point": i,
                "multiplicity": int(multiplicity[i]),
                "multiplicity_exact": bool(exact[i]),
                "critical_real": critical[i].real,
                "critical_imag": critical[i].imag,
            }
            for i in np.flatnonzero(codes)
        ],
        columns=[
            "kind",
            name,
            "point",
            "multiplicity",
            "multiplicity_exact",
            "critical_real",
            "critical_imag",
        ],
    )
    tables = {"special": special, "stability": stability_intervals(table, name)}
    data = {"parameter": name, "key": key, "ended": str(ds.attrs.get("ended", ""))}
    material = _table1_material(ds, key)
    if material is not None:
        tables["theory"] = theory_table(material, special, name)
        data["rho_kappa2"] = material["rho_kappa2"]
    return Result(STUDY, table, notes=_notes(ds, key), tables=tables, data=data)


THEORIES = (
    # (edge, kind of special point, Eq. (76) factor of ρκ² by reduction)
    ("hexagon_lower", "fold", {"averaged": -1 / 20, "triad": -9 / 80}),
    ("hexagon_bistable", "branch", {"averaged": 1.0, "triad": 9 / 4}),
    ("bistable_labyrinth", "branch", {"averaged": 4.0, "triad": 9.0}),
)
"""The seed's edges of the hexagons and labyrinths (theory.phase_boundaries' names), the
special point each is (a fold of the hexagon branch; stability changes: branch points)."""


def _table1_material(ds: xr.Dataset, key: str) -> dict[str, float] | None:
    """κ, η, ν, c1 and ρκ² of a Σe branch of Table I on a sphere; None otherwise."""
    from ..received import read_config

    if key != "model.material.sigma_e":
        return None
    scene = read_config(ds.attrs.get("config"), str(ds.encoding.get("source", "<dataset>")))
    geometry, material = scene.get("geometry", {}), scene.get("model", {}).get("material")
    if geometry.get("kind") != "sphere" or not isinstance(material, dict):
        return None
    values = {name: material.get(name) for name in ("kappa", "eta", "nu", "c1")}
    if not all(isinstance(v, int | float) for v in values.values()):
        return None
    found = {name: float(v) for name, v in values.items()}
    found["rho_kappa2"] = found["kappa"] ** 2 / found["c1"] ** 2
    return found


def theory_table(material: dict[str, float], special: pd.DataFrame, name: str) -> pd.DataFrame:
    """The seed's edges (Eq. 76 and Eq. 75 unexpanded, averaged and triad reductions)
    beside the nearest special point of the matching kind (NaN where there is none)."""
    from ..theory import excess_stress_phase_boundaries

    rho_kappa2 = material["rho_kappa2"]
    rows = []
    for reduction in ("averaged", "triad"):
        unexpanded = excess_stress_phase_boundaries(
            kappa=material["kappa"],
            eta=material["eta"],
            nu=material["nu"],
            c1=material["c1"],
            reduction=reduction,
        )
        for edge, kind, factors in THEORIES:
            leading = factors[reduction] * rho_kappa2
            found = special[special["kind"] == kind][name].to_numpy(dtype=float)
            nearest = float(found[np.argmin(np.abs(found - leading))]) if found.size else np.nan
            rows.append(
                {
                    "edge": edge,
                    "kind": kind,
                    "reduction": reduction,
                    "eq76": leading,
                    "eq76_rho_kappa2": factors[reduction],
                    "eq75": float(unexpanded[edge]),
                    "branch": nearest,
                    "branch_rho_kappa2": nearest / rho_kappa2,
                }
            )
    return pd.DataFrame(rows)


def stability_intervals(table: pd.DataFrame, name: str) -> pd.DataFrame:
    """Runs of consecutive points of one stability and unstable count."""
    rows: list[dict[str, Any]] = []
    for i, row in table.iterrows():
        state = (row["stability"], int(row["unstable_modes"]))
        if rows and (rows[-1]["stability"], rows[-1]["unstable_modes"]) == state:
            rows[-1].update(last_point=int(i), to=float(row[name]))
            continue
        rows.append(
            {
                "stability": state[0],
                "unstable_modes": state[1],
                "first_point": int(i),
                "last_point": int(i),
                "from": float(row[name]),
                "to": float(row[name]),
            }
        )
    columns = ["stability", "unstable_modes", "first_point", "last_point", "from", "to"]
    return pd.DataFrame(rows, columns=columns)


def _notes(ds: xr.Dataset, key: str) -> dict[str, Any]:
    """The settings a reader of the diagram needs: key, surface, grid, model, time."""
    attrs = ds.attrs
    notes: dict[str, Any] = {"continuation key": key}
    try:
        geometry = json.loads(str(attrs.get("geometry", "{}")))
        model = json.loads(str(attrs.get("model", "{}")))
    except ValueError:  # the header was verified before; a legacy file may lack these
        geometry, model = {}, {}
    if isinstance(geometry, dict) and geometry:
        notes["geometry"] = ", ".join(f"{k} = {v}" for k, v in geometry.items())
    axes = [d for d in ds["u_point"].dims if d != "point"] if "u_point" in ds else []
    if axes:
        notes["grid"] = " x ".join(f"{ds.sizes[d]} {d}" for d in axes)
    if isinstance(model, dict) and model.get("equation"):
        notes["model"] = str(model["equation"])
    notes["points"] = int(ds.sizes["point"])
    notes["ended"] = str(attrs.get("ended", "")) or "(not finished)"
    if "seconds" in attrs:
        notes["wall time"] = f"{float(attrs['seconds']):.1f} s"
    if "sandbox_version" in attrs:
        notes["sandbox"] = str(attrs["sandbox_version"])
    return notes
