"""The ``sandbox`` command line: run | validate | info | plot | steady | bench.

Exit status: 0 ok, 2 bad input (the message names the key, the value and the file; no
traceback), 3 numerical failure (time, step, dt and a remedy; the result file keeps
every frame saved so far; also a time error above solver.accuracy.tol with action
error, and a ``steady`` whose Newton does not converge: its residual history),
130 / 143 stopped by SIGINT / SIGTERM (the state reached is saved; the message says
how to resume), 1 anything else (a full disk: a message, and
the frames saved before stay resumable).
"""

from __future__ import annotations

import argparse
import math
import os
import shlex
import sys

from . import __version__

EXIT_OK, EXIT_ERROR, EXIT_INPUT, EXIT_NUMERICAL, EXIT_SIGINT = 0, 1, 2, 3, 130
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a tool cut off by a pipe


def _fail(message: str, status: int) -> int:
    print(f"sandbox: {message}", file=sys.stderr)
    return status


def _run(args: argparse.Namespace) -> int:
    from .config import load_scene

    overrides = list(args.set or [])
    if args.threads is not None:
        overrides.append(f"solver.threads={args.threads}")
    scene = load_scene(args.scene, overrides)  # read and check
    from .experiment import run_scene  # after the check: a refused scene waits for no py-pde

    summary = run_scene(scene, args.output, resume=args.resume, overwrite=args.overwrite)
    stopped = f" ({summary['stopped']})" if "stopped" in summary else ""
    krylov = summary.get("krylov_iterations_per_step")
    cg = "" if krylov is None else f", {krylov:.1f} CG iterations per step"
    print(f"wrote {summary['path']}: t = {summary['t']:g}{stopped}{_time_error(summary)}{cg}")
    return EXIT_OK


def _time_error(summary: dict) -> str:
    """The run's estimated time error for its closing line ("" where not estimated)."""
    if "time_error" not in summary:
        return ""
    error = summary["time_error"]
    if error != error:  # NaN
        return ", time error not measured (fewer than 8 steps)"
    return f", time error ≈ {error:.2g} (relative RMS)"


def _validate(args: argparse.Namespace) -> int:
    from .config import SceneError, load_scene, read_scene_file
    from .protocol import describe_protocol
    from .sweep.spec import is_sweep

    try:
        raw = read_scene_file(args.scene)
    except SceneError:
        raw = None  # load_scene says why
    if is_sweep(raw):
        return _validate_sweep(args)
    steady = isinstance(raw, dict) and raw.get("continuation") is not None
    scene = load_scene(args.scene, args.set or [], steady=steady)  # a branch: no time
    from .plan import make_plan  # after the check: a refused scene waits for no py-pde

    plan = make_plan(scene)  # what only building finds (e.g. an initial file's grid)
    model = type(plan.model).__name__
    branch = plan.branch
    what = (
        f"solver {plan.solver.name}, t_end {plan.time.t_end:g}"
        if branch is None
        else f"a branch (sandbox continue) in {branch.key} from {branch.start:g} to "
        f"{branch.stop:g}, step {branch.step:g}, at most {branch.max_points} points, "
        f"{branch.eigenvalues} eigenvalues per point"
        + (f", in the {branch.subspace} subspace" if branch.subspace else "")
    )
    print(
        f"{args.scene}: ok — {plan.geometry.kind} {list(plan.grid.shape)} "
        f"{plan.method}, {model}, {what}"
    )
    print(f"grid.shape: {list(plan.grid.shape)}")
    protocol = describe_protocol(plan.protocol)
    if protocol:
        print(f"protocol: {protocol}")
    if branch is None:
        print(f"estimates: {plan.estimates()}")
    else:  # a branch file holds one state per point
        size = branch.max_points * math.prod(plan.grid.shape) * 8 / 2**20
        print(f"estimates: branch file at most about {size:.1f} MiB ({branch.max_points} points)")
    return EXIT_OK


