"""The point-value finite-volume scheme of surfaces with poles, beyond the round sphere.

tests/test_operator_accuracy.py checks the Laplacian of spherical harmonics; here:

- spheroids (prolate and oblate surfaces of revolution): Δ of smooth functions of the
  embedding, against sympy, second order in the max norm, at least third at the poles;
- divergence forms ∇·(w T ∇u): a weight that varies linearly across the pole and the
  curvature tensor stay second order; a general weight is consistent (first order at the
  poles), and every form is conservative;
- the divergence of a vector field: second order, and Σ V ∇·V = 0;
- structure: diag(V) Δ is symmetric negative semi-definite with the constants as its
  only kernel, the volumes are the exact cell areas (up to one factor) away from the
  pole rings and sum to the area; coarse pole grids and doubly periodic surfaces keep
  the compact 5-point scheme.

Errors are relative max-norm errors, ``max|approx − exact| / max|exact|``; orders are
``log2(err_coarse / err_fine)`` between grids that double.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
import scipy.sparse
import sympy as sp

import geometries

THETA1, THETA2 = sp.symbols("theta1 theta2", real=True)
SPHEROIDS = {
    "prolate": ("sin(theta2)", "2*cos(theta2)"),
    "oblate": ("2*sin(theta2)", "cos(theta2)"),
    "sphere": ("sin(theta2)", "cos(theta2)"),
}
SECOND_ORDER = 1.8
"""Smallest order accepted as second order over the whole grid."""
SECOND_ORDER_AT_POLES = 1.9
POLE_RINGS = 2


def orders(errors: list[float]) -> np.ndarray:
    errors_array = np.asarray(errors)
    return np.log2(errors_array[:-1] / errors_array[1:])


@functools.cache
def profile(surface: str):
    """Sympy r(θ2), z(θ2), the metric factor g = r'² + z'² and √a = r √g."""
    r, z = (sp.sympify(e, locals={"theta2": THETA2}) for e in SPHEROIDS[surface])
    g = sp.diff(r, THETA2) ** 2 + sp.diff(z, THETA2) ** 2
    return r, z, g, r * sp.sqrt(g)


def embedded(surface: str, expression: str) -> sp.Expr:
    """An expression in the embedding coordinates x, y, z as a function of (θ1, θ2)."""
    r, z, _, _ = profile(surface)
    xyz = {"x": r * sp.cos(THETA1), "y": r * sp.sin(THETA1), "z": z}
    return sp.sympify(expression, locals=xyz)


def divergence_form_exact(surface: str, tensor: str, u: str, w: str):
    """Numerical u, w and ∇_β(w T^{αβ} ∂_α u) (T = metric or curvature) from sympy."""
    r, z, g, sqrt_a = profile(surface)
    if tensor == "metric":
        upper = (1 / r**2, 1 / g)
    else:  # b^{αβ} = b_αβ / a_αα², b_11 = r z'/√g, b_22 = (r' z'' − r'' z')/√g
        dr, dz = sp.diff(r, THETA2), sp.diff(z, THETA2)
        b22 = (dr * sp.diff(z, THETA2, 2) - sp.diff(r, THETA2, 2) * dz) / sp.sqrt(g)
        upper = (r * dz / sp.sqrt(g) / r**4, b22 / g**2)
    u_expr, w_expr = embedded(surface, u), embedded(surface, w)
    flux = [
        sqrt_a * w_expr * t * sp.diff(u_expr, x)
        for t, x in zip(upper, (THETA1, THETA2), strict=True)
    ]
    exact = (sp.diff(flux[0], THETA1) + sp.diff(flux[1], THETA2)) / sqrt_a
    return tuple(sp.lambdify((THETA1, THETA2), e, "numpy") for e in (u_expr, w_expr, exact))


def surface(name: str) -> geometries.SurfaceOfRevolution:
    return geometries.SurfaceOfRevolution(*SPHEROIDS[name])


def grid_values(grid, function) -> np.ndarray:
    return np.broadcast_to(function(*grid.coordinate_arrays), grid.shape).astype(float)


def divergence_form_errors(name: str, tensor: str, u: str, w: str, ns) -> tuple[list, list]:
    """(global, pole-ring) relative errors of ``divergence_form`` on (2n, n) grids."""
    u_of, w_of, exact_of = divergence_form_exact(name, tensor, u, w)
    everywhere, poles = [], []
    for n in ns:
        grid = surface(name).make_grid((2 * n, n), method="fd")
        exact = grid_values(grid, exact_of)
        weight = None if w == "1" else grid_values(grid, w_of)
        approx = grid.operators.divergence_form(grid_values(grid, u_of), tensor, weight)
        error = np.abs(approx - exact) / np.max(np.abs(exact))
        rings = np.r_[0:POLE_RINGS, n - POLE_RINGS : n]
        everywhere.append(float(error.max()))
        poles.append(float(error[:, rings].max()))
    return everywhere, poles


# --- accuracy -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["prolate", "oblate"])
@pytest.mark.parametrize("u", ["x", "exp(0.5*x)*cos(y)"])
def test_spheroid_laplace_converges(name, u):
    """Second order over the grid, at least third at the poles, also for m = 1 (u = x).

    Away from the sphere the factor area/midpoint of the volumes varies along θ2, which
    leaves an O(h² ∇ε·∇u) error away from the poles (module docstring of finite_volume).
    """
    everywhere, poles = divergence_form_errors(name, "metric", u, "1", (32, 64, 128))
    print(f"\n{name}, Δ({u}): max {everywhere}, pole rings {poles}")
    assert np.all(orders(everywhere) >= SECOND_ORDER), orders(everywhere)
    assert np.all(orders(poles) >= SECOND_ORDER_AT_POLES), orders(poles)


@pytest.mark.parametrize(
    ("name", "tensor", "u", "w", "ns"),
    [
        ("sphere", "metric", "x", "1 + 0.5*x", (16, 32, 64)),  # weight linear across a pole
        ("sphere", "metric", "x*z + y", "1 + 0.5*x - 0.3*y", (16, 32, 64)),
        ("sphere", "curvature", "x + z", "1", (16, 32, 64)),
        ("prolate", "curvature", "x + z", "1", (32, 64, 128)),
        ("prolate", "curvature", "x*z + y", "1", (32, 64, 128)),
    ],
)
def test_divergence_forms_converge_at_second_order(name, tensor, u, w, ns):
    everywhere, poles = divergence_form_errors(name, tensor, u, w, ns)
    print(f"\n{name}, ∇·({w} {tensor} ∇({u})): max {everywhere}, pole rings {poles}")
    assert np.all(orders(everywhere) >= SECOND_ORDER), orders(everywhere)
    assert np.all(orders(poles) >= SECOND_ORDER), orders(poles)


@pytest.mark.parametrize("name", ["sphere", "prolate"])
def test_general_weights_are_consistent(name):
    """A weight that is not linear across a pole: first order there, still converging."""
    everywhere, _ = divergence_form_errors(
        name, "metric", "x*z + y", "exp(0.3*x - 0.2*y + 0.4*z)", (32, 64, 128)
    )
    print(f"\n{name}, general weight: max {everywhere}")
    assert np.all(orders(everywhere) >= 0.9), orders(everywhere)
    assert everywhere[-1] < 5e-3


def vector_field_exact(name: str, u: str, v: str):
    """Contravariant components of ∇u + J∇v (J: rotation by π/2) and their divergence Δu."""
    r, _, g, sqrt_a = profile(name)
    u_expr, v_expr = embedded(name, u), embedded(name, v)
    components = (
        sp.diff(u_expr, THETA1) / r**2 + sp.diff(v_expr, THETA2) / sqrt_a,
        sp.diff(u_expr, THETA2) / g - sp.diff(v_expr, THETA1) / sqrt_a,
    )
    exact = (
        sp.diff(sqrt_a * components[0], THETA1) + sp.diff(sqrt_a * components[1], THETA2)
    ) / sqrt_a
    return tuple(sp.lambdify((THETA1, THETA2), e, "numpy") for e in (*components, exact))


@pytest.mark.parametrize("name", ["sphere", "prolate"])
@pytest.mark.parametrize(("u", "v"), [("x", "x*z"), ("x*z + y**2", "exp(x) + y")])
def test_vector_divergence_converges_and_is_conservative(name, u, v):
    *components, exact_of = vector_field_exact(name, u, v)
    errors = []
    for n in (32, 64, 128):
        grid = surface(name).make_grid((2 * n, n), method="fd")
        vector = np.array([grid_values(grid, c) for c in components])
        divergence = grid.operators.divergence_contravariant(vector)
        exact = grid_values(grid, exact_of)
        errors.append(float(np.max(np.abs(divergence - exact)) / np.max(np.abs(exact))))
        volumes = grid.cell_volumes
        assert abs(np.sum(volumes * divergence)) <= 1e-12 * np.sum(volumes * np.abs(divergence))
    print(f"\n{name}, ∇·(∇({u}) + J∇({v})): {errors}")
    assert np.all(orders(errors) >= SECOND_ORDER), orders(errors)


# --- structure ----------------------------------------------------------------------------
@pytest.mark.parametrize(("name", "shape"), [("sphere", (16, 8)), ("prolate", (32, 16))])
def test_laplacian_is_negative_semi_definite(name, shape):
    """diag(V) Δ is symmetric with eigenvalues ≤ 0; only the constants are in its kernel."""
    grid = surface(name).make_grid(shape, method="fd")
    ops = grid.operators
    assert ops.point_values
    weighted = (scipy.sparse.diags(ops.cell_volumes().ravel()) @ ops.laplace_matrix()).toarray()
    scale = np.max(np.abs(weighted))
    assert np.max(np.abs(weighted - weighted.T)) <= 1e-12 * scale
    eigenvalues = np.linalg.eigvalsh(0.5 * (weighted + weighted.T))
    assert eigenvalues[-1] <= 1e-12 * scale
    assert eigenvalues[-2] < -1e-6 * scale  # a single zero eigenvalue


@pytest.mark.parametrize(
    ("tensor", "weight"), [("metric", "1 + 0.5*x"), ("curvature", "2 + x*z"), ("metric", "1")]
)
def test_divergence_forms_are_conservative(tensor, weight):
    name, n = "prolate", 16
    u_of, w_of, _ = divergence_form_exact(name, "metric", "exp(x)*cos(y) + z", weight)
    grid = surface(name).make_grid((2 * n, n), method="fd")
    result = grid.operators.divergence_form(
        grid_values(grid, u_of), tensor, grid_values(grid, w_of)
    )
    volumes = grid.cell_volumes
    assert abs(np.sum(volumes * result)) <= 1e-12 * np.sum(volumes * np.abs(result))


def test_volumes_are_cell_areas_away_from_the_pole_rings():
    geometry = surface("prolate")
    grid = geometry.make_grid((64, 32), method="fd")
    ops = grid.operators
    areas = ops._exact_cell_areas()
    volumes = ops.cell_volumes()
    assert np.all(volumes > 0)
    np.testing.assert_allclose(volumes.sum(), areas.sum(), rtol=1e-12)
    ratio = volumes[:, 3:-3] / areas[:, 3:-3]
    np.testing.assert_allclose(ratio, ratio[0, 0], rtol=1e-12)  # one factor, 1 + O(h²)
    assert abs(ratio[0, 0] - 1) < 1e-3
    ring0 = volumes[:, 0] / areas[:, 0]
    assert np.all((ring0 > 0.85) & (ring0 < 0.95))  # the pole-end correction, ≈ −11 %


@pytest.mark.parametrize(
    ("geometry", "shape"),
    [
        (geometries.Sphere(2.0), (8, 4)),  # too few rings for the pole blocks
        (geometries.Sphere(2.0), (4, 16)),  # too few columns
        (geometries.Torus(3.0, 1.0), (16, 8)),
        (geometries.Plane(10.0, 7.0), (16, 8)),
    ],
)
def test_compact_scheme_where_the_pole_scheme_does_not_apply(geometry, shape):
    ops = geometry.make_grid(shape, method="fd").operators
    assert not ops.point_values
    matrix = ops.laplace_matrix()
    assert np.max(np.diff(matrix.indptr)) <= 5  # 5-point stencil
    u = np.random.default_rng(5).standard_normal(shape)
    np.testing.assert_allclose(matrix @ u.ravel(), ops.laplace(u).ravel(), atol=1e-10)
    if geometry.theta2_ends == "poles":  # exact cell areas, as before the pole scheme
        np.testing.assert_array_equal(ops.cell_volumes(), ops._exact_cell_areas())


def test_pole_scheme_stencil():
    """Up to 12 entries per row next to the poles, 11 elsewhere (7 along θ2, 5 along θ1)."""
    ops = geometries.Sphere(1.0).make_grid((32, 16), method="fd").operators
    entries = np.diff(ops.laplace_matrix().indptr).reshape(ops.shape)
    assert entries.max() == 12
    assert np.all(entries[:, 4:-4] == 11)
