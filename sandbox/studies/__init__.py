"""The seed's studies: each a sweep (or protocol) file under experiments/ and a report that
draws its figure and table, against the theory, from the result file alone.

``sandbox report RESULT`` reads the study a result belongs to from the file (a sweep's
combined file carries its sweep file's ``study`` key in the ``study`` attribute), builds
the study's table and figure with the reporter of :data:`STUDIES`, and writes them beside
the result (or to ``--out-dir``) as ``<stem>.<study>.md`` (the table and what it says,
Markdown), ``<stem>.<study>.csv`` and ``<stem>.<study>.png``. Nothing in a report is typed
by hand: every number comes from the result file and :mod:`sandbox.theory`.

A study is two modules. Its numerical module here defines ``compute(ds: xarray.Dataset)
-> Result`` (its tables and the data of its figure, no words), and may define ``check(ds,
reference) -> table``: ``sandbox report RERUN --reference RESULT`` then sets a rerun of
some of RESULT's points (finer grids, longer times) against it and writes a
``<stem>.<study>.check.csv`` (every study here has one). Its page module,
``sandbox.studies.pages.<study>``, writes the findings and draws the figure from that
(:mod:`sandbox.studies.pages`, which also holds :func:`~sandbox.studies.pages.report`
and :func:`~sandbox.studies.pages.write_report`); a numerical module never imports a page
module, nor does this package. Modules are imported when a report is asked for, so
naming a study in a sweep file costs nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd
    import xarray as xr

__all__ = [
    "STUDIES",
    "ReportError",
    "Result",
    "paired",
    "run_files",
    "run_shape",
    "transition",
]

STUDIES: dict[str, str] = {
    "wavelength": "Wavelength against curvature on spheres: Eqs. (47b), (57)",
    "torus": "Torus (Fig. S2): the pattern of each curvature region against a",
    "hysteresis": "Hysteresis on spheres (Fig. 4): U(Σe) up and down against Eqs. (78)-(82)",
    "hexagons": "Hexagons on spheres against the planar solution over R/h (Fig. S1)",
    "phase": "Phase diagram on spheres (Fig. 3): Σe against κ from three starts, Eqs. (75), (76)",
}
"""Study name (a sweep file's ``study`` key) -> what it measures; each has a module here."""


class ReportError(ValueError):
    """A result file that carries no study, or one whose data the study cannot use."""


@dataclass
class Result:
    """What a study's numerical module computes from a result file: its tables and the
    data of its figure, no words (the page module writes those: :mod:`.pages`)."""

    study: str
    table: pd.DataFrame
    """One row per measured point, the theory's numbers beside the simulation's."""
    notes: dict[str, Any] = field(default_factory=dict)
    """Settings and provenance (resolution, runs, wall time, seeds)."""
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    """Further tables by name, written as ``<stem>.<study>.<name>.csv``."""
    data: dict[str, Any] = field(default_factory=dict)
    """What the page needs beyond the tables (e.g. the theory's curves of the figure)."""


def run_files(ds: xr.Dataset) -> dict[tuple[int, ...], Path]:
    """The run files of a combined dataset that exist, by index into its ``path``: as
    recorded (relative to where the sweep ran), or else in the run folder beside the
    combined file (the sweep moved as a whole)."""
    import numpy as np

    source = Path(str(ds.encoding.get("source", ".")))
    folder = source.with_suffix("")
    files: dict[tuple[int, ...], Path] = {}
    recorded = np.asarray(ds["path"].values)
    for index in np.ndindex(recorded.shape):
        name = str(recorded[index])
        if not name:
            continue
        for candidate in (Path(name), folder / Path(name).name):
            if candidate.exists():
                files[index] = candidate
                break
    return files


def run_shape(path: str | Path) -> str:
    """The grid shape of a run file, e.g. ``"384x192"`` ("" for no file)."""
    from ..analysis import open_result, scene_of

    if not str(path):
        return ""
    with open_result(path, frames="last") as run:
        return "x".join(str(n) for n in scene_of(run)["grid"]["shape"])


def provenance(ds: xr.Dataset, runs: int) -> dict[str, Any]:
    """What every report states of its runs: how many, their grids and seeds (read off the
    run files) and the wall time they took."""
    import numpy as np

    from ..analysis import open_result, scene_of

    grids, seeds = [], []
    for path in run_files(ds).values():
        with open_result(path, frames="last") as run:
            scene = scene_of(run)
        geometry = ", ".join(f"{k} = {v:g}" for k, v in scene["geometry"].items() if k != "kind")
        shape = "x".join(str(n) for n in scene["grid"]["shape"])
        grid = f"{scene['geometry']['kind']} {geometry}: {shape} {scene['grid']['method']}"
        grids += [grid] if grid not in grids else []
        seed = scene["initial"].get("seed")
        seeds += [seed] if seed not in seeds else []
    return {
        "runs": runs,
        "grids": "; ".join(grids),
        "seeds": ", ".join(str(seed) for seed in seeds),
        "wall time of the runs (s)": f"{float(np.nansum(ds['wall_time'].values)):.0f}",
    }


def transition(values, classes: list[str], keep: str, ascending: bool = True):
    """Where a scan leaves a class: (last value of ``keep``, first value after it that is
    not), scanning ``values`` up (or down); None where the scan does not start in
    ``keep`` or never leaves it. The torus scans a down, the phase diagram Σe up and down."""
    import itertools

    import numpy as np

    order = np.argsort(np.asarray(values))
    order = order if ascending else order[::-1]
    if not len(order) or classes[order[0]] != keep:
        return None
    for previous, current in itertools.pairwise(order):
        if classes[current] != keep:
            return float(values[previous]), float(values[current])
    return None


def paired(rerun: pd.DataFrame, reference: pd.DataFrame, keys: list[str], what: str):
    """The rows of a ``rerun`` table (as dicts), each with the ``reference`` table's row
    at the same ``keys`` (a Series): what a study's ``check`` compares. Rows the reference
    lacks are left out; ReportError where none is left (``what``: the keys in words)."""
    before = reference.set_index(keys)
    pairs = []
    for row in rerun.to_dict("records"):
        key = tuple(row[k] for k in keys) if len(keys) > 1 else row[keys[0]]
        if key in before.index:
            pairs.append((row, before.loc[key]))
    if not pairs:
        raise ReportError(f"no {what} of the result is in the reference: nothing to check")
    return pairs


def study_of(ds: xr.Dataset) -> str:
    """The study a result file belongs to (its ``study`` attribute)."""
    source = ds.encoding.get("source", "<dataset>")
    name = ds.attrs.get("study")
    if not name:
        msg = (
            f"{source}: the file names no study (a sweep file's `study` key: one of "
            f"{sorted(STUDIES)})"
        )
        raise ReportError(msg)
    if name not in STUDIES:
        raise ReportError(f"{source}: study {name!r} is not one of {sorted(STUDIES)}")
    return str(name)
