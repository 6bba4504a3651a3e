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

Protocols (:mod:`sandbox.protocol`): a ramp is one run of a
:class:`~sandbox.models.ramp.RampedPDE`; a continuation runs its stages one after the
other into one file (each from the previous stage's final state, its end stored in the
stage variables), and ``resume=True`` repeats the first unfinished stage from the end of
the last finished one.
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
from .outputs import output_problem, shown
from .patterns.synthetic import KNOWN_PATTERNS, known_pattern
from .protocol import Continuation, Ramp, model_section_at, protocol_of
from .resources import file_estimate, free_disk, gib, machine_memory, memory_estimate
from .signals import RunSignals
from .trackers.interrupts import ScheduledInterrupts
from .trackers.netcdf import NetCDFWriter, ResultFileError, check_result_file, read_last_frame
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


def ramped_model(model: dict[str, Any], geometry: Any, ramp: Ramp):
    """The :class:`~sandbox.models.ramp.RampedPDE` of a ramp: the model of p(t) is the
    scene's model section with the ramped key set to p(t), built as the scene's."""
    from sandbox.models.ramp import LinearRamp, RampedPDE

    def model_at(value: float):
        return make_model(model_section_at(model, {ramp.key: value}), geometry)

    return RampedPDE(model_at, LinearRamp(ramp.start, ramp.end, ramp.duration, name=ramp.key))


