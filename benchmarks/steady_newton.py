"""Newton–Krylov steady states with the two-level preconditioner against the linear part's
shifted inverse (issue 21, Performance): Newton iterations, Krylov iterations per step,
preconditioner builds and their time, total time, on one thread.

Cases (Table I material, η = 0.329, ν = 0.5, c1 = 0.0188, Σe = 0.6, Eq. 43):

- ``quickstart``: experiments/quickstart.yaml (R = 40 h, 192 × 96) integrated to t = 4000
  from its random start (the state of issue 21's failure);
- ``quickstart-hexagons``: the same scene from ``initial.kind: hexagons``, t = 4000;
- ``r80``: R = 80 h on 576 × 288 from ``initial.kind: hexagons`` integrated to t = 2000.

The time integrations (``sandbox run``: etdrk2, adaptive, rtol 1e-3) are timed
separately. The baseline (M = (L − s)^{-1}) runs in the same process after the new one;
it stops after two Newton steps in a row at GMRES's 600-iteration cap.

With ``--eigenvalues K`` the K leading eigenvalues of the new solve's state are computed
by both eigensolvers of :mod:`sandbox.steady.stability` in the same run (Davidson needs
Gauss–Legendre rings: ``--nodes gauss_legendre``): seconds, products with J and the
largest difference of the eigenvalues.

    python benchmarks/steady_newton.py [--cases quickstart r80] [--baseline-iterations 25]
        [--globalisation auto|line_search|pseudo_transient] [--no-baseline]
        [--nodes uniform|gauss_legendre] [--eigenvalues K]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
QUICKSTART = ROOT / "experiments" / "quickstart.yaml"
CAP, CAPPED = 600, 2
"""A solve stops after CAPPED Newton steps in a row at GMRES's CAP iterations."""
CASES = {
    "quickstart": ([], 4000.0),
    "quickstart-hexagons": (["initial.kind=hexagons", "initial.amplitude=1.0"], 4000.0),
    "r80": (
        [
            "geometry.radius=80",
            "model.material.kappa=0.0125",
            "grid.shape=[576, 288]",
            "initial.kind=hexagons",
            "initial.amplitude=1.0",
        ],
        2000.0,
    ),
}


def guess(name: str, folder: Path, nodes: str = "uniform"):
    """(model, time-integrated state, seconds of the integration) of a case: ``sandbox run``
    of the quickstart scene with the case's overrides (one thread), its last frame."""
    import xarray as xr

    from geometries.fields import SurfaceScalarField
    from sandbox.config import load_scene
    from sandbox.plan import make_plan

    overrides, t_end = CASES[name]
    overrides = [*overrides, f"time.t_end={t_end}", "trackers.steady_state.tol=1e-12"]
    overrides.append(f"grid.nodes={nodes}")
    path = folder / f"{name}.nc"
    command = [sys.executable, "-m", "sandbox.cli", "run", str(QUICKSTART), "-o", str(path)]
    command += [arg for o in overrides for arg in ("--set", o)]
    started = time.perf_counter()
    subprocess.run([*command, "--threads", "1", "--overwrite"], check=True, capture_output=True)
    seconds = time.perf_counter() - started
    plan = make_plan(load_scene(QUICKSTART, overrides, steady=True))
    with xr.open_dataset(path) as ds:
        u = np.asarray(ds["u"].isel(time=-1).values, dtype=float)
    return plan.model, SurfaceScalarField(plan.grid, u), seconds


