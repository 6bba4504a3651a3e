"""p(Δ)⁻¹ by conjugate gradients preconditioned with the axisymmetric average
(sandbox.solvers.krylov, issue 23 item 2): the same solutions as the sparse LU, few
iterations, one on a surface of revolution, the LU where p(Δ) is not positive definite,
the tolerance tied to the solver's rtol, warm starts, and SBDF2 and stabilized runs on the
ellipsoid that match the LU's within their time-error estimate, with the CG iterations
recorded."""

from __future__ import annotations

import numpy as np
import pde
import pytest

import geometries
from sandbox.models import SurfaceWrinklingPDE
from sandbox.solvers.krylov import (
    ERROR_FRACTION,
    TOLERANCE_FLOOR,
    KrylovSolve,
    positive_on,
    solve_tolerance,
)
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
    assert 1 <= cg.last_iterations <= 20  # the axisymmetric average is a close preconditioner


def test_cg_takes_one_iteration_on_a_surface_of_revolution():
    """The spheroid's Δ commutes with θ1 translations: the average is the operator itself."""
    ops = geometries.get("ellipsoid", a=20.0, b=20.0, c=30.0).make_grid((64, 32), "fd").operators
    lu = SparseLaplacian(ops.laplace_matrix(), ops.shape)
    cg = KrylovSolve(ops.laplace_matrix(), ops.shape, ops.cell_volumes(), lu.spectral_radius)
    c = np.random.default_rng(2).normal(size=lu.matrix.shape[0])
    solved = cg.solve(sbdf2_polynomial(1.0), c)
    assert np.abs(solved - lu.solve(sbdf2_polynomial(1.0), c)).max() < 1e-9 * np.abs(solved).max()
    assert cg.last_iterations <= 2


def test_the_lu_solves_where_p_is_not_positive_definite():
    ops = ellipsoid_ops()
    basis = laplacian_basis(ops.geometry.make_grid(ops.shape, "fd"))
    assert isinstance(basis, SparseLaplacian) and basis.krylov is not None
    polynomial = (1.0, 1.0, 0.0)  # 1 + Δ: indefinite
    c = np.random.default_rng(3).normal(size=basis.matrix.shape[0])
    solved = basis.solve(polynomial, c)
    assert basis.krylov.last_iterations == 0 and basis.krylov.fallbacks == 1
    assert np.abs(basis.apply(polynomial, solved) - c).max() < 1e-8 * np.abs(c).max()


def test_the_tolerance_follows_the_solvers_rtol():
    assert solve_tolerance(1e-4) == pytest.approx(ERROR_FRACTION * 1e-4)
    assert solve_tolerance(1e-20) == TOLERANCE_FLOOR
    ops = ellipsoid_ops()
    lu = SparseLaplacian(ops.laplace_matrix(), ops.shape)
    c = np.random.default_rng(4).normal(size=lu.matrix.shape[0])
    polynomial = sbdf2_polynomial(1.0)
    expected = lu.solve(polynomial, c)
    iterations = []
    for rtol in (1e-4, 1e-10):
        cg = KrylovSolve(
            ops.laplace_matrix(), ops.shape, ops.cell_volumes(), lu.spectral_radius, rtol
        )
        solved = cg.solve(polynomial, c)
        # κ(M⁻¹A) is of order one: the relative error is of the order of the residual
        assert np.linalg.norm(solved - expected) < 10 * rtol * np.linalg.norm(expected)
        iterations.append(cg.last_iterations)
    assert iterations[0] < iterations[1]


def test_a_warm_start_near_the_solution_saves_iterations_and_a_bad_one_is_dropped():
    ops = ellipsoid_ops()
    lu = SparseLaplacian(ops.laplace_matrix(), ops.shape)
    cg = KrylovSolve(ops.laplace_matrix(), ops.shape, ops.cell_volumes(), lu.spectral_radius)
    t1, t2 = ops.coordinates
    expected = (np.sin(t2) ** 4 * np.cos(4 * t1) + np.cos(3 * t2)).ravel()
    polynomial = sbdf2_polynomial(1.0)
    c = lu.apply(polynomial, expected)
    cold = cg.solve(polynomial, c)
    cold_iterations = cg.last_iterations
    warm = cg.solve(polynomial, c, guess=expected * (1 + 1e-4))
    assert cg.last_iterations < cold_iterations
    far = cg.solve(polynomial, c, guess=1e6 * expected)  # worse than 0: CG starts from 0
    assert cg.last_iterations == cold_iterations
    for solved in (cold, warm, far):
        assert np.abs(solved - expected).max() < 1e-8 * np.abs(expected).max()
    assert cg.solves == 3 and cg.iterations > 0


