"""What the combined dataset records per run, and how it is read off a run's result file.

Every run of a sweep contributes one value of each variable below to the combined dataset
(:mod:`sandbox.sweep.combined`). The measures come from the run's own result file
(docs/guide/results.md) and from :mod:`sandbox.analysis`, so a measure in the combined
file is the same number the analysis functions give for that run's file.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

STATUSES = ("ok", "blowup", "error", "pending")
"""Outcome of a run: ``ok`` (reached t_end or a steady state), ``blowup`` (a numerical
blow-up or an under-resolved grid), ``error`` (the scene failed to build, or anything
else failed in the run), ``pending`` (not run yet, or interrupted: resumable)."""

FINISHED = ("ok", "blowup", "error")
"""Statuses that a resumed sweep does not recompute."""

STRINGS: dict[str, str] = {
    "status": "outcome of the run: " + " | ".join(STATUSES),
    "message": "what happened (the error, the blow-up, the stop), empty if nothing to say",
    "pattern": "pattern class of the last frame (sandbox.analysis.pattern), ok runs only",
    "path": "the run's result file",
}
"""Text variables: name -> long_name."""

FLOATS: dict[str, tuple[str, str]] = {
    "amplitude": ("h", "max u - min u of the last frame"),
    "energy": ("1", "energy of the last frame"),
    "wavelength": ("h", "pattern wavelength of the last frame (sandbox.analysis.wavelength)"),
    "degree": ("1", "spherical-harmonic degree of most power, last frame (spectral spheres)"),
    "sixfold_fraction": ("1", "share of dimples with six neighbours (last frame)"),
    "defect_charge": ("1", "sum of (6 - z) over the dimples (last frame)"),
    "t_reached": ("tau_h", "time of the last saved frame"),
    "wall_time": ("s", "seconds run_scene took in the attempt that finished the run"),
}
"""Number variables: name -> (units, long_name); NaN where a run has no value."""

REGION_PREFIX = "pattern_"
"""Result files of surfaces with curvature regions (the torus) hold ``pattern_outer``,
``pattern_inner``; the combined dataset then has them too."""

VARIABLES = (*STRINGS, *FLOATS)


def measure(path: str | Path, *, classify: bool) -> dict[str, Any]:
    """The per-run values read off the result file ``path``: ``t_reached``, ``amplitude``
    and ``energy`` of the last frame; with ``classify`` also the pattern class and
    measures (``pattern``, ``wavelength``, ``degree`` on spectral spheres,
    ``sixfold_fraction``, ``defect_charge`` and the region classes). An unreadable or
    missing file gives an empty dict."""
    from ..analysis import dominant_degree, open_result, pattern, wavelength
    from ..trackers.netcdf import ResultFileError

    try:
        ds = open_result(path, frames="last")
    except ResultFileError:
        return {}
    with ds:
        t = float(ds["time"].values[-1])
        values: dict[str, Any] = {
            "t_reached": t,
            "amplitude": float(ds["amplitude"].values[-1]),
            "energy": float(ds["energy"].values[-1]),
        }
        if classify:
            report = pattern(ds)
            values["pattern"] = report.pattern
            values["wavelength"] = float(wavelength(ds, t))
            try:
                values["degree"] = float(dominant_degree(ds))
            except ValueError:  # no spherical-harmonic basis: no degree
                values["degree"] = math.nan
            values["sixfold_fraction"] = float(report.six_fold_fraction)
            values["defect_charge"] = float(report.defect_charge)
            for name in ds.data_vars:
                # the classes as text (not their CF flag codes, ``pattern_flag``)
                if str(name).startswith(REGION_PREFIX) and ds[name].dtype.kind in "OSU":
                    values[str(name)] = str(ds[name].values[-1])
    # JSON has no NaN: an undefined measure (no dimples, a flat field) is None
    return {
        k: None if isinstance(v, float) and not math.isfinite(v) else v for k, v in values.items()
    }
