"""From a plan to a result file: run, stream the frames.

:func:`run` executes a :class:`~sandbox.plan.Plan` (the scene's geometry, grid, model,
initial state, protocol and solver options, built once by :func:`sandbox.plan.make_plan`)
with the scene's solver and trackers and writes the netCDF result file (README.md,
"Result files") frame by frame, so that nothing computed is lost: a killed run leaves
every saved frame readable, a numerical blow-up adds the last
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

import os
import shlex
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
import pde

from geometries.fields import SurfaceScalarField
from geometries.operators import threads

from .locking import ResultLock
from .outputs import output_problem, shown
from .plan import Plan, make_plan, saved_frames
from .protocol import Continuation, Ramp
from .resources import file_estimate, free_disk, gib
from .scene import ResolutionWatch, Scene, SceneError, with_defaults
from .signals import RunSignals
from .trackers.interrupts import ScheduledInterrupts
from .trackers.netcdf import NetCDFWriter, ResultFileError, check_result_file, read_last_frame
from .yamlio import YAMLError, dump_yaml, read_yaml


# --- the result file -----------------------------------------------------------------------------
class Stopped(Exception):  # noqa: N818 (a requested stop, not an error)
    """SIGINT or SIGTERM ended the run between two steps; the file holds every frame."""

    def __init__(self, message: str, exit_status: int):
        super().__init__(message)
        self.exit_status = exit_status


def output_path(scene: Scene, output: str | Path | None = None) -> Path:
    """Where a run of ``scene`` writes: ``output``, else ``output.path``, else the scene's
    name with ``.nc`` in the current directory."""
    return Path(output or scene.output.path or Path(scene.source).with_suffix(".nc").name)


def check_output(
    path: Path,
    scene: Scene,
    *,
    resume: bool = False,
    overwrite: bool = False,
    resumable: bool = True,
) -> None:
    """Refuse (SceneError) an output that would lose or mix data, before any work.

    An existing file is written only with ``resume`` (appended to; offered where the
    command is ``resumable``) or ``overwrite``; never
    the scene file, the initial file, or anything that is not a regular file (a
    directory, /dev/null); the file must be creatable there, its missing folders
    included (:func:`sandbox.outputs.output_problem` names the cause where not); the disk
    must hold the frames."""
    problems = []
    if resume and overwrite:
        problems.append("--resume and --overwrite exclude each other")
    exists = os.path.exists(path)  # False for a name too long (Path.exists raises)
    protected = [Path(scene.source)]
    if scene.initial.kind == "file":
        protected.append(Path(scene.initial.path))
    for other in protected:
        if exists and os.path.exists(other) and path.resolve() == other.resolve():
            problems.append(f"output {str(path)!r} is this run's own input ({other}); choose -o")
    if exists and not path.is_file():
        problems.append(f"output {str(path)!r} is not a regular file; choose another path")
    elif exists and not (resume or overwrite) and not problems:
        continued = "--resume to continue it, " if resumable else ""
        problems.append(
            f"output {str(path)!r} exists; use {continued}--overwrite to replace it, or -o "
            "for another file"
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
        count = saved_frames(scene)
        checked = scene.checked  # a mesh scene's shape is its vertices, not grid.shape
        shape = list(checked.shape if checked is not None else scene.grid.shape)
        needed, free = file_estimate(shape, count), free_disk(path)
        if needed > free:
            problems.append(
                f"output {str(path)!r}: {count} frames of {shape} need "
                f"about {gib(needed)}; the disk has {gib(free)} free (raise time.save_every)"
            )
    if problems:
        raise SceneError(problems, scene.source)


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
        aside = shlex.quote(str(path.with_name(path.name + ".damaged")))
        msg = (
            f"--resume: {err}; to keep what it holds, move it aside (mv "
            f"{shlex.quote(str(path))} {aside}: the frames before the damage stay readable) "
            "and run again; or replace it with --overwrite"
        )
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
    trackers: Sequence[Any] = (),
    callback: Callable[..., Any] | None = None,
) -> dict[str, Any]:
    """:func:`run` of the plan of ``scene``, its output checked before the plan is built
    (an output that would be refused costs no build)."""
    check_output(output_path(scene, output), scene, resume=resume, overwrite=overwrite)
    return run(
        make_plan(scene),
        output,
        resume=resume,
        overwrite=overwrite,
        stream=stream,
        trackers=trackers,
        callback=callback,
    )


def run(
    plan: Plan,
    output: str | Path | None = None,
    *,
    resume: bool = False,
    overwrite: bool = False,
    stream: IO[str] | None = None,
    trackers: Sequence[Any] = (),
    callback: Callable[..., Any] | None = None,
) -> dict[str, Any]:
    """Run a plan, writing its result file; returns a summary of the run (``path``, the
    time ``t`` reached, the ``amplitude`` max u − min u, the ``threads`` each library ran
    with: :func:`geometries.operators.threads.in_force`, and ``stopped`` where a steady
    state ended it).

    The output is checked and locked before any work (:func:`check_output`,
    :class:`~sandbox.locking.ResultLock`); SIGINT and SIGTERM end the run between two
    steps with the state saved (:class:`Stopped`). The run computes with
    ``solver.threads`` threads (:func:`geometries.operators.threads.using`: ducc0, the
    FFTs, numba and the BLAS); the results do not depend on it.

    ``trackers``: further py-pde trackers, run beside the scene's (each stage of a
    continuation runs them again); ``callback(state, t)`` (or ``callback(state)``) is
    called at every saved frame's time with a copy of the state, as py-pde's
    CallbackTracker calls it (raising StopIteration there ends the run, as in py-pde).

    Raises:
        SceneError: bad input found before the run (output, resume mismatch).
        LockedError: another process writes the same file.
        NumericalBlowupError: the solution blew up; the file keeps every saved frame and
            the last state within bounds, at its own time.
        Stopped: SIGINT or SIGTERM; the file keeps every frame and the state it stopped at.
        ResultWriteError: a frame could not be written (a full disk).
    """
    scene = plan.scene
    path = output_path(scene, output)
    check_output(path, scene, resume=resume, overwrite=overwrite)
    with ResultLock(path), RunSignals() as signals, threads.using(plan.solver.threads):
        # again under the lock: another run may have written the file meanwhile
        check_output(path, scene, resume=resume, overwrite=overwrite)
        run = _Run(plan, path, signals, sys.stderr if stream is None else stream)
        run.extra_trackers, run.callback = list(trackers), callback
        return _run_locked(run, resume)


def _run_locked(run: _Run, resume: bool) -> dict[str, Any]:
    plan, path = run.plan, run.path
    protocol = plan.protocol
    if isinstance(protocol, Continuation):
        return run.continuation(protocol, resume)
    t_start, t_end = 0.0, float(plan.time.t_end)
    state, mode = plan.state, "w"
    point = _resume_point(path, plan.scene) if resume else None
    if point is not None:
        t_start, u = point
        state, mode = SurfaceScalarField(plan.grid, u, label="u"), "append"
        if t_start >= t_end:
            return {"path": str(path), "t": t_start, "stopped": "already complete"}
    controls = {}
    if isinstance(protocol, Ramp):  # the control value at each frame
        controls = {protocol.name: (protocol.key, plan.model.ramp.value)}
    writer = run.writer(mode, controls=controls)
    try:
        final, steady = run.solve(plan.model, state, (t_start, t_end), writer, start=0.0)
    finally:
        writer.close()
    summary = run.summary(final)
    if steady is not None and steady.t_stop is not None:
        summary["stopped"] = f"steady state at t={steady.t_stop:g}"
    return run.judge_accuracy(summary)


def solved_by_cg(grid) -> bool:
    """Whether the stiff solvers' implicit solves on ``grid`` run by CG (no basis
    diagonalises Δ: finite volumes of general metrics, meshes); the basis is the one the
    solvers then use (cached per grid)."""
    from sandbox.solvers.linear import laplacian_basis

    return getattr(laplacian_basis(grid), "krylov", None) is not None


class _Run:
    """The pieces of one run of a scene: its result file's writer, the trackers and the
    solver of each (stage of a) run, the summary."""

    def __init__(self, plan: Plan, path: Path, signals: RunSignals, stream: IO[str]):
        self.plan, self.scene, self.path = plan, plan.scene, path
        self.signals, self.stream = signals, stream
        self.save_every = plan.time.interval
        self.resolution = plan.trackers.resolution
        from .solvers.accuracy import TimeErrorEstimate

        self.accuracy = plan.solver.accuracy
        self.time_error = None if self.accuracy["action"] == "off" else TimeErrorEstimate()
        """The run's time-error estimate, shared by its stages and the writer."""
        self.dt_last = plan.solver.dt
        self.krylov = [0, 0]
        """CG iterations and steps of the run's stages (finite volumes of general metrics)."""
        self.extra_trackers: list[Any] = []
        """Further py-pde trackers of the caller (:func:`run`'s ``trackers``)."""
        self.callback: Callable[..., Any] | None = None
        """Called at every saved frame's time (:func:`run`'s ``callback``)."""

    def writer(self, mode: str, **layout: Any) -> NetCDFWriter:
        """The result file's writer (``layout``: stages or controls of a protocol)."""
        plan = self.plan
        regions = {}
        curved = not plan.geometry.constant_curvature  # e.g. the torus: inner and outer
        if curved and not getattr(plan.geometry, "own_grid", False):  # a mesh: no regions
            K = plan.geometry.gaussian_curvature(*plan.grid.coordinate_arrays)
            regions = {"outer": K > 0, "inner": K < 0}
        return NetCDFWriter(
            str(self.path),
            plan.model,
            config_text=self.scene.to_yaml(),
            mode=mode,
            regions=regions,
            pattern=plan.trackers.pattern,
            tail_tolerance=(self.resolution or ResolutionWatch()).tol,
            time_error=self.time_error,
            defects=plan.trackers.defects,
            krylov=solved_by_cg(plan.grid),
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

        scene, grid, save_every = self.scene, self.plan.grid, self.save_every
        t_end = t_range[1]
        writer.interrupt = ScheduledInterrupts(save_every, times=(t_end,), start=start)
        trackers: list[Any] = [writer]
        if self.plan.trackers.progress:
            # at the frames' times: a time between two steps costs a transient step, and
            # py-pde's real-time interrupts shrink towards such times where a step is slow
            frames = ScheduledInterrupts(save_every, times=(t_end,), start=start)
            trackers.append(ProgressLine(model, interrupts=frames, stream=self.stream))
        if self.resolution is not None:
            trackers.append(
                ResolutionGuard(
                    self.resolution.tol,
                    self.resolution.patience,
                    ScheduledInterrupts(save_every, start=start),
                    stream=self.stream,
                )
            )
        criterion = self.plan.trackers.steady_state
        if steady is None and criterion is not None:
            steady = (criterion.tol, criterion.rtol)
        steady_stop = None
        if steady is not None:
            steady_stop = SteadyStateStop(
                model,
                tol=steady[0],
                rtol=steady[1],
                interrupts=ScheduledInterrupts(save_every, start=start),
            )
            trackers.append(steady_stop)
        if self.callback is not None:
            frames = ScheduledInterrupts(save_every, times=(t_end,), start=start)
            trackers.append(pde.CallbackTracker(_copying(self.callback), interrupts=frames))
        trackers.extend(self.extra_trackers)
        solver = self.plan.solver
        kwargs = solver.solver_kwargs()
        kwargs["time_error"] = self.time_error if self.time_error is not None else False
        if self.plan.noise is not None:  # model.noise: added by the solver once per step
            kwargs["noise"] = self.plan.noise
        try:
            final, info = model.solve(
                state,
                t_range=t_range,
                dt=solver.dt,
                solver=solver.name,
                tracker=trackers,
                should_stop=self.signals.requested,
                ret_info=True,
                **kwargs,
            )
        except NumericalBlowupError as error:
            # keep the last state within bounds as the file's final frame, at its own time
            writer.write_frame(SurfaceScalarField(grid, error.last_state), error.last_t)
            raise
        except RunInterrupted as stop:
            writer.write_frame(SurfaceScalarField(grid, stop.last_state), stop.t)
            signals = self.signals
            name = signal.Signals(signals.received).name if signals.received else "a stop request"
            msg = (
                f"{name}: stopped after step {stop.step} at t={stop.t:.6g}; {self.path} holds "
                f"{writer.frames_written} new frame(s), the last at t={stop.t:.6g}; continue "
                f"with: sandbox run {scene.source} -o {self.path} --resume"
            )
            raise Stopped(msg, signals.exit_status) from None
        self.dt_last = float(info["solver"].get("dt_last", solver.dt))
        if "krylov_iterations" in info["solver"]:  # p(Δ)⁻¹ by CG (sandbox.solvers.krylov)
            self.krylov[0] += info["solver"]["krylov_iterations"]
            self.krylov[1] += info["solver"]["steps"]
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
        solver = self.plan.solver
        order = self.time_error.order
        msg = (
            f"time error ≈ {error:.2g} (relative RMS, estimated) exceeds "
            f"solver.accuracy.tol={tol:g} at dt={self.dt_last:.3g} ({solver.name}, "
            f"{'adaptive' if solver.adaptive else 'fixed'} steps): "
            f"{remedy(error, tol, self.dt_last, order, adaptive=solver.adaptive)}; "
            f"{self.path} is complete"
        )
        if self.accuracy["action"] == "error":
            raise TimeErrorTooLarge(msg, error=error)
        print(f"warning: {msg}", file=self.stream)
        return summary

    def summary(self, final: pde.ScalarField) -> dict[str, Any]:
        """Path, final t, amplitude, threads, and ``krylov_iterations_per_step`` where the
        implicit solves ran by CG (shadow steps of the time-error estimate included)."""
        summary = {
            "path": str(self.path),
            "t": read_last_frame(self.path)[0],
            "amplitude": float(np.ptp(final.data)),
            "threads": threads.in_force(),
        }
        if self.krylov[1]:
            summary["krylov_iterations_per_step"] = self.krylov[0] / self.krylov[1]
        return summary

    def continuation(self, protocol: Continuation, resume: bool) -> dict[str, Any]:
        """The stages of ``protocol``: stage k runs the model of its values from the final
        state of stage k − 1 (stage 0 from the scene's initial state), until the steady
        state (``until: steady``) or for t_max; each stage's end is stored in the file's
        stage variables. ``resume`` repeats the first unfinished stage from the end of
        the last finished one (frames saved before are not written twice: the repeat
        computes the same ones)."""
        from .trackers.netcdf import StageAxis, read_stage

        plan, grid = self.plan, self.plan.grid
        axis = StageAxis(
            {protocol.names[key]: (key, values) for key, values in protocol.controls.items()}
        )
        first, t, state, mode = 0, 0.0, plan.state, "w"
        done = _resume_stages(self.path, self.scene, protocol) if resume else None
        if done is not None:
            mode, first = "append", done
            if done == protocol.stages:
                t = read_stage(self.path, done - 1)[0]
                return {"path": str(self.path), "t": t, "stopped": "already complete"}
            if done > 0:
                t, u = read_stage(self.path, done - 1)
                state = SurfaceScalarField(grid, u, label="u")
        writer = self.writer(mode, stages=axis)
        writer.open(grid)
        steady_stages = 0
        try:
            for stage in range(first, protocol.stages):
                if protocol.kick is not None and stage > 0:  # protocol.continuation.kick
                    kicked = protocol.stage_start(stage, state.data)
                    state = SurfaceScalarField(grid, kicked, label="u")
                model = plan.model if stage == 0 else plan.model_at(protocol.values_at(stage))
                writer.model, writer.stage = model, stage
                until = (protocol.tol, protocol.rtol) if protocol.until == "steady" else None
                t_range = (t, t + protocol.t_max)
                final, steady = self.solve(model, state, t_range, writer, start=t, steady=until)
                converged = steady is not None and steady.t_stop is not None
                t = steady.t_stop if converged else t_range[1]
                writer.write_stage(stage, final, t, steady=converged)
                steady_stages += converged
                state = SurfaceScalarField(grid, final.data.copy(), label="u")
        finally:
            writer.close()
        summary = self.summary(state)
        summary["stages"] = protocol.stages - first
        summary["stopped"] = (
            f"{protocol.stages - first} stage(s), {steady_stages} ended at the steady state"
        )
        return self.judge_accuracy(summary)


def _copying(callback: Callable[..., Any]) -> Callable[..., Any]:
    """``callback`` called with a copy of the state (py-pde hands trackers a live view),
    taking (state, t) or (state) as py-pde's CallbackTracker does."""
    import inspect

    try:
        parameters = inspect.signature(callback).parameters.values()
        positional = [
            p for p in parameters if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
        ]
        takes_time = len(positional) != 1 or any(p.kind == p.VAR_POSITIONAL for p in parameters)
    except (TypeError, ValueError):  # no signature (a builtin): as py-pde, (state, t)
        takes_time = True
    if takes_time:
        return lambda state, t: callback(state.copy(), t)
    return lambda state: callback(state.copy())


def _resume_stages(path: Path, scene: Scene, protocol: Continuation) -> int | None:
    """The stages an earlier run of the same continuation finished in ``path``, or None
    where it saved nothing (it is then started afresh)."""
    from .trackers.netcdf import finished_stages

    point = _resume_point(path, scene)
    done = finished_stages(path)
    return None if point is None and done == 0 else done
