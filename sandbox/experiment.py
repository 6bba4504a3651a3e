"""From a validated scene to a result file: build the pieces, run, stream the frames.

:func:`build` turns a :class:`~sandbox.config.Scene` into a geometry, a py-pde grid, a
model (its registered class, from coefficients or Table I) and the initial state;
:func:`run_scene` solves with the scene's solver and trackers and writes the netCDF
result file (README.md, "Result files") frame by frame, so that nothing computed is
lost: a killed run leaves every saved frame readable, a numerical blow-up adds the last
state within bounds as a final frame (at its own time) before the error propagates,
SIGINT/SIGTERM save the state reached and stop, and ``resume=True`` continues from the
last saved frame of an earlier run of the same scene. Nothing is overwritten unasked:
an existing output needs ``resume`` or ``overwrite``, and one process at a time writes
a file.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import pde

from geometries.expressions import ExpressionError
from geometries.expressions import parse as parse_expression
from geometries.operators import threads

from .config import TRACKER_KEYS, Scene, SceneError, with_defaults
from .locking import ResultLock
from .resources import file_estimate, free_disk, gib, machine_memory, memory_estimate
from .signals import RunSignals
from .trackers.interrupts import ScheduledInterrupts
from .trackers.netcdf import ResultFileError, check_result_file, read_last_frame
from .yamlio import YAMLError, dump_yaml, read_yaml


@dataclass
class Built:
    """The objects a scene describes."""

    geometry: Any
    grid: Any
    model: Any
    state: pde.ScalarField


def make_model(model: dict[str, Any], geometry: Any):
    """The PDE of a validated ``model`` section on ``geometry`` (its registered class)."""
    from sandbox.models.registry import model_class

    return model_class(model["equation"]).from_scene(model, geometry)


def initial_state(
    initial: dict[str, Any], grid, source: str = "<scene>", max_amplitude: float = math.inf
) -> pde.ScalarField:
    """The initial field: seeded random noise, an expression, or a result file's last frame.

    Expressions are parsed by the whitelist of :mod:`geometries.expressions` (never
    evaluated as Python); a result file must verify and come from the same geometry and
    grid points. The state must be real, finite and within ``max_amplitude``.

    Raises:
        SceneError: naming the ``initial`` key and what is wrong.
    """
    kind = initial["kind"]
    if kind == "random":
        rng = np.random.default_rng(initial["seed"])
        data = initial["amplitude"] * rng.standard_normal(grid.shape)
    elif kind == "expression":
        try:
            expression = parse_expression(
                initial["expression"], grid.axes, initial.get("constants") or {}
            )
        except ExpressionError as err:
            raise SceneError([f"initial.expression: {err}"], source) from None
        values = expression(**dict(zip(grid.axes, grid.coordinate_arrays, strict=True)))
        data = np.broadcast_to(values, grid.shape).astype(float)
    else:
        data = _initial_from_file(initial["path"], grid, source)
    problem = None
    if not np.all(np.isfinite(data)):
        problem = "is not finite everywhere (NaN or inf)"
    elif float(np.max(np.abs(data))) > max_amplitude:
        problem = (
            f"has max |u| = {float(np.max(np.abs(data))):.3g}, above solver.max_amplitude="
            f"{max_amplitude:g}; lower it (initial.amplitude) or raise solver.max_amplitude"
        )
    if problem:
        raise SceneError([f"initial: the initial state ({kind}) {problem}"], source)
    return pde.ScalarField(grid, data, label="u")


def _initial_from_file(path: str, grid, source: str) -> np.ndarray:
    """The last frame of a verified result file computed on the same grid points."""
    try:
        info = check_result_file(path)
        _, u, _ = read_last_frame(path)
    except ResultFileError as err:
        raise SceneError([f"initial.path: {err}"], source) from None
    stored = info["grid"] or {}
    expected = json.loads(json.dumps(grid.state))
    if stored.get("geometry") != expected["geometry"] or tuple(u.shape) != grid.shape:
        msg = (
            f"initial.path: {path!r} was computed on {stored.get('geometry')} with shape "
            f"{list(u.shape)}; this scene is {expected['geometry']} with shape "
            f"{list(grid.shape)}"
        )
        raise SceneError([msg], source)
    if stored.get("method") != grid.method and not _same_points(path, grid):
        msg = (
            f"initial.path: {path!r} holds values on the points of grid.method "
            f"{stored.get('method')!r}, which are not those of {grid.method!r}"
        )
        raise SceneError([msg], source)
    return u


def _same_points(path: str, grid) -> bool:
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        return all(
            axis in ds.variables and np.allclose(ds[axis][:], coords, rtol=0, atol=1e-12)
            for axis, coords in zip(grid.axes, grid.axes_coords, strict=True)
        )


def build(scene: Scene) -> Built:
    """Geometry, grid, model and initial state of a validated scene."""
    import geometries

    parameters = {k: v for k, v in scene["geometry"].items() if k != "kind"}
    geometry = geometries.get(scene["geometry"]["kind"], **parameters)
    grid = geometry.make_grid(
        tuple(scene["grid"]["shape"]), method=scene["grid"]["method"], nodes=scene["grid"]["nodes"]
    )
    model = make_model(scene["model"], geometry)
    state = initial_state(
        scene["initial"], grid, scene.source, max_amplitude=scene["solver"]["max_amplitude"]
    )
    return Built(geometry, grid, model, state)


# --- the result file -----------------------------------------------------------------------------
class Stopped(Exception):  # noqa: N818 (a requested stop, not an error)
    """SIGINT or SIGTERM ended the run between two steps; the file holds every frame."""

    def __init__(self, message: str, exit_status: int):
        super().__init__(message)
        self.exit_status = exit_status


def output_path(scene: Scene, output: str | Path | None = None) -> Path:
    """Where a run of ``scene`` writes: ``output``, else ``output.path``, else the scene's
    name with ``.nc`` in the current directory."""
    return Path(output or scene["output"]["path"] or Path(scene.source).with_suffix(".nc").name)


def check_output(
    path: Path, scene: Scene, *, resume: bool = False, overwrite: bool = False
) -> None:
    """Refuse (SceneError) an output that would lose or mix data, before any work.

    An existing file is written only with ``resume`` (appended to) or ``overwrite``; never
    the scene file, the initial file, or anything that is not a regular file (a
    directory, /dev/null); the folder must be writable."""
    problems = []
    if resume and overwrite:
        problems.append("--resume and --overwrite exclude each other")
    protected = [Path(scene.source)]
    if scene["initial"]["kind"] == "file":
        protected.append(Path(scene["initial"]["path"]))
    for other in protected:
        if path.exists() and other.exists() and path.resolve() == other.resolve():
            problems.append(f"output {str(path)!r} is this run's own input ({other}); choose -o")
    if path.exists() and not path.is_file():
        problems.append(f"output {str(path)!r} is not a regular file; choose another path")
    elif path.exists() and not (resume or overwrite) and not problems:
        problems.append(
            f"output {str(path)!r} exists; use --resume to continue it, --overwrite to "
            "replace it, or -o for another file"
        )
    folder = _existing_ancestor(path.parent)
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        problems.append(f"output {str(path)!r}: cannot write in {str(folder)!r}")
    if resume and not path.exists():
        problems.append(f"--resume: no result file {str(path)!r} to continue")
    if not problems:
        frames = _frames(scene)
        needed, free = file_estimate(scene["grid"]["shape"], frames), free_disk(path)
        if needed > free:
            problems.append(
                f"output {str(path)!r}: {frames} frames of {scene['grid']['shape']} need "
                f"about {gib(needed)}; the disk has {gib(free)} free (raise time.save_every)"
            )
    if problems:
        raise SceneError(problems, scene.source)


def _frames(scene: Scene) -> int:
    """Frames a run of ``scene`` saves (the regular ones, the start and the end)."""
    t_end, save_every = scene["time"]["t_end"], scene["time"]["save_every"]
    return math.ceil(t_end / save_every) + 1 if save_every else 21


def scene_estimates(scene: Scene) -> str:
    """Memory, frames and result-file size of a run of ``scene``, in words."""
    shape, method = scene["grid"]["shape"], scene["grid"]["method"]
    memory = memory_estimate(shape, method, scene["geometry"]["kind"])
    frames = _frames(scene)
    return (
        f"memory about {gib(memory)} (of {gib(machine_memory())}), "
        f"{frames} frames, result file about {gib(file_estimate(shape, frames))}"
    )


def _existing_ancestor(folder: Path) -> Path:
    folder = folder.absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    return folder


def _comparable(config: dict[str, Any]) -> dict[str, Any]:
    """What must agree between a run and its resumption (the end time may grow); keys
    added to the schema since the stored scene was written count with their defaults."""
    config = with_defaults(read_yaml(dump_yaml(config)))
    config["time"].pop("t_end", None)
    config["solver"].pop("threads", None)  # results do not depend on it
    config.pop("output", None)
    config["trackers"].pop("progress", None)
    return config


def _resume_point(path: Path, scene: Scene) -> tuple[float, np.ndarray] | None:
    """(t, u) of the last frame of the earlier run in ``path``, or None where that run
    stopped before saving a frame (it is then started afresh)."""
    try:
        info = check_result_file(path, allow_empty=True)
        stored = read_yaml(info["config"])
    except (ResultFileError, YAMLError) as err:
        msg = f"--resume: {err}; to start the run again instead, use --overwrite"
        raise SceneError([msg], scene.source) from None
    if not isinstance(stored, dict) or _comparable(stored) != _comparable(scene.config):
        msg = (
            f"--resume: {str(path)!r} was computed from a different scene "
            "(only time.t_end may change)"
        )
        raise SceneError([msg], scene.source)
    if info["frames"] == 0:
        return None
    t, u, _ = read_last_frame(path)
    return t, u


def run_scene(
    scene: Scene,
    output: str | Path | None = None,
    *,
    resume: bool = False,
    overwrite: bool = False,
    stream: IO[str] | None = None,
) -> dict[str, Any]:
    """Run a scene, writing its result file; returns a summary of the run (``path``, the
    time ``t`` reached, the ``amplitude`` max u − min u, the ``threads`` each library ran
    with: :func:`geometries.operators.threads.in_force`, and ``stopped`` where a steady
    state ended it).

    The output is checked and locked before any work (:func:`check_output`,
    :class:`~sandbox.locking.ResultLock`); SIGINT and SIGTERM end the run between two
    steps with the state saved (:class:`Stopped`). The run computes with
    ``solver.threads`` threads (:func:`geometries.operators.threads.using`: ducc0, the
    FFTs, numba and the BLAS); the results do not depend on it.

    Raises:
        SceneError: bad input found before the run (output, build, resume mismatch).
        LockedError: another process writes the same file.
        NumericalBlowupError: the solution blew up; the file keeps every saved frame and
            the last state within bounds, at its own time.
        Stopped: SIGINT or SIGTERM; the file keeps every frame and the state it stopped at.
        ResultWriteError: a frame could not be written (a full disk).
    """
    path = output_path(scene, output)
    check_output(path, scene, resume=resume, overwrite=overwrite)
    built = build(scene)
    with ResultLock(path), RunSignals() as signals, threads.using(scene["solver"]["threads"]):
        # again under the lock: another run may have written the file meanwhile
        check_output(path, scene, resume=resume, overwrite=overwrite)
        return _run_locked(scene, built, path, resume, signals, stream)


def _run_locked(
    scene: Scene,
    built: Built,
    path: Path,
    resume: bool,
    signals: RunSignals,
    stream: IO[str] | None,
) -> dict[str, Any]:
    import sandbox.solvers  # noqa: F401  (registers the solvers with py-pde)
    from sandbox.solvers import NumericalBlowupError, RunInterrupted

    from .trackers import NetCDFWriter, ProgressLine, SteadyStateStop
    from .trackers.resolution import ResolutionGuard

    stream = sys.stderr if stream is None else stream
    resolution = scene["trackers"]["resolution"]
    t_start, t_end = 0.0, float(scene["time"]["t_end"])
    state, mode = built.state, "w"
    point = _resume_point(path, scene) if resume else None
    if point is not None:
        t_start, u = point
        state, mode = pde.ScalarField(built.grid, u, label="u"), "append"
        if t_start >= t_end:
            return {"path": str(path), "t": t_start, "stopped": "already complete"}

    save_every = scene["time"]["save_every"] or t_end / 20
    regions = {}
    if not built.geometry.constant_curvature:  # e.g. the torus: inner and outer surface
        K = built.geometry.gaussian_curvature(*built.grid.coordinate_arrays)
        regions = {"outer": K > 0, "inner": K < 0}
    writer = NetCDFWriter(
        str(path),
        built.model,
        config_text=scene.to_yaml(),
        interrupts=ScheduledInterrupts(save_every, times=(t_end,), start=0.0),
        mode=mode,
        regions=regions,
        pattern=scene["trackers"]["pattern"],
        tail_tolerance=(resolution or TRACKER_KEYS["resolution"])["tol"],
    )
    trackers: list[Any] = [writer]
    if scene["trackers"]["progress"]:
        # at the frames' times: a time between two steps costs a transient step, and
        # py-pde's real-time interrupts shrink towards such times where a step is slow
        frames = ScheduledInterrupts(save_every, times=(t_end,), start=0.0)
        trackers.append(ProgressLine(built.model, interrupts=frames, stream=stream))
    if resolution is not False:
        trackers.append(
            ResolutionGuard(
                resolution["tol"],
                resolution["patience"],
                ScheduledInterrupts(save_every, start=0.0),
                stream=stream,
            )
        )
    steady = None
    if scene["trackers"]["steady_state"] is not None:
        steady = SteadyStateStop(
            built.model,
            tol=scene["trackers"]["steady_state"]["tol"],
            interrupts=ScheduledInterrupts(save_every, start=0.0),
        )
        trackers.append(steady)
    solver = scene["solver"]
    kwargs = {k: solver[k] for k in ("rtol", "atol", "dt_max", "max_amplitude", "stabilization")}
    if solver["adaptive"]:
        kwargs["adaptive"] = True
    try:
        final = built.model.solve(
            state,
            t_range=(t_start, t_end),
            dt=solver["dt"],
            solver=solver["name"],
            tracker=trackers,
            should_stop=signals.requested,
            **kwargs,
        )
    except NumericalBlowupError as error:
        # keep the last state within bounds as the file's final frame, at its own time
        writer.write_frame(pde.ScalarField(built.grid, error.last_state), error.last_t)
        raise
    except RunInterrupted as stop:
        writer.write_frame(pde.ScalarField(built.grid, stop.last_state), stop.t)
        name = signal.Signals(signals.received).name if signals.received else "a stop request"
        msg = (
            f"{name}: stopped after step {stop.step} at t={stop.t:.6g}; {path} holds "
            f"{writer.frames_written} new frame(s), the last at t={stop.t:.6g}; continue "
            f"with: sandbox run {scene.source} -o {path} --resume"
        )
        raise Stopped(msg, signals.exit_status) from None
    finally:
        writer.close()
    summary: dict[str, Any] = {
        "path": str(path),
        "t": read_last_frame(path)[0],
        "amplitude": float(np.ptp(final.data)),
        "threads": threads.in_force(),
    }
    if steady is not None and steady.t_stop is not None:
        summary["stopped"] = f"steady state at t={steady.t_stop:g}"
    return summary
