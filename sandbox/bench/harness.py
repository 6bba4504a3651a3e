"""The timing harness: one measured run, its budget, and its error against a reference.

:func:`measure` gets the scene's objects (geometry, grid, model: :meth:`BenchScene.build`,
outside the timer, since its plugin look-ups are no cost of the solver) and then times,
with ``time.perf_counter``, everything from the initial field to the final state: the
operator family or, for our solvers, the basis in which L is cheap (on the torus the
per-θ1-mode eigenvectors), the solver's own set-up, and every step. ``setup_time`` is the
part before the first step, ``wall_time`` the whole; with ``repeats`` > 1 the best of them.
A run still going after its budget is stopped (SIGALRM) and recorded without numbers; a run
predicted (:func:`predicted`) from the easier runs of its series to exceed the budget is
not started. The error of a run is the area-weighted relative L2 distance of its final
state to a reference (:func:`relative_error`), on the reference's grid by trigonometric
interpolation where that is finer (:func:`fourier_resample`). :func:`blas_threads` holds
the BLAS libraries at one thread during the runs (reproducible timings on a shared machine).

The runs of scenes marked ``isolated`` (the large ones) each run in a fresh process, whose
peak resident set size (``getrusage``'s maxrss, as ``benchmarks/memory.py`` takes it from
a fresh ``sandbox run``) the row reports; runs in the bench's own process share its memory
and report none.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import signal
import threading
import time
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from geometries.fields import SurfaceScalarField

from .solvers import is_adaptive, prepare

if TYPE_CHECKING:
    from .scenes import BenchScene

NO_THREADPOOLCTL = (
    "unknown: threadpoolctl is not installed, so the BLAS threads were neither read nor "
    "limited (pip install threadpoolctl)"
)


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """One measured run."""

    solver: str
    grid_method: str
    shape: tuple[int, int]
    dt: float
    """Fixed step, or the first step of an adaptive solver (NaN: not run)."""
    tolerance: float = math.nan
    study: str = "dt"
    """``"dt"``: a series over dt or tolerance; ``"resolution"``: over grid shapes."""
    backend: str = "numpy"
    """py-pde's backend (``numba`` compiles, included in the wall time)."""
    note: str = ""
    """Put in front of the run's notes."""
    not_run: str = ""
    """Why the run is not made (its row keeps this as its notes)."""


@dataclasses.dataclass
class Outcome:
    """What one run gave: the final state (None when it did not finish) and its costs."""

    data: np.ndarray | None
    wall_time: float = math.nan
    setup_time: float = math.nan
    steps: float = math.nan
    t_final: float = math.nan
    notes: str = ""
    peak_rss: float = math.nan
    """Peak resident set size of the run's own process in bytes (isolated runs only)."""


class _OverBudget(BaseException):
    """Raised by the watchdog inside a run that exceeds its time budget."""