def newton(model, state, *, baseline: bool, max_iterations: int, globalisation: str) -> dict:
    """One Newton solve; the preconditioner builds are counted and timed."""
    from sandbox import steady
    from sandbox.steady import newton as newton_module
    from sandbox.steady import preconditioner
    from sandbox.steady.system import SteadySystem

    builds: list[tuple[int, float]] = []
    krylov: list[int] = []
    original_build = preconditioner.build
    original_hook = SteadySystem.preconditioner
    original_solve = newton_module.bordered_solve

    def counted_solve(*args, **kwargs):
        solved = original_solve(*args, **kwargs)
        krylov.append(solved.iterations)
        if krylov[-CAPPED:] == [CAP] * CAPPED:
            msg = f"{CAPPED} Newton steps in a row at GMRES's {CAP}-iteration cap: stopped"
            raise steady.NewtonError(msg, [math.nan])
        return solved

    newton_module.bordered_solve = counted_solve

    def counted(*args, **kwargs):
        built = original_build(*args, **kwargs)
        if built is not None:
            builds.append((built.size, built.seconds))
        return built

    preconditioner.build = counted
    if baseline:
        SteadySystem.preconditioner = lambda self, u, shift=None, tol=None: self.shifted_inverse(
            shift
        )
    started, cpu_started = time.perf_counter(), time.process_time()
    try:
        result = steady.solve(
            model, state, max_iterations=max_iterations, globalisation=globalisation
        )
        outcome = {
            "pseudo_steps": result.pseudo_steps,
            "drift": result.drift,
            "converged": True,
            "krylov": krylov,
            "residual": result.residual,
            "u": result.u.data,
        }
    except steady.NewtonError as err:
        outcome = {"converged": False, "krylov": krylov, "residual": err.history[-1], "u": None}
        outcome["message"] = str(err).split(";")[0]
    finally:
        preconditioner.build = original_build
        SteadySystem.preconditioner = original_hook
        newton_module.bordered_solve = original_solve
    outcome["seconds"] = time.perf_counter() - started
    outcome["cpu_seconds"] = time.process_time() - cpu_started
    outcome["builds"] = builds
    return outcome


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    parser.add_argument("--baseline-iterations", type=int, default=25)
    parser.add_argument("--max-iterations", type=int, default=25)
    parser.add_argument(
        "--globalisation", default="auto", choices=["auto", "line_search", "pseudo_transient"]
    )
    parser.add_argument("--no-baseline", action="store_true", help="skip the (L - s)^-1 solve")
    parser.add_argument("--nodes", default="uniform", choices=["uniform", "gauss_legendre"])
    parser.add_argument("--eigenvalues", type=int, default=0, metavar="K")
    args = parser.parse_args()
    from geometries.operators import threads

    with threads.using(1), tempfile.TemporaryDirectory() as folder:
        for name in args.cases:
            model, state, seconds = guess(name, Path(folder), args.nodes)
            print(f"{name}: grid {state.grid.shape}, time integration {seconds:.1f} s")
            runs = [("new", False, args.max_iterations)]
            if not args.no_baseline:
                runs.append(("old", True, args.baseline_iterations))
            outcomes = {}
            for label, baseline, iterations in runs:
                outcomes[label] = newton(
                    model,
                    state,
                    baseline=baseline,
                    max_iterations=iterations,
                    globalisation=args.globalisation,
                )
                report(f"  {label}", outcomes[label])
            new, old = outcomes["new"], outcomes.get("old")
            if old is not None and new["u"] is not None and old["u"] is not None:
                gap = np.max(np.abs(new["u"] - old["u"])) / np.max(np.abs(new["u"]))
                print(f"  max |u_new - u_old| / max |u| = {gap:.1e}")
            if args.eigenvalues and new["u"] is not None:
                eigensolvers(model, state.grid, new["u"], args.eigenvalues)


def eigensolvers(model, grid, u, k: int) -> None:
    """The k leading eigenvalues at u by Davidson and by Arnoldi, in the same run."""
    from geometries.fields import SurfaceScalarField
    from sandbox import steady

    found = {}
    for method in ("davidson", "arnoldi"):
        system = steady.SteadySystem(model, grid)
        started = time.perf_counter()
        try:
            found[method] = steady.stability(
                model, SurfaceScalarField(grid, u), k, system=system, method=method
            )
        except RuntimeError as err:  # Davidson off Gauss rings
            print(f"  {method}: {str(err)[:100]}")
            continue
        result = found[method]
        print(
            f"  {method}: {time.perf_counter() - started:.1f} s, {result.products} products "
            f"with J, unstable {result.unstable_modes}, symmetry {result.symmetry_modes}, "
            f"largest residual {np.max(result.residuals) / result.scale:.1e} x scale"
        )
    if len(found) == 2:
        a, b = found["davidson"], found["arnoldi"]
        gap = np.max(np.abs(a.eigenvalues.real - b.eigenvalues.real)) / a.scale
        print(f"  max |lambda_davidson - lambda_arnoldi| = {gap:.1e} x scale")


def report(label: str, outcome: dict) -> None:
    builds = ", ".join(f"n={n} in {t:.1f} s" for n, t in outcome["builds"]) or "none"
    status = "converged" if outcome["converged"] else f"not converged ({outcome.get('message')})"
    krylov = outcome["krylov"]
    print(
        f"{label}: {status}; Newton steps {len(krylov)}, Krylov per step "
        f"{krylov}, residual {outcome['residual']:.1e}, total {outcome['seconds']:.1f} s "
        f"({outcome['cpu_seconds']:.1f} s CPU); "
        f"pseudo-time steps {outcome.get('pseudo_steps', '-')}, drift {outcome.get('drift', '-')}; "
        f"preconditioner builds: {builds}"
    )


if __name__ == "__main__":
    main()
