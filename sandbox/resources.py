"""What a scene will need, estimated before it starts: memory, disk, steps and frames.

The limits keep a typing error (a grid of 10⁵ × 10⁵, dt = 1e-12, save_every = 1e-9)
from becoming a frozen machine or a full disk: validation compares the estimates with
the machine and refuses, with the numbers, what cannot fit.

Memory (:func:`memory_estimate`), per grid point of the (n1, n2) grid, in float64 words:
the state, the stages and transforms of a step and the statistics of a frame
(:data:`WORK_ARRAYS`), and the per-dt functions of hL that the solvers cache (16 step
sizes × up to 6 arrays); grids whose Laplacian is block diagonal in θ1 modes (the
spectral torus, finite volumes on surfaces of revolution) add the blocks and their
eigenvectors, (n1/2 + 1) · n2² words each, :data:`BLOCK_COPIES` times. Measured peak
resident memory (``benchmarks/memory.py``, six scenes up to the 1024 × 256 torus) stays
below the estimate.
"""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path
from typing import Any

WORK_ARRAYS = 48
"""Grid-sized float64 arrays a step and a frame need at most (states, stages, transforms,
gradients, statistics), with headroom."""
CACHED_FUNCTIONS = 16 * 6
"""Grid-sized arrays of φ-functions the solvers keep (16 step sizes × 6 arrays)."""
BLOCK_COPIES = 10
"""float64 copies of the θ1-mode blocks alive at the peak: the complex blocks (2), their
symmetrised real form, the eigenvectors and their transposes, LAPACK's workspace
(measured: 7.6 on the 1024 × 256 torus)."""
BASELINE_BYTES = 250 * 2**20
"""The interpreter with numpy, numba, scipy, xarray and py-pde loaded (measured 230 MiB)."""

MAX_STEPS = 10**9
"""Most fixed steps a run may ask for (t_end / dt)."""
MAX_FRAMES = 100_000
"""Most frames a run may save (t_end / save_every)."""
MAX_POINTS_PER_AXIS = 1 << 16
"""Most grid points along one axis."""
MAX_RUNS = 10_000
"""Most runs a sweep may have unless its user confirms more (``sandbox sweep --yes``, or
``--max-runs N``; :func:`sandbox.sweep.load`'s ``max_runs``)."""
LIMIT_RUNS = 1_000_000
"""Most runs a sweep may have at all (each point is validated and kept in memory; a
larger study is several sweeps)."""
MAX_STAGES = 10_000
"""Most stages a continuation may have (each is a model built and checked, and a run)."""
SECONDS_PER_POINT_STEP = 1.5e-6
"""Wall time of one step per grid point on one core, for estimates: measured 0.6 to
1.7 µs (ETDRK2 and ETDRK4; plane, sphere and torus spectral, sphere fd; 128² to 256 × 96
grids, set-up included) on a 2-core machine; it is a rough guide."""


MESH_FACTOR_WORDS = 400
"""Words per vertex of the complex sparse LU of a shifted mesh Laplacian (measured: 131
complex entries, 262 words, a vertex on an icosphere of 10242 vertices), with room."""


def memory_estimate(shape: tuple[int, int], method: str, kind: str | None) -> int:
    """Bytes a run on a grid of ``shape`` needs at most (see the module docstring).

    Spectral spheres and planes have a diagonal Laplacian; every other grid (the
    spectral torus, finite volumes) is counted with θ1-mode blocks; a mesh's vertices
    (shape (n,)) with the sparse LU of the implicit solve, about MESH_FACTOR_WORDS a vertex."""
    if len(shape) == 1:
        per_vertex = WORK_ARRAYS + CACHED_FUNCTIONS + MESH_FACTOR_WORDS
        return BASELINE_BYTES + 8 * int(shape[0]) * per_vertex
    n1, n2 = (int(n) for n in shape)
    words = n1 * n2 * (WORK_ARRAYS + CACHED_FUNCTIONS)
    if method == "fd" or kind not in ("sphere", "plane"):
        words += BLOCK_COPIES * (n1 // 2 + 1) * n2 * n2
    return BASELINE_BYTES + 8 * words


def machine_memory() -> int:
    """Bytes of memory this process may use: physical memory, or a smaller cgroup limit."""
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    for limit_file in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(limit_file).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            total = min(total, int(text))
    return total


def file_estimate(shape: tuple[int, int], frames: int) -> int:
    """Bytes of a result file of ``frames`` float64 frames on a grid of ``shape``."""
    return 8 * math.prod(int(n) for n in shape) * (frames + 2) + 64 * 1024


def free_disk(path: str | os.PathLike) -> int:
    """Free bytes on the file system that holds ``path`` (or its nearest existing folder).

    Ask it only for a folder that can be written (:mod:`sandbox.outputs`): a pseudo file
    system such as /proc reports 0 bytes free, which is not a full disk."""
    folder = Path(path).absolute()
    while not os.path.exists(folder) and folder != folder.parent:
        folder = folder.parent
    return shutil.disk_usage(folder).free


def steps_estimate(scene: Any) -> float | None:
    """Steps a run of a scene (:class:`sandbox.scene.Scene`) takes to time.t_end:
    t_end / dt for fixed steps, t_end / dt_max for adaptive ones with a finite dt_max
    (at least), None where adaptive steps are not bounded (not estimated)."""
    solver, t_end = scene.solver, float(scene.time.t_end)
    if solver.adaptive is True:
        dt_max = float(solver.dt_max)
        return t_end / dt_max if dt_max < float("inf") else None
    return t_end / float(solver.dt)


def seconds_estimate(shape: tuple[int, int], steps: float) -> float:
    """Wall time of ``steps`` steps on a grid of ``shape`` on one core (rough:
    :data:`SECONDS_PER_POINT_STEP`)."""
    n1, n2 = (int(n) for n in shape)
    return steps * n1 * n2 * SECONDS_PER_POINT_STEP


def available_memory() -> int:
    """Bytes of memory free for new processes now: MemAvailable of /proc/meminfo (never
    more than :func:`machine_memory`), else :func:`machine_memory`."""
    total = machine_memory()
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return min(total, int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    return total


def gib(n_bytes: float) -> str:
    """A byte count in GiB (or MiB below 1 GiB), for messages."""
    return f"{n_bytes / 2**30:.1f} GiB" if n_bytes >= 2**30 else f"{n_bytes / 2**20:.0f} MiB"