@contextlib.contextmanager
def _watchdog(seconds: float | None) -> Iterator[None]:
    """Interrupt the enclosed code after ``seconds`` (SIGALRM; main thread on POSIX only)."""
    usable = (
        seconds is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    if not usable:
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise _OverBudget

    previous = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _run(built: Any, spec: RunSpec, initial: np.ndarray, t_end: float, start: float) -> Outcome:
    """Solve from ``initial`` to ``t_end``; ``start`` is when the timer started."""
    state = SurfaceScalarField(built.grid, initial.copy())
    kwargs = prepare(spec.solver, built.grid, spec.dt, spec.tolerance, spec.backend)
    setup = time.perf_counter() - start
    result, info = built.model.solve(state, t_range=t_end, **kwargs)
    solver_info = info.get("solver", {})
    controller = info.get("controller", {})
    notes = []
    if solver_info.get("rejected"):
        notes.append(f"{solver_info['rejected']} rejected steps")
    t_final = float(controller.get("t_final", math.nan))
    if math.isfinite(t_final) and abs(t_final - t_end) > 1e-9 * max(1.0, t_end):
        notes.append(f"ended at t = {t_final:.6g}")
    return Outcome(
        data=np.array(result.data, dtype=float),
        setup_time=setup,
        steps=float(solver_info.get("steps", math.nan)),
        t_final=t_final,
        notes="; ".join(notes),
    )


def measure(
    scene: BenchScene,
    spec: RunSpec,
    initial: np.ndarray,
    repeats: int = 1,
    budget_s: float | None = None,
) -> Outcome:
    """Run ``repeats`` times, each on fresh objects of the scene; the best wall time.

    A run still going after ``budget_s`` is stopped and recorded without numbers; a run
    that raises is recorded with its message. The runs of an ``isolated`` scene run in a
    fresh process each (:func:`_in_fresh_process`)."""
    if scene.entry.isolated:
        return _in_fresh_process(scene, spec, initial, repeats, budget_s)
    best: Outcome | None = None
    for _ in range(repeats):
        start = time.perf_counter()
        try:
            built = scene.build(spec.shape, spec.grid_method)
            start = time.perf_counter()
            with _watchdog(budget_s):
                outcome = _run(built, spec, initial, scene.t_end, start)
        except _OverBudget:
            elapsed = time.perf_counter() - start
            return Outcome(
                data=None,
                notes=(
                    f"aborted: over budget (stopped after {elapsed:.0f} s, budget {budget_s:g} s)"
                ),
            )
        except Exception as error:  # a failed run is a result, recorded with its message
            message = " ".join(str(error).split())
            return Outcome(
                data=None,
                wall_time=time.perf_counter() - start,
                notes=f"failed: {type(error).__name__}: {message[:200]}",
            )
        outcome.wall_time = time.perf_counter() - start
        if best is None or outcome.wall_time < best.wall_time:
            best = outcome
    assert best is not None
    return best


def _measured_here(
    scene: BenchScene, spec: RunSpec, initial: np.ndarray, budget_s: float | None
) -> Outcome:
    """One run in this process (a fresh one), with its peak resident set size."""
    import resource

    scene = dataclasses.replace(scene, entry=dataclasses.replace(scene.entry, isolated=False))
    outcome = measure(scene, spec, initial, 1, budget_s)
    outcome.peak_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0  # KiB
    return outcome


def _in_fresh_process(
    scene: BenchScene, spec: RunSpec, initial: np.ndarray, repeats: int, budget_s: float | None
) -> Outcome:
    """The best of ``repeats`` runs, each in a fresh (spawned) process, with the largest
    peak resident set size among them."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    outcomes = []
    for _ in range(repeats):
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(1, mp_context=context) as pool:
            outcomes.append(pool.submit(_measured_here, scene, spec, initial, budget_s).result())
    finished = [o for o in outcomes if o.data is not None]
    best = min(finished, key=lambda o: o.wall_time) if finished else outcomes[0]
    best.peak_rss = max(o.peak_rss for o in outcomes)
    return best


def predicted(previous: Sequence[tuple[RunSpec, float]], spec: RunSpec) -> float:
    """Wall time of ``spec`` expected from the previous runs of its series (0: the first)."""
    if not previous:
        return 0.0
    last_spec, last_time = previous[-1]
    if spec.study == "resolution":
        cells = spec.shape[0] * spec.shape[1] / (last_spec.shape[0] * last_spec.shape[1])
        steps = last_spec.dt / spec.dt if spec.solver == "euler" else 1.0
        return last_time * cells * steps
    if is_adaptive(spec.solver):
        if len(previous) >= 2 and previous[-2][1] > 0:
            return last_time * max(1.0, last_time / previous[-2][1])
        return 2 * last_time
    return last_time * last_spec.dt / spec.dt


def relative_error(u: np.ndarray, reference: np.ndarray, weights: np.ndarray) -> float:
    """Area-weighted relative L2 error ‖u − ref‖ / ‖ref‖ (inf where u is not finite)."""
    if not np.all(np.isfinite(u)):
        return math.inf
    difference = float(np.sum(weights * (u - reference) ** 2))
    return math.sqrt(difference / float(np.sum(weights * reference**2)))


def fourier_resample(u: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Trigonometric interpolation of cell-centred periodic samples onto a finer grid.

    Samples at x_i = (i + ½)L/n have DFT U_k = n c_k e^{iπk/n} for u = Σ c_k e^{2πikx/L};
    the Nyquist modes (ambiguous) are dropped. ``shape`` must be at least ``u.shape``.
    """
    n1, n2 = u.shape
    m1, m2 = shape
    if m1 < n1 or m2 < n2:
        raise ValueError(f"fourier_resample refines only: {u.shape} -> {shape}")
    k1 = np.fft.fftfreq(n1, 1 / n1)
    k2 = np.fft.fftfreq(n2, 1 / n2)
    c = np.fft.fft2(u) / (n1 * n2)
    c *= np.exp(-1j * np.pi * k1 / n1)[:, None] * np.exp(-1j * np.pi * k2 / n2)[None, :]
    if n1 % 2 == 0:
        c[n1 // 2, :] = 0
    if n2 % 2 == 0:
        c[:, n2 // 2] = 0
    out = np.zeros((m1, m2), dtype=complex)
    out[np.ix_(k1.astype(int) % m1, k2.astype(int) % m2)] = c
    k1m = np.fft.fftfreq(m1, 1 / m1)
    k2m = np.fft.fftfreq(m2, 1 / m2)
    out *= np.exp(1j * np.pi * k1m / m1)[:, None] * np.exp(1j * np.pi * k2m / m2)[None, :]
    return np.real(np.fft.ifft2(out)) * (m1 * m2)


@contextlib.contextmanager
def blas_threads(limit: int | None) -> Iterator[tuple[list[int], str]]:
    """Hold the BLAS libraries that numpy and scipy loaded at ``limit`` threads (None: as
    they are) inside the block, restoring them after. Yields the OpenBLAS thread counts in
    force and a note: empty, or :data:`NO_THREADPOOLCTL` where threadpoolctl is missing
    (then nothing is read or limited)."""
    import scipy.linalg  # noqa: F401  (loads scipy's BLAS next to numpy's)

    try:
        import threadpoolctl
    except ImportError:
        yield [], NO_THREADPOOLCTL
        return
    with threadpoolctl.threadpool_limits(limits=limit, user_api="blas"):
        threads = [
            int(library["num_threads"])
            for library in threadpoolctl.threadpool_info()
            if library.get("internal_api") == "openblas"
        ]
        yield threads, ""
