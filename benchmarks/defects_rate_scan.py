"""The compression study's rate check over a ladder of ramp rates (issue 22 item 3).

Each argument is ``F=file.nc[,file.nc...]``: the combined files of the sweeps that ramp
over F e-folds of σ(k_c) (the same surfaces, seeds and hold after the ramp). For every pair
of neighbouring F it prints the check of :func:`sandbox.studies.defects_compression.check`
(the final count, and the slower rerun's count at the faster one's lattice age, each
against the faster one's spread), and per surface the trend N ∝ F^β over all F
(:func:`~sandbox.studies.defects_compression.rate_trend`), as Markdown::

    python benchmarks/defects_rate_scan.py 24=a.nc 48=b.nc 96=c.nc > scan.md
"""

from __future__ import annotations

import itertools
import sys

import pandas as pd
import xarray as xr

from sandbox.studies import defects_compression as compression


def ladder(arguments: list[str]) -> dict[float, tuple[list, pd.DataFrame]]:
    """F → (run records, their table) of every file named for F."""
    rungs = {}
    for argument in arguments:
        efolds, _, files = argument.partition("=")
        runs, tables = [], []
        for path in files.split(","):
            with xr.open_dataset(path) as ds:
                r, t = compression.run_table(ds)
            runs += r
            tables.append(t)
        rungs[float(efolds)] = (runs, pd.concat(tables, ignore_index=True))
    return dict(sorted(rungs.items()))


def pairs(rungs) -> pd.DataFrame:
    """The check of each F against the next slower one."""
    rows = []
    for fast, slow in itertools.pairwise(rungs):
        runs, table = rungs[slow]
        table = table.copy()
        reference = rungs[fast][1]
        table["n_disclinations_same_age"] = compression.same_age_counts(runs, table, reference)
        check = compression.compare_rates(reference, table)
        check.insert(0, "ramps", f"{fast:g} → {slow:g}")
        rows.append(check)
    return pd.concat(rows, ignore_index=True)


def markdown(rungs) -> str:
    check = pairs(rungs)
    lines = [
        "| ramps (e-folds) | surface | final count: faster → slower (change) | within "
        "spread | lattice ages (e-folds) | slower at the faster's age (change) | within "
        "spread |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in check.to_dict("records"):
        lines.append(
            f"| {row['ramps']} | {row['surface']} | {row['n_disclinations_mean']:.1f} ± "
            f"{row['n_disclinations_spread']:.1f} → {row['n_disclinations_mean_rerun']:.1f} "
            f"({row['n_disclinations_change']:+.1f}) | {row[compression.CHECK_VERDICT]} | "
            f"{row['lattice_age_efolds']:.0f} / {row['lattice_age_efolds_rerun']:.0f} | "
            f"{row['n_disclinations_same_age_rerun']:.1f} "
            f"({row['n_disclinations_same_age_change']:+.1f}) | {row[compression.AGE_VERDICT]} |"
        )
    kept = check.groupby("ramps", sort=False)[[compression.CHECK_VERDICT, compression.AGE_VERDICT]]
    lines += ["", "| ramps | surfaces | within spread (final) | within spread (same age) |"]
    lines.append("| --- | --- | --- | --- |")
    for ramps, group in kept:
        lines.append(
            f"| {ramps} | {len(group)} | {int(group[compression.CHECK_VERDICT].sum())} | "
            f"{int(group[compression.AGE_VERDICT].sum())} |"
        )
    trend = pd.DataFrame(
        compression.rate_trend(pd.concat([t for _, t in rungs.values()], ignore_index=True))
    )
    lines += ["", "| surface | F (e-folds) | runs | β of N ∝ F^β (95 %) | 0 inside |"]
    lines.append("| --- | --- | --- | --- | --- |")
    for row in trend.to_dict("records"):
        lines.append(
            f"| {row['surface']} | {row['efolds_low']:.0f} … {row['efolds_high']:.0f} | "
            f"{row['points']} | {row['exponent']:.2f} [{row['low']:.2f}, {row['high']:.2f}] | "
            f"{row['law_inside']} |"
        )
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write(markdown(ladder(sys.argv[1:])))
