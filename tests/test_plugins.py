"""An outside geometry plugin, found through the entry-point group without editing the package."""

from __future__ import annotations

import numpy as np
import pde
import pytest

import geometries

SPHEROID = '''
"""A prolate spheroid r = a sin θ2, z = c cos θ2, written as an outside plugin."""
from geometries import SurfaceOfRevolution


class Spheroid(SurfaceOfRevolution):
    kind = "spheroid"

    def __init__(self, a, c):
        self.a, self.c = float(a), float(c)
        super().__init__("a*sin(theta2)", "c*cos(theta2)", {"a": self.a, "c": self.c})

    def parameters(self):
        return {"a": self.a, "c": self.c}
'''


@pytest.fixture
def spheroid_plugin(plugins):
    """The spheroid installed as an outside plugin distribution."""
    plugins(
        "spheroid_plugin", SPHEROID, "sandbox.geometries", "spheroid = spheroid_plugin:Spheroid"
    )


def prolate_spheroid_area(a: float, c: float) -> float:
    e = np.sqrt(1 - a**2 / c**2)
    return 2 * np.pi * a**2 * (1 + c / (a * e) * np.arcsin(e))


def test_outside_plugin_is_found_and_works(spheroid_plugin):
    assert "spheroid" in geometries.available()
    spheroid = geometries.get("spheroid", a=3.0, c=5.0)
    assert spheroid.kind == "spheroid"
    grid = spheroid.make_grid((64, 32), method="fd")
    np.testing.assert_allclose(grid.volume, prolate_spheroid_area(3.0, 5.0), rtol=1e-10)
    fields = spheroid.curvature_fields(grid)
    # Gauss–Bonnet holds to the quadrature's second order on a spheroid
    np.testing.assert_allclose(fields["K"].integral, 4 * np.pi, rtol=5e-3)
    # operators work through py-pde, and serialisation finds the plugin by name
    t1, t2 = grid.coordinate_arrays
    u = pde.ScalarField(grid, np.cos(t2) + np.sin(t2) * np.cos(t1))
    assert abs(u.laplace(None).integral) < 1e-10
    assert pde.grids.base.GridBase.from_state(grid.state_serialized) == grid


def test_gauss_bonnet_converges_on_the_plugin(spheroid_plugin):
    errors = []
    for n in (16, 32, 64):
        grid = geometries.get("spheroid", a=3.0, c=5.0).make_grid((2 * n, n), method="fd")
        errors.append(abs(grid.geometry.curvature_fields(grid)["K"].integral - 4 * np.pi))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), orders
