"""The surface fields of geometries.fields, and py-pde's own classes left untouched.

Importing geometries and the sandbox changes nothing of py-pde: its field classes keep
their own ``smooth``, ``interpolate``, ``insert`` and ``from_expression`` (and give
py-pde's results on its grids); surface grids get the right behaviour through the
subclasses, which every field the sandbox makes on a surface is.
"""

from __future__ import annotations

import pickle

import numpy as np
import pde
import pytest
from pde.fields import datafield_base, scalar, tensorial, vectorial
from pde.fields.datafield_base import DataFieldBase
from scipy import ndimage

import geometries
import sandbox
import sandbox.models
import sandbox.solvers
from geometries.fields import (
    SurfaceScalarField,
    SurfaceTensor2Field,
    SurfaceVectorField,
    is_surface_grid,
    surface_field,
)

assert sandbox  # imported for what it might install


# --- py-pde untouched ------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["smooth", "interpolate", "insert"])
def test_pypde_field_methods_are_pypdes_own(name):
    method = DataFieldBase.__dict__[name]
    assert method.__module__ == "pde.fields.datafield_base"
    assert method.__qualname__ == f"DataFieldBase.{name}"
    assert not hasattr(method, "_pypde_original") and not hasattr(method, "__wrapped__")
    assert getattr(datafield_base.DataFieldBase, name) is method
    for cls in (pde.ScalarField, pde.VectorField, pde.Tensor2Field):
        assert getattr(cls, name) is method, (cls, name)


@pytest.mark.parametrize(
    ("cls", "module"),
    [(pde.ScalarField, scalar), (pde.VectorField, vectorial), (pde.Tensor2Field, tensorial)],
)
def test_pypde_from_expression_is_pypdes_own(cls, module):
    function = cls.__dict__["from_expression"].__func__
    assert function.__module__ == module.__name__
    assert function.__qualname__ == f"{cls.__name__}.from_expression"
    assert not hasattr(function, "_pypde_original") and not hasattr(function, "__wrapped__")
    assert cls.from_expression.__func__ is function
    assert pde.ScalarField.get_class_by_rank(0) is pde.ScalarField
    assert DataFieldBase.get_class_by_rank(1) is pde.VectorField


def test_pypde_results_on_a_cartesian_grid():
    grid = pde.CartesianGrid([[0, 8]], 16, periodic=True)
    field = pde.ScalarField.from_expression(grid, "cos(2*pi*x/8)")
    np.testing.assert_allclose(field.data, np.cos(2 * np.pi * grid.axes_coords[0] / 8))
    expected = ndimage.gaussian_filter1d(field.data, 1.5 / 0.5, mode="wrap")
    np.testing.assert_allclose(field.smooth(1.5).data, expected)
    c = grid.axes_coords[0]
    point = np.array([0.5 * (c[3] + c[4])])
    assert field.interpolate(point) == pytest.approx(0.5 * (field.data[3] + field.data[4]))
    empty = pde.ScalarField(grid)
    empty.insert(np.array([c[5]]), 2.0)
    assert empty.data[5] == pytest.approx(2.0 / grid.cell_volumes[5]) and empty.integral == 2.0
    vector = pde.VectorField.from_expression(grid, ["x"])
    np.testing.assert_allclose(vector.data[0], c)
    tensor = pde.Tensor2Field.from_expression(grid, [["2"]])
    np.testing.assert_allclose(tensor.data, 2.0)
    assert type(field) is pde.ScalarField and type(field.smooth(1.0)) is pde.ScalarField


def test_pypde_classes_on_a_surface_grid_are_pypdes():
    """pde.ScalarField(surface_grid).smooth() is py-pde's filter in index space (θ1, θ2),
    which differs from the heat kernel; the surface class gives the heat kernel."""
    grid = geometries.Sphere(5.0).make_grid((32, 16))
    u = pde.ScalarField.random_normal(grid, rng=np.random.default_rng(0))
    index_space = ndimage.gaussian_filter(
        u.data, 1.0 / grid.discretization, mode=["wrap", "reflect"]
    )
    np.testing.assert_allclose(u.smooth(1.0).data, index_space)
    heat = SurfaceScalarField(grid, u.data).smooth(1.0).data
    np.testing.assert_allclose(heat, grid.heat_kernel(u.data, 0.5))
    assert not np.allclose(heat, index_space)


# --- the surface fields ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def sphere():
    return geometries.Sphere(5.0).make_grid((32, 16))


