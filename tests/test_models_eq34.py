"""Eq. (34) (sandbox.models.SurfaceWrinklingPDE): reduction to Eq. (43) on the sphere,
gradient flow of the energy (33b) on the torus, local coefficients (33c), pruning."""

from __future__ import annotations

import numpy as np
import pde
import pytest

import geometries
from sandbox import theory
from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE

S2 = {"gamma0": -0.079, "gamma2": 1 / 12, "a": 0.017, "c": 0.075, "nu": 0.5, "b": 0.02}
MATERIAL = {
    "gamma_bar": -0.05,
    "a_tilde": 0.03,
    "a2_tilde": -0.01,
    "sigma_e": 0.5,
    "c_tilde": 0.2,
    "Es_over_Ef": 0.11,
}


def smooth_sphere_field(grid, seed: int, lmax: int = 8) -> np.ndarray:
    """Random band-limited field of degree ≤ lmax, scaled to max |u| = 1."""
    rng = np.random.default_rng(seed)
    ops = grid.operators
    alm = np.zeros(ops.degree.shape, dtype=complex)
    low = ops.degree <= lmax
    alm[low] = rng.normal(size=low.sum()) + 1j * rng.normal(size=low.sum())
    alm[: lmax + 1] = alm[: lmax + 1].real  # m = 0 coefficients are real
    u = ops.synthesis(alm)
    return u / np.abs(u).max()


def smooth_periodic_field(grid, seed: int, modes: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t1, t2 = grid.coordinate_arrays
    u = sum(
        rng.normal()
        * np.cos(
            rng.integers(-modes, modes + 1) * t1
            + rng.integers(-modes, modes + 1) * t2
            + rng.uniform(0, 6.3)
        )
        for _ in range(8)
    )
    return u / np.abs(u).max()


@pytest.mark.parametrize("radius", [10.0, 80.0])
def test_eq34_on_the_sphere_is_eq43_with_gamma1_gamma2(radius):
    sphere = geometries.Sphere(radius)
    grid = sphere.make_grid((128, 64))
    nu = S2["nu"]
    model34 = SurfaceWrinklingPDE(sphere, **S2)
    model43 = SphereWrinklingPDE(
        S2["gamma0"],
        S2["gamma2"],
        S2["a"],
        S2["b"],
        S2["c"],
        Gamma1=(1 + nu) / (2 * radius),
        Gamma2=(1 + nu) / (2 * radius**2),
    )
    state = pde.ScalarField(grid, 2.0 * smooth_sphere_field(grid, 1, lmax=20))
    rate34, rate43 = model34.evolution_rate(state).data, model43.evolution_rate(state).data
    assert np.abs(rate34 - rate43).max() <= 1e-9 * np.abs(rate43).max()
    assert model34.energy(state) == pytest.approx(model43.energy(state), rel=1e-9)
    # the curvature terms are what produce Γ1, Γ2: without them the rates differ
    plain = SphereWrinklingPDE(S2["gamma0"], S2["gamma2"], S2["a"], S2["b"], S2["c"])
    assert np.abs(plain.evolution_rate(state).data - rate43).max() > 1e-3 * np.abs(rate43).max()


def directional_derivative_check(model, grid, u, v, epsilon=1e-4) -> tuple[float, float]:
    """(E(u+εv) − E(u−εv))/2ε and −∫ v ∂t u dω."""
    field = lambda data: pde.ScalarField(grid, data)  # noqa: E731
    numeric = model.energy(field(u + epsilon * v)) - model.energy(field(u - epsilon * v))
    numeric /= 2 * epsilon
    analytic = -float(np.sum(grid.cell_volumes * v * model.evolution_rate(field(u)).data))
    return numeric, analytic


@pytest.mark.parametrize(("R1", "R2"), [(3.0, 1.0), (8.0, 4.0)])
@pytest.mark.parametrize("local", [False, True], ids=["constant", "local-33c"])
def test_rate_is_minus_the_variational_derivative_on_the_torus(R1, R2, local):
    torus = geometries.Torus(R1, R2)
    grid = torus.make_grid((96, 64))
    if local:
        model = SurfaceWrinklingPDE.with_local_coefficients(torus, nu=0.4, **MATERIAL)
    else:
        model = SurfaceWrinklingPDE(torus, **S2)
    u = 1.5 * smooth_periodic_field(grid, 2)
    v = smooth_periodic_field(grid, 3)
    numeric, analytic = directional_derivative_check(model, grid, u, v)
    assert numeric == pytest.approx(analytic, rel=1e-6)
    # the curvature couplings carry a sizeable part of the derivative
    flat = SurfaceWrinklingPDE(torus, **{**S2, "nu": 0.0})
    assert abs(directional_derivative_check(flat, grid, u, v)[1] - analytic) > 1e-3 * abs(analytic)


def test_linear_plus_nonlinear_is_the_rate():
    torus = geometries.Torus(3.0, 1.0)
    grid = torus.make_grid((64, 32))
    u = smooth_periodic_field(grid, 4)
    for model in (
        SurfaceWrinklingPDE(torus, **S2),
        SurfaceWrinklingPDE.with_local_coefficients(torus, nu=0.4, **MATERIAL),
    ):
        rate = model.evolution_rate(pde.ScalarField(grid, u)).data
        split = model.linear_rate(u, grid) + model.nonlinear_rate(u, grid)
        assert np.abs(split - rate).max() <= 1e-12 * np.abs(rate).max()


def test_local_coefficients_follow_eq33c():
    torus = geometries.Torus(80.0, 16.0)
    grid = torus.make_grid((64, 32))
    model = SurfaceWrinklingPDE.with_local_coefficients(torus, nu=0.5, **MATERIAL)
    fields = model._fields(grid)
    t1, t2 = grid.coordinate_arrays
    inv = torus.curvature_invariants(t1, t2)
    laplace_R = grid.operators.laplace(inv["R"])
    expected = theory.local_coefficients(
        inv["H"], inv["K"], nu=0.5, laplace_R=laplace_R, **MATERIAL
    )
    for name in ("gamma0", "a", "b", "c"):
        np.testing.assert_allclose(fields[name], np.broadcast_to(expected[name], grid.shape))
    assert np.ptp(fields["b"]) > 0  # b changes sign between the outer and inner equator
    # L takes the area means; on the sphere the local coefficients are Eq. (38)
    sphere = geometries.Sphere(80.0)
    sphere_model = SurfaceWrinklingPDE.with_local_coefficients(sphere, nu=0.5, **MATERIAL)
    constants = theory.local_coefficients(-1 / 80, 1 / 80**2, nu=0.5, **MATERIAL)
    gamma0, gamma2, a = sphere_model.linear_coefficients
    assert gamma0 == pytest.approx(constants["gamma0"], rel=1e-12)
    assert a == pytest.approx(constants["a"], rel=1e-12)
    assert gamma2 == 1 / 12


def test_energy_decreases_along_a_solve_on_the_torus():
    torus = geometries.Torus(8.0, 4.0)
    grid = torus.make_grid((48, 32))
    model = SurfaceWrinklingPDE(torus, **S2)
    state = pde.ScalarField(grid, 0.5 * smooth_periodic_field(grid, 5))
    storage = pde.MemoryStorage()
    model.solve(
        state, t_range=2.0, dt=2e-3, solver="euler", backend="numpy", tracker=storage.tracker(0.2)
    )
    energies = [model.energy(field) for field in storage]
    assert len(energies) == 11
    assert np.all(np.diff(energies) <= 0), energies


def test_pruning_builds_only_what_the_scene_needs():
    plane = geometries.Plane(30.0, 30.0)
    grid = plane.make_grid((32, 32))
    model = SurfaceWrinklingPDE(plane, **S2)
    model.evolution_rate(pde.ScalarField(grid, smooth_periodic_field(grid, 6)))
    assert model.curvature_terms == ()
    assert not grid.operators.built_tensors() & {"curvature", "third_form"}
    assert "H" not in model._fields(grid)
    torus = geometries.Torus(3.0, 1.0)
    grid = torus.make_grid((32, 16))
    no_poisson = SurfaceWrinklingPDE(torus, **{**S2, "nu": 0.0, "b": 0.0})
    no_poisson.evolution_rate(pde.ScalarField(grid, smooth_periodic_field(grid, 7)))
    assert "mean_curvature" not in no_poisson.active_terms
    assert "quadratic" not in no_poisson.active_terms
    assert "H" not in no_poisson._fields(grid)
    assert "H(∇u)²" not in no_poisson.expression


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({**S2, "nu": 0.7}, "nu=0.7"),
        ({**S2, "gamma2": 0.0}, "gamma2=0.0"),
        ({**S2, "c": "x"}, "c='x'"),
    ],
)
def test_bad_parameters(kwargs, needle):
    with pytest.raises(ValueError) as info:
        SurfaceWrinklingPDE(geometries.Torus(3.0, 1.0), **kwargs)
    assert needle in str(info.value)


