"""p(Δ)⁻¹ by conjugate gradients preconditioned with the axisymmetric average
(sandbox.solvers.krylov, issue 23 item 2): the same solutions as the sparse LU, few
iterations, one on a surface of revolution, the LU where p(Δ) is not positive definite,
and an SBDF2 run on the ellipsoid that matches the LU's."""

from __future__ import annotations

import numpy as np
import pde
import pytest

import geometries
from sandbox.models import SurfaceWrinklingPDE
from sandbox.solvers.krylov import KrylovSolve, positive_on
from sandbox.solvers.linear import SparseLaplacian, laplacian_basis

COEFFICIENTS = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.0003, "c": 0.0095}


def sbdf2_polynomial(dt: float) -> tuple[float, float, float]:
    """3 − 2 dt L with L = γ0Δ − γ2Δ² − a: (3 + 2dt a, −2dt γ0, 2dt γ2)."""
    g0, g2, a = COEFFICIENTS["gamma0"], COEFFICIENTS["gamma2"], COEFFICIENTS["a"]
    return (3 + 2 * dt * a, -2 * dt * g0, 2 * dt * g2)


def ellipsoid_ops(shape=(64, 32)):
    return geometries.get("ellipsoid", a=20.0, b=25.0, c=30.0).make_grid(shape, "fd").operators


def test_positive_on():
    assert positive_on((1.0, 0.0, 1.0), 10.0)
    assert not positive_on((1.0, 1.0, 0.0), 10.0)  # 1 − λ... no: 1 + λ < 0 at λ = −10
    assert not positive_on((1.0, 4.0, 1.0), 10.0)  # (λ + 2)² − 3 < 0 at λ = −2
    assert positive_on((5.0, 4.0, 1.0), 10.0)  # (λ + 2)² + 1


@pytest.mark.parametrize("dt", [0.5, 2.0, 20.0])
def test_cg_solves_as_the_lu_does_in_a_few_iterations(dt):
    ops = ellipsoid_ops()
    lu = SparseLaplacian(ops.laplace_matrix(), ops.shape)
    cg = KrylovSolve(ops.laplace_matrix(), ops.shape, ops.cell_volumes(), lu.spectral_radius)
    c = np.random.default_rng(1).normal(size=lu.matrix.shape[0])
    polynomial = sbdf2_polynomial(dt)
    expected = lu.solve(polynomial, c)
    solved = cg.solve(polynomial, c)
    assert np.abs(solved - expected).max() < 1e-8 * np.abs(expected).max()
    assert 1 <= cg.iterations[-1] <= 20  # the axisymmetric average is a close preconditioner


def test_cg_takes_one_iteration_on_a_surface_of_revolution():
    """The spheroid's Δ commutes with θ1 translations: the average is the operator itself."""
    ops = geometries.get("ellipsoid", a=20.0, b=20.0, c=30.0).make_grid((64, 32), "fd").operators
    lu = SparseLaplacian(ops.laplace_matrix(), ops.shape)
    cg = KrylovSolve(ops.laplace_matrix(), ops.shape, ops.cell_volumes(), lu.spectral_radius)
    c = np.random.default_rng(2).normal(size=lu.matrix.shape[0])
    solved = cg.solve(sbdf2_polynomial(1.0), c)
    assert np.abs(solved - lu.solve(sbdf2_polynomial(1.0), c)).max() < 1e-9 * np.abs(solved).max()
    assert cg.iterations[-1] <= 2


def test_the_lu_solves_where_p_is_not_positive_definite():
    ops = ellipsoid_ops()
    basis = laplacian_basis(ops.geometry.make_grid(ops.shape, "fd"))
    assert isinstance(basis, SparseLaplacian) and basis.krylov is not None
    polynomial = (1.0, 1.0, 0.0)  # 1 + Δ: indefinite
    c = np.random.default_rng(3).normal(size=basis.matrix.shape[0])
    solved = basis.solve(polynomial, c)
    assert basis.krylov.iterations[-1] == 0
    assert np.abs(basis.apply(polynomial, solved) - c).max() < 1e-8 * np.abs(c).max()


def test_an_sbdf2_run_on_the_ellipsoid_matches_the_lu_run():
    from sandbox.solvers import registered

    geometry = geometries.get("ellipsoid", a=20.0, b=25.0, c=30.0)
    grid = geometry.make_grid((48, 24), "fd")
    t1, t2 = grid.operators.coordinates
    data = 0.3 * np.sin(t2) ** 4 * np.cos(4 * t1) + 0.2 * np.cos(3 * t2)
    results = []
    for krylov in (True, False):
        model = SurfaceWrinklingPDE(geometry, **COEFFICIENTS, nu=0.5)
        state = pde.ScalarField(grid, data.copy())
        solver = registered()["sbdf2"](model)
        stepper = solver.make_stepper(state, 1.0)
        if not krylov:
            solver.basis.krylov = None
        stepper(state, 0.0, 20.0)
        results.append(state.data.copy())
        if krylov:
            iterations = solver.basis.krylov.iterations
            assert len(iterations) >= 20 and max(iterations) <= 20
    assert np.abs(results[0] - results[1]).max() < 1e-8 * np.abs(results[1]).max()
