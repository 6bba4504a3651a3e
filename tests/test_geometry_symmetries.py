"""The continuous symmetries a geometry declares (``round``, ``axisymmetric``, ``translations``
of geometries.base.Geometry) and the generators sandbox.steady.symmetry makes of them:

- the built-in surfaces keep their generators (sphere L_x, L_y, L_z; torus and surface
  of revolution ∂_θ1; plane ∂_x, ∂_y), and an ellipsoid declares what its semi-axes give:
  a spheroid (a = b) the rotation ∂_θ1, a round one (a = b = c) the three rotations,
  a triaxial one none; a bumpy sphere with m = 0 is axisymmetric;
- the round ellipsoid's generators are the sphere's, value for value, on the same grid;
- the axisymmetric subspace takes the spheroid and refuses the triaxial ellipsoid;
- Newton on a spheroid imposes the rotation's phase condition and converges
  quadratically; its state has 1 symmetry mode, a round ellipsoid's 3, a triaxial one's 0.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import geometries
from geometries.bumpy_sphere import BumpySphere
from geometries.ellipsoid import Ellipsoid
from geometries.fields import SurfaceScalarField
from sandbox import steady
from sandbox.models.eq34 import SurfaceWrinklingPDE
from sandbox.steady.subspace import SubspaceError, subspace_of
from sandbox.steady.symmetry import generators

EQ34 = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.0003, "c": 0.0095, "nu": -0.5}
ROTATIONS = ["L_x", "L_y", "L_z"]
DECLARED = {
    "sphere": (geometries.Sphere(8.0), ROTATIONS),
    "torus": (geometries.Torus(10.0, 4.0), ["d_theta1"]),
    "revolution": (
        geometries.SurfaceOfRevolution("8*sin(theta2)", "12*cos(theta2)"),
        ["d_theta1"],
    ),
    "plane": (geometries.Plane(20.0, 12.0), ["d_x", "d_y"]),
    "spheroid": (Ellipsoid(8.0, 8.0, 12.0), ["d_theta1"]),
    "round_ellipsoid": (Ellipsoid(8.0, 8.0, 8.0), ROTATIONS),
    "triaxial": (Ellipsoid(8.0, 10.0, 12.0), []),
    "bumpy_m0": (BumpySphere(8.0, 3, 0, 0.1), ["d_theta1"]),
    "bumpy_m2": (BumpySphere(8.0, 3, 2, 0.1), []),
}


@pytest.mark.parametrize("name", sorted(DECLARED))
def test_each_geometry_declares_its_generators(name):
    geometry, expected = DECLARED[name]
    grid = geometry.make_grid((24, 12), method="fd")
    assert list(generators(grid)) == expected


def test_the_round_ellipsoid_has_the_spheres_rotations_value_for_value():
    sphere = geometries.Sphere(8.0).make_grid((24, 12), method="fd")
    ellipsoid = Ellipsoid(8.0, 8.0, 8.0).make_grid((24, 12), method="fd")
    u = np.random.default_rng(3).normal(size=sphere.shape)
    for name, act in generators(sphere).items():
        np.testing.assert_allclose(generators(ellipsoid)[name](u), act(u), rtol=0, atol=1e-12)


def test_the_axisymmetric_subspace_follows_the_declaration():
    grid = Ellipsoid(8.0, 8.0, 12.0).make_grid((24, 12), method="fd")
    assert subspace_of(grid, "axisymmetric").name == "axisymmetric"
    triaxial = Ellipsoid(8.0, 10.0, 12.0).make_grid((24, 12), method="fd")
    with pytest.raises(SubspaceError, match="geometry 'ellipsoid' has none"):
        subspace_of(triaxial, "axisymmetric")


def steady_state(geometry, tol: float):
    """(model, Newton's result) on the 64 × 32 finite volumes of ``geometry``: Eq. (34)
    from small random data integrated to t = 2000, then Newton (pseudo-time where needed)."""
    grid = geometry.make_grid((64, 32), method="fd")
    model = SurfaceWrinklingPDE(geometry, **EQ34)
    start = SurfaceScalarField(grid, 0.1 * np.random.default_rng(1).normal(size=grid.shape))
    guess = model.solve(start, t_range=2000, dt=5.0, solver="sbdf2", tracker=None)
    return model, steady.solve(model, guess, tol=tol)


@pytest.mark.slow
def test_a_spheroid_newton_has_the_rotation_and_converges_quadratically():
    model, found = steady_state(Ellipsoid(8.0, 8.0, 12.0), 1e-7)
    assert found.symmetries == ["d_theta1"]
    polished = steady.solve(model, found.u, tol=1e-11, globalisation="line_search")
    assert polished.symmetries == ["d_theta1"]
    assert all(step == 1 for step in polished.step_lengths)
    r = polished.residuals
    assert r[-1] <= 1e-11 and len(r) <= 4
    for before, after in itertools.pairwise(r):
        assert after <= 10 * before**2 / r[0]
    assert polished.drift < 1e-8  # the grid keeps the rotation (shifts by a cell exactly)
    found = steady.stability(model, polished.u, k=6, system=polished.system)
    assert found.symmetry_modes == 1 and found.unstable_modes == 0


@pytest.mark.slow
@pytest.mark.parametrize(("axes", "modes"), [((8.0, 8.0, 8.0), 3), ((8.0, 10.0, 12.0), 0)])
def test_round_and_triaxial_ellipsoid_states_have_three_and_no_symmetry_modes(axes, modes):
    # to 1e-7: the finite volumes break the round ellipsoid's L_x and L_y (drift 1.6e-5),
    # and Newton's residual there wanders between 1e-8 and 1.4e-7 after step 19 (measured)
    model, found = steady_state(Ellipsoid(*axes), 1e-7)
    assert len(found.symmetries) == modes and found.residual <= 1e-7
    stability = steady.stability(model, found.u, k=6, system=found.system)
    assert stability.symmetry_modes == modes and stability.unstable_modes == 0
