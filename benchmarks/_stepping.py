"""The timing loop the per-step benchmarks share: the best of R runs of N steps of a
stepper, with the mean Krylov iterations per linear solve where the stiff solver solves
its systems by Krylov (``solver.basis.krylov``: sandbox/solvers/krylov.py)."""

from __future__ import annotations

import time
from typing import Any


def timed_steps(
    stepper: Any, state: Any, t: float, dt: float, steps: int, repeats: int, krylov: Any = None
) -> tuple[float, float, float]:
    """(ms per step of the fastest of ``repeats`` runs of ``steps`` steps, mean Krylov
    iterations per solve (nan without ``krylov``), the time reached)."""
    times, iterations, solves = [], 0, 0
    for _ in range(repeats):
        before = (krylov.iterations, krylov.solves) if krylov is not None else (0, 0)
        begin = time.perf_counter()
        t = stepper(state, t, t + steps * dt)
        times.append(time.perf_counter() - begin)
        if krylov is not None:
            iterations += krylov.iterations - before[0]
            solves += krylov.solves - before[1]
    mean = iterations / solves if solves else float("nan")
    return 1e3 * min(times) / steps, mean, t
