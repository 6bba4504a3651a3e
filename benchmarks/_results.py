"""Where the benchmark scripts put their tables: benchmarks/results/NAME.csv."""

from __future__ import annotations

import csv
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def write_rows(rows: list[dict], name: str) -> Path:
    """Write ``rows`` (dicts; the union of their keys are the columns) as a CSV file."""
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / name
    fields = list(dict.fromkeys(key for row in rows for key in row))
    with path.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    print(f"wrote {path}")
    return path
