"""The stiff solvers: exactness on the linear part, convergence orders, every basis
(diagonal, torus block eigenbasis, sparse), energy stability, adaptivity, blow-up."""

from __future__ import annotations

import functools
import math

import numpy as np
import pde
import pytest
from scipy.special import sph_harm_y

import geometries
import sandbox.solvers  # noqa: F401  (registers the solvers with py-pde)
from geometries.fields import SurfaceScalarField
from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE
from sandbox.solvers import NumericalBlowupError, registered

EXPONENTIAL = ["etd1", "etdrk2", "etdrk4"]
SH = {
    "gamma0": -0.08,
    "gamma2": 1 / 12,
    "a": 0.0151,
    "b": 0.05,
    "c": 0.0095,
    "Gamma1": 0.02,
    "Gamma2": 0.001,
}


def solve(model, state, t, dt, solver, **kwargs):
    return model.solve(state, t_range=t, dt=dt, solver=solver, tracker=None, **kwargs)


@pytest.mark.parametrize("solver", EXPONENTIAL)
@pytest.mark.parametrize("dt", [0.1, 7.0, 1000.0])
def test_exponential_schemes_are_exact_on_the_linear_equation(solver, dt):
    """Y_l^m under ∂t u = L u grows as exp(σ_l t) at any dt (l near the critical 55)."""
    radius, l, m = 80.0, 54, 3
    grid = geometries.Sphere(radius).make_grid((256, 128))
    t1, t2 = grid.coordinate_arrays
    u0 = np.real(sph_harm_y(l, m, t2, t1))
    model = SphereWrinklingPDE(SH["gamma0"], SH["gamma2"], SH["a"])
    k2 = l * (l + 1) / radius**2
    sigma = -SH["gamma0"] * k2 - SH["gamma2"] * k2**2 - SH["a"]
    t_end = 3 * dt
    result = solve(model, pde.ScalarField(grid, u0), t_end, dt, solver)
    expected = u0 * np.exp(sigma * t_end)
    assert np.abs(result.data - expected).max() <= 1e-10 * np.abs(expected).max()


def plane_scene():
    """A small periodic SH box with all nonlinear terms, from smooth random data."""
    grid = geometries.Plane(40.0, 40.0).make_grid((32, 32))
    rng = np.random.default_rng(0)
    state = SurfaceScalarField.random_normal(grid, std=0.3, rng=rng).smooth(2.0)
    return SphereWrinklingPDE(**SH), state


@functools.cache
def plane_reference(t_end: float) -> np.ndarray:
    """The plane scene at t_end by ETDRK4 at dt = 2e-3 (error ~ dt⁴: far below any error
    the tests measure), computed once per t_end for every test that compares with it."""
    model, state = plane_scene()
    data = solve(model, state, t_end, 2e-3, "etdrk4").data
    data.setflags(write=False)
    return data


def errors_against_reference(solver, dts, t_end=8.0):
    model, state = plane_scene()
    reference = plane_reference(t_end)
    return [
        np.abs(solve(model, state.copy(), t_end, dt, solver).data - reference).max() for dt in dts
    ]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("solver", "order"),
    [("etd1", 1), ("etdrk2", 2), ("etdrk4", 4), ("sbdf2", 2), ("stabilized", 1)],
)
def test_convergence_at_the_designed_order(solver, order):
    dts = [0.4, 0.2, 0.1] if order < 4 else [2.0, 1.0, 0.5]
    errors = errors_against_reference(solver, dts)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > order - 0.3), (errors, orders)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["spectral", "fd"])
def test_torus_and_finite_volume_bases(method):
    """The eigenvectors of the θ1-mode blocks of Δ serve every scheme: spectral torus and
    finite volumes alike (the torus is θ1-invariant)."""
    from sandbox.solvers.linear import DiagonalLaplacian, laplacian_basis

    torus = geometries.Torus(8.0, 4.0)
    grid = torus.make_grid((48, 32), method=method)
    assert isinstance(laplacian_basis(grid), DiagonalLaplacian)
    model = SurfaceWrinklingPDE(torus, gamma0=-0.5, gamma2=1 / 12, a=0.2, c=0.5, nu=0.5, b=0.1)
    rng = np.random.default_rng(1)
    # smooth random data: a Gaussian of width 3 h on the surface (smooth is the heat
    # kernel exp(σ²Δ/2); it was a filter of 1 cell in index space, 4–12 h here)
    state = SurfaceScalarField(grid, 0.2 * rng.normal(size=grid.shape)).smooth(3.0)
    reference = solve(model, state.copy(), 2.0, 2e-3, "etdrk4")
    for name in registered():
        result = solve(model, state.copy(), 2.0, 0.05, name)
        error = np.abs(result.data - reference.data).max() / np.abs(reference.data).max()
        assert error < 2e-2, (name, error)


