"""Yardstick: one ETD1 step of the full Eq. (43) on the sphere in plain numpy + ducc0.

    python benchmarks/sphere_etd1_yardstick.py [--steps N] [--lmax 127,255]

The yardstick keeps the spherical-harmonic coefficients a_lm between steps, on ducc0's
"F1" grid (n_theta = lmax + 1 rings, n_phi = 2 n_theta, cell-centred in both angles):

    u  = synthesis(a),  Δu = synthesis(μ a),  (∂θ u, ∂φ u / sin θ) = synthesis_2d_deriv1(a) / R
    N  = −b u² − c u³ + Γ1[(∇u)² + 2uΔu] + Γ2[u(∇u)² + u²Δu]
    a' = e^{hσ} a + h φ1(hσ) analysis(N),    σ_l = −γ0 l(l+1)/R² − γ2 (l(l+1)/R²)² − a

(four transforms per step, e^{hσ} and hφ1 precomputed). It is timed against the sandbox's
``etd1`` (``registered()["etd1"](model).make_stepper(state, dt)``, then ``stepper(state, t,
t + n·dt)`` over n steps) in the same process, both with ducc0 on one thread, and the
states after one step from the same initial data are compared. Prints a table and writes
``benchmarks/results/sphere_etd1_yardstick.csv``.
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
NTHREADS = 1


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
    """ETD1 for Eq. (43) on the F1 grid; state = a_lm (ducc0 ordering, m-major)."""

    def __init__(self, lmax: int, radius: float, dt: float, coefficients: dict[str, float]):
        self.ntheta, self.nphi = lmax + 1, 2 * (lmax + 1)
        self.radius = radius
        self.sht = {
            "lmax": lmax,
            "mmax": lmax,
            "geometry": "F1",
            "phi0": math.pi / self.nphi,  # cell-centred azimuth, as the sandbox's grid
            "nthreads": NTHREADS,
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

    def nonlinear(self, alm: np.ndarray) -> np.ndarray:
        k = self.k
        u = self.synthesis(alm)
        lap = self.synthesis(self.mu * alm)
        d = ducc0.sht.experimental.synthesis_2d_deriv1(alm=alm[None], **self.sht, **self.shape)
        grad2 = (d[0] ** 2 + d[1] ** 2) / self.radius**2
        n = -k["b"] * u * u - k["c"] * u * u * u  # (u**3 calls pow: 100x slower)
        n += k["Gamma1"] * (grad2 + 2 * u * lap) + k["Gamma2"] * u * (grad2 + u * lap)
        return self.analysis(n)

    def step(self, alm: np.ndarray) -> np.ndarray:
        return self.E * alm + self.phi1 * self.nonlinear(alm)


def best_of(repeats: int, function) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def measure(lmax: int, steps: int, repeats: int) -> dict[str, float]:
    import pde

    import geometries
    from sandbox.bench import fig_s1_coefficients
    from sandbox.models import SphereWrinklingPDE
    from sandbox.solvers import registered

    coefficients = fig_s1()
    expected = fig_s1_coefficients()
    for name, value in coefficients.items():  # the yardstick integrates the same equation
        assert math.isclose(value, expected[name], rel_tol=1e-12), (name, value, expected[name])
    yard = Yardstick(lmax, RADIUS, DT, coefficients)
    grid = geometries.Sphere(RADIUS).make_grid((yard.nphi, yard.ntheta))
    model = SphereWrinklingPDE(**coefficients)

    # initial data: random band-limited field with saturated-pattern amplitude
    rng = np.random.default_rng(1)
    u0_maps = yard.synthesis(yard.analysis(rng.standard_normal((yard.ntheta, yard.nphi))))
    u0_maps *= 1.0 / np.std(u0_maps)
    u0_grid = np.ascontiguousarray(u0_maps.T)  # sandbox layout (θ1 = φ, θ2 = θ)

    # --- one step from the same data: do both give the same state? ---------------------------
    alm1 = yard.step(yard.analysis(u0_maps))
    yard_state = yard.synthesis(alm1).T
    state = pde.ScalarField(grid, u0_grid.copy())
    stepper = registered()["etd1"](model).make_stepper(state, DT)
    stepper(state, 0.0, DT)
    difference = float(np.linalg.norm(state.data - yard_state) / np.linalg.norm(yard_state))

    # --- timings over n steps -----------------------------------------------------------------
    def run_yardstick():
        alm = yard.analysis(u0_maps)
        for _ in range(steps):
            alm = yard.step(alm)
        return yard.synthesis(alm)

    def run_sandbox():
        field = pde.ScalarField(grid, u0_grid.copy())
        stepper(field, 0.0, steps * DT)

    run_yardstick()  # warm-up (ducc0 plans, caches)
    run_sandbox()
    t_yard = best_of(repeats, run_yardstick)
    t_sandbox = best_of(repeats, run_sandbox)
    return {
        "lmax": lmax,
        "shape": f"{yard.nphi}x{yard.ntheta}",
        "steps": steps,
        "dt": DT,
        "yardstick_ms_per_step": 1e3 * t_yard / steps,
        "sandbox_ms_per_step": 1e3 * t_sandbox / steps,
        "ratio_sandbox_over_yardstick": t_sandbox / t_yard,
        "one_step_relative_difference": difference,
        "same_state": difference <= 1e-10,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--lmax", default="127,255")
    args = parser.parse_args(argv)
    rows = [measure(int(l), args.steps, args.repeats) for l in args.lmax.split(",")]
    header = (
        f"{'lmax':>5} {'shape':>9} {'yardstick ms/step':>18} {'sandbox ms/step':>16} "
        f"{'sandbox/yardstick':>18} {'1-step rel. diff':>17}"
    )
    print(f"ETD1 step of Eq. (43), R = {RADIUS:g}, dt = {DT:g}, ducc0 nthreads = {NTHREADS}")
    print(header)
    for row in rows:
        flag = "" if row["same_state"] else "  <-- DIFFERENT (> 1e-10)"
        print(
            f"{row['lmax']:>5} {row['shape']:>9} {row['yardstick_ms_per_step']:>18.3f} "
            f"{row['sandbox_ms_per_step']:>16.3f} {row['ratio_sandbox_over_yardstick']:>18.2f} "
            f"{row['one_step_relative_difference']:>17.2e}{flag}"
        )
    write_rows(rows, "sphere_etd1_yardstick.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
