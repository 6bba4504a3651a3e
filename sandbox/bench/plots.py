"""The bench's pictures: ``bench_<scene>.png``, error against wall time, log–log.

One marker series per solver (and grid method): left the error against the same-grid
reference (dt study), right, where the scene has a fine reference, the total error
against it, the resolution study dotted with open markers. The dashed line is the target
error of the speed ratios.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

from .study import Row, label

MARKERS = "os^vD<>pPX*h"


def plot_scene(rows: Sequence[Row], scene: str, path: Path, target: float) -> None:
    """Write the error-against-wall-time figure of ``scene`` to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene_rows = [r for r in rows if r["scene"] == scene and math.isfinite(r["wall_time"])]
    panels = [("dt", "error", "error vs. same-grid reference")]
    if any(math.isfinite(r["error_total"]) for r in scene_rows):
        panels.append(("all", "error_total", "total error vs. fine spectral reference"))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 4.8), squeeze=False)

    def series_label(row: Row) -> str:  # the resolution study joins its solver's series
        return label({**row, "study": "dt"})

    labels = list(dict.fromkeys(series_label(r) for r in scene_rows))
    for ax, (study, column, title) in zip(axes[0], panels, strict=True):
        for index, name in enumerate(labels):
            for kind in ("dt", "resolution") if study == "all" else ("dt",):
                points = [
                    (r["wall_time"], r[column])
                    for r in scene_rows
                    if series_label(r) == name
                    and r["study"] == kind
                    and math.isfinite(r[column])
                    and r[column] > 0
                ]
                if not points:
                    continue
                x, y = zip(*points, strict=True)  # in series order (dt or tolerance)
                color = f"C{index % 10}"
                ax.loglog(
                    x,
                    y,
                    marker=MARKERS[index % len(MARKERS)],
                    linestyle="-" if kind == "dt" else ":",
                    color=color,
                    markerfacecolor="none" if kind == "resolution" else color,
                    label=name + (" [resolution]" if kind == "resolution" else ""),
                )
        ax.axhline(target, color="grey", linewidth=0.8, linestyle="--")
        ax.set_xlabel("wall time incl. setup [s]")
        ax.set_ylabel("relative L2 error at t_end")
        ax.set_title(f"{scene}: {title}", fontsize=10)
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
