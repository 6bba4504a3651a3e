"""Fundamental forms and curvature of the built-in surfaces (seed Eqs. 1–26, 35, 83–85)."""

from __future__ import annotations

import numpy as np
import pytest

import geometries
from geometries.base import Geometry

RNG = np.random.default_rng(7)


def random_points(geometry: Geometry, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
    (lo1, hi1), (lo2, hi2) = geometry.axes_bounds
    margin = 0.05 * (hi2 - lo2) if geometry.theta2_ends == "poles" else 0.0
    return RNG.uniform(lo1, hi1, n), RNG.uniform(lo2 + margin, hi2 - margin, n)


QUANTITIES = [
    "metric",
    "inverse_metric",
    "sqrt_det_metric",
    "christoffel",
    "curvature_tensor",
    "third_form",
    "curvature_upper",
    "third_form_upper",
    "mean_curvature",
    "gaussian_curvature",
    "normal",
]


@pytest.mark.parametrize(
    "geometry",
    [geometries.Sphere(3.0), geometries.Torus(5.0, 2.0), geometries.Plane(4.0, 6.0)],
    ids=repr,
)
@pytest.mark.parametrize("quantity", QUANTITIES)
def test_closed_forms_match_the_generic_machinery(geometry, quantity):
    """Eqs. (35), (83)-(85) against the same quantity derived from the embedding."""
    t1, t2 = random_points(geometry)
    closed = getattr(geometry, quantity)(t1, t2)
    generic = getattr(Geometry, quantity)(geometry, t1, t2)
    np.testing.assert_allclose(closed, generic, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("quantity", QUANTITIES)
@pytest.mark.parametrize(
    ("dedicated", "revolution"),
    [
        (geometries.Sphere(3.0), geometries.SurfaceOfRevolution.sphere(3.0)),
        (geometries.Torus(5.0, 2.0), geometries.SurfaceOfRevolution.torus(5.0, 2.0)),
    ],
    ids=["sphere", "torus"],
)
def test_surface_of_revolution_reproduces_sphere_and_torus(dedicated, revolution, quantity):
    t1, t2 = random_points(dedicated)
    np.testing.assert_allclose(
        getattr(revolution, quantity)(t1, t2),
        getattr(dedicated, quantity)(t1, t2),
        rtol=1e-12,
        atol=1e-12,
    )


def test_sphere_values_of_the_seed():
    """H = −1/R, K = 1/R², R = 2/R², S = −2/R³, T = 2/R⁴ (Eq. 36), b = −a/R."""
    R = 80.0
    sphere = geometries.Sphere(R)
    t1, t2 = random_points(sphere)
    inv = sphere.curvature_invariants(t1, t2)
    np.testing.assert_allclose(inv["H"], -1 / R)
    np.testing.assert_allclose(inv["K"], 1 / R**2)
    np.testing.assert_allclose(inv["R"], 2 / R**2)
    np.testing.assert_allclose(inv["S"], -2 / R**3)
    np.testing.assert_allclose(inv["T"], 2 / R**4)
    # outward normal: n = Θ/R
    np.testing.assert_allclose(sphere.normal(t1, t2), sphere.embedding(t1, t2) / R, atol=1e-14)


def test_torus_normal_is_outward_and_curvature_signs():
    torus = geometries.Torus(80.0, 16.0)
    t1 = np.array([0.0, 0.0])
    t2 = np.array([0.0, np.pi])  # outer and inner equator
    n = torus.normal(t1, t2)
    np.testing.assert_allclose(n[:, 0], [1, 0, 0], atol=1e-14)  # outer: away from the axis
    np.testing.assert_allclose(n[:, 1], [-1, 0, 0], atol=1e-14)  # inner: towards the axis
    K = torus.gaussian_curvature(t1, t2)
    assert K[0] > 0 > K[1]
    np.testing.assert_allclose(K, [1 / (16 * 96), -1 / (16 * 64)])


@pytest.mark.parametrize("geometry", [geometries.Torus(5.0, 2.0), geometries.Sphere(2.0)], ids=repr)
def test_curvature_invariant_identities(geometry):
    """R = b^{αβ}b_{αβ} = c^γ_γ, S = b^{αβ}c_{αβ}, T = c^{αβ}c_{αβ} (Eq. 26c–e)."""
    t1, t2 = random_points(geometry)
    inv = geometry.curvature_invariants(t1, t2)
    b_lower, b_upper = geometry.curvature_tensor(t1, t2), geometry.curvature_upper(t1, t2)
    c_lower, c_upper = geometry.third_form(t1, t2), geometry.third_form_upper(t1, t2)
    contract = lambda x, y: np.einsum("ab...,ab...->...", x, y)  # noqa: E731
    np.testing.assert_allclose(contract(b_upper, b_lower), inv["R"], rtol=1e-10)
    np.testing.assert_allclose(
        np.einsum("ab...,ab...->...", geometry.inverse_metric(t1, t2), c_lower),
        inv["R"],
        rtol=1e-10,
    )
    np.testing.assert_allclose(contract(b_upper, c_lower), inv["S"], rtol=1e-10)
    np.testing.assert_allclose(contract(c_upper, c_lower), inv["T"], rtol=1e-10)


@pytest.mark.parametrize("method", ["spectral", "fd"])
def test_areas_and_gauss_bonnet(method):
    R, R1, R2 = 7.0, 80.0, 16.0
    sphere = geometries.Sphere(R).make_grid((64, 32), method=method)
    torus = geometries.Torus(R1, R2).make_grid((128, 64), method=method)
    np.testing.assert_allclose(sphere.volume, 4 * np.pi * R**2, rtol=1e-12)
    np.testing.assert_allclose(torus.volume, 4 * np.pi**2 * R1 * R2, rtol=1e-12)
    fields_s = sphere.geometry.curvature_fields(sphere)
    fields_t = torus.geometry.curvature_fields(torus)
    np.testing.assert_allclose(fields_s["K"].integral, 4 * np.pi, rtol=1e-12)
    assert abs(fields_t["K"].integral) < 1e-12
    # ∫H dω = −½ ∫∫ (R2 cos θ2 + R1 + R2 cos θ2)... = −2π² R1 on the torus
    np.testing.assert_allclose(fields_t["H"].integral, -2 * np.pi**2 * R1, rtol=1e-12)


def test_curvature_fields_are_pde_fields_with_the_documented_keys():
    import pde

    grid = geometries.Torus(3.0, 1.0).make_grid((16, 8))
    fields = grid.geometry.curvature_fields(grid)
    assert set(fields) == {"H", "K", "R", "S", "T", "b_upper", "c_upper"}
    assert isinstance(fields["H"], pde.ScalarField)
    assert isinstance(fields["b_upper"], pde.Tensor2Field)
    t1, t2 = grid.coordinate_arrays
    np.testing.assert_allclose(fields["b_upper"].data[1, 1], -1 / 1.0**3)  # b^22 = b_22/R2⁴
    np.testing.assert_allclose(fields["H"].data, grid.geometry.mean_curvature(t1, t2))


@pytest.mark.parametrize(
    ("kind", "params", "needle"),
    [
        ("sphere", {"radius": -1}, "radius=-1"),
        ("sphere", {"radius": "big"}, "radius='big'"),
        ("torus", {"R1": 16, "R2": 80}, "R2=80"),
        ("plane", {"Lx": 0, "Ly": 1}, "Lx=0"),
        (
            "surface_of_revolution",
            {"r": "R*sin(theta2)+1", "z": "cos(theta2)", "constants": {"R": 1}},
            "meet the axis",
        ),
        ("surface_of_revolution", {"r": "a*sin(theta2)", "z": "cos(theta2)"}, "'a'"),
    ],
)
def test_bad_parameters_name_the_parameter_and_value(kind, params, needle):
    with pytest.raises(ValueError) as info:
        geometries.get(kind, **params)
    assert needle in str(info.value)


def test_unknown_geometry_suggests_a_name():
    with pytest.raises(KeyError, match="did you mean 'sphere'"):
        geometries.get("shpere", radius=1)
    assert {"plane", "sphere", "torus", "surface_of_revolution"} <= set(geometries.available())
