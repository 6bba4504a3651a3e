"""Where the runs of a sweep execute: ``concurrent.futures`` executors, one thread per run.

The sweep drives any :class:`concurrent.futures.Executor` the same way (submit, wait on
futures). Two are built here:

* :class:`ProcessPool`, the default: a local ``ProcessPoolExecutor`` of fresh ("spawn")
  worker processes, one run at a time each.
* :func:`dask_executor`: ``distributed.Client(...).get_executor()`` on an existing cluster
  (``scheduler="tcp://..."``) or on a ``LocalCluster`` of single-threaded worker
  processes. dask is imported only here, and only when asked for.

A run uses one thread (the workers already run in parallel; more threads per run would
oversubscribe the cores): every run's scene has ``solver.threads: 1`` (:mod:`.spec`),
which the run applies to ducc0, the FFTs, numba and the BLAS
(:func:`geometries.operators.threads.using`); besides, ``OMP_NUM_THREADS``,
``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS`` and ``NUMBA_NUM_THREADS`` are 1 in a worker's
environment before it imports anything (libraries read them once, at load time), and
every run is wrapped in ``threadpoolctl.threadpool_limits(1)`` (:func:`single_threaded`)
for workers started by someone else.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

from ..config import SceneError

THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "NUMBA_NUM_THREADS",
)
"""Environment variables that limit the threads of OpenMP, the BLAS and numba."""


def default_workers() -> int:
    """The cores this process may use (:func:`geometries.operators.threads.available`)."""
    from geometries.operators.threads import available

    return available()


def worker_cap(requested: int | None, memory_per_run: int | None = None) -> tuple[int, str]:
    """How many runs may go at once on this machine: ``requested`` (default: every core),
    at most the cores this process may use and, given ``memory_per_run`` (bytes, the
    largest run's estimate: :func:`sandbox.resources.memory_estimate`), at most the runs
    whose memory fits in what is available now; and why it is lower than requested
    ("" where it is not)."""
    from ..resources import available_memory, gib

    cores = default_workers()
    wanted = requested or cores
    workers, why = wanted, ""
    if workers > cores:
        workers, why = cores, f"the {cores} core(s) this process may use"
    if memory_per_run:
        available = available_memory()
        fit = max(1, available // int(memory_per_run))
        if workers > fit:
            workers = int(fit)
            why = (
                f"the memory: {fit} run(s) of about {gib(memory_per_run)} each fit in the "
                f"{gib(available)} available"
            )
    return workers, why


@contextlib.contextmanager
def _kept_environ() -> Iterator[None]:
    """:data:`THREAD_VARIABLES` of ``os.environ`` as they were before the block, after it."""
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    try:
        yield
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


@contextlib.contextmanager
def single_threaded_environment() -> Iterator[None]:
    """``os.environ`` with :data:`THREAD_VARIABLES` = 1 inside the block (restored after),
    for the processes started in it: a spawned process reads them before its first import.
    """
    with _kept_environ():
        os.environ.update(dict.fromkeys(THREAD_VARIABLES, "1"))
        yield


def single_threaded() -> None:
    """Limit this process to one thread per library from now on: the environment (for
    libraries loaded later) and the thread pools already loaded (threadpoolctl)."""
    from threadpoolctl import threadpool_limits

    for name in THREAD_VARIABLES:
        # numba read its variable at import; set later, its next compilation would raise
        # (its threads are running). Each run sets numba's threads itself (solver.threads).
        if not (name == "NUMBA_NUM_THREADS" and "numba" in sys.modules):
            os.environ[name] = "1"
    threadpool_limits(1)


def undo_malloc_trimming() -> None:
    """Give glibc's malloc back the thresholds that ``MALLOC_TRIM_THRESHOLD_`` took away.

    dask's nannies set that variable in their workers (``distributed.nanny.pre-spawn-
    environ``) to hand freed memory back to the system at once. Setting it also turns off
    glibc's dynamic mmap threshold, so that every array above 128 KiB is a fresh mmap
    that the kernel zeroes page by page: a run allocates such arrays at every step and
    takes 2.5 times as long (R = 40 and 80 spheres, 256 x 128). The values here are the
    ones the dynamic thresholds reach for such arrays (32 MiB, glibc's largest)."""
    if "MALLOC_TRIM_THRESHOLD_" not in os.environ or not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc
        return
    m_trim_threshold, m_mmap_threshold = -1, -3  # from glibc's malloc.h
    mallopt(m_mmap_threshold, 32 << 20)
    mallopt(m_trim_threshold, 64 << 20)


def prepare_worker() -> None:
    """Make this process a good place for runs: one thread per library, glibc's malloc
    thresholds back (idempotent: every run calls it, for workers started by others)."""
    single_threaded()
    undo_malloc_trimming()


def init_pool_worker() -> None:
    """Initializer of a :class:`ProcessPool` worker: one thread, and SIGINT/SIGTERM/SIGHUP
    ignored between runs.

    A run catches both signals itself while it runs (:class:`sandbox.signals.RunSignals`:
    it saves its state and stops; the handler it restores afterwards is this "ignore"),
    so a Ctrl-C on the terminal, a signal to the whole process group or one forwarded by
    the sweep (:meth:`ProcessPool.stop_runs`) stops every running run cleanly, and a
    repeated signal, or one that reaches an idle worker, changes nothing.
    """
    prepare_worker()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        signal.signal(signal.SIGHUP, signal.SIG_IGN)  # the sweep's process forwards a stop


class ProcessPool(ProcessPoolExecutor):
    """A local pool of ``workers`` (default, and at most: every core) fresh worker
    processes.

    Workers are started with "spawn" (not "fork": a fork would copy the thread pools and
    locks of the parent) when the first runs are submitted, with :data:`THREAD_VARIABLES`
    set to 1 in their environment; :func:`init_pool_worker` initialises each.
    """

    def __init__(self, workers: int | None = None):
        self.requested = workers
        """The workers asked for (None: every core); :attr:`workers` is at most the cores."""
        self.workers = worker_cap(workers)[0]
        super().__init__(
            max_workers=self.workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=init_pool_worker,
        )

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        # the pool starts a worker inside submit, when no idle one is left
        with single_threaded_environment():
            return super().submit(fn, *args, **kwargs)

    def stop_runs(self) -> None:
        """Ask every running run to stop (SIGTERM to the workers): each saves its state
        and returns its outcome as "pending". Idle workers ignore it; repeating it is
        harmless (a run that was still starting stops at the next one)."""
        # ProcessPoolExecutor keeps its processes in _processes (since Python 3.2)
        for process in list((getattr(self, "_processes", None) or {}).values()):
            with contextlib.suppress(ProcessLookupError, TypeError):
                os.kill(process.pid, signal.SIGTERM)


def capacity(executor: Executor, default: int | None = None) -> int:
    """How many runs ``executor`` runs at once: ``workers`` of the executors made here,
    ``_max_workers`` of the standard pools, the threads of a dask cluster; else
    ``default`` or the number of cores."""
    count = getattr(executor, "workers", None) or getattr(executor, "_max_workers", None)
    client = getattr(executor, "_client", None)  # distributed's ClientExecutor
    if count is None and client is not None and hasattr(client, "nthreads"):
        count = sum(client.nthreads().values())
    return max(1, int(count or default or default_workers()))


SCHEDULER_TIMEOUT = 10.0
"""Seconds a scheduler address has to answer with the dask protocol's greeting."""


def probe_scheduler(address: str, timeout: float = SCHEDULER_TIMEOUT) -> None:
    """Refuse (SceneError, naming the address) a ``tcp://host:port`` (or ``host:port``)
    that does not greet as a dask scheduler within ``timeout`` seconds: a dask listener
    sends its handshake first, as one message framed by two little-endian 64-bit counts
    (its bytes, then its frames); a web server, a database or a closed port does not
    (``distributed.Client`` would wait on them for minutes). Other schemes (tls://,
    ucx://) are left to ``distributed``."""
    import socket
    import struct
    import time

    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return
    host, _, port_text = (
        rest.rpartition(":") if ":" in rest.rsplit("]", 1)[-1] else (rest, "", "8786")
    )
    host = host.strip("[]")
    where = "--scheduler"
    if not host or not port_text.isdigit() or not 0 < int(port_text) < 65536:
        msg = f"{address!r} is not a scheduler address; give tcp://HOST:PORT (dask's 8786)"
        raise SceneError([msg], where)
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, int(port_text)), timeout=timeout) as sock:
            data = b""
            while len(data) < 16:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError
                sock.settimeout(left)
                chunk = sock.recv(16 - len(data))
                if not chunk:
                    break
                data += chunk
    except TimeoutError:
        msg = (
            f"{address} did not answer with the dask protocol within {timeout:g} s (it "
            "accepts connections but sends no dask greeting: is it the scheduler's port, "
            "not its dashboard's or another server's?)"
        )
        raise SceneError([msg], where) from None
    except OSError as err:
        msg = f"cannot reach the scheduler at {address}: {err.strerror or err}"
        raise SceneError([msg], where) from None
    if len(data) < 16:
        msg = f"{address} closed the connection without the dask protocol's greeting"
        raise SceneError([msg], where)
    size, frames = struct.unpack("<QQ", data)
    if not (16 <= size <= 1 << 26 and 1 <= frames <= 1 << 10):
        msg = f"{address} answers, but not with the dask protocol (its first bytes: {data!r})"
        raise SceneError([msg], where)


