"""The bench's tables and summary: ``bench.csv``, ``bench.nc`` and ``summary.txt``.

One row per run (columns :data:`~sandbox.bench.study.COLUMNS`), the same in the CSV file
and in the netCDF file (an xarray Dataset with dimension ``run``, whose attributes say what
the columns mean and under which conditions they were measured). :func:`speed_ratios`
gives, per scene and error column, the fastest of our solvers and of py-pde's that reach
the target error, and their ratio; :func:`summary` puts them in words.
"""

from __future__ import annotations

import csv
import json
import math
import os
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .study import COLUMNS, Row, label

TARGET_ERROR = 1e-4
"""The error the speed ratios are stated at."""
COLUMN_NOTES = {
    "error": (
        "area-weighted relative L2 error at t_end against the reference of the same "
        "semi-discretisation (column reference: 'sandbox' = etdrk4 in the grid's basis, "
        "'grid' = scipy DOP853 rtol 1e-12 on the grid values)"
    ),
    "error_total": (
        "plane: against etdrk4 on the spectral grid of twice the resolution (Fourier "
        "interpolation); sphere, torus: against the etdrk4 reference on the same grid"
    ),
    "wall_time": "time.perf_counter around the whole run including its own setup",
    "peak_rss_mib": (
        "peak resident set size of the run's own fresh process (getrusage maxrss; isolated "
        "scenes only, NaN where runs share the bench's process)"
    ),
    "dt": "fixed step; adaptive rows: t_end / accepted steps (scipy-bdf: initial step)",
}
"""What the columns mean (netCDF attributes)."""


def _csv_value(value: Any) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def write_csv(rows: Sequence[Row], path: Path) -> None:
    """The rows as CSV: a header, empty cells for NaN, floats as ``repr``."""
    with open(path, "w", newline="") as file:
        writer = csv.writer(file, lineterminator="\n")
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow([_csv_value(row[column]) for column in COLUMNS])


def attributes(
    *,
    quick: bool,
    target: float,
    budget_s: float,
    elapsed_s: float,
    threads: list[int],
    load_before: tuple[float, ...],
    metadata: dict[str, Any],
) -> dict[str, Any]:
    """The netCDF attributes: the conditions of the measurement and what the columns mean."""
    return {
        "title": "sandbox bench: error against wall time",
        "quick": int(quick),
        "target_error": target,
        "per_run_budget_s": budget_s,
        "total_time_s": elapsed_s,
        "openblas_threads": json.dumps(threads),
        "load_average_before": json.dumps(load_before),
        "load_average_after": json.dumps(os.getloadavg()),
        "machine": f"{platform.machine()} {platform.processor()} {os.cpu_count()} cpus",
        **COLUMN_NOTES,
        "references": json.dumps(metadata),
    }


def write_netcdf(rows: Sequence[Row], path: Path, attrs: dict[str, Any]) -> None:
    """The rows as netCDF: one variable per column along dimension ``run``."""
    import xarray as xr

    dataset = xr.Dataset(
        {
            column: ("run", np.array([row[column] for row in rows], dtype=kind))
            for column, kind in COLUMNS.items()
        },
        coords={"run": np.arange(len(rows))},
        attrs=attrs,
    )
    dataset.to_netcdf(path)


def _fastest(
    rows: Sequence[Row], scene: str, family: str, column: str, target: float, method: str | None
) -> Row | None:
    hits = [
        row
        for row in rows
        if row["scene"] == scene
        and row["family"] == family
        and row["study"] == "dt"
        and (method is None or row["grid_method"] == method)
        and row[column] <= target
        and math.isfinite(row["wall_time"])
    ]
    return min(hits, key=lambda row: row["wall_time"], default=None)


def _ratio(ours: Row | None, theirs: Row | None) -> float:
    return theirs["wall_time"] / ours["wall_time"] if ours and theirs else math.nan


def speed_ratios(rows: Sequence[Row], target: float = TARGET_ERROR) -> dict[str, Any]:
    """Per scene and error column: the fastest run of ours and of py-pde with error ≤ target
    (rows of the dt study), their ratio py-pde / sandbox, and, where the scene has fd runs,
    our fastest on the fd grid (where the plane's py-pde solvers run) and its ratio."""
    summary: dict[str, Any] = {}
    for scene in dict.fromkeys(row["scene"] for row in rows):
        has_fd = any(r["scene"] == scene and r["grid_method"] == "fd" for r in rows)
        entry: dict[str, Any] = {}
        for column in ("error", "error_total"):
            ours = _fastest(rows, scene, "sandbox", column, target, None)
            theirs = _fastest(rows, scene, "py-pde", column, target, None)
            part = {"sandbox": ours, "py-pde": theirs, "ratio": _ratio(ours, theirs)}
            if has_fd:
                ours_fd = _fastest(rows, scene, "sandbox", column, target, "fd")
                part["sandbox_fd"] = ours_fd
                part["ratio_same_grid"] = _ratio(ours_fd, theirs)
            entry[column] = part
        summary[scene] = entry
    return summary


def _describe(row: Row | None, column: str) -> str:
    if row is None:
        return "none reached the target"
    setting = f"tol={row['tolerance']:g}" if row["adaptive"] else f"dt={row['dt']:.4g}"
    return (
        f"{label(row)} {setting}: {column} {row[column]:.2e}, {row['wall_time']:.3f} s, "
        f"{row['grid_method']} grid"
    )


def summary(
    metadata: dict[str, dict[str, Any]],
    ratios: dict[str, Any],
    *,
    target: float,
    quick: bool,
    elapsed_s: float,
    threads: str,
    load_before: tuple[float, ...],
) -> str:
    """The summary text: the conditions, then per scene its description, its references
    (and their differences to half the effort) and the speed ratios at ``target``."""
    lines = [f"sandbox bench ({'quick' if quick else 'full'}), {elapsed_s:.1f} s in all"]
    lines.append(f"OpenBLAS threads {threads}; load average before {load_before}")
    for name, meta in metadata.items():
        lines.append(f"\n[{name}] {meta['description']}")
        for key, value in meta.items():
            if key.startswith("reference"):
                lines.append(f"  {key}: {value if isinstance(value, str) else f'{value:.2e}'}")
        for column in ("error", "error_total"):
            entry = ratios.get(name, {}).get(column, {})
            lines.append(f"  by {column} <= {target:g}:")
            lines.append(f"    fastest sandbox: {_describe(entry.get('sandbox'), column)}")
            lines.append(f"    fastest py-pde:  {_describe(entry.get('py-pde'), column)}")
            lines.append(f"    speed ratio py-pde / sandbox: {entry.get('ratio', math.nan):.3g}")
            if "ratio_same_grid" in entry:
                lines.append(
                    f"    same (fd) grid: sandbox {_describe(entry.get('sandbox_fd'), column)}; "
                    f"ratio {entry['ratio_same_grid']:.3g}"
                )
    return "\n".join(lines) + "\n"
