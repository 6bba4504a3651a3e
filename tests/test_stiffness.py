"""``nonlinear_stiffness`` of the models against the linearisation of N, measured numerically.

For N'(u)v = D:∇∇v + B·∇v + Cv (the principal part relative to the metric):

- C = N'(u)·1, and
- for any smooth w, N'[w²] − 2w N'[w] + w² N'[1] = 2 D:∇w∇w, so with w = w(θ1) or w(θ2)
  (orthogonal coordinates, diagonal D) the quotient by 2|∇w|² is D's eigenvalue along
  that coordinate line.

N'(u)v is the central difference (N(u + εv) − N(u − εv))/2ε, exact to O(ε²) for the cubic N.
"""

from __future__ import annotations

import numpy as np
import pytest

import geometries
from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE
from sandbox.models.normal_form import NormalFormPDE

EPSILON = 1e-4


def derivative(model, grid, u, v):
    plus = model.nonlinear_rate(u + EPSILON * v, grid)
    minus = model.nonlinear_rate(u - EPSILON * v, grid)
    return (plus - minus) / (2 * EPSILON)


def probes(grid):
    """Smooth test functions w with the points where ∇w is large and along a principal
    direction: sin and cos of the coordinates on periodic surfaces (at every point one of
    them has |w'| ≥ 0.7); on spheres, where D is isotropic, the Cartesian coordinates."""
    t1, t2 = grid.coordinate_arrays
    if grid.geometry.theta2_ends == "poles":
        ops = grid.operators
        for w in grid.geometry.embedding(t1, t2):
            gradient_squared = ops.gradient_squared(w)
            yield w, gradient_squared >= 0.3 * gradient_squared.max()
        return
    for angle in (t1 + 0 * t2, 2 * t2 + 0 * t1):
        yield np.sin(angle), np.abs(np.cos(angle)) >= 0.7
        yield np.cos(angle), np.abs(np.sin(angle)) >= 0.7


def measured_stiffness(model, grid, u) -> tuple[float, float]:
    """(max(0, −min C), max(0, max D)) from directional derivatives of N."""
    zeroth = derivative(model, grid, u, np.ones_like(u))
    principal = -np.inf
    for w, where in probes(grid):
        second = (
            derivative(model, grid, u, w * w)
            - 2 * w * derivative(model, grid, u, w)
            + w * w * zeroth
        )
        quotient = second[where] / (2 * grid.operators.gradient_squared(w)[where])
        principal = max(principal, float(np.max(quotient)))
    return max(0.0, -float(zeroth.min())), max(0.0, principal)


def pattern(grid, amplitude: float) -> np.ndarray:
    t1, t2 = grid.coordinate_arrays
    return amplitude * (np.cos(3 * t1) * np.sin(t2) ** 2 + 0.6 * np.sin(2 * t2) + 0.3)


CASES = {
    "eq43-sphere": lambda: (
        geometries.Sphere(12.0).make_grid((96, 48)),
        SphereWrinklingPDE(-0.12, 1 / 12, 0.035, 0.0026, 0.009, 0.0625, 0.0052),
    ),
    "normal-form-plane": lambda: (
        geometries.Plane(40.0, 40.0).make_grid((64, 64)),
        NormalFormPDE(0.787, 0.333),
    ),
    "eq34-torus": lambda: (
        (torus := geometries.Torus(8.0, 3.0)).make_grid((96, 64)),
        SurfaceWrinklingPDE(torus, gamma0=-0.1, gamma2=1 / 12, a=0.03, b=0.01, c=0.02, nu=0.5),
    ),
    "eq34-torus-local": lambda: (
        (torus := geometries.Torus(8.0, 3.0)).make_grid((96, 64)),
        SurfaceWrinklingPDE.with_local_coefficients(
            torus,
            nu=0.4,
            gamma_bar=-0.05,
            a_tilde=0.03,
            a2_tilde=-0.01,
            sigma_e=0.5,
            c_tilde=0.2,
            Es_over_Ef=0.11,
        ),
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("amplitude", [0.5, 8.0])
def test_stiffness_is_that_of_the_linearised_rate(case, amplitude):
    grid, model = CASES[case]()
    u = pattern(grid, amplitude)
    reported = model.nonlinear_stiffness(u, grid)
    expected = measured_stiffness(model, grid, u)
    assert reported[0] == pytest.approx(expected[0], rel=1e-6, abs=1e-9)
    # D from the w² identity carries the grid's O(h²) product-rule error on fd parts
    assert reported[1] == pytest.approx(expected[1], rel=1e-3, abs=1e-6)


def test_eq34_on_a_sphere_reports_the_stiffness_of_eq43():
    sphere = geometries.Sphere(10.0)
    grid = sphere.make_grid((64, 32))
    nu, radius = 0.5, 10.0
    parameters = {"gamma0": -0.1, "gamma2": 1 / 12, "a": 0.03, "b": 0.01, "c": 0.02}
    eq34 = SurfaceWrinklingPDE(sphere, nu=nu, **parameters)
    eq43 = SphereWrinklingPDE(
        **parameters, Gamma1=(1 + nu) / (2 * radius), Gamma2=(1 + nu) / (2 * radius**2)
    )
    u = pattern(grid, 3.0)
    (c34, d34), (c43, d43) = eq34.nonlinear_stiffness(u, grid), eq43.nonlinear_stiffness(u, grid)
    assert d34 == pytest.approx(d43, rel=1e-12)
    # C: divergence forms (eq34) against uΔu, (∇u)² (eq43), equal up to the truncation
    assert c34 == pytest.approx(c43, rel=1e-3)


def test_linear_models_are_not_stiff():
    grid = geometries.Sphere(12.0).make_grid((32, 16))
    model = SphereWrinklingPDE(-0.12, 1 / 12, 0.035)
    assert model.nonlinear_stiffness(pattern(grid, 5.0), grid) == (0.0, 0.0)