@contextlib.contextmanager
def dask_executor(scheduler: str | None = None, n_workers: int | None = None) -> Iterator[Executor]:
    """A dask.distributed executor: on the cluster at ``scheduler`` (``tcp://host:port``),
    or on a ``LocalCluster(n_workers, threads_per_worker=1, processes=True)`` started for
    the block and closed after it.

    Raises:
        SceneError: dask.distributed is not installed, or the scheduler cannot be reached.
    """
    try:
        import dask
        from distributed import Client, LocalCluster
    except ImportError:
        msg = "dask.distributed is not installed: pip install 'wrinkling-sandbox[dask]'"
        raise SceneError([msg], "--scheduler/--dask-workers") from None
    cluster = None
    if scheduler:
        probe_scheduler(scheduler)  # an address that is not a dask scheduler hangs Client
        try:
            client = Client(scheduler, timeout=30)
        except (OSError, TimeoutError, ValueError) as err:
            raise SceneError([f"cannot reach the scheduler: {err}"], scheduler) from None
    else:
        # the nannies set these in a worker's environment before they spawn it; dask's
        # default MALLOC_TRIM_THRESHOLD_ is left out (see undo_malloc_trimming)
        environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}) or {})
        environ.pop("MALLOC_TRIM_THRESHOLD_", None)
        environ.update(dict.fromkeys(THREAD_VARIABLES, 1))
        # the nannies live in this process and set those variables in its os.environ
        # too, for good: numba here would then refuse its next compilation
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}), _kept_environ():
            cluster = LocalCluster(
                n_workers=n_workers or default_workers(),
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        client = Client(cluster)
    try:
        client.run(prepare_worker)  # also the workers of a cluster started by others
        executor = client.get_executor(pure=False)  # every submit is a run: never deduplicate
        executor.workers = capacity(executor)
        yield executor
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
