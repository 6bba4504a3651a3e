"""Newton's ``implicit_euler`` globalisation (sandbox.steady.newton): solved implicit Euler
steps of growing length from a start outside Newton's basin, and the sparse LU factors a
preconditioner cache keeps (sandbox.steady.sparse_jacobian.MAX_FACTORS)."""

from __future__ import annotations

import gc
import itertools
import weakref

import numpy as np
import pytest

import geometries
from geometries.ellipsoid import Ellipsoid
from geometries.fields import SurfaceScalarField
from sandbox import steady
from sandbox.models.eq34 import SurfaceWrinklingPDE
from sandbox.models.eq43 import SphereWrinklingPDE
from sandbox.steady import newton, sparse_jacobian
from sandbox.steady.system import SteadySystem

EQ34 = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.0003, "c": 0.0095, "nu": -0.5}
SH = {"gamma0": -2.0, "gamma2": 1.0, "a": 0.7, "b": -1.0, "c": 1.0}
"""Swift–Hohenberg with ε = 0.3, g = 1 (Eq. 43 without curvature): hexagons."""


def plane_guess() -> tuple[SphereWrinklingPDE, SurfaceScalarField]:
    """Hexagons of amplitude 0.3 on a 4π × 4π/√3·2 box, disturbed by 20 % noise."""
    lx, ly = 4 * np.pi, 4 * np.pi / np.sqrt(3) * 2
    grid = geometries.Plane(lx, ly).make_grid((32, 20))
    x, y = grid.operators.coordinates
    hexagons = sum(
        np.cos(x * np.cos(angle) + y * np.sin(angle)) for angle in (0, 2 * np.pi / 3, 4 * np.pi / 3)
    )
    noise = np.random.default_rng(3).standard_normal(grid.shape)
    return SphereWrinklingPDE(**SH), SurfaceScalarField(grid, 0.3 * hexagons + 0.06 * noise)


def refusals(result, scale: float) -> int:
    """The refused steps between the accepted ones of an ``implicit_euler`` result, read off
    its τ: after a step solved in at most EULER_EASY iterations τ grows by
    max(EULER_GAIN, r_before / r_after) (SER), else it is kept (never past
    1/(NEWTON_SHIFT scale)), and each refused step is retried EULER_CUT times shorter, so
    every accepted τ is the rule's next one over a power of EULER_CUT (asserted)."""
    taus, inner, r = result.pseudo_times, result.euler_iterations, result.residuals
    cap = 1 / (newton.NEWTON_SHIFT * scale)
    count = 0
    for i in range(len(taus) - 1):
        grow = max(newton.EULER_GAIN, r[i] / r[i + 1]) if inner[i] <= newton.EULER_EASY else 1
        cuts = np.log(min(taus[i] * grow, cap) / taus[i + 1]) / np.log(newton.EULER_CUT)
        assert cuts == pytest.approx(round(cuts), abs=1e-2) and round(cuts) >= 0
        count += round(cuts)
    return count


def test_implicit_euler_steps_grow_from_the_linear_scale_and_end_as_newton():
    """From disturbed hexagons: the first step is τ = 1/scale, each step solved in at most
    EULER_ITERATIONS Newton iterations; after one solved in at most EULER_EASY, τ grows by
    max(EULER_GAIN, r_before / r_after) (SER), else it is kept, and a refused step is
    retried EULER_CUT times shorter: every accepted τ is the rule's next τ over a power of
    EULER_CUT. The residual ends below tol, Newton's last steps quadratic."""
    model, guess = plane_guess()
    result = steady.solve(model, guess, tol=1e-10, globalisation="implicit_euler")
    _, scale = SteadySystem(model, guess.grid).linear_extent
    taus, inner, r = result.pseudo_times, result.euler_iterations, result.residuals
    assert r[-1] <= 1e-10 < r[0]
    assert result.pseudo_steps == len(taus) == len(inner) == result.newton_iterations
    assert len(r) == result.pseudo_steps + 1
    assert taus[0] == pytest.approx(1 / scale)
    assert all(1 <= k <= newton.EULER_ITERATIONS for k in inner)
    assert refusals(result, scale) == 0  # SER took τ from 1/scale to 470 at once
    assert max(inner) > newton.EULER_EASY  # a step that keeps τ
    for before, after in itertools.pairwise(r[-4:-1]):  # quadratic: r_(k+1) ~ r_k^2 (the
        assert after < 0.1 * before and after < 1e3 * before**2  # last: GMRES to tol only


