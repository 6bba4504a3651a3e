"""Running the points of a sweep: the worker's side (:func:`execute`) and the loop that
hands them to an executor (:func:`drive`).

A run is :func:`sandbox.experiment.run_scene` on the point's scene, writing the point's
result file; the worker then reads the measures off the file and records the outcome in
the run folder (:mod:`.folder`) before returning it. A failed run does not stop the
sweep; its status says what happened:

==========  ==================================================================================
ok          reached time.t_end, or stopped at a steady state
blowup      NumericalBlowupError, or UnderResolvedError (the message says which)
error       the scene could not be built (SceneError), or anything else failed in the run
pending     not run yet, or interrupted (SIGINT/SIGTERM: the file keeps every frame), or a
            transient failure (the file locked by another process, a full disk, memory):
            a resumed sweep runs it again, from its last frame where it has one
==========  ==================================================================================

Resuming recomputes nothing that finished (:func:`.folder.finished`); a worker continues
an unfinished run's result file from its last frame (``run_scene(..., resume=True)``; a
file that reached t_end returns at once).
"""

from __future__ import annotations

import datetime
import io
import os
import signal
import socket
import time
import traceback
from collections import Counter, deque
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from ..config import Scene, SceneError
from ..signals import RunSignals
from ..trackers.netcdf import ResultFileError, check_result_file
from . import folder
from .executors import prepare_worker
from .measures import measure
from .progress import Progress
from .spec import Point, Sweep