def test_a_nearby_polynomial_reuses_the_preconditioner():
    ops = ellipsoid_ops()
    lu = SparseLaplacian(ops.laplace_matrix(), ops.shape)
    cg = KrylovSolve(ops.laplace_matrix(), ops.shape, ops.cell_volumes(), lu.spectral_radius)
    p0, p1, p2 = sbdf2_polynomial(1.0)
    assert cg.preconditioner((p0 * 1.05, p1, p2)) is cg.preconditioner((p0, p1, p2))
    assert cg.preconditioner((p0 * 2, p1, p2)) is not cg.preconditioner((p0, p1, p2))
    c = np.random.default_rng(5).normal(size=lu.matrix.shape[0])
    solved = cg.solve((p0 * 1.05, p1, p2), c)
    expected = lu.solve((p0 * 1.05, p1, p2), c)
    assert np.abs(solved - expected).max() < 1e-8 * np.abs(expected).max()


@pytest.mark.parametrize("name", ["sbdf2", "stabilized"])
def test_a_run_on_the_ellipsoid_matches_the_lu_run_within_its_time_error(name):
    """CG at solve_tolerance(rtol) against the LU: the difference is far below the run's
    own time-error estimate, and the solver's info counts the CG iterations."""
    from sandbox.solvers import registered

    geometry = geometries.get("ellipsoid", a=20.0, b=25.0, c=30.0)
    grid = geometry.make_grid((48, 24), "fd")
    t1, t2 = grid.operators.coordinates
    data = 0.3 * np.sin(t2) ** 4 * np.cos(4 * t1) + 0.2 * np.cos(3 * t2)
    results, infos = [], []
    for krylov in (True, False):
        model = SurfaceWrinklingPDE(geometry, **COEFFICIENTS, nu=0.5)
        state = pde.ScalarField(grid, data.copy())
        solver = registered()[name](model)
        stepper = solver.make_stepper(state, 1.0)
        if not krylov:
            solver.basis.krylov = None
        stepper(state, 0.0, 20.0)
        results.append(state.data.copy())
        infos.append(dict(solver.info))
        if krylov:
            error = solver.time_error.largest
            cg = solver.basis.krylov
            assert cg.rtol == solve_tolerance(solver.rtol) and cg.fallbacks == 0
            assert cg.solves >= 20 and cg.iterations <= 20 * cg.solves
    weights = grid.operators.cell_volumes()
    difference = np.sqrt(np.sum(weights * (results[0] - results[1]) ** 2) / weights.sum())
    size = np.sqrt(np.sum(weights * results[1] ** 2) / weights.sum())
    assert error > 0 and difference / size < 1e-2 * error
    steps = infos[0]["steps"]
    assert steps == 20 and 20 <= infos[0]["krylov_iterations"] <= 20 * 2 * steps
    assert "krylov_iterations" not in infos[1]  # the LU run has no CG


def test_a_run_of_an_ellipsoid_scene_reports_its_cg_iterations_per_step(tmp_path, capsys):
    """``sandbox run``'s closing line and the run's summary give the CG iterations per step."""
    from sandbox.cli import main

    scene = tmp_path / "ellipsoid.yaml"
    scene.write_text(
        "geometry: {kind: ellipsoid, a: 4, b: 5, c: 6}\n"
        "grid: {shape: [48, 24], method: fd, resolution_check: false}\n"  # a test of counting
        "model:\n  equation: eq34\n"
        "  coefficients: {gamma0: -0.08, gamma2: 0.0833333333333333, a: 0.0151, b: 0.0003,\n"
        "                 c: 0.0095, nu: -0.5}\n"
        "initial: {kind: random, amplitude: 0.1, seed: 1}\n"
        "solver: {name: sbdf2, dt: 1.0}\n"
        "time: {t_end: 20, save_every: 10}\n"
    )
    assert main(["run", str(scene), "-o", str(tmp_path / "e.nc")]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert "time error ≈" in line and "CG iterations per step" in line
    per_step = float(line.split(", ")[-1].split()[0])
    assert 1 <= per_step <= 2 * 20  # a step's solves, shadow steps of the estimate included


def test_the_amg_preconditioner_solves_as_the_lu_does():
    """pyamg's smoothed aggregation (the ``amg`` extra, in the test extra): the same solution,
    in more iterations than the axisymmetric average; a bad name is refused by name."""
    ops = ellipsoid_ops((32, 16))
    lu = SparseLaplacian(ops.laplace_matrix(), ops.shape)
    args = (ops.laplace_matrix(), ops.shape, ops.cell_volumes(), lu.spectral_radius)
    amg = KrylovSolve(*args, preconditioner="amg")
    average = KrylovSolve(*args)
    c = np.random.default_rng(6).normal(size=lu.matrix.shape[0])
    polynomial = sbdf2_polynomial(1.0)
    expected = lu.solve(polynomial, c)
    solved = amg.solve(polynomial, c)
    assert amg.kind == "amg" and amg.fallbacks == 0
    assert np.abs(solved - expected).max() < 1e-8 * np.abs(expected).max()
    average.solve(polynomial, c)
    assert average.last_iterations < amg.last_iterations
    with pytest.raises(ValueError, match="'multigrid' is not valid; use one of"):
        average.use("multigrid")
