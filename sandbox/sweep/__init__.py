"""Sweeps and ensembles: one file, many runs, one dataset with the parameters as dimensions.

::

    sandbox sweep experiments/quickstart_sweep.yaml                 # local process pool
    sandbox sweep experiments/quickstart_sweep.yaml --resume        # after an interruption
    sandbox sweep experiments/quickstart_sweep.yaml --dask-workers 8
    sandbox sweep experiments/quickstart_sweep.yaml --scheduler tcp://10.0.0.1:8786
    sandbox sweep experiments/quickstart_sweep.yaml --dry-run       # list the runs: .preview
    sandbox validate experiments/quickstart_sweep.yaml              # every run built; estimates

    import sandbox.sweep, xarray
    ds = sandbox.sweep.run("experiments/quickstart_sweep.yaml")    # the combined dataset
    ds.amplitude.sel(sigma_e=0.6)                                   # xarray.open_dataset too

A sweep file (YAML 1.2)::

    base: quickstart.yaml                 # scene file, relative to this file (or a mapping)
    set: {time.t_end: 2000}               # overrides of the base, as --set
    vary:                                 # Cartesian product of the values
      model.material.sigma_e: [0.2, 0.6, 1.0]
      geometry.radius: [40, 80]
      grid.shape: [[192, 96], [384, 192]]
    zip: [[geometry.radius, grid.shape]]  # radius and shape vary together
    repeat: 3                             # seeds 0, 1, 2: a seed dimension
    output: {path: out/my_sweep.nc}       # combined file; the runs go to out/my_sweep/

Key by key (keys without a default are required):

=================  ========================================================================
key                meaning; what is valid
=================  ========================================================================
``base``           the scene every run starts from: a scene file (relative to the sweep
                   file; for a mapping given to :func:`run`, to the current directory) or
                   an inline scene mapping. With ``set`` it must be a valid scene itself
                   (give varied keys a value there). Its ``output`` is replaced by the run's.
``set`` [none]     ``{dotted.key: value}`` overrides of the base, as ``--set``.
``vary`` [none]    ``{dotted.key: values}``: the runs are the Cartesian product of the
                   values. A key is a scene key (docs/guide/scenes.md): one of the
                   validated base scene, a parameter of its geometry, or any key with
                   which the scene validates; not ``output.*``, ``trackers.progress``
                   or ``solver.threads`` (the sweep sets them). Values: a non-empty list
                   without repeats, or ``{linspace: [a, b, n]}`` / ``{logspace: [a, b,
                   n]}`` (numpy's, so logspace takes base-10 exponents; kept to 12
                   significant digits).
``zip`` [none]     groups of keys of ``vary`` that vary together instead of crossed:
                   ``[[key1, key2], ...]``, at least two keys each, equal numbers of
                   values, each key in one group at most. Only the first key of a
                   group must not repeat a value (it is the dimension); the others
                   may (``[[model.material.sigma_e, geometry.radius]]``: several Σe
                   per radius).
``repeat`` [none]  n > 0: every point runs with ``initial.seed`` = 0 … n−1 (a ``seed``
                   dimension); needs ``initial.kind: random``, and no varied initial.seed.
``study`` [none]   the study of :mod:`sandbox.studies` the sweep is for (e.g.
                   ``wavelength``): stored in the combined file, whose report
                   ``sandbox report`` then draws.
``output.path``    the combined file, ending in ``.nc`` (relative to the current
                   directory, as scene outputs are); the runs go to the folder of the same
                   name without ``.nc``.
=================  ========================================================================

Every point's scene is the base + ``set`` + the point's values (+ ``initial.seed``, + the
run's ``output.path``, + ``trackers.progress: false``, + ``solver.threads: 1``) and is
validated with :func:`sandbox.config.validate` before any run starts; so
``model.material.kappa``, omitted, follows each point's sphere radius. All problems, of
the sweep file and of every point (``point {sigma_e: 0.2, radius: -40}: geometry.radius:
-40 must be > 0``), come in one :class:`~sandbox.config.SceneError`.

Dimensions and files: a varied key is a dimension named after its last part (``sigma_e``,
``radius``; the whole key with ``_`` where that part is shared, or the name of a variable),
its coordinate carries the dotted key in its ``key`` attribute; a zip group is one
dimension named after its first key, the others are coordinates along it; ``repeat`` adds
``seed`` last. A run's file is named after its values, ``sigma_e=0.2_radius=40_seed=0.nc``
(numbers as Python writes them, lists joined by ``x``, other characters replaced by ``-``),
the same on every rerun and when values are added. The combined file: :mod:`.combined`;
the run folder: :mod:`.folder`; statuses and resume rules: :mod:`.runner`.

On a dask cluster the workers need the sandbox installed and must see the run folder at
the same absolute path (a shared file system): each worker writes its runs' result files
and outcome records itself. A stopped sweep cancels the runs it handed to dask that have
not started; a ``--dask-workers`` LocalCluster closes with the sweep, which cuts its
running runs off (resumable from their last frame), while on a cluster of one's own
(``--scheduler``) they go on to their end and record their outcome (a ``--resume``
meanwhile finds their files locked and leaves them pending).

Reruns: a run folder that holds runs is continued only with ``resume`` (``--resume``),
else the sweep stops with exit status 2 and says so (as ``sandbox run`` does for an
existing output); ``--resume`` on a new sweep simply starts it. Resuming recomputes
nothing finished and continues interrupted runs from their last frame. A sweep file
edited by adding or removing values or seeds, or by raising ``time.t_end``, is the same
sweep; any other edit makes it a different one, whose runs never go into the folder (or
its combined file over the file) of the first.
"""

