"""The issue 23 performance target: an ellipsoid hexagon run (≈ 100k unknowns) from random
data to the steady state in at most 10 minutes, timed on this machine.

The pipeline is the user's (the CLI calls of experiments/ellipsoid_hexagons_100k.yaml):

1. ``sandbox run experiments/ellipsoid_hexagons_100k.yaml``: Eq. (34) on the ellipsoid
   40 : 50 : 60 h, 448 × 224 = 100,352 finite volumes, sbdf2 at dt = 20, until the lattice
   has formed (the scene's loose stop, area-RMS ∂t u < 1e-4 × area-RMS u) or t = 16000;
2. what ``sandbox steady experiments/ellipsoid_hexagons_100k_steady.yaml --tol TOL`` does,
   here in this process to see its iterations (``verbose``): Newton–Krylov
   (:func:`sandbox.steady.newton.solve`) from the first step's last frame to
   ‖F(u)‖/‖u‖ ≤ TOL (area norms, F = ∂t u: the criterion of the stop, tightened), given
   what is left of the 10 minutes after step 1 (at least ``--min-newton`` s): where it
   has not converged by then it is stopped (SIGALRM) and its residuals so far recorded.

Timed per step and in all: wall (``time.perf_counter``) and CPU (step 1: user + system of
the child, ``resource.getrusage(RUSAGE_CHILDREN)``; step 2: ``time.process_time``), with
the 1-minute load average before and after (the machine is shared: 2 cores). Then, where
Newton converged, untimed, the state is checked: RMS ∂t u / RMS u of Newton's u
recomputed from the model (:func:`sandbox.trackers.statistics.rate_l2`), its class and defects
(:func:`sandbox.patterns.classify.classify`, :func:`sandbox.patterns.defects.analyse_defects`)
and, with ``--eigenvalues K``, the K leading eigenvalues of the Jacobian
(:func:`sandbox.steady.stability.stability`: is the state stable?), timed on their own.
Prints a table and writes ``benchmarks/results/ellipsoid_hexagons_100k.csv``; for Newton
also its sparse-LU preconditioner's builds (:mod:`sandbox.steady.sparse_jacobian`: the
number, wall seconds of each, its probing and factoring parts, the shifts, the colors,
J's entries, the factors' MB) and the process's peak RSS.

Measured before (2 shared cores, load 5.5–6.2; HEAD 38b28a4): step 1 stops at t = 7000
(hexagons, 337 dimples, 76 disclinations, relative rate 9.7e-5) in 175 s wall / 59 s
CPU; Newton (``auto``) with the sparse LU: GMRES 1, 20, 1 on the first steps, the line
search cuts them to 1/64–1/128, pseudo-time steps follow (τ = 26 → 1300, residual 9.6e-5
→ 1.7e-4); 5 LU builds of 80–88 s (455 probing colors), stopped after 606 s in all. With
the pole rings probed by least squares (26 colors, builds 17–23 s; HEAD 0b39f14, load
1.5–2.8): 26 steps (τ up to 1e6) in 278 s CPU, residual 3.0e-5–1.5e-3, peak RSS 9.9 GB.

Measured now (HEAD 739a4aa, ``--globalisation implicit_euler``, the default here; load
1.0–2.2, the machine otherwise idle): step 1 stops at t = 7000 as before in 41 s wall /
66 s CPU; Newton then takes 31 solved implicit Euler steps in the remaining 559 s wall
(525 s CPU): τ = 26 → 6760 (steps 22–27; 1–3 Newton iterations each, GMRES 1–145 per
step, 8 LU builds of 16–47 s wall), residual 9.6e-5 → 1.4e-5 (step 21) → 3.8e-6 (step 27)
→ 5.4e-6 (step 31): the steps follow the flow over about 88000 τ_h, and the flow there
leaves a saddle. Peak RSS 4.5 GB (9.9 GB before: at most 2 LU factors kept now,
:data:`sandbox.steady.sparse_jacobian.MAX_FACTORS`). 600 s in all, no steady state: the
10-minute target is not met, and not for want of a faster solver:
``benchmarks/ellipsoid_soft_modes.py`` measures why. Continued by sbdf2 for 2e5 τ_h
after the hand-off (12.5 min wall) the flow does not settle: its relative rate dips to
4.8e-6 at t ≈ 56000 and to 1.9e-6 at t ≈ 200000 (disclinations 76 → 38 → 34) and grows
again each time, the states there being near saddles (1–3 positive eigenvalues of J,
+2e-6 … +4e-5), and J has three eigenvalues −1.6e-8 … −1.3e-6 (against the linear scale
0.038) whose modes are 93–97 % the lattice's rigid rotations, a sphere's symmetries that
the triaxial surface breaks weakly. Near the rate's minima Newton's step, 3.5–15.7 ‖u‖,
lies 94–100 % along the softest of them, a rotation far beyond the linear model: at none
of the four states measured (t = 0, 48000, 56000, 200000 after the hand-off) does a step
t δ, t = 1 … 1/64, lower the residual, so no later hand-off found is in Newton's basin,
and the implicit Euler steps, which follow the flow, inherit its pace. (At equal
physical time the implicit Euler steps cost about twice the sbdf2 steps here: 88000 τ_h
in 559 s against about 260 s.)

    python benchmarks/ellipsoid_hexagons_100k.py [--tol 1e-8] [--eigenvalues K] [--out DIR]
        [--min-newton S]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

from _results import write_rows

ROOT = Path(__file__).resolve().parent.parent
RUN = ROOT / "experiments" / "ellipsoid_hexagons_100k.yaml"
STEADY = ROOT / "experiments" / "ellipsoid_hexagons_100k_steady.yaml"
TARGET_S = 600.0
"""The issue's target: random data to the steady state in at most 10 minutes."""

