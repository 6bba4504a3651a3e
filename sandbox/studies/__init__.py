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
``<stem>.<study>.check.csv`` (every study here has one). A check is made of three
reruns of the same points: on a finer grid, for longer, and at a tighter time step
(rtol/10 of an adaptive step, or a smaller fixed dt; ``--also RERUN`` gives the further
reruns); each row of a check says which of the three its rerun changed
(:func:`rerun_changes`), and :func:`confirm` puts the reruns together: a class (an edge,
a degree) counts as confirmed only where it survives all three
(``<stem>.<study>.confirmed.csv``). Its page module,
``sandbox.studies.pages.<study>``, writes the findings and draws the figure from that
(:mod:`sandbox.studies.pages`, which also holds :func:`~sandbox.studies.pages.report`
and :func:`~sandbox.studies.pages.write_report`); a numerical module never imports a page
module, nor does this package. Modules are imported when a report is asked for, so
naming a study in a sweep file costs nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

    import pandas as pd
    import xarray as xr

__all__ = [
    "ASPECTS",
    "STUDIES",
    "ReportError",
    "Result",
    "confirm",
    "paired",
    "rerun_changes",
    "run_files",
    "run_settings",
    "run_shape",
    "transition",
]

STUDIES: dict[str, str] = {
    "wavelength": "Wavelength against curvature on spheres: Eqs. (47b), (57)",
    "torus": "Torus (Fig. S2): the pattern of each curvature region against a",
    "hysteresis": "Hysteresis on spheres (Fig. 4): U(Σe) up and down against Eqs. (78)-(82)",
    "hexagons": "Hexagons on spheres against the planar solution over R/h (Fig. S1)",
    "phase": "Phase diagram on spheres (Fig. 3): Σe against κ from three starts, Eqs. (75), (76)",
    "defects_compression": "Defects after slow compression: count against R/λc (PRL 116, 104301)",
    "defects_quench": "Defects after a quench through onset against τQ (Kibble–Zurek)",
    "ellipsoid": "Hexagons on a triaxial ellipsoid: defects against K, where hexagons give way",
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
        geometry = ", ".join(
            f"{k} = {v:g}" if isinstance(v, int | float) else f"{k} = {v}"
            for k, v in scene["geometry"].items()
            if k != "kind"
        )  # a surface of revolution's profile is text and a mapping of constants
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


ASPECTS = ("finer grid", "longer", "tighter time step")
"""What a rerun of a check changes; a result counts as confirmed only where reruns that
change each of them keep it (:func:`confirm`)."""


def run_settings(path: str | Path) -> dict[str, Any]:
    """What a check compares of a run file's scene: its grid points (``cells``), its
    horizon (a continuation's t_max per stage, else time.t_end) and its time step
    (``adaptive``, ``rtol``, ``dt``, ``dt_max``); empty for no file."""
    import xarray as xr

    from ..yamlio import read_yaml

    if not str(path) or not Path(path).exists():
        return {}
    with xr.open_dataset(path) as run:
        scene = read_yaml(str(run.attrs.get("config", "{}"))) or {}
    shape = scene.get("grid", {}).get("shape") or []
    solver = scene.get("solver", {})
    continuation = (scene.get("protocol") or {}).get("continuation") or {}
    horizon = continuation.get("t_max") or scene.get("time", {}).get("t_end")
    return {
        "cells": int(np.prod(shape)) if shape else 0,
        "horizon": float(horizon) if horizon is not None else float("nan"),
        "adaptive": bool(solver.get("adaptive", False)),
        "rtol": float(solver.get("rtol", float("nan"))),
        "dt": float(solver.get("dt", float("nan"))),
        "dt_max": float(solver.get("dt_max", float("inf"))),
    }


def tighter_time_step(old: dict[str, Any], new: dict[str, Any]) -> bool:
    """Whether ``new`` (:func:`run_settings`) steps in time at least ten times more
    accurately than ``old``: an adaptive step at rtol ≤ rtol/10 (or with a dt cap below
    the old one), or a step (fixed dt, or an adaptive step's cap) at most half the old
    fixed dt. An adaptive run's steps are not known from its scene, so a fixed-step rerun
    of one does not count (its accepted steps are not recorded)."""
    if not old or not new:
        return False
    if old["adaptive"]:
        if not new["adaptive"]:
            return False
        return new["rtol"] <= old["rtol"] / 10 * (1 + 1e-9) or new["dt_max"] < old["dt_max"]
    largest = new["dt_max"] if new["adaptive"] else new["dt"]
    return largest <= old["dt"] / 2


def rerun_changes(old_file: str | Path, new_file: str | Path) -> dict[str, Any]:
    """Which of :data:`ASPECTS` the run ``new_file`` changes against ``old_file`` (a
    finer grid: more grid points; longer: a longer horizon; a tighter time step:
    :func:`tighter_time_step`), and the time step of each in words (``time step``,
    ``time step rerun``)."""
    old, new = run_settings(old_file), run_settings(new_file)
    changes: dict[str, Any] = {
        "finer grid": bool(old and new and new["cells"] > old["cells"]),
        "longer": bool(old and new and new["horizon"] > old["horizon"]),
        "tighter time step": tighter_time_step(old, new),
    }
    changes["time step"], changes["time step rerun"] = _step(old), _step(new)
    return changes


def _step(settings: dict[str, Any]) -> str:
    if not settings:
        return ""
    if settings["adaptive"]:
        cap = f", dt ≤ {settings['dt_max']:g}" if math.isfinite(settings["dt_max"]) else ""
        return f"rtol {settings['rtol']:g}{cap}"
    return f"dt {settings['dt']:g}"


def confirm(
    checks: list[pd.DataFrame], keys: list[str], verdict: str, parts: Sequence[str] = ()
) -> pd.DataFrame:
    """The check tables of several reruns of the same points (each with the columns
    ``keys``, the boolean ``verdict`` — the point kept its class, edges or degrees — and
    :data:`ASPECTS`, which its rerun changed) put together: the first table's rows and
    columns, each further rerun's verdict and time step as ``<verdict> (rerun k)`` and
    ``time step (rerun k)`` (None where it lacks the point), and per aspect
    ``kept: <aspect>``: True where every rerun that changed it kept the point, False where
    one did not, None where no rerun changed it. ``confirmed``: kept on all three aspects
    (a point not rerun at a tighter time step, say, is not confirmed). ``parts``: further
    verdict columns (conclusions checked one by one, None where a rerun does not reach
    one), each confirmed on its own in the same way as ``confirmed: <part>``."""
    if not checks:
        raise ReportError("no check table to confirm")
    table = checks[0].reset_index(drop=True).copy()
    index = table.set_index(keys).index
    reruns: list[tuple[list[bool | None], dict[str, list[bool]]]] = []
    for k, check in enumerate(checks, start=1):
        other = table if k == 1 else check.set_index(keys).reindex(index).reset_index(drop=True)
        present = other[verdict].notna().tolist()
        kept = [bool(v) if p else None for v, p in zip(other[verdict], present, strict=True)]
        changed = {
            aspect: [bool(v) and p for v, p in zip(other[aspect], present, strict=True)]
            for aspect in ASPECTS
        }
        if k > 1:
            table[f"{verdict} (rerun {k})"] = kept
            steps = other["time step rerun"] if "time step rerun" in other else [""] * len(kept)
            steps = [step if p else "" for step, p in zip(steps, present, strict=True)]
            table[f"time step (rerun {k})"] = steps
        reruns.append((kept, changed))
    confirmed = [True] * len(table)
    for aspect in ASPECTS:
        column: list[bool | None] = []
        for row in range(len(table)):
            seen = [bool(kept[row]) for kept, changed in reruns if changed[aspect][row]]
            column.append(all(seen) if seen else None)
        table[f"kept: {aspect}"] = column
        confirmed = [c and value is True for c, value in zip(confirmed, column, strict=True)]
    table["confirmed"] = confirmed
    for part in parts:
        table[f"confirmed: {part}"] = confirm(checks, keys, part)["confirmed"].to_numpy()
    return table
