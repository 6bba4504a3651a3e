"""Peak memory of runs against the estimate that scene validation checks.

    python benchmarks/memory.py        # writes benchmarks/results/memory.csv

Each scene runs in a fresh process (``sandbox run`` with a short t_end, the progress
line off); its peak resident set size comes from ``os.wait4``'s rusage. The estimate is
``sandbox.resources.memory_estimate`` (what ``sandbox validate`` prints and what
validation compares with the machine's memory); the script fails if a run needs more
than its estimate.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from _results import write_rows

from sandbox.resources import memory_estimate
from sandbox.yamlio import dump_yaml

TABLE_I = {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.6}}
TORUS = {
    "equation": "eq34",
    "coefficients": {"gamma0": -0.079, "a": 0.016, "c": 0.075, "nu": 0.5},
}
PLANE = {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095}}

SCENES = [
    (
        "plane 256x256 etdrk4",
        {"kind": "plane", "Lx": 290, "Ly": 290},
        (256, 256),
        "spectral",
        PLANE,
        "etdrk4",
    ),
    (
        "sphere R80 256x128 etdrk2 adaptive",
        {"kind": "sphere", "radius": 80},
        (256, 128),
        "spectral",
        TABLE_I,
        "etdrk2-adaptive",
    ),
    (
        "sphere R160 512x256 etd1",
        {"kind": "sphere", "radius": 160},
        (512, 256),
        "spectral",
        TABLE_I,
        "etd1",
    ),
    (
        "torus 512x128 eq34 sbdf2",
        {"kind": "torus", "R1": 80, "R2": 16},
        (512, 128),
        "spectral",
        TORUS,
        "sbdf2",
    ),
    (
        "torus 1024x256 eq34 etd1",
        {"kind": "torus", "R1": 160, "R2": 32},
        (1024, 256),
        "spectral",
        TORUS,
        "etd1",
    ),
    (
        "fd sphere R40 256x128 sbdf2",
        {"kind": "sphere", "radius": 40},
        (256, 128),
        "fd",
        TABLE_I,
        "sbdf2",
    ),
]


def peak_memory(scene: dict, folder: Path) -> int:
    """Peak RSS in bytes of ``sandbox run`` on ``scene`` in a fresh process."""
    path = folder / "scene.yaml"
    path.write_text(dump_yaml(scene))
    process = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "sandbox.cli",
            "run",
            str(path),
            "-o",
            str(folder / "x.nc"),
            "--overwrite",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    _, status, usage = os.wait4(process.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(process.stderr.read().decode())
    return usage.ru_maxrss * 1024  # kilobytes on Linux


def main() -> None:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, geometry, shape, method, model, solver in SCENES:
            adaptive = solver.endswith("-adaptive")
            scene = {
                "geometry": geometry,
                "grid": {"shape": list(shape), "method": method},
                "model": model,
                "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
                "solver": {
                    "name": solver.removesuffix("-adaptive"),
                    "dt": 1.0,
                    "adaptive": adaptive,
                },
                "time": {"t_end": 20.0, "save_every": 5.0},
                "trackers": {"progress": False},
            }
            measured = peak_memory(scene, Path(tmp))
            estimate = memory_estimate(shape, method, geometry["kind"])
            rows.append(
                {
                    "scene": label,
                    "shape": f"{shape[0]}x{shape[1]}",
                    "peak_rss_mib": round(measured / 2**20, 1),
                    "estimate_mib": round(estimate / 2**20, 1),
                    "ratio": round(measured / estimate, 3),
                }
            )
            print(rows[-1], flush=True)
    write_rows(rows, "memory.csv")
    over = [row["scene"] for row in rows if row["ratio"] > 1]
    if over:
        raise SystemExit(f"runs above their estimate: {over}")


if __name__ == "__main__":
    main()
