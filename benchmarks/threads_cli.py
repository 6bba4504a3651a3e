"""Threads through ``sandbox run`` against the Python path: ms per ETD1 step at 1 and 2 threads.

    python benchmarks/threads_cli.py [--threads 1,2] [--repeats 3] [--frames few,default]
                                     [--steps 20] [--max-load 0.15] [--patience 120]
                                     [--load N | --priority NICE] [--env K=V] [--skip PATH]

One scene (a sphere of R = 120 h at lmax 255: grid 512 × 256, spectral, Eq. (43) from
Table I, ``etd1`` at dt = 1, fixed steps), two paths:

- ``sandbox run``: whole processes, ``--threads N``, to t_end = 420 and to t_end = 20;
  the difference over 400 steps is the cost per step (set-up, imports and compilation
  cancel). ``--frames few`` saves 2 frames per run (``time.save_every`` = t_end),
  ``default`` 21 (t_end/20, the default: the frames cancel too). The runs get the
  environment this script was started in, plus ``--env`` (e.g. ``OMP_NUM_THREADS=1``);
- the Python path: the same scene's model and state in this process, an ``etd1`` stepper
  warmed 20 steps, then rounds of ``--steps`` steps under each count in turn
  (:func:`geometries.operators.threads.using`).

Each row gives the median and best per step, the speed-up (median at the first count /
median), and the CPU time per step of all the process's threads (a second thread that
computes adds to it; a pool that is not used leaves it at the wall time).

The machine is shared (2 cores here, other processes come and go), so every timed piece
records the *foreign load*: the CPU time the rest of the machine used meanwhile
(``/proc/stat`` minus the process's own), in cores. Each piece starts once the machine
has been quiet (under ``--max-load`` cores) for a second, waiting up to ``--patience``
seconds; a piece with more foreign load is timed again (up to 4 times), and its row
says the most the machine carried. A run that shares 2 cores with another busy process
loses most of its second thread's gain, on either path (``--load N`` starts N busy
loops, in sessions of their own, beside the runs to show it; ``--priority`` raises this
session above the others instead). Writes ``benchmarks/results/threads_cli.csv``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

from _results import write_rows

SHORT, LONG, DT = 20.0, 420.0, 1.0
SCENE = {
    "geometry": {"kind": "sphere", "radius": 120.0},
    "grid": {"shape": [512, 256], "method": "spectral"},
    "model": {
        "equation": "eq43",
        "material": {"kappa": 1 / 120, "eta": 0.329, "nu": 0.5, "c1": 0.0188, "sigma_e": 0.6},
    },
    "initial": {"kind": "random", "amplitude": 0.01, "seed": 2},
    "solver": {"name": "etd1", "dt": DT, "adaptive": False},
    "time": {"t_end": LONG},
}
RETRIES = 4
"""Times a piece is timed at most while the machine is busier than --max-load."""

_HZ = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100
_ENVIRON = dict(os.environ)
"""The environment this script was started in, for the runs: importing the sandbox here
sets variables (geometries.operators.threads) that a ``sandbox run`` from a shell sets
itself, or not."""


def _machine_busy() -> float:
    """CPU seconds the whole machine has been busy (every core; /proc/stat), NaN elsewhere."""
    try:
        with open("/proc/stat") as stream:
            fields = [int(v) for v in stream.readline().split()[1:9]]
    except OSError:
        return math.nan
    return (sum(fields) - fields[3] - fields[4]) / _HZ  # less idle and iowait


@dataclasses.dataclass(frozen=True)
class Sample:
    """One timed piece: wall and CPU seconds (all threads of the process), and the
    foreign load meanwhile (cores the rest of the machine kept busy)."""

    wall: float
    cpu: float
    load: float

    def minus(self, other: Sample, steps: float) -> Sample:
        """Per step of the ``steps`` that this piece took more than ``other``."""
        load = max(self.load, other.load)
        return Sample((self.wall - other.wall) / steps, (self.cpu - other.cpu) / steps, load)


def _cli_run(scene: Path, out: Path, threads: int, t_end: float, few: bool, env: dict) -> Sample:
    """One ``sandbox run`` process, timed whole."""
    command = [sys.executable, "-m", "sandbox.cli", "run", str(scene), "--threads", str(threads)]
    command += ["--set", f"time.t_end={t_end:g}", "-o", str(out), "--overwrite"]
    if few:
        command += ["--set", f"time.save_every={t_end:g}"]
    busy = _machine_busy()
    start = time.perf_counter()
    process = subprocess.Popen(
        command,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env={**_ENVIRON, **env},
        text=True,
    )
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    stderr = process.stderr.read()
    process.stderr.close()
    if status:
        raise RuntimeError(f"{' '.join(command)} failed:\n{stderr[-3000:]}")
    cpu = usage.ru_utime + usage.ru_stime
    return Sample(wall, cpu, (_machine_busy() - busy - cpu) / wall)


def wait_quiet(max_load: float, patience: float) -> float:
    """Wait (at most ``patience`` seconds) until the machine was busy less than
    ``max_load`` cores over one second; returns the last such load."""
    deadline = time.monotonic() + patience
    while True:
        busy, start = _machine_busy(), time.perf_counter()
        time.sleep(1.0)
        load = (_machine_busy() - busy) / (time.perf_counter() - start)
        if not load > max_load or time.monotonic() > deadline:
            return load


def _timed_again(measure, max_load: float, patience: float) -> Sample:
    """``measure()`` on a quiet machine (:func:`wait_quiet` first), again while the
    machine was busier than ``max_load`` meanwhile (at most :data:`RETRIES` times)."""
    for _ in range(RETRIES):
        wait_quiet(max_load, patience)
        sample = measure()
        if not sample.load > max_load:
            break
    return sample


def _log(path: str, count: int, sample: Sample) -> None:
    print(
        f"  {path}, {count} thread(s): {1e3 * sample.wall:.2f} ms/step "
        f"(CPU {1e3 * sample.cpu:.2f} ms), foreign load {sample.load:.2f}",
        file=sys.stderr,
        flush=True,
    )


def cli_rows(scene: Path, folder: Path, counts, args, env) -> list[dict]:
    """Per step through ``sandbox run``: the t_end = LONG process less the SHORT one."""
    rows = []
    for frames in args.frames.split(","):
        path = f"sandbox run ({frames} frames)"
        samples: dict[int, list[Sample]] = {c: [] for c in counts}
        for _ in range(args.repeats):
            for count in counts:

                def pair(count=count, few=frames == "few"):
                    out = folder / f"cli{count}.nc"
                    short = _cli_run(scene, out, count, SHORT, few, env)
                    long = _cli_run(scene, out, count, LONG, few, env)
                    return long.minus(short, (LONG - SHORT) / DT)

                sample = _timed_again(pair, args.max_load, args.patience)
                _log(path, count, sample)
                samples[count].append(sample)
        rows += _rows(path, samples, counts)
    return rows


def python_rows(counts, args) -> list[dict]:
    """Per step in this process: rounds of ``args.steps`` steps under each count in turn."""
    from geometries.operators import threads
    from sandbox.config import validate
    from sandbox.plan import make_plan
    from sandbox.solvers import registered

    path = "python, threads.using"
    built = make_plan(validate(SCENE))
    state = built.state
    with threads.using(counts[0]):
        stepper = registered()["etd1"](built.model).make_stepper(state, DT)
        reached = stepper(state, 0.0, SHORT)
    samples: dict[int, list[Sample]] = {c: [] for c in counts}
    for round_ in range(2 * args.repeats + 1):  # the first round warms every count
        for count in counts:

            def one_round(count=count):
                nonlocal reached
                busy, cpu = _machine_busy(), time.process_time()
                with threads.using(count):
                    start = time.perf_counter()
                    reached = stepper(state, reached, reached + args.steps * DT)
                    wall = time.perf_counter() - start
                cpu = time.process_time() - cpu
                load = (_machine_busy() - busy - cpu) / wall
                return Sample(wall / args.steps, cpu / args.steps, load)

            sample = _timed_again(one_round, args.max_load, args.patience)
            if round_:
                _log(path, count, sample)
                samples[count].append(sample)
    return _rows(path, samples, counts)


def _rows(path: str, samples: dict[int, list[Sample]], counts) -> list[dict]:
    def median(count, key):
        return statistics.median(getattr(s, key) for s in samples[count])

    one = median(counts[0], "wall")
    return [
        {
            "path": path,
            "threads": count,
            "ms_per_step": 1e3 * median(count, "wall"),
            "ms_per_step_best": 1e3 * min(s.wall for s in samples[count]),
            "speedup": one / median(count, "wall"),
            "cpu_ms_per_step": 1e3 * median(count, "cpu"),
            "foreign_load_max": max(s.load for s in samples[count]),
            "samples_ms": " ".join(f"{1e3 * s.wall:.2f}" for s in samples[count]),
        }
        for count in counts
    ]


@contextlib.contextmanager
def raised_priority(nice: int | None) -> Iterator[None]:
    """This session's CPU share above the other processes' (Linux: the nice value of its
    scheduler autogroup, which weighs it against other sessions, and of this process and
    its children within it; a negative value needs root), restored after. None: as is."""
    if nice is None:
        yield
        return
    group = Path("/proc/self/autogroup")
    before = group.read_text().split()[-1] if group.exists() else None
    own = os.getpriority(os.PRIO_PROCESS, 0)
    try:
        if before is not None:
            group.write_text(str(nice))
        os.setpriority(os.PRIO_PROCESS, 0, nice)
        yield
    finally:
        os.setpriority(os.PRIO_PROCESS, 0, own)
        if before is not None:
            group.write_text(before)


@contextlib.contextmanager
def busy_loops(n: int) -> Iterator[None]:
    """``n`` processes that spin on one core each, in sessions of their own (another
    user's load on the machine), ended after."""
    loop = [sys.executable, "-c", "while True: pass"]
    loops = [subprocess.Popen(loop, start_new_session=True) for _ in range(n)]  # other sessions
    try:
        yield
    finally:
        for loop in loops:
            loop.kill()
            loop.wait()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", default="1,2", help="thread counts (the first: the base)")
    parser.add_argument("--repeats", type=int, default=3, help="pairs of runs per count")
    parser.add_argument("--frames", default="few,default", help="few, default or both")
    parser.add_argument("--steps", type=int, default=20, help="steps per Python-path round")
    parser.add_argument("--max-load", type=float, default=0.15, help="foreign cores allowed")
    parser.add_argument(
        "--patience", type=float, default=120.0, help="seconds to wait for a quiet machine"
    )
    parser.add_argument("--load", type=int, default=0, help="busy loops beside the runs")
    parser.add_argument("--env", action="append", default=[], help="K=V for the CLI runs")
    parser.add_argument("--skip", choices=("cli", "python"), help="leave one path out")
    parser.add_argument(
        "--priority",
        type=int,
        metavar="NICE",
        help="run at this nice value, e.g. -15 (root), above the other processes of a "
        "shared machine (they then slow down instead of the runs; no waiting for quiet)",
    )
    args = parser.parse_args(argv)
    if args.load and args.priority is not None:
        parser.error("--load and --priority exclude each other (the loops would be outweighed)")
    if args.priority is not None or args.load:
        args.patience = 0.0  # the machine is not going to be quiet
    counts = [int(c) for c in args.threads.split(",")]
    env = dict(item.split("=", 1) for item in args.env)
    from geometries.operators.threads import available
    from sandbox.yamlio import dump_yaml

    print(f"{available()} cores; scene: sphere R = 120, 512 x 256 spectral, eq43, etd1 dt 1")
    rows = []
    with (
        tempfile.TemporaryDirectory() as folder,
        raised_priority(args.priority),
        busy_loops(args.load),
    ):
        scene = Path(folder) / "threads_cli.yaml"
        scene.write_text(dump_yaml(SCENE))
        if args.skip != "cli":
            rows += cli_rows(scene, Path(folder), counts, args, env)
        if args.skip != "python":
            rows += python_rows(counts, args)
    print(
        f"{'path':30s} {'threads':>7s} {'ms/step':>8s} {'best':>7s} {'speed-up':>8s} "
        f"{'CPU ms':>7s} {'load':>5s}"
    )
    for row in rows:
        row.update(busy_loops=args.load, priority=args.priority, env=" ".join(args.env))
        print(
            f"{row['path']:30s} {row['threads']:>7d} {row['ms_per_step']:>8.2f} "
            f"{row['ms_per_step_best']:>7.2f} {row['speedup']:>8.2f} "
            f"{row['cpu_ms_per_step']:>7.2f} {row['foreign_load_max']:>5.2f}"
        )
    write_rows(rows, "threads_cli.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