from __future__ import annotations

import os
import shlex
import signal
import sys
from collections.abc import Mapping
from concurrent.futures import Executor
from typing import IO, TYPE_CHECKING, Any

from ..locking import ResultLock
from .executors import ProcessPool, capacity
from .measures import STATUSES
from .spec import Coordinate, Point, Sweep, load

if TYPE_CHECKING:
    import xarray as xr
# folder, combined, runner and experiment are imported where used: ``sandbox validate``
# tells a sweep file from a scene (spec.is_sweep) without waiting for xarray or py-pde

__all__ = ["Coordinate", "Point", "Sweep", "combine", "load", "run"]


def run(
    sweep: str | os.PathLike | Mapping[str, Any] | Sweep,
    executor: Executor | None = None,
    *,
    workers: int | None = None,
    resume: bool = False,
    stream: IO[str] | None = None,
) -> xr.Dataset:
    """Run a sweep and return its combined dataset (in memory; the file is written and
    closed).

    Args:
        sweep: a sweep file, an inline sweep mapping, or a loaded :class:`Sweep`.
        executor: any ``concurrent.futures.Executor`` (e.g.
            ``distributed.Client(...).get_executor()``); default: a local process pool.
        workers: runs at a time (default: the pool's size, the cluster's threads, or the
            number of cores).
        resume: continue a sweep whose run folder holds runs (without it that is an
            error); nothing finished is recomputed.
        stream: where the progress goes (default: stderr).

    Raises:
        SceneError: a problem of the sweep, its points, its run folder or its output
            (one that cannot be written: the cause), found before any run.
        LockedError: another sweep writes the same combined file (through any of its
            names: :class:`~sandbox.locking.ResultLock`).
        Stopped: SIGINT/SIGTERM; the combined file holds what finished (the others
            pending), ``exit_status`` is 130 or 143.
    """
    from . import folder
    from .combined import check_owner

    spec = load(sweep)
    stream = sys.stderr if stream is None else stream
    folder.check_writable(spec)  # an output that cannot be written: the cause, before a run
    check_owner(spec)
    with ResultLock(spec.output, what="sweep", in_place=False):  # one sweep per output
        check_owner(spec)  # again under the lock: another sweep may have written it
        return _run_locked(spec, executor, workers, resume, stream)


def _run_locked(
    spec: Sweep, executor: Executor | None, workers: int | None, resume: bool, stream: IO[str]
) -> xr.Dataset:
    """:func:`run` under the lock of the combined file."""
    from ..experiment import Stopped
    from .combined import rebuild
    from .runner import drive

    if executor is None:
        with ProcessPool(workers) as pool:
            result = drive(
                spec, pool, pool.workers, resume=resume, stream=stream, describe="process pool"
            )
    else:
        describe = "dask" if type(executor).__module__.startswith("distributed") else ""
        result = drive(
            spec,
            executor,
            workers or capacity(executor),
            resume=resume,
            stream=stream,
            describe=describe,
        )
    ds = rebuild(spec)
    counts = {status: int((ds["status"] == status).sum()) for status in STATUSES}
    summary = ", ".join(f"{n} {status}" for status, n in counts.items() if n)
    print(f"sweep {spec.output}: wrote {spec.output}: {summary}", file=stream, flush=True)
    if result["failure"]:
        print(
            f"sweep {spec.output}: the executor failed ({result['failure']}); "
            f"{counts['pending']} run(s) left pending; --resume runs them",
            file=stream,
            flush=True,
        )
    if result["stopped"]:
        name = signal.Signals(result["stopped"]).name
        finished = len(spec.points) - counts["pending"]
        msg = (
            f"{name}: stopped the sweep; {finished} of {len(spec.points)} runs finished, the "
            f"others are pending (interrupted runs continue from their last frame); wrote "
            f"{spec.output}; continue with: sandbox sweep {shlex.quote(str(spec.source))} --resume"
        )
        raise Stopped(msg, 128 + int(result["stopped"]))
    return ds


def combine(sweep: str | os.PathLike | Mapping[str, Any] | Sweep) -> xr.Dataset:
    """Rebuild the combined dataset of a sweep from its run folder (a partial sweep's
    unfinished runs are "pending"), write it to ``output.path`` and return it."""
    from . import folder
    from .combined import rebuild

    spec = load(sweep)
    folder.check_writable(spec, run_folder=False)
    with ResultLock(spec.output, what="sweep", in_place=False):
        return rebuild(spec)
