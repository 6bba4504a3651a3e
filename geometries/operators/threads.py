"""How many threads the operators of a run use: one setting for ducc0, FFTs, numba and BLAS.

The operator families compute with four thread pools: ducc0's spherical-harmonic
transforms (``nthreads`` per call), scipy's FFTs (``workers`` per call), numba's parallel
kernels (finite volumes, the per-mode products of the θ1-mode eigenbases, the fused
pointwise terms; ``numba.set_num_threads``) and the BLAS libraries that numpy and scipy
load (threadpoolctl). :func:`using` sets all of them for a block and restores them after;
the families read :func:`count` at every call, so a grid built before the block computes
with the setting in force when it computes. Outside a block each library keeps its own
default: one thread for ducc0 and the FFTs (as the operators ran before the setting
existed), numba's and the BLAS' pools as they are (every core unless limited).

numba cannot start more threads than ``NUMBA_NUM_THREADS``, which it fixes at its import
(the cores of the machine, 1 in the workers of a sweep): a larger count is capped there
for numba's kernels only. ducc0 likewise caps ``nthreads`` at the size of its thread
pool, which it fixes at its first transform from ``DUCC0_NUM_THREADS``, else
``OMP_NUM_THREADS``, else the cores: this module sets ``DUCC0_NUM_THREADS`` to every core
where it is unset, so that an ``OMP_NUM_THREADS=1`` in the environment (a cluster's
default, a sweep worker's) does not run the transforms of ``--threads 2`` on one thread
in silence (numba does not read it; threadpoolctl raises the BLAS'); one that is set stays
in force. :func:`in_force` reports what each library can run.

Every parallel piece splits its work so that each number is computed by one thread in a
fixed order (rings and m of ducc0's transforms, lines of the FFTs, θ1 columns and modes
of the kernels), so results do not depend on the count
(tests/test_threads.py). The setting belongs to the thread that made it (a run in a
worker thread of its own sets its own).
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["AUTO", "available", "count", "ducc0_threads", "in_force", "resolve", "using"]

AUTO = "auto"
"""The setting that means every core this process may use (:func:`available`)."""

# numba's OpenMP threads (GNU libgomp) spin 300 000 times after each kernel before they
# sleep: on a machine with as many cores as threads they take the cores from ducc0's and
# the FFTs' threads, which start next (a 2-thread sphere step took 1.5x as long). Read
# when libgomp starts, at numba's first parallel kernel, which this module precedes.
os.environ.setdefault("GOMP_SPINCOUNT", "10000")

_local = threading.local()  # .count: the setting of this thread (1 where none was made)


def available() -> int:
    """The cores this process may use: ``os.process_cpu_count()`` (Python ≥ 3.13), else
    the CPU affinity ``os.sched_getaffinity(0)`` where the platform has one, else
    ``os.cpu_count()``."""
    counter = getattr(os, "process_cpu_count", None)
    if counter is not None:
        cores = counter()
    elif hasattr(os, "sched_getaffinity"):
        cores = len(os.sched_getaffinity(0))
    else:
        cores = os.cpu_count()
    return max(1, cores or 1)


# ducc0 sizes its pool once, at its first parallel call, from DUCC0_NUM_THREADS or else
# OMP_NUM_THREADS: with OMP_NUM_THREADS=1 inherited, nthreads=2 ran the transforms on one
# thread (`sandbox run --threads 2` at lmax 255: 15.95 ms per step, 16.05 at 1 thread).
# Set before ducc0's first transform, which this module precedes (the families import it).
os.environ.setdefault("DUCC0_NUM_THREADS", str(available()))


def resolve(value: Any) -> int:
    """The thread count of a setting: a positive integer, or ``"auto"`` (every core).

    Raises:
        ValueError: naming the value and what is valid.
    """
    if value == AUTO:
        return available()
    if isinstance(value, int) and not isinstance(value, bool) and value >= 1:
        return value
    msg = f"{value!r} is not valid; use a positive integer or {AUTO!r} (every core)"
    raise ValueError(msg)


def count() -> int:
    """The threads the operators of this thread use now (1 outside :func:`using`)."""
    return getattr(_local, "count", 1)


@contextlib.contextmanager
def using(threads: Any) -> Iterator[int]:
    """Inside the block ducc0, the FFTs, numba and the BLAS use ``threads`` (a positive
    integer or ``"auto"``); yields the count. Nested blocks restore the outer setting."""
    import numba
    import scipy.linalg  # noqa: F401  (loads scipy's BLAS, so that threadpoolctl sees it)
    from threadpoolctl import threadpool_limits

    threads = resolve(threads)
    saved, saved_numba = count(), numba.get_num_threads()
    with threadpool_limits(limits=threads):
        _local.count = threads
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        try:
            yield threads
        finally:
            _local.count = saved
            numba.set_num_threads(saved_numba)


def ducc0_threads() -> int:
    """The threads ducc0's transforms run on now: :func:`count`, capped at the size of
    ducc0's thread pool (``ducc0.misc.thread_pool_size``)."""
    import ducc0

    return min(count(), int(ducc0.misc.thread_pool_size()))


def in_force() -> dict[str, Any]:
    """The threads each library would use now: ``operators`` (the setting the operator
    families pass to ducc0 and the FFTs, :func:`count`), ``ducc0`` (what ducc0 runs of it,
    :func:`ducc0_threads`), ``numba`` (``numba.get_num_threads``) and ``blas`` (the
    distinct ``num_threads`` of the BLAS libraries threadpoolctl finds loaded)."""
    import numba
    from threadpoolctl import threadpool_info

    blas = sorted(
        {int(lib["num_threads"]) for lib in threadpool_info() if lib["user_api"] == "blas"}
    )
    return {
        "operators": count(),
        "ducc0": ducc0_threads(),
        "numba": numba.get_num_threads(),
        "blas": blas,
    }
