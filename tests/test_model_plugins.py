"""An outside model plugin, found through the entry-point group ``sandbox.models`` and run
from a scene file without editing the package."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from conftest import sandbox_info

from sandbox.config import SceneError, validate
from sandbox.experiment import run_scene
from sandbox.models import model_class

DRIFT = '''
"""Eq. (43) with a drift: ∂t u = (Eq. 43) − v ∂_1 u, written as an outside plugin."""
from dataclasses import dataclass
from typing import ClassVar

from sandbox.models import Eq43Coefficients, SphereWrinklingPDE, coefficient


@dataclass(frozen=True, kw_only=True)
class DriftCoefficients(Eq43Coefficients):
    velocity: float = coefficient(0.0, "drift velocity along the first axis", units="h/tau_h")


class DriftPDE(SphereWrinklingPDE):
    """Eq. (43) plus a drift −v ∂_1 u."""

    equation: ClassVar[str] = "drift43"
    Coefficients: ClassVar[type] = DriftCoefficients
    takes_table1: ClassVar[bool] = False

    def __init__(self, velocity=0.0, **eq43):
        super().__init__(**eq43)
        self.velocity = velocity
        self._drift = DriftCoefficients(velocity=velocity, **eq43)

    @classmethod
    def build(cls, coefficients, geometry):
        return cls(**coefficients.as_dict())

    @property
    def coefficients(self):
        return self._drift

    def nonlinear_uses_gradient(self):
        return True

    def nonlinear_rate(self, state_array, grid, laplace_u=None, du=None):
        if du is None:
            du = grid.operators.covariant_gradient(state_array)
        rate = super().nonlinear_rate(state_array, grid, laplace_u, du)
        return rate - self.velocity * du[0]
'''

SCENE = {
    "geometry": {"kind": "plane", "Lx": 40.0, "Ly": 40.0},
    "grid": {"shape": [64, 32], "method": "spectral"},
    "model": {
        "equation": "drift43",
        "coefficients": {"gamma0": -0.08, "a": 0.0151, "velocity": 0.5},
    },
    "initial": {"kind": "expression", "expression": "0.01*cos(2*pi*3*x/40)"},
    "solver": {"name": "etdrk4", "dt": 0.1},
    "time": {"t_end": 20, "save_every": 5},
    "trackers": {"progress": False, "pattern": False},
}


@pytest.fixture
def drift_plugin(plugins):
    """Eq. (43) with a drift, installed as an outside plugin distribution."""
    return plugins("drift_plugin", DRIFT, "sandbox.models", "drift43 = drift_plugin:DriftPDE")


def test_an_outside_model_runs_from_a_scene_and_drifts_exactly(drift_plugin, tmp_path):
    scene = validate(SCENE, "drift.yaml")
    assert scene["model"]["coefficients"]["velocity"] == 0.5
    assert scene["model"]["coefficients"]["gamma2"] == pytest.approx(1 / 12)  # its default
    run_scene(scene, tmp_path / "drift.nc")
    with xr.open_dataset(tmp_path / "drift.nc") as ds:
        u = ds["u"].isel(time=-1).values
        x = ds["x"].values
        t = float(ds["time"][-1])
        assert "drift43" in ds.attrs["model"] and "velocity" in ds.attrs["model"]
    k = 2 * math.pi * 3 / 40
    growth = 0.08 * k**2 - k**4 / 12 - 0.0151  # −γ0k² − γ2k⁴ − a
    exact = 0.01 * math.exp(growth * t) * np.cos(k * (x - 0.5 * t))
    np.testing.assert_allclose(u, np.broadcast_to(exact[:, None], u.shape), atol=1e-8)


def test_an_outside_model_is_validated_by_its_own_declaration(drift_plugin):
    bad = {**SCENE, "model": {"equation": "drift43", "coefficients": {"gamma0": -0.08}}}
    bad["model"]["coefficients"].update({"a": "x", "velocty": 1.0})
    with pytest.raises(SceneError) as info:
        validate(bad, "drift.yaml")
    text = str(info.value)
    assert "model.coefficients.a: 'x'" in text
    assert "model.coefficients.velocty: unknown key" in text and "'velocity'" in text
    table = {**SCENE, "model": {"equation": "drift43", "material": {"kappa": 0.1}}}
    with pytest.raises(SceneError, match=r"takes model\.coefficients"):
        validate(table, "drift.yaml")


def test_sandbox_info_lists_the_outside_model(drift_plugin):
    result = sandbox_info(drift_plugin)
    assert result.returncode == 0, result.stderr
    assert "drift43" in result.stdout and "drift velocity" in result.stdout
    assert model_class("drift43").equation == "drift43"


def test_the_seed_models_come_in_through_the_entry_points():
    from importlib.metadata import entry_points

    names = {ep.name: ep.value for ep in entry_points(group="sandbox.models")}
    assert names == {
        "eq43": "sandbox.models.eq43:SphereWrinklingPDE",
        "eq34": "sandbox.models.eq34:SurfaceWrinklingPDE",
        "normal-form": "sandbox.models.normal_form:NormalFormPDE",
    }
    for name in names:
        assert model_class(name).equation == name


def test_solvers_are_registered_in_a_fresh_interpreter():
    code = (
        "import geometries, pde\n"
        "from sandbox.models import SphereWrinklingPDE\n"
        "eq = SphereWrinklingPDE(-0.08, 1 / 12, 0.0151, c=0.0095)\n"
        "g = geometries.Plane(20.0, 20.0).make_grid((16, 16))\n"
        "u = pde.ScalarField.random_normal(g, std=0.01)\n"
        "print(eq.solve(u, t_range=10, dt=1, solver='etdrk4', tracker=None).data.std())\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert float(result.stdout) > 0


def test_import_sandbox_gives_the_public_names_and_stays_light():
    code = (
        "import sys, sandbox\n"
        "heavy = [m for m in ('xarray', 'netCDF4', 'matplotlib', 'dask') if m in sys.modules]\n"
        "names = [n for n in sandbox.__all__ if getattr(sandbox, n) is None]\n"
        "print(heavy, names, sandbox.open_result.__module__, sandbox.run_scene.__module__)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["[]", "[]", "sandbox.analysis", "sandbox.experiment"]