@pytest.mark.slow
def test_sparse_lu_where_the_fd_laplacian_has_no_theta1_blocks(monkeypatch):
    """Without θ1-mode blocks (a surface whose Δ varies along θ1) the fd grid falls back to
    sparse LU: the implicit schemes run, the exponential ones say what to use instead."""
    from geometries.operators.finite_volume import FiniteVolumeOperators
    from sandbox.solvers.linear import SparseLaplacian, laplacian_basis

    def no_blocks(self):
        raise ValueError("varies along theta1")

    monkeypatch.setattr(FiniteVolumeOperators, "laplace_blocks", no_blocks)
    sphere = geometries.Sphere(6.0)
    grid = sphere.make_grid((32, 16), method="fd")
    assert isinstance(laplacian_basis(grid), SparseLaplacian)
    model = SphereWrinklingPDE(-0.5, 1 / 12, 0.2, c=0.5)
    state = pde.ScalarField(grid, 0.2 * np.random.default_rng(1).normal(size=grid.shape))
    reference = solve(model, state.copy(), 2.0, 2e-3, "sbdf2")
    for name, bound in (("sbdf2", 2e-2), ("stabilized", 0.1)):  # second / first order
        result = solve(model, state.copy(), 2.0, 0.05, name)
        error = np.abs(result.data - reference.data).max() / np.abs(reference.data).max()
        assert error < bound, (name, error)
    with pytest.raises(ValueError, match="sbdf2"):
        solve(model, state.copy(), 1.0, 0.1, "etd1")


def test_fd_theta1_blocks_reproduce_the_matrix():
    for geometry, shape in [
        (geometries.Sphere(5.0), (32, 16)),
        (geometries.Torus(6.0, 2.0), (24, 12)),
    ]:
        ops = geometry.make_grid(shape, method="fd").operators
        u = np.random.default_rng(2).standard_normal(shape)
        expected = (ops.laplace_matrix() @ u.ravel()).reshape(shape)
        found = ops.laplace_blocks().apply(u)
        assert np.abs(found - expected).max() <= 1e-12 * np.abs(expected).max()


@pytest.mark.parametrize("scene", ["sphere", "torus"])
def test_stabilized_energy_never_increases_at_large_dt(scene):
    if scene == "sphere":
        geometry = geometries.Sphere(20.0)
        grid = geometry.make_grid((64, 32))
        model = SphereWrinklingPDE(-0.08, 1 / 12, 0.0151, 8.8e-6 * 64, 0.0095, 0.0375, 0.0019)
    else:
        geometry = geometries.Torus(20.0, 8.0)
        grid = geometry.make_grid((64, 32))
        model = SurfaceWrinklingPDE(
            geometry, gamma0=-0.079, gamma2=1 / 12, a=0.007, c=0.075, nu=0.5
        )
    state = pde.ScalarField.random_normal(grid, std=0.5, rng=np.random.default_rng(2))
    storage = pde.MemoryStorage()
    dt = 20.0  # ~10x the accuracy-limited dt of ETD1 on these scenes
    model.solve(state, t_range=400.0, dt=dt, solver="stabilized", tracker=storage.tracker(dt))
    energies = np.array([model.energy(field) for field in storage])
    assert len(energies) == 21
    assert np.all(np.diff(energies) <= 1e-12 * np.abs(energies[:-1])), np.diff(energies)
    assert energies[-1] < energies[0]


@pytest.mark.slow
def test_adaptive_etdrk2_meets_its_tolerance_with_fewer_steps():
    model, state = plane_scene()
    reference = plane_reference(20.0)
    result, info = model.solve(
        state.copy(),
        t_range=20.0,
        dt=0.01,
        solver="etdrk2",
        adaptive=True,
        rtol=1e-5,
        atol=1e-9,
        tracker=None,
        ret_info=True,
    )
    error = np.abs(result.data - reference).max() / np.abs(reference).max()
    assert error < 1e-3
    assert info["solver"]["steps"] < 20.0 / 0.01 / 5
    with pytest.raises(ValueError, match="etdrk2"):
        solve(model, state.copy(), 1.0, 0.1, "etdrk4", adaptive=True)


