"""Throughput of ``sandbox.sweep``: 16 Fig. S1-class sphere runs on 1 and 2 pool workers and
on a dask LocalCluster of 2 workers, in one invocation.

    python benchmarks/sweep_throughput.py [--seeds 4] [--radii 40,53.33,66.67,80]
                      [--t-end 2000] [--rounds 3] [--out bench_out/sweep_throughput]

The sweep: Eq. (43) with the Table I material (eta 0.329, nu 0.5, c1 0.0188, sigma_e 0.6;
kappa = h/R of each sphere) from random data of amplitude 0.01, R = 40 … 80 (4 radii) x
4 seeds, to t = 2000 with adaptive ETDRK2 (rtol 1e-3), a frame every 500. The spectral
grid scales with R: n_theta2 = 1.6 R rounded up to a multiple of 8, n_theta1 = 2 n_theta2
((256, 128) at R = 80, as Fig. S1).

Per variant: the wall time of ``sandbox.sweep.run`` (worker start-up and the combined file
included; for dask also with the cluster's start), the mean wall time of a run as
``run_scene`` took it inside its worker (the combined file's ``wall_time``), and the
overhead per run = wall x workers / runs - mean run time. Targets: 2 workers / 1 worker
<= 0.55, dask / pool (2 workers each) <= 1.05, overhead per run <= 0.5 s. A first tiny
sweep (not timed) warms the disk caches. The variants must agree on every status and
amplitude. The machine's other work makes single timings noisy: every variant runs
``--rounds`` times (in a rotating order) and the ratios use each variant's fastest round.
Prints a table and writes ``benchmarks/results/sweep_throughput.csv``.
"""

from __future__ import annotations

import argparse
import io
import math
import os
import shutil
import time
from pathlib import Path

from _results import write_rows

TARGETS = {"parallel": 0.55, "dask": 1.05, "overhead_s": 0.5}


def sweep_of(radii: list[float], seeds: int, t_end: float, output: Path) -> dict:
    """The benchmark's sweep as a mapping (radius and grid zipped, seeds repeated)."""
    shapes = []
    for radius in radii:
        n_theta2 = 8 * math.ceil(1.6 * radius / 8)
        shapes.append([2 * n_theta2, n_theta2])
    return {
        "base": {
            "geometry": {"kind": "sphere", "radius": radii[-1]},
            "grid": {"shape": shapes[-1], "method": "spectral"},
            "model": {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": 0.6}},
            "initial": {"kind": "random", "amplitude": 0.01},
            "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
            "time": {"t_end": t_end, "save_every": min(500.0, t_end)},
        },
        "vary": {"geometry.radius": radii, "grid.shape": shapes},
        "zip": [["geometry.radius", "grid.shape"]],
        "repeat": seeds,
        "output": {"path": str(output)},
    }


def timed(data: dict, workers: int, dask: bool) -> tuple[float, float, object]:
    """(wall of sandbox.sweep.run, wall including the dask cluster's start, dataset)."""
    from sandbox import sweep
    from sandbox.sweep.executors import dask_executor

    log = io.StringIO()
    start = time.perf_counter()
    if dask:
        with dask_executor(n_workers=workers) as executor:
            begun = time.perf_counter()
            ds = sweep.run(data, executor, stream=log)
            wall = time.perf_counter() - begun
    else:
        ds = sweep.run(data, workers=workers, stream=log)
        wall = time.perf_counter() - start
    return wall, time.perf_counter() - start, ds


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--radii", default="40,53.3333333333,66.6666666667,80")
    parser.add_argument("--t-end", type=float, default=2000.0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", default="bench_out/sweep_throughput")
    args = parser.parse_args()
    radii = [float(r) for r in args.radii.split(",")]
    out = Path(args.out)
    if out.exists():
        shutil.rmtree(out)

    timed(sweep_of(radii[:1], 1, 10.0, out / "warmup.nc"), 1, dask=False)
    variants = [("pool 1", 1, False), ("pool 2", 2, False), ("dask 2", 2, True)]
    rows, best, first = [], {}, {}
    for round_ in range(args.rounds):
        # a new order each round, so that a slow spell of the machine's other work does
        # not always fall on the same variant
        for label, workers, dask in variants[round_ % 3 :] + variants[: round_ % 3]:
            load = os.getloadavg()[0]
            output = out / f"{label.replace(' ', '_')}_{round_}.nc"
            wall, total, ds = timed(sweep_of(radii, args.seeds, args.t_end, output), workers, dask)
            runs = int(ds["status"].size)
            mean_run = float(ds["wall_time"].mean())
            row = {
                "variant": label,
                "round": round_,
                "workers": workers,
                "runs": runs,
                "ok": int((ds["status"] == "ok").sum()),
                "wall_s": wall,
                "wall_with_cluster_start_s": total,
                "mean_run_s": mean_run,
                "overhead_per_run_s": wall * workers / runs - mean_run,
                "load_before": load,
            }
            rows.append(row)
            first.setdefault(label, ds)
            if label not in best or total < best[label]["wall_with_cluster_start_s"]:
                best[label] = row
            print(
                f"round {round_} {label}: {runs} runs in {wall:.1f} s (with start "
                f"{total:.1f} s), mean run {mean_run:.2f} s, overhead "
                f"{row['overhead_per_run_s']:.3f} s/run, load {load:.2f}"
            )

    reference = first["pool 1"]
    agree = all(
        (ds["status"].values == reference["status"].values).all()
        and float(abs(ds["amplitude"] - reference["amplitude"]).max()) == 0.0
        for ds in first.values()
    )
    one, two, dask = (best[k] for k in ("pool 1", "pool 2", "dask 2"))
    summary = {
        "2 workers / 1 worker": (two["wall_s"] / one["wall_s"], TARGETS["parallel"]),
        "dask / pool, 2 workers, cluster start included": (
            dask["wall_with_cluster_start_s"] / two["wall_with_cluster_start_s"],
            TARGETS["dask"],
        ),
        "dask / pool, 2 workers, cluster start excluded": (
            dask["wall_s"] / two["wall_s"],
            TARGETS["dask"],
        ),
    }
    for label, row in best.items():
        summary[f"overhead per run, {label} (s)"] = (
            row["overhead_per_run_s"],
            TARGETS["overhead_s"],
        )
    print("best of each variant:")
    for what, (value, target) in summary.items():
        rows.append({"variant": f"best: {what}", "ratio": value, "target": target})
        print(f"  {what}: {value:.3f} (target <= {target})")
    print(f"statuses and amplitudes identical across the variants: {agree}")
    rows.append({"variant": "identical statuses and amplitudes", "ratio": float(agree)})
    write_rows(rows, "sweep_throughput.csv")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
