"""One scene's study: its references, the series of runs under the budget, a row per run.

Column ``error`` is the area-weighted relative L2 error at t_end against the reference of
the same semi-discretisation (column ``reference``): "sandbox" = ETDRK4 at a finer dt in
the coefficients of the grid's basis, what our solvers integrate; "grid" = scipy DOP853 at
rtol 1e-12 on the grid values, what py-pde's solvers integrate (on fd grids also what
sbdf2 integrates). The two can differ on the spectral sphere: its F1 grid has twice as
many values as there are harmonics l ≤ lmax, and N(u) has degrees up to 3 lmax, so a rate
that is not projected on the harmonics moves the grid values out of the discrete space.
Column ``error_total`` is the error against the sandbox reference: on the spectral grid of
twice the resolution where the scene has that (the plane: spatial + temporal error, the
error the targets are stated in), else on the same grid. Every reference is made twice,
the second time with half the effort, and their difference is reported.

Runs that a budget stops or skips keep a row with their reason in ``notes`` and NaN
numbers, as do failed runs (with the error message). No number is estimated: each is
measured once (best of two in quick mode).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from .harness import RunSpec, fourier_resample, measure, predicted, relative_error
from .plan import series
from .scenes import BenchScene, Log
from .solvers import GRID_REFERENCE, counts_steps, family, is_adaptive

Row = dict[str, Any]

COLUMNS: dict[str, type] = {
    "scene": str,
    "solver": str,
    "family": str,
    "grid_method": str,
    "study": str,
    "backend": str,
    "shape": str,
    "n1": int,
    "n2": int,
    "dt": float,
    "tolerance": float,
    "adaptive": bool,
    "t_end": float,
    "reference": str,
    "error": float,
    "error_total": float,
    "wall_time": float,
    "setup_time": float,
    "steps": float,
    "peak_rss_mib": float,
    "notes": str,
}
"""The columns of a row (of ``bench.csv`` and ``bench.nc``) and their types."""
REFERENCE_SOLVER = "etdrk4"
"""The sandbox reference: our highest order scheme at the scene's ``ref_dt``."""
WARM_UP = {"spectral": "etd1", "fd": "sbdf2"}
"""One untimed run per grid method first: one-off costs of a process (imports, numba
kernels from the disk cache, ducc0 plans) should not land on whichever run comes first."""


def label(row: Row) -> str:
    """The solver with what tells its series apart (fd grid, numba, resolution shape)."""
    extra = [row["grid_method"]] if row["grid_method"] == "fd" else []
    if row["backend"] == "numba":
        extra.append("numba")
    if row["study"] == "resolution":
        extra.append(row["shape"])
    return row["solver"] + (f" ({', '.join(extra)})" if extra else "")


def _new_row(scene: BenchScene, spec: RunSpec) -> Row:
    return {
        "scene": scene.name,
        "solver": spec.solver,
        "family": family(spec.solver),
        "grid_method": spec.grid_method,
        "study": spec.study,
        "backend": spec.backend if family(spec.solver) == "py-pde" else "sandbox",
        "shape": f"{spec.shape[0]}x{spec.shape[1]}",
        "n1": int(spec.shape[0]),
        "n2": int(spec.shape[1]),
        "dt": float(spec.dt),
        "tolerance": float(spec.tolerance),
        "adaptive": is_adaptive(spec.solver),
        "t_end": float(scene.t_end),
        "reference": "",
        "error": math.nan,
        "error_total": math.nan,
        "wall_time": math.nan,
        "setup_time": math.nan,
        "steps": math.nan,
        "peak_rss_mib": math.nan,
        "notes": "",
    }


def _join(*notes: str) -> str:
    return "; ".join(note for note in notes if note)


def reference(
    scene: BenchScene, method: str, kind: str, shape: tuple[int, int], initial: np.ndarray, log: Log
) -> tuple[np.ndarray, float, str]:
    """A converged reference, the difference to one made with half the effort, and what
    it is in words. ``kind``: "sandbox" (ETDRK4 at ``ref_dt`` and 2 ``ref_dt``) or "grid"
    (DOP853 at rtol 1e-12 and 1e-10 on the grid values)."""
    ref_dt = scene.settings.ref_dt
    if kind == "sandbox":
        fine = RunSpec(REFERENCE_SOLVER, method, shape, ref_dt)
        coarse = RunSpec(REFERENCE_SOLVER, method, shape, 2 * ref_dt)
        text = f"{REFERENCE_SOLVER} dt={ref_dt:g} on the {method} {shape[0]}x{shape[1]} grid"
    else:
        fine = RunSpec(GRID_REFERENCE, method, shape, ref_dt, tolerance=1e-12)
        coarse = RunSpec(GRID_REFERENCE, method, shape, ref_dt, tolerance=1e-10)
        text = (
            f"scipy DOP853 rtol=1e-12 atol=1e-14 on the grid values of the {method} "
            f"{shape[0]}x{shape[1]} grid"
        )
    results = [measure(scene, spec, initial) for spec in (fine, coarse)]
    for result in results:
        if result.data is None:
            raise RuntimeError(f"{scene.name}: the reference run failed: {result.notes}")
    self_error = relative_error(results[1].data, results[0].data, scene.weights(shape, method))
    log(
        f"  [{scene.name}] reference: {text}, {results[0].wall_time:.1f} s; "
        f"difference to half the effort {self_error:.2e}"
    )
    return results[0].data, self_error, text


def _reference_of(scene: BenchScene, spec: RunSpec) -> tuple[str, str]:
    """(grid method, kind) of the reference of the same semi-discretisation as the run:
    on fd grids every solver integrates the grid values; on spectral grids ours integrate
    the basis coefficients, and py-pde's the grid values (their own reference where the
    scene says these differ)."""
    if spec.grid_method == "fd":
        return "fd", "grid"
    if family(spec.solver) == "py-pde" and scene.entry.grid_reference:
        return spec.grid_method, "grid"
    return spec.grid_method, "sandbox"


