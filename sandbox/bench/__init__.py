"""Error against cost of the sandbox's solvers and of py-pde's built-in ones (``sandbox bench``).

:func:`run_bench` runs, for each scene, each solver over a range of dt (adaptive solvers
over a range of tolerances), measures the error of the final state against a converged
reference and the wall time of the whole run, and writes to its output folder

- ``bench.csv`` and ``bench.nc`` (xarray Dataset with dimension ``run``): one row per run,
- ``bench_<scene>.png``: log–log error against wall time, one marker series per solver,
- ``summary.txt``: the references and, per scene, the speed ratio of the fastest of our
  solvers against the fastest py-pde solver that reach ``target_error``.

Modules, one concept each:

- :mod:`.scenes`: the scenes (files of ``experiments/``) and the bench's settings for them,
- :mod:`.solvers`: which solvers are compared (ours from py-pde's registry) and how each is
  called,
- :mod:`.plan`: which runs a scene gets (dt ladders, tolerances, resolution study),
- :mod:`.harness`: one timed run, its budget, its error against a reference; BLAS threads,
- :mod:`.study`: one scene: references, the series of runs under the budget, the rows,
- :mod:`.report`: CSV, netCDF and the summary with the speed ratios,
- :mod:`.plots`: the figures.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..outputs import folder_problem, shown
from .harness import blas_threads, fourier_resample, relative_error
from .plots import plot_scene
from .report import TARGET_ERROR, attributes, speed_ratios, summary, write_csv, write_netcdf
from .scenes import (
    ALL_SCENES,
    SCENES,
    BenchInputError,
    BenchScene,
    band_limited_random,
    fig_s1_coefficients,
    load,
    parse_names,
    scene_coefficients,
)
from .solvers import BASELINES, solver_names
from .study import run_scene

__all__ = [
    "ALL_SCENES",
    "BASELINES",
    "SCENES",
    "TARGET_ERROR",
    "BenchInputError",
    "BenchResult",
    "band_limited_random",
    "fig_s1_coefficients",
    "fourier_resample",
    "main",
    "relative_error",
    "run_bench",
    "solver_names",
    "speed_ratios",
]


def __getattr__(name: str) -> Any:
    if name == "TORUS_S2":  # Eq. (34) coefficients of Fig. S2(b), read when asked for
        return scene_coefficients("torus_s2")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclasses.dataclass
class BenchResult:
    """What :func:`run_bench` wrote."""

    rows: list[dict[str, Any]]
    csv: Path
    netcdf: Path
    plots: list[Path]
    summary: Path
    ratios: dict[str, Any]


def _with_dts(scene: BenchScene, dts: tuple[float, ...]) -> BenchScene:
    """The scene with another dt ladder (and a reference step at most a quarter of it)."""
    settings = dataclasses.replace(
        scene.settings,
        dts=tuple(sorted(dts, reverse=True)),
        ref_dt=min(scene.settings.ref_dt, min(dts) / 4),
    )
    return dataclasses.replace(scene, settings=settings)


def run_bench(
    scenes: Sequence[str] | str | None = None,
    solvers: Sequence[str] | str | None = None,
    dts: Sequence[float] | None = None,
    out_dir: str | os.PathLike = "bench_out",
    quick: bool = False,
    *,
    budget_s: float | None = None,
    target_error: float = TARGET_ERROR,
    blas: int | None = 1,
    verbose: bool = True,
    overwrite: bool = False,
) -> BenchResult:
    """Benchmark solvers on scenes; write CSV, netCDF, plots and a summary to ``out_dir``.

    Args:
        scenes: names from :data:`ALL_SCENES` (list or comma-separated; None: the default
            set :data:`SCENES`, without the large scenes).
        solvers: names from :func:`solver_names` (None: all).
        dts: step sizes of the fixed-step solvers (None: each scene's own range).
        out_dir: output folder (created).
        quick: small grids, few dt, short horizons, best of two timings.
        budget_s: per-run time budget (default 5 s quick, 180 s full); runs predicted to
            exceed it are recorded as skipped.
        target_error: error threshold of the speed-ratio summary.
        blas: BLAS threads during the runs (1: reproducible timings on a shared machine;
            None: leave as is), restored afterwards; needs threadpoolctl (without it the
            summary says so and the threads stay as they are).
        verbose: print each run as it completes.
        overwrite: replace the files of an earlier bench in ``out_dir`` (else refused).

    Raises:
        BenchInputError: an unknown scene or solver, bad ``dts``, or an ``out_dir`` that
            cannot be written (the cause: :func:`sandbox.outputs.folder_problem`).
        sandbox.config.SceneError: a scene file that does not validate.
    """
    scene_names = parse_names(scenes, ALL_SCENES, "scene") if scenes is not None else list(SCENES)
    names = parse_names(solvers, solver_names(), "solver")
    if dts is not None:
        dts = tuple(float(dt) for dt in dts)
        if not dts or any(not (math.isfinite(dt) and dt > 0) for dt in dts):
            raise BenchInputError(f"dts must be positive numbers, not {list(dts)}")
    if budget_s is not None and (
        isinstance(budget_s, bool) or not math.isfinite(float(budget_s)) or float(budget_s) <= 0
    ):
        raise BenchInputError(
            f"--budget: {budget_s!r} must be a finite number of seconds > 0 (default 5 "
            "with --quick, else 180)"
        )
    if problem := folder_problem(out_dir, creates_folders=True):  # before any run
        raise BenchInputError(f"--out-dir {shown(out_dir)}: {problem}")
    _check_outputs(Path(out_dir), scene_names, overwrite)
    loaded = [load(name, quick) for name in scene_names]
    if dts is not None:
        loaded = [_with_dts(scene, dts) for scene in loaded]
    budget = float(budget_s) if budget_s is not None else (5.0 if quick else 180.0)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    def log(text: str) -> None:
        if verbose:
            print(text, flush=True)

    rows: list[dict[str, Any]] = []
    metadata: dict[str, Any] = {}
    with blas_threads(blas) as (threads, blas_note):
        if blas_note:
            log(f"BLAS threads {blas_note}")
        load_before = os.getloadavg()
        started = time.perf_counter()
        for scene in loaded:
            scene_rows, meta = run_scene(scene, names, quick, budget, log)
            rows.extend(scene_rows)
            metadata[scene.name] = meta
        elapsed = time.perf_counter() - started
    ratios = speed_ratios(rows, target_error)

    csv_path, nc_path, summary_path = out / "bench.csv", out / "bench.nc", out / "summary.txt"
    write_csv(rows, csv_path)
    attrs = attributes(
        quick=quick,
        target=target_error,
        budget_s=budget,
        elapsed_s=elapsed,
        threads=threads,
        load_before=load_before,
        metadata=metadata,
    )
    write_netcdf(rows, nc_path, attrs)
    plots = []
    for name in scene_names:
        path = out / f"bench_{name}.png"
        plot_scene(rows, name, path, target_error)
        plots.append(path)
    text = summary(
        metadata,
        ratios,
        target=target_error,
        quick=quick,
        elapsed_s=elapsed,
        threads=blas_note or str(threads),
        load_before=load_before,
    )
    summary_path.write_text(text)
    log(text.rstrip("\n"))
    log(f"wrote {csv_path}, {nc_path}, {', '.join(map(str, plots))}, {summary_path}")
    return BenchResult(rows, csv_path, nc_path, plots, summary_path, ratios)


def _check_outputs(out: Path, scene_names: Sequence[str], overwrite: bool) -> None:
    """Refuse (BenchInputError) before any run an output that exists: one that is not a
    regular file (a folder named bench.csv) always, since writing it would fail after the
    runs; an earlier bench's files unless ``overwrite``."""
    names = ["bench.csv", "bench.nc", "summary.txt", *(f"bench_{n}.png" for n in scene_names)]
    for name in names:
        path = out / name
        if os.path.lexists(path) and not path.is_file():
            raise BenchInputError(
                f"--out-dir {shown(out)}: {shown(path)} exists and is not a regular file, so "
                "the bench cannot write it; remove it, or choose another --out-dir"
            )
    existing = [shown(out / name) for name in names if os.path.lexists(out / name)]
    if existing and not overwrite:
        raise BenchInputError(
            f"--out-dir {shown(out)}: {', '.join(existing)} exist(s) (an earlier bench); pass "
            "--overwrite to replace them, or choose another --out-dir"
        )


def main(args: Any) -> int:
    """The ``sandbox bench`` command (argparse namespace with ``quick``, ``scenes``,
    ``solvers``, ``out_dir``, ``budget``): exit status 0, or 2 for bad names."""
    try:
        run_bench(
            scenes=args.scenes,
            solvers=args.solvers,
            out_dir=args.out_dir,
            quick=args.quick,
            budget_s=getattr(args, "budget", None),
            overwrite=getattr(args, "overwrite", False),
        )
    except BenchInputError as error:
        print(f"sandbox bench: {error}", file=sys.stderr)
        return 2
    return 0
