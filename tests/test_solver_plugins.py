"""An outside solver plugin, found through the entry-point group ``sandbox.solvers`` and
run by name from a scene without editing the package."""

from __future__ import annotations

import sys
from importlib.metadata import entry_points

import numpy as np
import pytest
import xarray as xr
from conftest import sandbox_info
from pde.solvers.base import SolverBase

from sandbox.config import validate
from sandbox.experiment import run_scene
from sandbox.solvers import ETD1Solver, registered
from sandbox.solvers.base import GROUP, solver_class

OUTSIDE = '''
"""Exponential Euler under another name, written as an outside plugin."""
from typing import ClassVar

from sandbox.solvers import ETD1Solver


class OutsideETD1(ETD1Solver):
    """Exponential Euler, from an outside package."""

    name: ClassVar[str] = "outside_etd1"
'''

SCENE = {
    "geometry": {"kind": "plane", "Lx": 40.0, "Ly": 40.0},
    "grid": {"shape": [32, 16], "method": "spectral"},
    "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "gamma2": 0.25, "a": 0.02}},
    "initial": {"kind": "expression", "expression": "0.01*cos(2*pi*3*x/40)"},
    "solver": {"name": "outside_etd1", "dt": 0.5},
    "time": {"t_end": 5, "save_every": 5},
    "trackers": {"progress": False, "pattern": False},
}


@pytest.fixture
def outside_solver(plugins, monkeypatch):
    """The plugin installed as an outside distribution; py-pde's solver registry is
    restored afterwards (the plugin's class registers itself there when imported)."""
    monkeypatch.setattr(SolverBase, "_subclasses", dict(SolverBase._subclasses))
    return plugins("outside_solver", OUTSIDE, GROUP, "outside_etd1 = outside_solver:OutsideETD1")


def test_the_builtin_solvers_come_in_through_the_entry_points():
    names = {ep.name: ep.value for ep in entry_points(group=GROUP)}
    assert names == {
        "etd1": "sandbox.solvers.exponential:ETD1Solver",
        "etdrk2": "sandbox.solvers.exponential:ETDRK2Solver",
        "etdrk4": "sandbox.solvers.exponential:ETDRK4Solver",
        "sbdf2": "sandbox.solvers.imex:SBDF2Solver",
        "stabilized": "sandbox.solvers.stabilized:StabilizedSolver",
    }
    solvers = registered()
    for name in names:
        assert solver_class(name) is solvers[name] and solvers[name].name == name


def test_an_outside_solver_is_registered_and_runs_a_scene_by_name(outside_solver, tmp_path):
    assert "outside_solver" not in sys.modules  # found by its entry point, not imported
    solvers = registered()
    assert "outside_etd1" in solvers and issubclass(solvers["outside_etd1"], ETD1Solver)
    assert solvers["outside_etd1"].__module__ == "outside_solver"
    scene = validate(SCENE, "outside.yaml")
    run_scene(scene, tmp_path / "outside.nc")
    reference = validate({**SCENE, "solver": {"name": "etd1", "dt": 0.5}}, "etd1.yaml")
    run_scene(reference, tmp_path / "etd1.nc")
    with xr.open_dataset(tmp_path / "outside.nc") as a, xr.open_dataset(tmp_path / "etd1.nc") as b:
        assert float(a["time"][-1]) == 5.0
        np.testing.assert_array_equal(a["u"].values, b["u"].values)  # the same scheme


def test_sandbox_info_lists_the_outside_solver(outside_solver):
    result = sandbox_info(outside_solver)
    assert result.returncode == 0, result.stderr
    assert "outside_etd1" in result.stdout and "from an outside package" in result.stdout


def test_a_broken_solver_plugin_is_left_out_with_a_warning(plugins):
    plugins(
        "broken_solver",
        "class NotASolver:\n    name = 'broken'\n",
        GROUP,
        "broken = broken_solver:NotASolver",
    )
    with pytest.warns(UserWarning, match="'broken'.*not a StiffSolver subclass"):
        solvers = registered()
    assert "broken" not in solvers and "etd1" in solvers
    with pytest.raises(KeyError, match="unknown solver 'etd2'"):
        solver_class("etd2")