def test_implicit_euler_cannot_deflate():
    model, guess = plane_guess()
    with pytest.raises(ValueError, match="'implicit_euler' cannot deflate; use 'auto'"):
        steady.solve(model, guess, deflate=[guess.data], globalisation="implicit_euler")


@pytest.fixture(scope="module")
def coarsening_ellipsoid():
    """Eq. (34) on the 10 : 12.5 : 15 h ellipsoid (48 × 24) from random data at t = 3000:
    still coarsening (outside Newton's basin)."""
    geometry = Ellipsoid(10.0, 12.5, 15.0)
    grid = geometry.make_grid((48, 24), method="fd")
    model = SurfaceWrinklingPDE(geometry, **EQ34)
    start = SurfaceScalarField(grid, 0.1 * np.random.default_rng(1).normal(size=grid.shape))
    guess = model.solve(start, t_range=3000, dt=5.0, solver="sbdf2", tracker=None)
    return model, guess


@pytest.mark.slow
def test_implicit_euler_reaches_the_steady_state_where_the_line_search_fails(
    coarsening_ellipsoid,
):
    """Damped Newton stalls at the coarsening state (residual 1.1e-4, the line search finds
    no decrease); solved implicit Euler steps follow the flow (τ stays below 1e3 until the
    endgame: each step's ‖G‖ fell below EULER_RTOL ‖F‖) to the stable state, which Newton's
    last steps reach quadratically (measured: 47 steps, residual 1.1e-4 … 1.4e-3 … 3.3e-12)."""
    model, guess = coarsening_ellipsoid
    with pytest.raises(steady.NewtonError, match="line search found no decrease") as caught:
        steady.solve(model, guess, tol=1e-10, globalisation="line_search")
    assert caught.value.history[-1] > 1e-4
    result = steady.solve(model, guess, tol=1e-10, globalisation="implicit_euler")
    r = result.residuals
    assert r[0] == pytest.approx(caught.value.history[0])
    assert r[-1] <= 1e-10 and result.pseudo_steps == len(r) - 1 <= 80
    assert max(r) < 30 * r[0]  # no excursion: the steps follow the flow
    assert all(k <= newton.EULER_ITERATIONS for k in result.euler_iterations)
    _, scale = result.system.linear_extent
    assert refusals(result, scale) >= 5  # τ twice as long failed to solve
    endgame = next(i for i, tau in enumerate(result.pseudo_times) if tau > 1e3)
    assert endgame >= 0.8 * result.pseudo_steps  # long steps only once near the state
    for before, after in itertools.pairwise(r[-4:-1]):
        assert after < 0.2 * before
    found = steady.stability(model, result.u, k=4, system=result.system)
    assert found.unstable_modes == 0


@pytest.mark.slow
def test_a_cache_keeps_the_last_built_sparse_factors_only(monkeypatch):
    """Pseudo-time steps ask for an LU per shift level: the cache keeps the
    MAX_FACTORS last built (each 0.96 GB at 100k unknowns), drops the older ones before a
    build and frees them; it still serves the kept ones."""
    geometry = Ellipsoid(10.0, 12.5, 15.0)
    grid = geometry.make_grid((16, 8), method="fd")
    system = SteadySystem(SurfaceWrinklingPDE(geometry, **EQ34), grid)
    builds = []
    build = sparse_jacobian.build

    def recorded(system, u, shift):
        built = build(system, u, shift)
        builds.append(weakref.ref(built))
        return built

    monkeypatch.setattr(sparse_jacobian, "build", recorded)
    u = np.random.default_rng(2).normal(size=grid.shape)
    _, scale = system.linear_extent
    shifts = [scale, scale / 8, scale / 64, None]
    served = [system.preconditioner(u, shift, tol=1e-2) for shift in shifts]
    served[:2] = [None, None]  # no solve holds the first two any more
    assert sparse_jacobian.MAX_FACTORS == 2
    assert list(system.preconditioners) == [scale / 64, None]
    gc.collect()
    assert [build() is None for build in builds] == [True, True, False, False]  # freed
    assert system.preconditioner(u, None, tol=1e-2) is served[-1]  # still served
    assert system.preconditioner(u, scale / 64, tol=1e-2) is served[-2]
    assert len(builds) == 4
    f = np.random.default_rng(4).normal(size=grid.shape)
    jacobian = system.jacobian(u)
    assert system.norm(jacobian(served[-1](f)) - f) < 1e-8 * system.norm(f)