GLOBALISATION = "implicit_euler"
"""Newton's globalisation (:data:`sandbox.steady.newton.GLOBALISATIONS`)."""

THREADS = {"OPENBLAS_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}


def timed(command: list[str]) -> dict[str, float]:
    """Run ``command`` in a fresh process (one thread of each kind, niced by 10); its wall
    and CPU seconds and the 1-minute load average before and after. Exits on failure."""
    env = os.environ | THREADS
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    load = os.getloadavg()[0]
    wall = time.perf_counter()
    done = subprocess.run(["nice", "-n", "10", *command], env=env, cwd=ROOT, check=False)
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"{' '.join(command)}: exit {done.returncode}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu, "load_before": load, "load_after": os.getloadavg()[0]}


class OutOfTimeError(Exception):
    """Newton's wall-time budget is spent (SIGALRM)."""


class _Tee(io.TextIOBase):
    """Writes through to ``stream`` and keeps the text (Newton's verbose lines)."""

    def __init__(self, stream):
        self.stream, self.text = stream, []

    def write(self, text: str) -> int:
        self.text.append(text)
        return self.stream.write(text)


def newton(
    steady_scene: Path, start: Path, tol: float, budget: float, globalisation: str = GLOBALISATION
) -> dict:
    """Newton from the last frame of ``start`` as ``sandbox steady`` runs it, stopped after
    ``budget`` wall seconds: wall and CPU time, load, the residuals per iteration, the
    state where it converged (``u``, else None)."""
    from sandbox.config import load_scene
    from sandbox.plan import make_plan
    from sandbox.steady import sparse_jacobian
    from sandbox.steady.newton import solve

    builds = []  # the sparse LU preconditioner's builds: their info (sparse_jacobian.build)
    build = sparse_jacobian.build

    def recorded(system, u, shift):
        built = build(system, u, shift)
        if built is not None:
            builds.append(built.info | {"seconds": built.seconds})
        return built

    sparse_jacobian.build = recorded
    load = os.getloadavg()[0]
    wall, cpu = time.perf_counter(), time.process_time()
    scene = load_scene(str(steady_scene), [f"initial.path={start}"], steady=True)
    plan = make_plan(scene)

    def out_of_time(signum, frame):
        raise OutOfTimeError

    previous = signal.signal(signal.SIGALRM, out_of_time)
    signal.setitimer(signal.ITIMER_REAL, max(budget - (time.perf_counter() - wall), 1.0))
    tee, result = _Tee(sys.stdout), None
    try:
        with contextlib.redirect_stdout(tee):
            result = solve(
                plan.model, plan.state, tol=tol, globalisation=globalisation, verbose=True
            )
    except OutOfTimeError:
        pass
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        sparse_jacobian.build = build
    row = {
        "wall_s": time.perf_counter() - wall,
        "cpu_s": time.process_time() - cpu,
        "load_before": load,
        "load_after": os.getloadavg()[0],
        "budget_s": budget,
        "converged": result is not None,
    }
    residuals = [float(x) for x in re.findall(r"residual ([0-9.eE+-]+),", "".join(tee.text))]
    krylov = [int(x) for x in re.findall(r"(\d+) Krylov iterations", "".join(tee.text))]
    taus = re.findall(r"(?:implicit Euler|pseudo-time) step ([0-9.eE+-]+)", "".join(tee.text))
    inner = re.findall(r"\((\d+) Newton iterations\)", "".join(tee.text))
    if result is not None:
        residuals = [float(x) for x in result.residuals]
        krylov = [int(k) for k in result.krylov_iterations]
        row["pseudo_steps"] = int(result.pseudo_steps)
    row["iterations"] = len(krylov)
    row["residuals"] = " ".join(f"{x:.3e}" for x in residuals)
    row["residual_last"] = residuals[-1] if residuals else float("nan")
    row["krylov_per_step"] = " ".join(str(k) for k in krylov)
    row["globalisation"] = globalisation
    row["pseudo_times"] = " ".join(taus)
    row["euler_iterations"] = " ".join(inner)
    row["lu_builds"] = len(builds)
    row["lu_build_s"] = " ".join(f"{b['seconds']:.1f}" for b in builds)
    row["lu_assembly_s"] = " ".join(f"{b['assembly_s']:.1f}" for b in builds)
    row["lu_factor_s"] = " ".join(f"{b['factor_s']:.1f}" for b in builds)
    row["lu_shifts"] = " ".join(f"{b['shift']:.3g}" for b in builds)
    row["lu_colors"] = builds[0]["colors"] if builds else 0
    row["lu_matrix_entries"] = builds[0]["matrix_entries"] if builds else 0
    row["lu_factor_mb"] = builds[0]["factor_bytes"] / 1e6 if builds else 0.0
    row["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    row["u"] = None if result is None else result.u.data.copy()
    return row


def first_step(path: Path) -> dict[str, float | str]:
    """Where the time stepping stopped: its last time, relative rate and class."""
    import numpy as np
    import xarray as xr

    from sandbox.analysis import grid_of
    from sandbox.trackers.statistics import area_rms

    with xr.open_dataset(path) as run:
        last = run.isel(time=-1)
        u = np.asarray(last["u"].values, dtype=float)
        rate = float(last["rate_l2"].values)
        grid = grid_of(run)
        return {
            "unknowns": int(np.prod(grid.shape)),
            "t_stop": float(last["time"].values),
            "relative_rate_stop": rate / area_rms(grid, u),
            "pattern_stop": str(last["pattern"].values),
            "n_dimples_stop": int(last["n_dimples"].values),
            "n_disclinations_stop": int(np.nan_to_num(last["n_disclinations"].values, nan=-1)),
        }


def check_state(u, start: Path, eigenvalues: int) -> dict[str, float | int | str]:
    """Newton's state ``u``: its relative rate recomputed from the model, its class and
    defects, how far it is from the run's last frame (``start``; area RMS of the difference
    against the area RMS of u) and (``eigenvalues`` > 0) its leading eigenvalues with
    their wall and CPU time."""
    import numpy as np
    import xarray as xr

    from sandbox.config import load_scene
    from sandbox.patterns.classify import classify
    from sandbox.patterns.defects import analyse_defects
    from sandbox.plan import make_plan
    from sandbox.trackers.statistics import area_rms, rate_l2

    row: dict[str, float | int | str] = {}
    plan = make_plan(load_scene(str(STEADY), [f"initial.path={start}"], steady=True))
    plan.state.data[...] = u
    row["relative_rate_recomputed"] = rate_l2(plan.model, plan.state) / area_rms(plan.grid, u)
    with xr.open_dataset(start) as run:
        u_stop = np.asarray(run["u"].isel(time=-1).values, dtype=float)
    row["change_relative"] = area_rms(plan.grid, u - u_stop) / area_rms(plan.grid, u)
    row["pattern"] = classify(u, plan.grid).pattern
    defects = analyse_defects(u, plan.grid)
    row["n_dimples"] = int(defects.n_dimples)
    row["n_disclinations"] = int(defects.n_disclinations)
    row["defect_charge"] = int(defects.defect_charge)
    if eigenvalues:
        from sandbox.steady.stability import stability

        wall, cpu = time.perf_counter(), time.process_time()
        found = stability(plan.model, plan.state, eigenvalues)
        row["eigen_wall_s"] = time.perf_counter() - wall
        row["eigen_cpu_s"] = time.process_time() - cpu
        row["leading_eigenvalue"] = float(found.eigenvalues[0].real)
        row["eigenvalues"] = " ".join(f"{lam.real:.4g}" for lam in found.eigenvalues)
        row["unstable_modes"] = int(found.unstable_modes)
        row["symmetry_modes"] = int(found.symmetry_modes)
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tol", type=float, default=1e-8, help="Newton's ||F||/||u||")
    parser.add_argument("--eigenvalues", type=int, default=0, help="leading eigenvalues (0: none)")
    parser.add_argument("--out", default="out/ellipsoid31", help="folder of the run's file")
    parser.add_argument(
        "--min-newton", type=float, default=120.0, help="Newton's least wall budget (s)"
    )
    parser.add_argument(
        "--globalisation", default=GLOBALISATION, help="Newton's (sandbox steady's option)"
    )
    args = parser.parse_args(argv)
    run_file = ROOT / args.out / "ellipsoid_hexagons_100k.nc"
    run_file.unlink(missing_ok=True)  # this benchmark's own output, rewritten each time
    sandbox = [shutil.which("sandbox") or "sandbox"]
    run = timed([*sandbox, "run", str(RUN), "-o", str(run_file)])
    budget = max(TARGET_S - run["wall_s"], args.min_newton)
    steady = newton(STEADY, run_file, args.tol, budget, args.globalisation)
    u = steady.pop("u")
    row: dict[str, float | int | str] = {"tol": args.tol}
    row |= {f"run_{key}": value for key, value in run.items()}
    row |= first_step(run_file)
    row |= {f"newton_{key}": value for key, value in steady.items()}
    row["total_wall_s"] = run["wall_s"] + steady["wall_s"]
    row["total_cpu_s"] = run["cpu_s"] + steady["cpu_s"]
    row["steady"] = False
    if u is not None:
        row |= check_state(u, run_file, args.eigenvalues)
        row["steady"] = bool(float(row["relative_rate_recomputed"]) <= args.tol * 1.01)
    row["target_met"] = bool(row["steady"] and row["total_wall_s"] <= TARGET_S)
    row["cores"] = os.cpu_count() or 0
    for key, value in row.items():
        print(f"{key} = {value:.4g}" if isinstance(value, float) else f"{key} = {value}")
    write_rows([row], "ellipsoid_hexagons_100k.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