def _validate_sweep(args: argparse.Namespace) -> int:
    """``sandbox validate SWEEP``: the sweep and every point's scene, built as a scene is
    (every problem at once, each naming its point), then the run count and estimates."""
    from . import sweep
    from .config import SceneError
    from .sweep.preview import check_points, summary

    if args.set:
        msg = "--set: a sweep file takes its overrides in its own set: {key: value}"
        raise SceneError([msg], args.scene)
    spec = sweep.load(args.scene, max_runs=_max_runs(args))
    built = check_points(spec)
    print("\n".join(summary(spec, built)))
    return EXIT_OK


def _first_line(cls: type) -> str:
    return ((cls.__doc__ or "").strip().splitlines() or [""])[0]


def _info(args: argparse.Namespace) -> int:
    import geometries
    from geometries.grid import _OPERATORS, METHODS
    from sandbox.models.registry import available as available_models
    from sandbox.models.registry import model_class
    from sandbox.solvers import registered

    print(f"wrinkling sandbox {__version__}")
    print("\ngeometries (entry-point group 'sandbox.geometries'):")
    for name, target in geometries.available().items():
        try:
            doc = _first_line(geometries.geometry_class(name))
        except Exception as err:  # a broken plugin must not hide the others
            doc = f"cannot be loaded: {err}"
        print(f"  {name:24s} {target:45s} {doc}")
    print(f"\noperator methods: {', '.join(METHODS)}")
    print("  spectral: plane/torus 2-D FFT, sphere spherical harmonics (ducc0)")
    print("  fd:       finite volumes (numba), any regular surface (a12 != 0 too), poles")
    print(f"\npy-pde operators on surface grids: {', '.join(_OPERATORS)}")
    print("\nmodels (model.equation; entry-point group 'sandbox.models'):")
    for name, target in available_models().items():
        try:
            cls = model_class(name)
        except Exception as err:  # a broken plugin must not hide the others
            print(f"  {name:24s} {target:45s} cannot be loaded: {err}")
            continue
        table1 = "; or model.material (Table I)" if cls.takes_table1 else ""
        print(f"  {name:24s} {target:45s} {_first_line(cls)}")
        print(f"    model.coefficients{table1}:")
        for line in cls.Coefficients.describe():
            print(f"      {line}")
    print("\nsolvers (solver.name):")
    for name, cls in registered().items():
        adaptive = " [adaptive]" if cls.supports_adaptive else ""
        print(f"  {name:12s} order {cls.order}{adaptive}: {_first_line(cls)}")
    print("\ntrackers (sandbox.trackers):")
    for cls in _trackers():
        print(f"  {cls.__name__:18s} {_first_line(cls)}")
    return EXIT_OK


def _trackers() -> list[type]:
    """The tracker classes that ``sandbox.trackers`` exports."""
    from pde.trackers.base import TrackerBase

    from . import trackers

    exported = (getattr(trackers, name) for name in trackers.__all__)
    return [obj for obj in exported if isinstance(obj, type) and issubclass(obj, TrackerBase)]


