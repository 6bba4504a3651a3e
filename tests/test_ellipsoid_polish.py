"""The issue 23 performance pipeline as a user runs it (experiments/ellipsoid_hexagons_100k.yaml
and its _steady.yaml; benchmarks/ellipsoid_hexagons_100k.py times it at 100k unknowns): a
time-stepping run of Eq. (34) on a triaxial ellipsoid stopped loosely by
``trackers.steady_state.rtol``, then ``sandbox steady`` from its last frame
(``initial: {kind: file}``) to ‖F(u)‖/‖u‖ ≤ tol, checked against the rate recomputed from
the model (F = ∂t u: the same criterion as the stop's, tightened)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from conftest import run_cli

from sandbox.analysis import grid_of
from sandbox.config import load_scene
from sandbox.plan import make_plan
from sandbox.trackers.statistics import area_rms, rate_l2
from sandbox.yamlio import dump_yaml

SURFACE = {
    "geometry": {"kind": "ellipsoid", "a": 10, "b": 12.5, "c": 15},
    # below the resolution rule: a small stand-in of the 448 x 224 grid, fast enough here
    "grid": {"shape": [64, 32], "method": "fd", "resolution_check": False},
    "model": {
        "equation": "eq34",
        "coefficients": {
            "gamma0": -0.08,
            "gamma2": 1 / 12,
            "a": 0.0151,
            "b": 0.0003,
            "c": 0.0095,
            "nu": -0.5,
        },
    },
}
LOOSE, TIGHT = 1e-3, 1e-8


@pytest.mark.slow
def test_loose_stop_then_newton_reaches_the_steady_state(tmp_path):
    run_file, steady_file = tmp_path / "run.nc", tmp_path / "steady.nc"
    run = SURFACE | {
        "initial": {"kind": "random", "amplitude": 0.1, "seed": 1},
        "solver": {"name": "sbdf2", "dt": 5.0, "accuracy": {"action": "off"}},
        "time": {"t_end": 4000, "save_every": 250},
        "trackers": {"resolution": False, "steady_state": {"tol": 1e-12, "rtol": LOOSE}},
        "output": {"path": str(run_file)},
    }
    steady = SURFACE | {"initial": {"kind": "file", "path": str(run_file)}}
    (tmp_path / "run.yaml").write_text(dump_yaml(run))
    (tmp_path / "steady.yaml").write_text(dump_yaml(steady))

    done = run_cli("run", str(tmp_path / "run.yaml"))
    assert done.returncode == 0, done.stderr
    with xr.open_dataset(run_file) as result:
        grid = grid_of(result)
        stopped = result.isel(time=-1)
        t_stop = float(stopped["time"].values)
        u_stop = np.asarray(stopped["u"].values, dtype=float)
        relative_stop = float(stopped["rate_l2"].values) / area_rms(grid, u_stop)
    assert t_stop < 4000  # the loose stop ended it, not t_end
    assert TIGHT < relative_stop < LOOSE

    done = run_cli(
        "steady", str(tmp_path / "steady.yaml"), "-o", str(steady_file),
        "--tol", f"{TIGHT:g}", "--eigenvalues", "0",
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    with xr.open_dataset(steady_file) as found:
        u = np.asarray(found["u"].isel(time=0).values, dtype=float)
        residuals = np.asarray(found["residual"].values, dtype=float)
    assert residuals[0] == pytest.approx(relative_stop, rel=1e-6)  # Newton's guess: the stop
    assert residuals[-1] <= TIGHT

    plan = make_plan(load_scene(str(tmp_path / "steady.yaml"), steady=True))
    plan.state.data[...] = u
    recomputed = rate_l2(plan.model, plan.state) / area_rms(plan.grid, u)
    assert recomputed == pytest.approx(residuals[-1], rel=1e-6)
    assert recomputed <= TIGHT