def initial_state(
    initial: dict[str, Any],
    grid,
    source: str = "<scene>",
    max_amplitude: float = math.inf,
    wavelength: float | None = None,
) -> pde.ScalarField:
    """The initial field: seeded random noise, an expression, a known pattern or a result
    file's last frame.

    Expressions are parsed by the whitelist of :mod:`geometries.expressions` (never
    evaluated as Python); a known pattern (hexagons, stripes) is laid out at the model's
    ``wavelength`` λc by :func:`sandbox.patterns.synthetic.known_pattern`, plus ``noise``
    × seeded standard normal (so that no symmetry of the start is kept exactly); a result
    file must verify and come from the same geometry and grid points. The state must be
    real, finite and within ``max_amplitude``.

    Raises:
        SceneError: naming the ``initial`` key and what is wrong.
    """
    kind = initial["kind"]
    if kind == "random":
        rng = np.random.default_rng(initial["seed"])
        data = initial["amplitude"] * rng.standard_normal(grid.shape)
    elif kind in KNOWN_PATTERNS:
        if wavelength is None:
            raise SceneError([f"initial.kind: {kind!r} needs the model's wavelength"], source)
        data = known_pattern(kind, grid, 2 * math.pi / wavelength, initial["amplitude"])
        rng = np.random.default_rng(initial["seed"])
        data = data + initial["noise"] * rng.standard_normal(grid.shape)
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
    protocol = protocol_of(scene.config)
    if isinstance(protocol, Ramp):
        model = ramped_model(scene["model"], geometry, protocol)
    else:  # a continuation's first stage: the scene's model section holds its values
        model = make_model(scene["model"], geometry)
    wavelength = None
    if scene["initial"]["kind"] in KNOWN_PATTERNS:
        # the model of t = 0: the scene's own, or a ramp's start (its section's values)
        start = make_model(scene["model"], geometry) if isinstance(protocol, Ramp) else model
        wavelength = type(start).pattern_wavelength(start.coefficients)
    state = initial_state(
        scene["initial"],
        grid,
        scene.source,
        max_amplitude=scene["solver"]["max_amplitude"],
        wavelength=wavelength,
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
    directory, /dev/null); the file must be creatable there, its missing folders
    included (:func:`sandbox.outputs.output_problem` names the cause where not); the disk
    must hold the frames."""
    problems = []
    if resume and overwrite:
        problems.append("--resume and --overwrite exclude each other")
    exists = os.path.exists(path)  # False for a name too long (Path.exists raises)
    protected = [Path(scene.source)]
    if scene["initial"]["kind"] == "file":
        protected.append(Path(scene["initial"]["path"]))
    for other in protected:
        if exists and other.exists() and path.resolve() == other.resolve():
            problems.append(f"output {str(path)!r} is this run's own input ({other}); choose -o")
    if exists and not path.is_file():
        problems.append(f"output {str(path)!r} is not a regular file; choose another path")
    elif exists and not (resume or overwrite) and not problems:
        problems.append(
            f"output {str(path)!r} exists; use --resume to continue it, --overwrite to "
            "replace it, or -o for another file"
        )
    # the writer creates missing folders; a non-regular file was refused above
    unwritable = (
        output_problem(path, creates_folders=True) if not exists or path.is_file() else None
    )
    if unwritable:
        problems.append(f"output {shown(path)}: {unwritable}")
    if resume and not exists:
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


def _comparable(config: dict[str, Any]) -> dict[str, Any]:
    """What must agree between a run and its resumption (the end time may grow); keys
    added to the schema since the stored scene was written count with their defaults."""
    config = with_defaults(read_yaml(dump_yaml(config)))
    config["time"].pop("t_end", None)
    config["solver"].pop("threads", None)  # results do not depend on it
    config["solver"].pop("accuracy", None)  # nor on what a large time error does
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

    run = _Run(scene, built, path, signals, sys.stderr if stream is None else stream)
    protocol = protocol_of(scene.config)
    if isinstance(protocol, Continuation):
        return run.continuation(protocol, resume)
    t_start, t_end = 0.0, float(scene["time"]["t_end"])
    state, mode = built.state, "w"
    point = _resume_point(path, scene) if resume else None
    if point is not None:
        t_start, u = point
        state, mode = pde.ScalarField(built.grid, u, label="u"), "append"
        if t_start >= t_end:
            return {"path": str(path), "t": t_start, "stopped": "already complete"}
    controls = {}
    if isinstance(protocol, Ramp):  # the control value at each frame
        controls = {protocol.name: (protocol.key, built.model.ramp.value)}
    writer = run.writer(mode, controls=controls)
    try:
        final, steady = run.solve(built.model, state, (t_start, t_end), writer, start=0.0)
    finally:
        writer.close()
    summary = run.summary(final)
    if steady is not None and steady.t_stop is not None:
        summary["stopped"] = f"steady state at t={steady.t_stop:g}"
    return run.judge_accuracy(summary)


class _Run:
    """The pieces of one run of a scene: its result file's writer, the trackers and the
    solver of each (stage of a) run, the summary."""

    def __init__(
        self, scene: Scene, built: Built, path: Path, signals: RunSignals, stream: IO[str]
    ):
        self.scene, self.built, self.path = scene, built, path
        self.signals, self.stream = signals, stream
        self.save_every = scene["time"]["save_every"] or float(scene["time"]["t_end"]) / 20
        self.resolution = scene["trackers"]["resolution"]
        from .solvers.accuracy import TimeErrorEstimate

        self.accuracy = scene["solver"]["accuracy"]
        self.time_error = None if self.accuracy["action"] == "off" else TimeErrorEstimate()
        """The run's time-error estimate, shared by its stages and the writer."""
        self.dt_last = float(scene["solver"]["dt"])

    def writer(self, mode: str, **layout: Any) -> NetCDFWriter:
        """The result file's writer (``layout``: stages or controls of a protocol)."""
        built = self.built
        regions = {}
        if not built.geometry.constant_curvature:  # e.g. the torus: inner and outer surface
            K = built.geometry.gaussian_curvature(*built.grid.coordinate_arrays)
            regions = {"outer": K > 0, "inner": K < 0}
        return NetCDFWriter(
            str(self.path),
            built.model,
            config_text=self.scene.to_yaml(),
            mode=mode,
            regions=regions,
            pattern=self.scene["trackers"]["pattern"],
            tail_tolerance=(self.resolution or TRACKER_KEYS["resolution"])["tol"],
            time_error=self.time_error,
            **layout,
        )

    def solve(
        self,
        model: Any,
        state: pde.ScalarField,
        t_range: tuple[float, float],
        writer: NetCDFWriter,
        *,
        start: float,
        steady: tuple[float, float | None] | None = None,
    ) -> tuple[pde.ScalarField, Any]:
        """Solve ``model`` from ``state`` over ``t_range`` with the scene's solver and
        trackers, frames at start + k·save_every and at the end; returns the final state
        and the steady-state tracker (or None). ``steady`` = (tol, rtol) replaces the
        scene's trackers.steady_state.

        A blow-up saves the last state within bounds as a frame and propagates; SIGINT /
        SIGTERM save the state reached and raise :class:`Stopped`."""
        from sandbox.solvers import NumericalBlowupError, RunInterrupted

        from .trackers import ProgressLine, SteadyStateStop
        from .trackers.resolution import ResolutionGuard

        scene, grid, save_every = self.scene, self.built.grid, self.save_every
        t_end = t_range[1]
        writer.interrupt = ScheduledInterrupts(save_every, times=(t_end,), start=start)
        trackers: list[Any] = [writer]
        if scene["trackers"]["progress"]:
            # at the frames' times: a time between two steps costs a transient step, and
            # py-pde's real-time interrupts shrink towards such times where a step is slow
            frames = ScheduledInterrupts(save_every, times=(t_end,), start=start)
            trackers.append(ProgressLine(model, interrupts=frames, stream=self.stream))
        if self.resolution is not False:
            trackers.append(
                ResolutionGuard(
                    self.resolution["tol"],
                    self.resolution["patience"],
                    ScheduledInterrupts(save_every, start=start),
                    stream=self.stream,
                )
            )
        criterion = scene["trackers"]["steady_state"]
        if steady is None and criterion is not None:
            steady = (criterion["tol"], criterion["rtol"])
        steady_stop = None
        if steady is not None:
            steady_stop = SteadyStateStop(
                model,
                tol=steady[0],
                rtol=steady[1],
                interrupts=ScheduledInterrupts(save_every, start=start),
            )
            trackers.append(steady_stop)
        solver = scene["solver"]
        keys = ("rtol", "atol", "dt_max", "max_amplitude", "stabilization")
        kwargs = {k: solver[k] for k in keys}
        if solver["adaptive"]:
            kwargs["adaptive"] = True
        kwargs["time_error"] = self.time_error if self.time_error is not None else False
        try:
            final, info = model.solve(
                state,
                t_range=t_range,
                dt=solver["dt"],
                solver=solver["name"],
                tracker=trackers,
                should_stop=self.signals.requested,
                ret_info=True,
                **kwargs,
            )
        except NumericalBlowupError as error:
            # keep the last state within bounds as the file's final frame, at its own time
            writer.write_frame(pde.ScalarField(grid, error.last_state), error.last_t)
            raise
        except RunInterrupted as stop:
            writer.write_frame(pde.ScalarField(grid, stop.last_state), stop.t)
            signals = self.signals
            name = signal.Signals(signals.received).name if signals.received else "a stop request"
            msg = (
                f"{name}: stopped after step {stop.step} at t={stop.t:.6g}; {self.path} holds "
                f"{writer.frames_written} new frame(s), the last at t={stop.t:.6g}; continue "
                f"with: sandbox run {scene.source} -o {self.path} --resume"
            )
            raise Stopped(msg, signals.exit_status) from None
        self.dt_last = float(info["solver"].get("dt_last", solver["dt"]))
        return final, steady_stop

    def judge_accuracy(self, summary: dict[str, Any]) -> dict[str, Any]:
        """The run's time error in the summary (``time_error``: the estimated relative
        error, NaN where the run took too few steps to measure it), and what
        ``solver.accuracy`` does above its tol: a warning on the stream naming dt and the
        remedy, or :class:`~sandbox.solvers.accuracy.TimeErrorTooLarge` (the file is
        complete and closed by then)."""
        from sandbox.solvers.accuracy import TimeErrorTooLarge, remedy

        if self.time_error is None:
            return summary
        error = self.time_error.largest
        summary["time_error"] = error
        tol = self.accuracy["tol"]
        if not error > tol:  # NaN (not measured) is not a failure
            return summary
        solver = self.scene["solver"]
        order = self.time_error.order
        msg = (
            f"time error ≈ {error:.2g} (relative RMS, estimated) exceeds "
            f"solver.accuracy.tol={tol:g} at dt={self.dt_last:.3g} ({solver['name']}, "
            f"{'adaptive' if solver['adaptive'] else 'fixed'} steps): "
            f"{remedy(error, tol, self.dt_last, order, adaptive=solver['adaptive'])}; "
            f"{self.path} is complete"
        )
        if self.accuracy["action"] == "error":
            raise TimeErrorTooLarge(msg, error=error)
        print(f"warning: {msg}", file=self.stream)
        return summary

    def summary(self, final: pde.ScalarField) -> dict[str, Any]:
        return {
            "path": str(self.path),
            "t": read_last_frame(self.path)[0],
            "amplitude": float(np.ptp(final.data)),
            "threads": threads.in_force(),
        }

    def continuation(self, protocol: Continuation, resume: bool) -> dict[str, Any]:
        """The stages of ``protocol``: stage k runs the model of its values from the final
        state of stage k − 1 (stage 0 from the scene's initial state), until the steady
        state (``until: steady``) or for t_max; each stage's end is stored in the file's
        stage variables. ``resume`` repeats the first unfinished stage from the end of
        the last finished one (frames saved before are not written twice: the repeat
        computes the same ones)."""
        from .trackers.netcdf import StageAxis, read_stage

        built, grid = self.built, self.built.grid
        axis = StageAxis(
            {protocol.names[key]: (key, values) for key, values in protocol.controls.items()}
        )
        first, t, state, mode = 0, 0.0, built.state, "w"
        done = _resume_stages(self.path, self.scene, protocol) if resume else None
        if done is not None:
            mode, first = "append", done
            if done == protocol.stages:
                t = read_stage(self.path, done - 1)[0]
                return {"path": str(self.path), "t": t, "stopped": "already complete"}
            if done > 0:
                t, u = read_stage(self.path, done - 1)
                state = pde.ScalarField(grid, u, label="u")
        writer = self.writer(mode, stages=axis)
        writer.open(grid)
        steady_stages = 0
        try:
            for stage in range(first, protocol.stages):
                model = built.model if stage == 0 else self.stage_model(protocol, stage)
                writer.model, writer.stage = model, stage
                until = (protocol.tol, protocol.rtol) if protocol.until == "steady" else None
                t_range = (t, t + protocol.t_max)
                final, steady = self.solve(model, state, t_range, writer, start=t, steady=until)
                converged = steady is not None and steady.t_stop is not None
                t = steady.t_stop if converged else t_range[1]
                writer.write_stage(stage, final, t, steady=converged)
                steady_stages += converged
                state = pde.ScalarField(grid, final.data.copy(), label="u")
        finally:
            writer.close()
        summary = self.summary(state)
        summary["stages"] = protocol.stages - first
        summary["stopped"] = (
            f"{protocol.stages - first} stage(s), {steady_stages} ended at the steady state"
        )
        return self.judge_accuracy(summary)

    def stage_model(self, protocol: Continuation, stage: int) -> Any:
        """The model of a stage's values, built as the scene's (Table I follows them)."""
        section = model_section_at(self.scene["model"], protocol.values_at(stage))
        return make_model(section, self.built.geometry)


def _resume_stages(path: Path, scene: Scene, protocol: Continuation) -> int | None:
    """The stages an earlier run of the same continuation finished in ``path``, or None
    where it saved nothing (it is then started afresh)."""
    from .trackers.netcdf import finished_stages

    point = _resume_point(path, scene)
    done = finished_stages(path)
    return None if point is None and done == 0 else done