def test_missing_material_and_wrong_grid_are_clear_errors():
    torus = geometries.Torus(3.0, 1.0)
    with pytest.raises(ValueError, match="missing \\['sigma_e'\\]"):
        SurfaceWrinklingPDE.with_local_coefficients(
            torus, nu=0.5, **{k: v for k, v in MATERIAL.items() if k != "sigma_e"}
        )
    model = SurfaceWrinklingPDE(torus, **S2)
    other = geometries.Torus(3.0, 1.5).make_grid((16, 8))
    with pytest.raises(ValueError, match="not"):
        model.evolution_rate(pde.ScalarField(other, 0.0))


def test_linear_part_in_the_form_each_grid_allows():
    """L u from the blocks (spectral torus) and the sparse matrix (finite volumes)."""
    torus = geometries.Torus(3.0, 1.0)
    model = SurfaceWrinklingPDE(torus, **S2)
    for method in ("spectral", "fd"):
        grid = torus.make_grid((48, 32), method=method)
        u = smooth_periodic_field(grid, 8)
        expected = model.linear_rate(u, grid)
        if method == "spectral":
            basis, blocks = model.linear_blocks(grid)
            result = basis.apply(u, blocks)
        else:
            result = (model.linear_matrix(grid) @ u.ravel()).reshape(grid.shape)
        assert np.abs(result - expected).max() <= 1e-11 * np.abs(expected).max()
    sphere = geometries.Sphere(5.0)
    grid = sphere.make_grid((32, 16), method="fd")
    u = np.cos(grid.coordinate_arrays[1])
    result = (model.linear_matrix(grid) @ u.ravel()).reshape(grid.shape)
    # the pole rings' Δ² entries are ~1e4 × the equator's: round-off of the sparse
    # product order shows there at ~1e-10 relative
    assert np.abs(result - model.linear_rate(u, grid)).max() < 1e-9 * np.abs(result).max()