def test_fields_stay_surface_fields(sphere, tmp_path):
    u = sphere.field_from_expression("cos(theta2) + sin(theta2)*cos(theta1)", label="u")
    assert is_surface_grid(sphere) and not is_surface_grid(pde.UnitGrid([4]))
    for made in (u.copy(), u + 1, 2 * u, u * u, u - u, -u, np.sin(u), u.laplace(None), u**2):
        assert type(made) is SurfaceScalarField
    grad = u.gradient(None)
    assert type(grad) is SurfaceVectorField
    assert type(grad * u) is SurfaceVectorField and type(grad.copy()) is SurfaceVectorField
    for made in (grad[0], grad @ grad, grad.dot(grad), grad.to_scalar(), grad.divergence(None)):
        assert type(made) is SurfaceScalarField
    tensor = grad.outer_product(grad)
    assert type(tensor) is SurfaceTensor2Field
    assert type(tensor.trace()) is SurfaceScalarField and type(tensor[0, 1]) is SurfaceScalarField
    assert type(tensor.dot(grad)) is SurfaceVectorField
    np.testing.assert_allclose((grad @ grad).data, np.sum(grad.data**2, axis=0))
    # a component is a view, as py-pde's
    grad[1].data[...] = 0.0
    assert np.all(grad.data[1] == 0.0)
    assert type(SurfaceScalarField.random_normal(sphere)) is SurfaceScalarField
    assert type(pickle.loads(pickle.dumps(u))) is SurfaceScalarField
    pytest.importorskip("h5py")
    u.to_file(str(tmp_path / "u.h5"))
    again = pde.fields.base.FieldBase.from_file(str(tmp_path / "u.h5"))
    assert type(again) is SurfaceScalarField and again.grid == sphere
    np.testing.assert_array_equal(again.data, u.data)


def test_surface_field_converts_pypde_fields(sphere):
    plain = pde.ScalarField(sphere, 1.0, label="v")
    converted = surface_field(plain)
    assert type(converted) is SurfaceScalarField and converted.label == "v"
    np.testing.assert_array_equal(converted.data, plain.data)
    assert surface_field(converted) is converted
    assert type(surface_field(pde.VectorField(sphere))) is SurfaceVectorField
    assert type(surface_field(pde.Tensor2Field(sphere))) is SurfaceTensor2Field


def test_other_grids_keep_pypde_behaviour():
    grid = pde.UnitGrid([16], periodic=True)
    field = SurfaceScalarField(grid, np.cos(2 * np.pi * grid.axes_coords[0] / 16))
    expected = ndimage.gaussian_filter1d(field.data, 1.5, mode="wrap")
    np.testing.assert_allclose(field.smooth(1.5).data, expected)
    assert field.interpolate(np.array([3.5])) == pytest.approx(field.data[3])


@pytest.mark.slow  # over 4 s in the quick tier
def test_interpolate_and_insert_on_gauss_legendre_rings():
    """py-pde's cells are uniform; the surface fields map a point to the uniform point of
    the same cell coordinates, so a ring's centre gives the ring's value."""
    grid = geometries.Sphere(5.0).make_grid((16, 8), nodes="gauss_legendre")
    t1, t2 = grid.coordinate_arrays
    data = np.cos(t2) + 0.1 * np.cos(t1)
    field = SurfaceScalarField(grid, data)
    centres = np.stack([t1[3], t2[3]], axis=-1)  # column 3, every ring
    np.testing.assert_allclose(field.interpolate(centres), data[3], atol=1e-12)
    plain = pde.ScalarField(grid, data).interpolate(centres)
    assert not np.allclose(plain, data[3])  # py-pde's own reads uniform cells
    empty = SurfaceScalarField(grid)
    empty.insert(np.array([t1[2, 1], t2[2, 1]]), 3.0)
    assert empty.data[2, 1] == pytest.approx(3.0 / grid.cell_volumes[2, 1])
    assert np.count_nonzero(empty.data) == 1


def test_sandbox_fields_are_surface_fields(sphere):
    fields = sphere.geometry.curvature_fields(sphere)
    assert type(fields["H"]) is SurfaceScalarField
    assert type(fields["b_upper"]) is SurfaceTensor2Field
    model = sandbox.models.model_class("eq43")(gamma0=-0.08, gamma2=2.0, a=0.0151)
    state = pde.ScalarField(sphere, 0.01 * np.cos(sphere.coordinate_arrays[1]))
    assert type(model.evolution_rate(state)) is SurfaceScalarField
    final = model.solve(state, t_range=0.2, dt=0.1, solver="etd1", tracker=None)
    assert type(final) is SurfaceScalarField


def test_a_plans_initial_state_is_a_surface_field():
    from sandbox.config import validate
    from sandbox.plan import make_plan

    scene = {
        "geometry": {"kind": "sphere", "radius": 10.0},
        "grid": {"shape": [32, 16], "method": "spectral"},
        "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.02}},
        "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
        "solver": {"name": "etd1", "dt": 0.5},
        "time": {"t_end": 1, "save_every": 1},
        "trackers": {"progress": False, "pattern": False},
    }
    state = make_plan(validate(scene, "sphere.yaml")).state
    assert type(state) is SurfaceScalarField
    np.testing.assert_allclose(state.smooth(1.0).data, state.grid.heat_kernel(state.data, 0.5))