@dataclasses.dataclass
class References:
    """The references of a scene and the errors of a run's final state against them."""

    scene: BenchScene
    data: dict[tuple[str, str], np.ndarray]
    """By (grid method, kind), on the scene's grid."""
    weights: dict[str, np.ndarray]
    fine: np.ndarray | None = None
    """On the spectral grid of twice the resolution (the scene's ``fine_shape``)."""
    fine_weights: np.ndarray | None = None

    def error(self, spec: RunSpec, data: np.ndarray) -> tuple[str, float]:
        """Kind of the run's reference and the error against it (column ``error``)."""
        key = _reference_of(self.scene, spec)
        return key[1], relative_error(data, self.data[key], self.weights[spec.grid_method])

    def error_total(self, data: np.ndarray) -> float:
        """Error against the fine reference, else the sandbox one (column ``error_total``)."""
        if self.fine is not None:
            fine = fourier_resample(data, self.fine.shape)
            return relative_error(fine, self.fine, self.fine_weights)
        return relative_error(data, self.data["spectral", "sandbox"], self.weights["spectral"])


def make_references(
    scene: BenchScene,
    plan: Sequence[Sequence[RunSpec]],
    initial: dict[str, np.ndarray],
    meta: dict[str, Any],
    log: Log,
) -> References:
    """The references the runs of ``plan`` are compared with; what each is, and its
    difference to half the effort, go into ``meta``."""
    needed = {("spectral", "sandbox")}  # error_total where the scene has no fine reference
    needed.update(
        _reference_of(scene, spec)
        for runs in plan
        for spec in runs
        if not spec.not_run and spec.shape == scene.shape
    )
    weights = {m: scene.weights(scene.shape, m) for m in initial}
    references = References(scene, {}, weights)
    for method, kind in sorted(needed):
        data, self_error, text = reference(scene, method, kind, scene.shape, initial[method], log)
        references.data[method, kind] = data
        meta[f"reference_{method}_{kind}"] = text
        meta[f"reference_{method}_{kind}_self_difference"] = self_error
    if scene.fine_shape is not None:
        shape = scene.fine_shape
        fine_initial = scene.initial(shape, "spectral", log)
        references.fine, self_error, text = reference(
            scene, "spectral", "sandbox", shape, fine_initial, log
        )
        references.fine_weights = scene.weights(shape, "spectral")
        meta["reference_fine"] = text
        meta["reference_fine_self_difference"] = self_error
    return references


def run_scene(
    scene: BenchScene, solvers: Sequence[str], quick: bool, budget_s: float, log: Log
) -> tuple[list[Row], dict[str, Any]]:
    """Every run of a scene: the rows and the scene's metadata (description, references)."""
    repeats = 2 if quick else 1
    methods = ["fd", "spectral"] if scene.entry.fd_baselines else ["spectral"]
    log(f"[{scene.name}] {scene.description}")
    initial = {m: scene.initial(scene.shape, m, log) for m in methods}
    meta: dict[str, Any] = {"description": scene.description}
    plan = series(scene, solvers, quick)
    references = make_references(scene, plan, initial, meta, log)
    for method in methods:
        measure(scene, RunSpec(WARM_UP[method], method, scene.shape, scene.t_end), initial[method])

    rows: list[Row] = []
    for runs in plan:
        done: list[tuple[RunSpec, float]] = []
        over_budget = False
        for spec in runs:
            row = _new_row(scene, spec)
            rows.append(row)
            if spec.not_run:
                row["notes"] = spec.not_run
                continue
            expected = predicted(done, spec)
            if over_budget or expected > budget_s:
                why = (
                    "an easier run of this series was"
                    if over_budget
                    else f"predicted {expected:.0f} s > {budget_s:g} s per run"
                )
                row["notes"] = f"skipped: over budget ({why})"
                over_budget = True
                log(f"  {label(row):34s} {row['notes']}")
                continue
            if spec.shape == scene.shape:
                init = initial[spec.grid_method]
            else:  # resolution study (the plane: the same band-limited function)
                init = scene.initial(spec.shape, spec.grid_method, log)
            outcome = measure(scene, spec, init, repeats, budget_s)
            over_budget = outcome.notes.startswith("aborted")
            done.append((spec, outcome.wall_time))
            row.update(
                wall_time=outcome.wall_time,
                setup_time=outcome.setup_time,
                steps=outcome.steps,
                peak_rss_mib=outcome.peak_rss / 2**20,
                notes=_join(spec.note, outcome.notes),
            )
            if outcome.data is not None:
                if spec.shape == scene.shape:
                    row["reference"], row["error"] = references.error(spec, outcome.data)
                row["error_total"] = references.error_total(outcome.data)
                if is_adaptive(spec.solver) and counts_steps(spec.solver) and outcome.steps > 0:
                    row["dt"] = scene.t_end / outcome.steps  # the mean accepted step
                if not math.isfinite(row["error"]) and spec.study == "dt":
                    row["notes"] = _join(row["notes"], "not finite")
            memory = f" rss={row['peak_rss_mib']:.0f} MiB" if scene.entry.isolated else ""
            log(
                f"  {label(row):34s} dt={row['dt']:<9.4g} tol={row['tolerance']:<8.2g} "
                f"err={row['error']:<10.3e} total={row['error_total']:<10.3e} "
                f"wall={row['wall_time']:8.3f} s steps={row['steps']:<7.0f}{memory} {row['notes']}"
            )
    return rows, meta
