"""Yardstick and transform floor: one ETD1 step of the full Eq. (43) on the sphere.

    python benchmarks/sphere_etd1_yardstick.py [--steps N] [--repeats R] [--lmax 127,255]
                                               [--threads T]

The yardstick keeps the spherical-harmonic coefficients a_lm between steps, in plain
numpy + ducc0, on ducc0's "F1" grid (n_theta = lmax + 1 rings, n_phi = 2 n_theta,
cell-centred in both angles) or its Gauss–Legendre "GL" grid (the rings at the Gauss
nodes):

    u  = synthesis(a),  Δu = synthesis(μ a),  (∂θ u, ∂φ u / sin θ) = synthesis_2d_deriv1(a) / R
    N  = −b u² − c u³ + Γ1[(∇u)² + 2uΔu] + Γ2[u(∇u)² + u²Δu]
    a' = e^{hσ} a + h φ1(hσ) analysis(N),    σ_l = −γ0 l(l+1)/R² − γ2 (l(l+1)/R²)² − a

(four transforms per step, e^{hσ} and hφ1 precomputed). Timed in the same process, each
the best over R rounds that take every variant in turn (a noisy machine slows all alike):

- ``yardstick_f1``: the numpy + ducc0 step on F1;
- ``floor_f1``, ``floor_gl``: the step's four transforms alone (two syntheses, the
  derivative synthesis, one analysis), on fixed inputs: what a step cannot do without;
- ``sandbox_f1``, ``sandbox_gl``: the sandbox's ``etd1`` (``make_stepper(state, dt)``, then
  ``stepper(state, t, t + n·dt)``) on the sphere grid with ``grid.nodes`` uniform (F1) and
  gauss_legendre (GL).

Everything runs with ``--threads`` threads (ducc0's nthreads, numba, BLAS; default 1).
The states after one step from the same initial data are compared (sandbox against the
yardstick on the same grid). Prints a table and writes
``benchmarks/results/sphere_etd1_yardstick.csv`` (``..._threads<T>.csv`` for T > 1).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

from _results import write_rows

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # reproducible timings on a shared machine

import ducc0
import numpy as np

RADIUS = 80.0
DT = 1.0
NODES = {"F1": "uniform", "GL": "gauss_legendre"}
"""ducc0's grid name → the sandbox's grid.nodes."""


def fig_s1() -> dict[str, float]:
    """Fig. S1: γ0, γ2, a, c of the figure; b, Γ1, Γ2 of Table I (κ = 1/80, ν = 0.5)."""
    kappa, nu = 1 / 80, 0.5
    return {
        "gamma0": -0.08,
        "gamma2": 1 / 12,
        "a": 0.0151,
        "b": 3 * (1 + nu) * kappa**3,
        "c": 0.0095,
        "Gamma1": (1 + nu) * kappa / 2,
        "Gamma2": (1 + nu) * kappa**2 / 2,
    }


class Yardstick:
    """ETD1 for Eq. (43) on ducc0's ``geometry`` grid; state = a_lm (m-major ordering)."""

    def __init__(
        self,
        lmax: int,
        radius: float,
        dt: float,
        coefficients: dict[str, float],
        geometry: str,
        nthreads: int,
    ):
        self.ntheta, self.nphi = lmax + 1, 2 * (lmax + 1)
        self.radius = radius
        self.sht = {
            "lmax": lmax,
            "mmax": lmax,
            "geometry": geometry,
            "phi0": math.pi / self.nphi,  # cell-centred azimuth, as the sandbox's grid
            "nthreads": nthreads,
        }
        self.shape = {"ntheta": self.ntheta, "nphi": self.nphi}
        degree = np.concatenate([np.arange(m, lmax + 1) for m in range(lmax + 1)])
        self.mu = -degree * (degree + 1.0) / radius**2  # eigenvalues of Δ
        k = coefficients
        self.k = k
        sigma = k["gamma0"] * self.mu - k["gamma2"] * self.mu**2 - k["a"]
        z = dt * sigma
        self.E = np.exp(z)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.phi1 = np.where(z != 0, dt * np.expm1(z) / z, dt)

    def analysis(self, maps: np.ndarray) -> np.ndarray:
        return ducc0.sht.experimental.analysis_2d(map=maps[None], spin=0, **self.sht)[0]

    def synthesis(self, alm: np.ndarray) -> np.ndarray:
        return ducc0.sht.experimental.synthesis_2d(alm=alm[None], spin=0, **self.sht, **self.shape)[
            0
        ]

    def derivatives(self, alm: np.ndarray) -> np.ndarray:
        return ducc0.sht.experimental.synthesis_2d_deriv1(alm=alm[None], **self.sht, **self.shape)

    def nonlinear(self, alm: np.ndarray) -> np.ndarray:
        k = self.k
        u = self.synthesis(alm)
        lap = self.synthesis(self.mu * alm)
        d = self.derivatives(alm)
        grad2 = (d[0] ** 2 + d[1] ** 2) / self.radius**2
        n = -k["b"] * u * u - k["c"] * u * u * u  # (u**3 calls pow: 100x slower)
        n += k["Gamma1"] * (grad2 + 2 * u * lap) + k["Gamma2"] * u * (grad2 + u * lap)
        return self.analysis(n)

    def step(self, alm: np.ndarray) -> np.ndarray:
        return self.E * alm + self.phi1 * self.nonlinear(alm)

    def transforms(self, alm: np.ndarray, lap_alm: np.ndarray, maps: np.ndarray) -> None:
        """The four transforms of a step alone, on fixed inputs (the floor)."""
        self.synthesis(alm)
        self.synthesis(lap_alm)
        self.derivatives(alm)
        self.analysis(maps)