def _plot(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .outputs import output_problem, shown
    from .plotting import plot_result
    from .studies.branch import is_branch_path
    from .studies.pages.branch import plot_branch

    result = Path(args.result)
    if args.movie is not None:
        return _movie(args, result)
    image = Path(args.output) if args.output else result.with_suffix(".png")
    if args.time is not None and not math.isfinite(args.time):
        msg = f"plot --time: {args.time!r} is not a time; give a finite number (default: the last)"
        return _fail(msg, EXIT_INPUT)
    # savefig creates no folder; beside a missing result, the result's error comes first
    if (args.output or os.path.exists(result)) and (
        problem := output_problem(image, creates_folders=False)
    ):
        return _fail(f"plot: the image {shown(image)}: {problem}", EXIT_INPUT)
    if image.exists() and result.exists() and image.resolve() == result.resolve():
        return _fail(f"plot: the image {str(image)!r} would replace the result file", EXIT_INPUT)
    if image.exists() and not args.overwrite:
        msg = f"plot: {str(image)!r} exists; use --overwrite to replace it, or -o another file"
        return _fail(msg, EXIT_INPUT)
    if image.exists() and not image.is_file():
        return _fail(f"plot: {str(image)!r} is not a regular file", EXIT_INPUT)
    if is_branch_path(result):  # a branch of steady states: its bifurcation diagram
        if args.time is not None:
            return _fail("plot --time: a branch file has no time; leave --time out", EXIT_INPUT)
        print(f"wrote {plot_branch(result, image)}")
        return EXIT_OK
    print(f"wrote {plot_result(result, image, time=args.time)}")
    return EXIT_OK


def _movie(args: argparse.Namespace, result) -> int:
    """``sandbox plot RESULT --movie OUT``: every saved frame as a .gif (pillow) or .mp4
    (ffmpeg) (sandbox.movie); refused: another extension, an existing file without
    --overwrite, a result of fewer than two frames, -o or --time beside it."""
    from pathlib import Path

    from .movie import write_movie
    from .outputs import output_problem, shown
    from .studies.branch import is_branch_path

    movie = Path(args.movie)
    if args.output:
        msg = "plot --movie: -o names a picture; the movie is the file of --movie (leave -o out)"
        return _fail(msg, EXIT_INPUT)
    if args.time is not None:
        return _fail("plot --movie: a movie shows every frame; leave --time out", EXIT_INPUT)
    if os.path.exists(result) and (problem := output_problem(movie, creates_folders=False)):
        return _fail(f"plot --movie: {shown(movie)}: {problem}", EXIT_INPUT)
    if movie.exists() and result.exists() and movie.resolve() == result.resolve():
        return _fail(f"plot --movie: {str(movie)!r} would replace the result file", EXIT_INPUT)
    if is_branch_path(result):
        msg = "plot --movie: a branch file has no time; draw it with plot (no --movie)"
        return _fail(msg, EXIT_INPUT)
    written = write_movie(result, movie, overwrite=args.overwrite)
    print(f"wrote {written['path']}: {written['frames']} frames, {written['seconds']:.1f} s")
    return EXIT_OK


def _export(args: argparse.Namespace) -> int:
    """``sandbox export --vtk RESULT``: every saved frame as a VTK file and a .pvd time
    series for ParaView (sandbox.export)."""
    from .export import export_vtk

    written = export_vtk(args.vtk, args.out_dir, overwrite=args.overwrite)
    print(f"wrote {written['pvd']} and {len(written['frames'])} frames in {written['folder']}")
    return EXIT_OK


def _report(args: argparse.Namespace) -> int:
    from .studies.pages import write_report

    written = write_report(
        args.result, args.out_dir, overwrite=args.overwrite, reference=args.reference
    )
    print(written["md"].read_text(encoding="utf-8"), end="")
    print(f"wrote {', '.join(str(path) for path in written.values())}")
    return EXIT_OK


def _steady(args: argparse.Namespace) -> int:
    """``sandbox steady``: Newton from the scene's initial state, the leading eigenvalues,
    a netCDF file (sandbox.steady.output); exit 3 when Newton does not converge."""
    from .config import load_scene

    if args.tol is not None and not (math.isfinite(args.tol) and args.tol > 0):
        msg = f"steady --tol: {args.tol!r} must be a finite number > 0, e.g. 1e-10 (the default)"
        return _fail(msg, EXIT_INPUT)
    scene = load_scene(args.scene, args.set or [], steady=True)
    from .steady.output import steady_scene  # after the check, as in run

    found = steady_scene(
        scene,
        args.output,
        eigenvalues=args.eigenvalues,
        overwrite=args.overwrite,
        tol=args.tol,
        globalisation=args.globalisation,
        subspace=args.subspace,
    )
    result, stability = found["result"], found["stability"]
    krylov = ", ".join(str(k) for k in result.krylov_iterations)
    print(
        f"wrote {found['path']}: residual {result.residual:.2e} after "
        f"{result.newton_iterations} Newton iterations (Krylov: {krylov}), "
        f"{result.seconds:.1f} s"
    )
    if result.pseudo_steps:
        print(
            f"{result.pseudo_steps} of them pseudo-time steps (the guess was outside Newton's "
            f"basin), the last of length {result.pseudo_times[-1]:.3g}"
        )
    if result.drift:
        print(f"drift along the symmetry orbit ||F - F_perp|| / ||u||: {result.drift:.2e}")
    if stability is not None:
        bound = "" if stability.complete else " (at least: ask for more --eigenvalues)"
        leading = ", ".join(f"{lam.real:.4g}" for lam in stability.eigenvalues)
        print(
            f"eigenvalues: {leading}; unstable modes {stability.unstable_modes}{bound}, "
            f"symmetry modes {stability.symmetry_modes} ({stability.method}, "
            f"{stability.products} products with J)"
        )
    return EXIT_OK


def _continue(args: argparse.Namespace) -> int:
    """``sandbox continue``: the scene's branch of steady states (sandbox.steady), streamed
    point by point; exit 3 when Newton fails at the start or before the branch's end
    (every point found is in the file; --resume goes on)."""
    from .config import load_scene

    scene = load_scene(args.scene, args.set or [], steady=True)
    from .steady.branch_file import continue_scene  # after the check, as in run
    from .steady.continuation import ContinuationError

    try:
        found = continue_scene(scene, args.output, resume=args.resume, overwrite=args.overwrite)
    except ContinuationError as err:
        return _fail(str(err), EXIT_NUMERICAL)
    branch = found["branch"]
    specials = "; ".join(
        f"{s.kind} at {branch.parameter} = {s.parameter:.6g} "
        f"(x{s.multiplicity}{'' if s.exact else ' at least'})"
        for s in branch.special
    )
    new = len(branch.points) - found["resumed"]
    print(
        f"wrote {found['path']}: {len(branch.points)} points ({new} new) in "
        f"{branch.seconds:.1f} s, {branch.ended}; special points: {specials or 'none'}"
    )
    if not found["complete"]:
        return _fail(f"continuation stopped early: {branch.ended}", EXIT_NUMERICAL)
    return EXIT_OK


def _bench(args: argparse.Namespace) -> int:
    from . import bench

    return bench.main(args)


def _sweep(args: argparse.Namespace) -> int:
    """Run a sweep file (sandbox.sweep): 0 when every run has an outcome (ok, blowup or
    error: failed runs are results of the sweep), 1 when runs are left pending because the
    executor failed, 2 bad input, 130/143 stopped (the combined file is written)."""
    from . import sweep
    from .config import SceneError
    from .sweep.executors import dask_executor

    for option in ("workers", "dask_workers"):
        value = getattr(args, option)
        if value is not None and value < 1:
            flag = "--" + option.replace("_", "-")
            raise SceneError([f"{flag}: {value} must be an integer >= 1"], args.sweep)
    # every problem of the file, before a cluster starts
    spec = sweep.load(args.sweep, max_runs=_max_runs(args))
    if args.dask_workers:  # a LocalCluster: at most the cores and the memory here
        from .sweep.executors import worker_cap
        from .sweep.preview import estimates

        cap, why = worker_cap(args.dask_workers, estimates(spec)["memory"])
        if why:
            print(
                f"sandbox: --dask-workers {args.dask_workers}: {cap} used, at most {why}",
                file=sys.stderr,
            )
            args.dask_workers = cap
    if args.dry_run:
        from .sweep.preview import dry_run

        print("\n".join(dry_run(spec, resume=args.resume)))
        return EXIT_OK
    if args.scheduler or args.dask_workers:
        with dask_executor(args.scheduler, args.dask_workers) as executor:
            result = sweep.run(spec, executor, workers=args.workers, resume=args.resume)
    else:
        result = sweep.run(spec, workers=args.workers, resume=args.resume)
    if bool((result["status"] == "pending").any()):
        pending = int((result["status"] == "pending").sum())
        return _fail(
            f"sweep: {pending} run(s) left pending (the reasons are above); continue with: "
            f"sandbox sweep {shlex.quote(str(args.sweep))} --resume",
            EXIT_ERROR,
        )
    return EXIT_OK


def _max_runs(args: argparse.Namespace) -> int | None:
    """The most runs a sweep may have: --max-runs, or the default (sandbox.resources.
    MAX_RUNS); None (no confirmation needed) with --yes."""
    from .config import SceneError
    from .resources import MAX_RUNS

    given = getattr(args, "max_runs", None)
    if given is not None and given < 1:
        raise SceneError([f"--max-runs: {given} must be an integer >= 1"], "--max-runs")
    return None if getattr(args, "yes", False) else given or MAX_RUNS


def _add_run_limits(parser: argparse.ArgumentParser) -> None:
    """--yes and --max-runs of ``sweep`` and ``validate``."""
    from .resources import LIMIT_RUNS, MAX_RUNS

    parser.add_argument(
        "--yes",
        action="store_true",
        help=f"confirm a sweep of more than --max-runs runs (at most {LIMIT_RUNS})",
    )
    parser.add_argument(
        "--max-runs",
        type=int,
        metavar="N",
        help=f"the most runs a sweep may have without --yes (default {MAX_RUNS})",
    )


def _steady_arguments(parser: argparse.ArgumentParser, scene: str, default: str) -> None:
    """The arguments ``steady`` and ``continue`` share: the scene, -o, --set, --overwrite."""
    parser.add_argument("scene", help=f"scene file (YAML); {scene}")
    parser.add_argument("-o", "--output", help=f"result file (default: {default})")
    parser.add_argument("--set", action="append", metavar="KEY.SUB=VALUE")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing file")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sandbox", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    run = commands.add_parser("run", help="run a scene file, writing a netCDF result")
    run.add_argument("scene", help="scene file (YAML)")
    run.add_argument("-o", "--output", help="result file (default: output.path of the scene)")
    run.add_argument(
        "--set",
        action="append",
        metavar="KEY.SUB=VALUE",
        help="override a scene key, e.g. --set solver.dt=0.5 (repeatable)",
    )
    run.add_argument(
        "--threads",
        metavar="N",
        help="threads of the run: a positive integer or auto (every core); overrides "
        "solver.threads of the scene (default there: auto)",
    )
    run.add_argument(
        "--resume",
        action="store_true",
        help="continue from the last saved frame of the result file",
    )
    run.add_argument(
        "--overwrite",
        action="store_true",
        help="replace an existing result file (without it, an existing file is an error)",
    )
    run.set_defaults(handler=_run)

    validate = commands.add_parser(
        "validate", help="check a scene or sweep file without running it (a sweep: every run)"
    )
    validate.add_argument("scene", help="scene file, or sweep file (keys base, vary, ...)")
    validate.add_argument("--set", action="append", metavar="KEY.SUB=VALUE")
    _add_run_limits(validate)
    validate.set_defaults(handler=_validate)

    info = commands.add_parser("info", help="geometries, methods, equations, solvers, trackers")
    info.set_defaults(handler=_info)

    plot = commands.add_parser("plot", help="pictures of a result file (PNG)")
    plot.add_argument("result", help="result file (netCDF)")
    plot.add_argument("-o", "--output", help="image file (default: the result's name, .png)")
    plot.add_argument("--time", type=float, help="time of the frame (default: the last)")
    plot.add_argument(
        "--overwrite", action="store_true", help="replace an existing image (or movie)"
    )
    plot.add_argument(
        "--movie",
        metavar="OUT",
        help="write every saved frame as a movie instead: OUT.gif (pillow) or OUT.mp4 "
        "(where ffmpeg is installed)",
    )
    plot.set_defaults(handler=_plot)

    export = commands.add_parser(
        "export", help="a run's frames as files for ParaView (VTK .vtu and a .pvd series)"
    )
    export.add_argument("--vtk", metavar="RESULT", required=True, help="result file (netCDF)")
    export.add_argument(
        "-o", "--out-dir", help="folder of the files (default: beside the result, <name>_vtk)"
    )
    export.add_argument("--overwrite", action="store_true", help="replace an earlier export")
    export.set_defaults(handler=_export)

    report = commands.add_parser(
        "report", help="a study's table and figure from its result file (sandbox.studies)"
    )
    report.add_argument("result", help="result file of a study (a sweep's combined netCDF)")
    report.add_argument("-o", "--out-dir", help="folder of the report (default: the result's)")
    report.add_argument("--overwrite", action="store_true", help="replace an existing report")
    report.add_argument(
        "--reference",
        metavar="RESULT",
        help="a result of the same study whose points RESULT reruns (finer, longer): "
        "a check table: does each point keep its class (degree, edges) on the rerun?",
    )
    report.set_defaults(handler=_report)

    steady = commands.add_parser(
        "steady",
        help="a steady state by Newton-Krylov from the scene's initial state, "
        "with its leading eigenvalues (sandbox.steady)",
    )
    _steady_arguments(steady, "its initial state is the guess", "<scene>_steady.nc")
    steady.add_argument(
        "--eigenvalues", type=int, default=6, metavar="K", help="leading eigenvalues (0: none)"
    )
    steady.add_argument("--tol", type=float, help="Newton's ||F||/||u|| (default 1e-10)")
    steady.add_argument(
        "--globalisation",
        choices=("auto", "line_search", "pseudo_transient", "implicit_euler"),
        default="auto",
        help="auto: Newton's line search, pseudo-time steps where it stalls (default); "
        "line_search: give up where it stalls; pseudo_transient: pseudo-time steps from "
        "the first step; implicit_euler: solved implicit Euler steps of growing length "
        "(they follow the flow)",
    )
    steady.add_argument(
        "--subspace",
        choices=("axisymmetric",),
        default=None,
        help="axisymmetric: Newton among the theta1-independent states of a sphere, torus "
        "or surface of revolution (the stability is still the full space's)",
    )
    steady.set_defaults(handler=_steady)

    branch = commands.add_parser(
        "continue",
        help="a branch of steady states by pseudo-arclength continuation in the scene's "
        "continuation.key, with folds and branch points (sandbox.steady)",
    )
    _steady_arguments(branch, "with a continuation section", "<scene>_branch.nc")
    branch.add_argument("--resume", action="store_true", help="go on from the file's last points")
    branch.set_defaults(handler=_continue)

    bench = commands.add_parser(
        "bench", help="error against wall time of the solvers (CSV, netCDF, plots)"
    )
    bench.add_argument("--quick", action="store_true", help="small grids, short runs (< 60 s)")
    bench.add_argument(
        "--scenes",
        help="comma-separated: plane,sphere_s1,torus_s2 (the default), and the large "
        "sphere_r400,torus_1024 (each run in a fresh process: its peak memory)",
    )
    bench.add_argument("--solvers", help="comma-separated solver names (default all)")
    bench.add_argument("-o", "--out-dir", default="bench_out", help="output folder")
    bench.add_argument("--budget", type=float, help="seconds per run before it is cut off")
    bench.add_argument(
        "--overwrite", action="store_true", help="replace an earlier bench's files in --out-dir"
    )
    bench.set_defaults(handler=_bench)

    sweep = commands.add_parser(
        "sweep", help="run a sweep file: many runs, one combined netCDF (sandbox.sweep)"
    )
    sweep.add_argument("sweep", help="sweep file (YAML; keys in sandbox/sweep/__init__.py)")
    sweep.add_argument(
        "--workers",
        type=int,
        help="runs at a time (default: every core; with dask: the cluster's threads)",
    )
    cluster = sweep.add_mutually_exclusive_group()
    cluster.add_argument("--scheduler", metavar="ADDRESS", help="run on a dask cluster (tcp://...)")
    cluster.add_argument(
        "--dask-workers",
        type=int,
        metavar="N",
        help="run on a dask LocalCluster of N single-threaded worker processes",
    )
    sweep.add_argument(
        "--resume",
        action="store_true",
        help="continue the sweep in its run folder: nothing finished is recomputed",
    )
    sweep.add_argument(
        "--dry-run",
        action="store_true",
        help="list the runs (index, values, seed, file) and their count; run and write nothing",
    )
    _add_run_limits(sweep)
    sweep.set_defaults(handler=_sweep)
    parser.description = f"The sandbox command line: {' | '.join(commands.choices)}."
    return parser


def _user_errors() -> tuple[type[Exception], ...]:
    """Exceptions that are the user's to fix: exit 2, the message, no traceback."""
    from .config import SceneError
    from .export import ExportError
    from .locking import LockedError
    from .plotting import PlotError
    from .studies import ReportError
    from .trackers.netcdf import ResultFileError

    return SceneError, LockedError, ResultFileError, ReportError, PlotError, ExportError


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sandbox`` console script. A stdout that is closed or fails
    (a reader gone, /dev/full) drops what is printed, the command finishes its work, and
    it exits 141 where it would exit 0 (:mod:`sandbox.streams`); never a traceback."""
    from .streams import guarded_streams

    with guarded_streams() as (out, _):
        status = _main(argv)
        out.flush()
        if out.error is not None and status == EXIT_OK:
            if not isinstance(out.error, BrokenPipeError):  # a pipe's reader left: silent
                print(
                    f"sandbox: stdout {out.reason()}; what the command printed is lost "
                    "(the files it wrote are complete)",
                    file=sys.stderr,
                )
            status = EXIT_BROKEN_PIPE
    return status


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    try:
        status = int(args.handler(args))
        sys.stdout.flush()  # here, so that a closed pipe is met inside the handler below
        return status
    except BrokenPipeError:
        # the reader of stdout went away (``sandbox report … | head``): what was computed
        # or written is kept; stop printing without a traceback, as a shell tool does
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except Exception as error:
        from .scene import SceneError

        if isinstance(error, SceneError):  # at once: the imports below wait for py-pde
            return _fail(str(error), EXIT_INPUT)
        from .experiment import Stopped
        from .solvers import NumericalBlowupError
        from .solvers.accuracy import TimeErrorTooLarge
        from .trackers.netcdf import ResultWriteError
        from .trackers.resolution import UnderResolvedError

        if isinstance(error, _user_errors()):
            return _fail(str(error), EXIT_INPUT)
        if isinstance(error, Stopped):
            return _fail(str(error), error.exit_status)
        if isinstance(error, NumericalBlowupError):
            return _fail(
                f"{error} The result file keeps every saved frame and this last state.",
                EXIT_NUMERICAL,
            )
        from .steady import NewtonError

        if isinstance(error, UnderResolvedError | TimeErrorTooLarge | NewtonError):
            return _fail(str(error), EXIT_NUMERICAL)
        if isinstance(error, ResultWriteError):
            return _fail(str(error), EXIT_ERROR)
        if isinstance(error, OSError):  # an output (or a lock beside it) that cannot be made
            from .streams import os_error_message

            return _fail(os_error_message(error), EXIT_INPUT)
        if isinstance(error, UnicodeEncodeError):  # a file name the netCDF library refuses
            return _fail(
                f"a file name is not UTF-8 text ({error.object!r}); choose a UTF-8 name",
                EXIT_INPUT,
            )
        if isinstance(error, MemoryError):
            return _fail(
                "out of memory while setting up or running the scene: choose a smaller "
                "grid.shape (sandbox validate estimates the memory a scene needs)",
                EXIT_INPUT,
            )
        raise
    except KeyboardInterrupt:
        return _fail("interrupted before the run started; nothing was written", EXIT_SIGINT)


if __name__ == "__main__":
    sys.exit(main())