POLL = 0.2
"""Seconds between two looks at the runs and at a stop request."""
LOG_CHARS = 4000
"""Most characters of a run's own messages (warnings) kept in its outcome record."""


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run (picklable, absolute paths)."""

    name: str
    config: dict[str, Any]
    source: str
    outcome: str

    @classmethod
    def of(cls, point: Point) -> RunTask:
        outcome = os.path.abspath(folder.outcome_path(point))
        return cls(point.name, point.scene.config, point.scene.source, outcome)


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="milliseconds")


def _resumable(path: Path) -> bool:
    """Whether ``path`` is a result file that a run can continue (a verified one, with or
    without frames); a damaged one is started afresh."""
    try:
        check_result_file(path, allow_empty=True)
    except ResultFileError:
        return False
    return True


def execute(task: RunTask) -> dict[str, Any]:
    """Run one point in this (worker) process; returns its outcome and, unless the failure
    is transient, records it in the run folder.

    Never raises for a failed run: every exception becomes a status (module docstring).
    """
    from threadpoolctl import threadpool_limits

    from ..experiment import Stopped, run_scene
    from ..locking import LockedError
    from ..solvers import NumericalBlowupError
    from ..trackers.netcdf import ResultWriteError
    from ..trackers.resolution import UnderResolvedError

    prepare_worker()  # also where the executor was started by someone else
    scene = Scene(task.config, task.source)
    path = Path(scene.output.path)
    begun = time.perf_counter()
    outcome: dict[str, Any] = {
        "name": task.name,
        "started": _now(),
        "host": socket.gethostname(),
        "pid": os.getpid(),
        "t_end": float(scene.time.t_end),
        "resumed_from": folder.last_time(path),
        "steady": False,
        "message": "",
    }
    record, log = True, io.StringIO()
    with threadpool_limits(1):
        resume = path.exists() and _resumable(path)
        started = time.perf_counter()
        try:
            summary = run_scene(scene, path, resume=resume, overwrite=not resume, stream=log)
            outcome["status"] = "ok"
            outcome["message"] = summary.get("stopped", "")
            outcome["threads"] = summary.get("threads")  # None: it was complete before
            outcome["steady"] = outcome["message"].startswith("steady state")
        except NumericalBlowupError as err:
            outcome.update(status="blowup", message=str(err))
        except UnderResolvedError as err:
            outcome.update(status="blowup", message=f"under-resolved: {err}")
        except Stopped as err:
            name = signal.Signals(err.exit_status - 128).name if err.exit_status > 128 else ""
            reached = folder.last_time(path)
            at = f" at t={reached:g}" if reached is not None else ""
            message = f"interrupted by {name or 'a stop request'}{at}; --resume continues it"
            outcome.update(status="pending", message=message)
        except (LockedError, ResultWriteError, MemoryError) as err:
            # transient: another process writes the file, a full disk: not recorded
            outcome.update(status="pending", message=f"{type(err).__name__}: {err}")
            record = False
        except SceneError as err:
            outcome.update(status="error", message="; ".join(err.problems))
        except Exception as err:  # a run's failure must not end the sweep
            outcome.update(status="error", message=f"{type(err).__name__}: {err}")
            outcome["traceback"] = traceback.format_exc()
        outcome["wall_time"] = time.perf_counter() - started
        outcome.update(measure(path, classify=outcome["status"] == "ok"))
    outcome["log"] = log.getvalue()[-LOG_CHARS:]
    outcome["finished"] = _now()
    outcome["elapsed"] = time.perf_counter() - begun
    if record:
        folder.write_json(Path(task.outcome), outcome)
    return outcome


def drive(
    sweep: Sweep,
    executor: Executor,
    workers: int,
    *,
    resume: bool = False,
    stream: IO[str],
    describe: str = "",
) -> dict[str, Any]:
    """Run the points of ``sweep`` that are left on ``executor``, ``workers`` at a time.

    The run folder is claimed first (:func:`.folder.claim`). The runs go out largest grid
    x t_end first (so that the sweep does not end waiting on one long run), at most
    ``workers`` at a time, so that "running" means running and a stop leaves nothing
    queued. On SIGINT/SIGTERM (in the main thread) nothing more is submitted; an executor
    with ``stop_runs`` (the process pool) is asked to stop the running runs, which save
    their state and come back "pending"; with any other (dask) the runs still waiting are
    cancelled and those running are left to finish on their own. The executor failing
    (a worker killed) leaves the runs it had "pending".

    Returns:
        ``{"stopped": signal number or None, "failure": text or None}``.
    """
    from .executors import ProcessPool, worker_cap
    from .preview import announce, check_disk, estimates

    folder.check_claim(sweep, resume=resume)
    done, todo = folder.plan(sweep)
    check_disk(sweep, todo)  # before the folder is claimed: nothing written yet
    capped = ""
    if isinstance(executor, ProcessPool):  # local: the cores and the memory of this machine
        memory = estimates(sweep, todo)["memory"] if todo else None
        cap, why = worker_cap(executor.requested, memory)
        workers = min(workers, cap)
        if why:
            asked = f"the {executor.requested} asked for" if executor.requested else "one per core"
            capped = f"{workers} worker(s), not {asked}: at most {why}"
    folder.claim(sweep, resume=resume)
    todo.sort(key=_cost, reverse=True)  # the longest first: the last to end are short ones
    progress = Progress(stream, str(sweep.output), len(sweep.points), workers)
    if capped:
        progress.say(capped)
    progress.say(announce(sweep, todo, workers))
    failed = sum(1 for outcome in done.values() if outcome["status"] != "ok")
    progress.begin(len(done), failed, len(todo), describe or type(executor).__name__)
    queue, running = deque(todo), {}
    failure: str | None = None
    pending: dict[str, str] = {}
    with RunSignals() as signals:
        while queue or running:
            stopping = signals.requested()
            while queue and not stopping and failure is None and len(running) < workers:
                point = queue.popleft()
                try:
                    future = executor.submit(execute, RunTask.of(point))
                except Exception as err:  # a broken pool refuses new work
                    failure = f"{type(err).__name__}: {err}"
                    break
                running[future] = point
                progress.started()
            if stopping and not _stop(executor, running, progress):
                break
            progress.flush()
            if not running:
                break
            # short: a signal's handler runs, but does not end the wait
            ended, _ = wait(running, timeout=POLL, return_when=FIRST_COMPLETED)
            for future in ended:
                point = running.pop(future)
                outcome = _outcome(future)
                if outcome.get("executor_failed") and failure is None:
                    failure = outcome["message"]
                if outcome.get("status") == "pending" and outcome.get("message"):
                    pending[point.name] = str(outcome["message"])
                progress.finished(point.name, outcome)
    progress.flush()
    if pending and signals.received is None:  # why (a run that cannot write its file, ...)
        reasons = Counter(pending.values())
        shown = "; ".join(
            f"{message} ({n} run(s), e.g. {next(k for k, v in pending.items() if v == message)})"
            for message, n in reasons.most_common(3)
        )
        more = f"; and {len(reasons) - 3} other reason(s)" if len(reasons) > 3 else ""
        progress.say(f"{len(pending)} run(s) left pending: {shown}{more}")
    return {"stopped": signals.received, "failure": failure}


def _cost(point: Point) -> float:
    """A guess at the relative cost of a run: grid points x time.t_end."""
    n_theta1, n_theta2 = point.scene.grid.shape
    return float(n_theta1 * n_theta2 * point.scene.time.t_end)


def _stop(executor: Executor, running: dict[Future, Point], progress: Progress) -> bool:
    """Stop the running runs; False when they are abandoned (nothing to wait for)."""
    stop_runs = getattr(executor, "stop_runs", None)
    if callable(stop_runs):
        stop_runs()  # again at every pass: a run that was still starting missed the last one
        return True
    for future in running:
        future.cancel()
    progress.abandoned(len(running))
    running.clear()
    return False


def _outcome(future: Future) -> dict[str, Any]:
    """The outcome a future brings back; a future that failed or was cancelled is a run
    left pending (the executor failed, not the run: :func:`execute` never raises)."""
    if future.cancelled():
        return {"status": "pending", "message": "cancelled"}
    error = future.exception()
    if error is None:
        return future.result()
    return {
        "status": "pending",
        "message": f"the executor failed: {type(error).__name__}: {error}",
        "executor_failed": True,
    }
