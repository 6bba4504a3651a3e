"""A continuation with stability, timed (issue 21, Performance: a 40-point continuation with
stability at R = 60 h in at most 15 min on this 2-core machine; each Newton iteration at
most 30 Krylov iterations).

Runs ``sandbox continue SCENE`` in a subprocess with ``continuation.max_points`` = N and
``solver.threads`` = T into a temporary file, and reports from it and from the process:
wall and CPU seconds (the child's user + system time), points and special points, Newton
steps per point, GMRES iterations per Newton step (mean and most, the corrector's steps:
``krylov_*_point``), the 1-minute load before and after. One row per call is appended to
``benchmarks/results/bifurcation_continuation.csv``.

The default scene is the R = 60 h hexagon branch from the time-integrated start at
Σe = 0.393 down through its fold (a branch point of 3 modes at −0.1021 and the fold at
−0.1026 are located on the way) and back along the unstable branch, 8 eigenvalues per
point (``experiments/bifurcation_R60_hex_down.yaml``). Where the scene's start file
(``initial.path``) is missing, ``sandbox run GUESS`` makes it first, GUESS being the scene
of the same name with ``_guess`` for its last part (``bifurcation_R60_hex_guess.yaml``:
about 2 min); that run is not timed.

    python benchmarks/bifurcation_continuation.py [--scene S] [--points 40] [--threads 2]
        [--keep BRANCH.nc]

Each row also gives the branch's arclength and Σe range (a step control that takes smaller
steps does 40 points faster but covers less of the branch) and the commit that ran
(``code``).
"""

from __future__ import annotations

import argparse
import csv
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "experiments" / "bifurcation_R60_hex_down.yaml"
RESULTS = ROOT / "benchmarks" / "results" / "bifurcation_continuation.csv"
KINDS = {1: "fold", 2: "branch", 3: "hopf"}
CLI = "import sys; from sandbox.cli import main; sys.exit(main(sys.argv[1:]))"


def ensure_start(scene: Path) -> None:
    """Make the scene's start file with its guess scene where it is missing (module
    docstring); SystemExit with the reason where that cannot be done."""
    from sandbox.yamlio import read_yaml

    initial = read_yaml(scene.read_text()).get("initial", {})
    if initial.get("kind") != "file" or (ROOT / initial["path"]).exists():
        return
    guess = scene.with_name(scene.stem.rsplit("_", 1)[0] + "_guess.yaml")
    if not guess.exists():
        raise SystemExit(f"{scene.name}: its start {initial['path']} is missing, and so is {guess}")
    print(f"making the start {initial['path']} with {guess.name} (not timed)", flush=True)
    done = subprocess.run([sys.executable, "-c", CLI, "run", str(guess)], cwd=ROOT)
    if done.returncode:
        raise SystemExit(f"{guess.name} exited {done.returncode}: no start for {scene.name}")


def measure(scene: Path, points: int, threads: str, keep: Path | None = None) -> dict:
    """Run the continuation and read its file (see the module docstring); ``keep``: where
    to copy the branch file (a study may use it)."""
    import shutil

    import xarray as xr

    with tempfile.TemporaryDirectory() as folder:
        output = Path(folder) / "branch.nc"
        command = [
            sys.executable, "-c", CLI, "continue", str(scene), "-o", str(output),
            "--set", f"continuation.max_points={points}", "--set", f"solver.threads={threads}",
        ]  # fmt: skip
        load_before = os.getloadavg()[0]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        print(done.stdout + done.stderr, end="")
        if not output.exists():
            raise SystemExit(f"sandbox continue exited {done.returncode} with no branch file")
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        with xr.open_dataset(output) as ds:
            n = ds.sizes["point"]
            newton = ds["newton_iterations_point"].values
            krylov_total = ds["krylov_total_point"].values
            krylov_max = ds["krylov_max_point"].values
            special = [
                f"{KINDS[int(c)]} {p:.5g}"
                for c, p in zip(ds["special_point"].values, ds["parameter"].values, strict=True)
                if c
            ]
            grid = "x".join(str(ds.sizes[d]) for d in ds["u_point"].dims[1:])
            eigenvalues = ds.sizes.get("eigenvalue", 0)
            ended = ds.attrs.get("ended", "")
            arclength = float(ds["arclength_point"].values[-1])
            low, high = float(ds["parameter"].min()), float(ds["parameter"].max())
        if keep is not None:
            shutil.copyfile(output, keep)
    return {
        "scene": scene.name,
        "grid": grid,
        "eigenvalues": eigenvalues,
        "threads": threads,
        "points": n,
        "special": "; ".join(special) or "-",
        "arclength": round(arclength, 4),
        "parameter_range": f"{low:.5g} … {high:.5g}",
        "wall_s": round(wall, 1),
        "cpu_s": round(cpu, 1),
        "wall_s_per_point": round(wall / n, 1),
        "cpu_s_per_point": round(cpu / n, 1),
        "newton_per_point": round(float(newton.mean()), 2),
        "newton_max": int(newton.max()),
        "krylov_per_newton": round(float(krylov_total.sum() / max(newton.sum(), 1)), 1),
        "krylov_max": int(krylov_max.max()),
        "load_before": round(load_before, 2),
        "load_after": round(os.getloadavg()[0], 2),
        "exit": done.returncode,
        "ended": ended,
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "code": code_version(),
    }


def code_version() -> str:
    """The commit the benchmark ran (``+changes`` where the tree differed from it)."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True
        ).stdout.strip()
        changed = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=ROOT,
            capture_output=True,
            text=True,
        ).stdout.strip()
    except OSError:
        return ""
    return head + ("+changes" if changed else "")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", type=Path, default=SCENE)
    parser.add_argument("--points", type=int, default=40)
    parser.add_argument("--threads", default="2")
    parser.add_argument("--results", type=Path, default=RESULTS)
    parser.add_argument("--keep", type=Path, help="copy the branch file here (a new file)")
    args = parser.parse_args(argv)
    if args.keep is not None and args.keep.exists():
        parser.error(f"--keep: {args.keep} exists; name a new file")
    ensure_start(args.scene.resolve())
    row = measure(args.scene.resolve(), args.points, args.threads, args.keep)
    for key, value in row.items():
        print(f"{key:>18}: {value}")
    earlier = []
    if args.results.exists() and args.results.read_text().startswith("scene,"):
        with open(args.results, newline="") as handle:
            earlier = list(csv.DictReader(handle))
    rows = [*earlier, row]  # the union of the columns: older rows lack the newer ones
    fields = list(dict.fromkeys(key for r in rows for key in r))
    with open(args.results, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return 0 if row["exit"] == 0 and np.isfinite(row["cpu_s"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
