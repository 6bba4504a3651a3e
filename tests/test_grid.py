"""py-pde integration of surface grids: identity, caching, serialisation, plotting, storage."""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np
import pde
import pytest
from pde.grids.base import GridBase

import geometries


def test_grids_of_different_radii_are_unequal_and_do_not_share_operators():
    small = geometries.Sphere(1.0).make_grid((32, 16))
    large = geometries.Sphere(10.0).make_grid((32, 16))
    assert small != large
    assert small._cache_hash() != large._cache_hash()
    assert not small.compatible_with(large)
    t2 = small.coordinate_arrays[1]
    u_small, u_large = pde.ScalarField(small, np.cos(t2)), pde.ScalarField(large, np.cos(t2))
    # same data, same shape: py-pde's default cache would return the radius-1 operator
    for backend in ("numpy", "numba"):
        lap_small = u_small.laplace(None, backend=backend).data
        lap_large = u_large.laplace(None, backend=backend).data
        np.testing.assert_allclose(lap_small, -2 * np.cos(t2), atol=1e-11)
        np.testing.assert_allclose(lap_large, -2 * np.cos(t2) / 100, atol=1e-13)


def test_equality_includes_method_torus_radii_and_profile():
    torus = geometries.Torus(3.0, 1.0)
    assert torus.make_grid((16, 8)) == geometries.Torus(3.0, 1.0).make_grid((16, 8))
    assert torus.make_grid((16, 8)) != torus.make_grid((16, 8), method="fd")
    assert torus.make_grid((16, 8)) != geometries.Torus(3.0, 1.5).make_grid((16, 8))
    spheroid_a = geometries.SurfaceOfRevolution("sin(theta2)", "2*cos(theta2)")
    spheroid_b = geometries.SurfaceOfRevolution("sin(theta2)", "3*cos(theta2)")
    assert spheroid_a.make_grid((16, 8), "fd") != spheroid_b.make_grid((16, 8), "fd")
    assert spheroid_a.make_grid((16, 8), "fd") == geometries.SurfaceOfRevolution(
        "sin(theta2)", "2*cos(theta2)"
    ).make_grid((16, 8), "fd")


@pytest.mark.parametrize(
    "geometry",
    [
        geometries.Sphere(4.0),
        geometries.Torus(3.0, 1.0),
        geometries.Plane(5.0, 7.0),
        geometries.SurfaceOfRevolution.torus(3.0, 1.0),
    ],
    ids=repr,
)
def test_state_round_trip(geometry):
    grid = geometry.make_grid((16, 8), method="fd")
    for copy in (
        GridBase.from_state(grid.state_serialized),
        pickle.loads(pickle.dumps(grid)),
        grid.copy(),
    ):
        assert copy == grid
        np.testing.assert_allclose(copy.cell_volumes, grid.cell_volumes)
    field = pde.ScalarField.random_uniform(grid, rng=np.random.default_rng(1))
    again = pde.ScalarField.from_state(field.attributes, field.data)
    assert again.grid == grid
    np.testing.assert_array_equal(again.data, field.data)


@pytest.mark.slow
def test_pypde_solver_and_storage_run_on_a_torus():
    """py-pde's own DiffusionPDE, explicit solver and MemoryStorage on a surface grid."""
    grid = geometries.Torus(3.0, 1.0).make_grid((32, 16))
    t1 = grid.coordinate_arrays[0]
    state = pde.ScalarField(grid, np.cos(t1))
    storage = pde.MemoryStorage()
    result = pde.DiffusionPDE(diffusivity=1.0, bc="auto_periodic_neumann").solve(
        state, t_range=0.2, dt=1e-3, solver="euler", tracker=storage.tracker(0.1)
    )
    assert len(storage) == 3
    # diffusion conserves the integral and decreases the variance
    np.testing.assert_allclose(result.integral, state.integral, atol=1e-10)
    assert np.var(result.data) < np.var(state.data)


@pytest.mark.slow
def test_bc_none_and_auto_periodic_neumann_agree_on_closed_surfaces(surface_grid):
    t1, t2 = surface_grid.coordinate_arrays
    u = pde.ScalarField(surface_grid, np.cos(t1) * np.sin(t2) ** 2)
    for op in ("laplace", "gradient", "bilaplace"):
        a = u.apply_operator(op, bc=None).data
        b = u.apply_operator(op, bc="auto_periodic_neumann").data
        np.testing.assert_array_equal(a, b)


def test_image_data_and_plot():
    grid = geometries.Sphere(2.0).make_grid((16, 8))
    field = pde.ScalarField(grid, grid.coordinate_arrays[1])
    image = grid.get_image_data(field.data)
    assert image["data"].shape == (16, 8)
    assert image["label_x"] == "theta1" and image["label_y"] == "theta2"
    field.plot(action="none")


def test_spectral_request_without_basis_is_a_clear_error():
    spheroid = geometries.SurfaceOfRevolution("sin(theta2)", "2*cos(theta2)")
    with pytest.raises(ValueError, match="method='fd'"):
        spheroid.make_grid((16, 8))
    with pytest.raises(ValueError, match="method='fem'"):
        spheroid.make_grid((16, 8), method="fem")
    with pytest.raises(ValueError, match="even"):
        geometries.Sphere(1.0).make_grid((15, 8), method="fd").operators  # noqa: B018


@pytest.mark.slow
def test_scenes_build_only_what_they_need():
    """ducc0 is imported for spectral sphere grids only; no curvature unless asked."""
    code = (
        "import sys, numpy as np, pde, geometries\n"
        "for g in (geometries.Torus(3, 1), geometries.Plane(4, 4)):\n"
        "    grid = g.make_grid((16, 8)); pde.ScalarField(grid, 1.0).laplace(None)\n"
        "grid = geometries.Sphere(2).make_grid((16, 8), method='fd')\n"
        "pde.ScalarField(grid, 1.0).laplace(None)\n"
        "assert grid.operators.built_tensors() == {'metric'}\n"
        "assert 'ducc0' not in sys.modules\n"
        "grid = geometries.Sphere(2).make_grid((16, 8))\n"
        "pde.ScalarField(grid, 1.0).laplace(None)\n"
        "assert 'ducc0' in sys.modules and not grid.operators.built_tensors()\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
