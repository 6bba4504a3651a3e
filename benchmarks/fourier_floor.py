"""Transform floor of an ETD1 step on the FFT grids: the Fig. S2 torus (Eq. 34) and the plane.

    python benchmarks/fourier_floor.py [--steps N] [--repeats R] [--threads T]
                                       [--scenes torus_512,torus_1024,plane_256]

The floor of a step is what it cannot do without, timed alone on fixed inputs of the
right shapes with the same kernels and thread counts:

- torus (Eq. 34 in the θ1-mode eigenbasis of Δ): the per-mode products of the basis'
  backward and forward transforms (even and odd halves, the kernel the basis uses, or
  numpy's batched BLAS product where that is faster), the real FFTs along θ1 between the
  modes and the grid, the 2-D FFTs of the covariant gradient (one forward, two inverse)
  and of the divergence of the flux (two forward, one inverse);
- plane (Eq. 43 with Fig. S1's coefficients, Γ terms included, in the 2-D FFT basis): the
  inverse FFTs of u, Δu and the two components of ∇u, the forward FFT of N.

Against it the sandbox's ``etd1`` step (``make_stepper``, 20 steps from band-limited random
data of RMS 0.5, then ``stepper(state, t, t + n·dt)`` going on from there, as in
``per_step.py``). Every number is the best over R rounds that take each variant in turn. Prints a
table and writes ``benchmarks/results/fourier_floor.csv`` (``..._threads<T>.csv`` for T > 1).
"""

from __future__ import annotations

import argparse
import os
import sys

from _results import write_rows
from _warm import warm_etd1

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # reproducible timings on a shared machine

import numpy as np
import scipy.fft
from sphere_etd1_yardstick import best_of_rounds, fig_s1

DT = 1.0
SCENES = {
    "torus_512": ("torus", {"R1": 80.0, "R2": 16.0}, (512, 128)),
    "torus_1024": ("torus", {"R1": 160.0, "R2": 32.0}, (1024, 256)),
    "plane_256": ("plane", {"Lx": 290.0, "Ly": 290.0}, (256, 256)),
}
"""name → (geometry, parameters, shape); the 1024 × 256 torus is the 512 × 128 one doubled."""


def _torus_floor(grid, workers: int):
    """One Eq. (34) step's transforms on the spectral torus, alone, in the step's order: the
    four eigenvector sets do not fit in the caches together (apart they would)."""
    from geometries.operators.base import _per_mode_into

    n1, n2 = grid.shape
    modes, half = n1 // 2 + 1, n2 // 2
    rng = np.random.default_rng(0)
    matrices = [rng.standard_normal((modes, half, half)) for _ in range(4)]  # Q, Qᵀ per half
    coefficients = rng.standard_normal((modes, n2)) + 1j * rng.standard_normal((modes, n2))
    out = np.empty_like(coefficients)
    u = rng.standard_normal(grid.shape)
    spectrum = scipy.fft.rfft2(u)

    def step():
        _per_mode_into(matrices[0], coefficients, 0, out)  # backward: coefficients → modes
        _per_mode_into(matrices[1], coefficients, half, out)
        scipy.fft.irfft(out, n1, axis=0, workers=workers)  # modes → grid
        scipy.fft.rfft2(u, workers=workers)  # the covariant gradient
        for _ in range(2):
            scipy.fft.irfft2(spectrum, s=grid.shape, workers=workers)
        for _ in range(2):  # the divergence of the flux
            scipy.fft.rfft2(u, workers=workers)
        scipy.fft.irfft2(spectrum, s=grid.shape, workers=workers)
        modes_grid = scipy.fft.rfft(u, axis=0, workers=workers)  # forward: grid → modes
        _per_mode_into(matrices[2], modes_grid, 0, out)
        _per_mode_into(matrices[3], modes_grid, half, out)

    return step


def _plane_floor(grid, workers: int):
    """One Eq. (43) step's transforms on the spectral plane, alone."""
    u = np.random.default_rng(0).standard_normal(grid.shape)
    spectrum = scipy.fft.rfft2(u)

    def step():
        for _ in range(4):  # u, Δu, ∂1u, ∂2u
            scipy.fft.irfft2(spectrum, s=grid.shape, workers=workers)
        scipy.fft.rfft2(u, workers=workers)  # N

    return step


def measure(name: str, steps: int, repeats: int, threads_count: int) -> dict:

    import geometries
    from sandbox.bench import TORUS_S2
    from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE

    kind, parameters, shape = SCENES[name]
    geometry = geometries.get(kind, **parameters)
    grid = geometry.make_grid(shape)
    if kind == "torus":
        model = SurfaceWrinklingPDE(geometry, **TORUS_S2)
        floor = _torus_floor(grid, threads_count)
    else:
        model = SphereWrinklingPDE(**fig_s1())
        floor = _plane_floor(grid, threads_count)
    state, stepper, start = warm_etd1(grid, model, DT)
    reached = [start]

    def sandbox():  # the main sequence goes on (as in a run: no restart between the calls)
        reached[0] = stepper(state, reached[0], reached[0] + steps * DT)

    def floor_steps():
        for _ in range(steps):
            floor()

    functions = {"sandbox": sandbox, "floor": floor_steps}
    for function in functions.values():  # warm-up
        function()
    best = {k: 1e3 * t / steps for k, t in best_of_rounds(repeats, functions).items()}
    row = {"scene": name, "shape": f"{shape[0]}x{shape[1]}", "threads": threads_count}
    row.update(steps=steps, sandbox_ms_per_step=best["sandbox"], floor_ms=best["floor"])
    row["ratio_sandbox_over_floor"] = best["sandbox"] / best["floor"]
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--scenes", default=",".join(SCENES))
    args = parser.parse_args(argv)
    from geometries.operators import threads

    with threads.using(args.threads):
        rows = [measure(s, args.steps, args.repeats, args.threads) for s in args.scenes.split(",")]
    print(f"ETD1 step against its transforms, threads = {args.threads} (ms per step)")
    print(f"{'scene':12s} {'floor':>8s} {'sandbox':>8s} {'ratio':>6s}")
    for row in rows:
        print(
            f"{row['scene']:12s} {row['floor_ms']:>8.3f} {row['sandbox_ms_per_step']:>8.3f} "
            f"{row['ratio_sandbox_over_floor']:>6.2f}"
        )
    suffix = "" if args.threads == 1 else f"_threads{args.threads}"
    write_rows(rows, f"fourier_floor{suffix}.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