def best_of_rounds(repeats: int, functions: dict) -> dict[str, float]:
    """Best time of each function over ``repeats`` rounds that call every one in turn."""
    best = dict.fromkeys(functions, math.inf)
    for _ in range(repeats):
        for name, function in functions.items():
            start = time.perf_counter()
            function()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def measure(lmax: int, steps: int, repeats: int, nthreads: int) -> dict[str, float]:
    import pde

    import geometries
    from sandbox.bench import fig_s1_coefficients
    from sandbox.models import SphereWrinklingPDE
    from sandbox.solvers import registered

    coefficients = fig_s1()
    expected = fig_s1_coefficients()
    for name, value in coefficients.items():  # the yardstick integrates the same equation
        assert math.isclose(value, expected[name], rel_tol=1e-12), (name, value, expected[name])
    model = SphereWrinklingPDE(**coefficients)
    functions, differences = {}, {}
    for geometry, nodes in NODES.items():
        yard = Yardstick(lmax, RADIUS, DT, coefficients, geometry, nthreads)
        grid = geometries.Sphere(RADIUS).make_grid((yard.nphi, yard.ntheta), nodes=nodes)
        # initial data: random band-limited field with saturated-pattern amplitude
        rng = np.random.default_rng(1)
        u0_maps = yard.synthesis(yard.analysis(rng.standard_normal((yard.ntheta, yard.nphi))))
        u0_maps *= 1.0 / np.std(u0_maps)
        u0_grid = np.ascontiguousarray(u0_maps.T)  # sandbox layout (θ1 = φ, θ2 = θ)
        alm0 = yard.analysis(u0_maps)

        # one step from the same data: do both give the same state?
        yard_state = yard.synthesis(yard.step(alm0)).T
        state = pde.ScalarField(grid, u0_grid.copy())
        stepper = registered()["etd1"](model).make_stepper(state, DT)
        stepper(state, 0.0, DT)
        differences[geometry] = float(
            np.linalg.norm(state.data - yard_state) / np.linalg.norm(yard_state)
        )

        def run_yardstick(yard=yard, alm0=alm0):
            alm = alm0
            for _ in range(steps):
                alm = yard.step(alm)
            return yard.synthesis(alm)

        def run_floor(yard=yard, alm0=alm0, maps=u0_maps):
            lap_alm = yard.mu * alm0
            for _ in range(steps):
                yard.transforms(alm0, lap_alm, maps)

        def run_sandbox(grid=grid, u0=u0_grid, stepper=stepper):
            stepper(pde.ScalarField(grid, u0.copy()), 0.0, steps * DT)

        if geometry == "F1":
            functions["yardstick_f1"] = run_yardstick
        functions[f"floor_{geometry.lower()}"] = run_floor
        functions[f"sandbox_{geometry.lower()}"] = run_sandbox
    for function in functions.values():  # warm-up (ducc0 plans, caches, numba kernels)
        function()
    best = best_of_rounds(repeats, functions)
    row = {"lmax": lmax, "shape": f"{2 * (lmax + 1)}x{lmax + 1}", "threads": nthreads}
    row.update({"steps": steps, "dt": DT})
    row.update({f"{name}_ms_per_step": 1e3 * t / steps for name, t in best.items()})
    row["ratio_sandbox_f1_over_yardstick_f1"] = best["sandbox_f1"] / best["yardstick_f1"]
    row["ratio_sandbox_f1_over_floor_f1"] = best["sandbox_f1"] / best["floor_f1"]
    row["ratio_sandbox_gl_over_floor_gl"] = best["sandbox_gl"] / best["floor_gl"]
    for geometry, difference in differences.items():
        row[f"one_step_relative_difference_{geometry.lower()}"] = difference
    row["same_state"] = all(d <= 1e-10 for d in differences.values())
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--lmax", default="127,255")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)
    from geometries.operators import threads

    with threads.using(args.threads):
        rows = [
            measure(int(l), args.steps, args.repeats, args.threads) for l in args.lmax.split(",")
        ]
    print(f"ETD1 step of Eq. (43), R = {RADIUS:g}, dt = {DT:g}, threads = {args.threads}")
    print(
        f"{'lmax':>5} {'yard F1':>8} {'floor F1':>9} {'floor GL':>9} {'ours F1':>8} {'ours GL':>8}"
        f" {'F1/yard':>8} {'F1/floor':>9} {'GL/floor':>9} {'1-step diff':>12}  (ms per step)"
    )
    for row in rows:
        flag = "" if row["same_state"] else "  <-- DIFFERENT (> 1e-10)"
        difference = max(
            row["one_step_relative_difference_f1"], row["one_step_relative_difference_gl"]
        )
        print(
            f"{row['lmax']:>5} {row['yardstick_f1_ms_per_step']:>8.3f} "
            f"{row['floor_f1_ms_per_step']:>9.3f} {row['floor_gl_ms_per_step']:>9.3f} "
            f"{row['sandbox_f1_ms_per_step']:>8.3f} {row['sandbox_gl_ms_per_step']:>8.3f} "
            f"{row['ratio_sandbox_f1_over_yardstick_f1']:>8.2f} "
            f"{row['ratio_sandbox_f1_over_floor_f1']:>9.2f} "
            f"{row['ratio_sandbox_gl_over_floor_gl']:>9.2f} {difference:>12.2e}{flag}"
        )
    suffix = "" if args.threads == 1 else f"_threads{args.threads}"
    write_rows(rows, f"sphere_etd1_yardstick{suffix}.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