@pytest.mark.parametrize("atol", [1e-8, 0.0])
def test_an_adaptive_step_without_error_grows_the_step(atol):
    """From u ≡ 0 (or a state decayed so far that the nonlinear terms vanish: a stage of a
    continuation in the flat phase) ETD is exact and the embedded error estimate is 0;
    the controller then grows dt by its most, 2× per step up to dt_max."""
    model, state = plane_scene()
    state.data[:] = 0.0
    result, info = model.solve(
        state,
        t_range=2000.0,
        dt=0.5,
        solver="etdrk2",
        adaptive=True,
        rtol=1e-3,
        atol=atol,
        dt_max=256.0,
        tracker=None,
        ret_info=True,
    )
    assert np.all(result.data == 0.0)
    assert info["solver"]["dt_last"] == pytest.approx(256.0)
    assert info["solver"]["steps"] < 20  # 0.5 → 256 in 9 doublings, then 256 at a time
    from sandbox.solvers.sequence import StepLadder

    ladder = StepLadder(1.0, 1e-3, 100.0, error_order=2)
    assert ladder.propose(1.0, 0.0) == 2.0  # exact: the most growth
    assert ladder.propose(1.0, math.nan) < 1.0  # an undefined error never grows the step


def test_blowup_stops_with_time_step_dt_and_remedy_and_keeps_a_finite_state():
    grid = geometries.Plane(20.0, 20.0).make_grid((16, 16))
    model = SphereWrinklingPDE(-0.5, 1 / 12, -1.0, c=-1.0)  # u³ drives finite-time blow-up
    state = pde.ScalarField.random_normal(grid, std=1.0, rng=np.random.default_rng(3))
    with pytest.raises(NumericalBlowupError) as info:
        model.solve(state, t_range=100.0, dt=0.1, solver="etd1", tracker=None)
    message = str(info.value)
    for needle in ("t=", "step", "dt=", "Remedy"):
        assert needle in message
    assert info.value.step > 0 and info.value.dt == 0.1
    assert np.all(np.isfinite(info.value.last_state))


def test_only_sandbox_models():
    with pytest.raises(TypeError, match="WrinklingPDE"):
        pde.DiffusionPDE().solve(
            pde.ScalarField(pde.UnitGrid([8]), 1.0), t_range=1.0, dt=0.1, solver="etd1"
        )


@pytest.mark.parametrize(
    "polynomial",
    [
        (3.0, 0.16, 0.17),  # complex roots (sbdf2 at small dt)
        (1.001, 20.0, 0.1),  # two real roots
        (1.0, 0.5, 0.0),  # degree 1
        (2.0, 0.0, 0.0),  # a number
    ],
)
@pytest.mark.parametrize("geometry", [geometries.Sphere(5.0), geometries.Torus(6.0, 2.0)])
def test_sparse_solve_through_linear_factors_is_p_of_laplace_inverse(geometry, polynomial):
    """SparseLaplacian factors p(Δ) = p2(Δ − r1)(Δ − r2): the same as solving p(Δ) directly."""
    import scipy.sparse
    import scipy.sparse.linalg

    from sandbox.solvers.linear import SparseLaplacian

    grid = geometry.make_grid((24, 12), method="fd")
    matrix = grid.operators.laplace_matrix()
    basis = SparseLaplacian(matrix, grid.shape)
    rhs = np.random.default_rng(0).standard_normal(matrix.shape[0])
    p0, p1, p2 = polynomial
    operator = p0 * scipy.sparse.identity(matrix.shape[0]) + p1 * matrix + p2 * matrix @ matrix
    expected = scipy.sparse.linalg.spsolve(operator.tocsc(), rhs)
    found = basis.solve(polynomial, rhs)
    assert found.dtype == float
    assert np.abs(found - expected).max() <= 1e-9 * np.abs(expected).max()
    assert np.allclose(basis.apply(polynomial, found), rhs, rtol=0, atol=1e-9)
