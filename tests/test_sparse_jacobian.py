"""The sparse Jacobian of finite-volume grids (sandbox.steady.sparse_jacobian), against exact
results:

- the assembled J = L + N'(u) equals the exact JVP: column by column (J e_i, every i) on
  tiny grids, and on random vectors on small ones, on every finite-volume geometry (the
  triaxial ellipsoid with its cross fluxes and pole discs, a spheroid and its surface of
  revolution with the point-value scheme, the fd sphere, a bumpy sphere, the torus and
  the plane), for Eq. (43) and Eq. (34) (also from the 100k scene's Table I material);
- on grids whose pole discs couple the ring next to a pole (ellipsoid, bumpy sphere) the
  ring rows come from the local colors and a few random probes by least squares on the
  discs' functionals (26 JVPs, not one per ring column), equal to the full coloring's
  matrix; a ring coupling beyond the discs falls back;
- a model whose N' reaches beyond the pattern is assembled on the wider one, and one that
  couples every cell falls back to the old preconditioner (L − s)^{-1}, as spectral grids
  and meshes do;
- with phase conditions (the torus's rotation) M inverts J − scale g gᵀW;
- Newton with it converges quadratically on a small ellipsoid in at most 5 GMRES
  iterations per step, where the linear part's inverse takes many more.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import geometries
from geometries.bumpy_sphere import BumpySphere
from geometries.ellipsoid import Ellipsoid
from geometries.fields import SurfaceScalarField
from sandbox import steady
from sandbox.models.eq34 import SurfaceWrinklingPDE
from sandbox.models.eq43 import SphereWrinklingPDE
from sandbox.steady import newton, sparse_jacobian
from sandbox.steady.symmetry import symmetry_directions
from sandbox.steady.system import SteadySystem

EQ34 = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.0003, "c": 0.0095, "nu": -0.5}
EQ43 = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 0.0003, "c": 0.0095}
PROFILE = geometries.SurfaceOfRevolution(
    "sin(theta2)/sqrt(sin(theta2)**2/a**2 + cos(theta2)**2/c**2)",
    "cos(theta2)/sqrt(sin(theta2)**2/a**2 + cos(theta2)**2/c**2)",
    {"a": 10.0, "c": 15.0},
)
GEOMETRIES = {
    "ellipsoid": Ellipsoid(10.0, 12.5, 15.0),
    "spheroid": Ellipsoid(10.0, 10.0, 15.0),
    "revolution": PROFILE,
    "sphere": geometries.Sphere(8.0),
    "bumpy_sphere": BumpySphere(8.0, 3, 2, 0.1),
    "torus": geometries.Torus(10.0, 4.0),
    "plane": geometries.Plane(20.0, 12.0),
}


def model_of(equation: str, geometry):
    """Eq. (43) with both Γ terms, or Eq. (34) with its curvature couplings."""
    if equation == "eq43":
        return SphereWrinklingPDE(**EQ43, Gamma1=0.02, Gamma2=0.003)
    return SurfaceWrinklingPDE(geometry, **EQ34)


def dense_jacobian(system: SteadySystem, u: np.ndarray) -> np.ndarray:
    """J column by column: J e_i for every cell i."""
    jacobian = system.jacobian(u)
    unit = np.eye(system.size)
    return np.array([jacobian(unit[i].reshape(system.shape)).ravel() for i in range(system.size)]).T


def assembled_at_random(name: str, equation: str, shape, rng):
    """(system, u, jacobian_matrix(system, u)) on the fd grid ``shape`` of GEOMETRIES[name],
    u standard normal from ``rng``."""
    geometry = GEOMETRIES[name]
    grid = geometry.make_grid(shape, method="fd")
    system = SteadySystem(model_of(equation, geometry), grid)
    u = rng.normal(size=grid.shape)
    return system, u, sparse_jacobian.jacobian_matrix(system, u)


@pytest.mark.parametrize("equation", ["eq43", "eq34"])
@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_the_assembled_matrix_is_the_jacobian_column_by_column(name, equation):
    system, u, assembled = assembled_at_random(name, equation, (12, 8), np.random.default_rng(1))
    assert assembled is not None
    matrix, colors = assembled
    exact = dense_jacobian(system, u)
    assert np.max(np.abs(matrix.toarray() - exact)) <= 1e-13 * np.max(np.abs(exact))
    assert colors < system.size // 2  # probing, not one JVP per column


@pytest.mark.parametrize("equation", ["eq43", "eq34"])
@pytest.mark.parametrize("name", sorted(GEOMETRIES))
def test_the_assembled_matrix_is_the_jvp_on_random_vectors(name, equation):
    rng = np.random.default_rng(2)
    system, u, (matrix, colors) = assembled_at_random(name, equation, (32, 16), rng)
    grid = system.grid
    jacobian = system.jacobian(u)
    for _ in range(3):
        v = rng.normal(size=grid.shape)
        exact = jacobian(v)
        found = (matrix @ v.ravel()).reshape(grid.shape)
        assert system.norm(found - exact) <= 1e-13 * system.norm(exact)
    # the ring next to a pole couples all its cells (the cross fluxes' discs): probed by
    # the local colors and a few random vectors, not a color per column (455 at 448 x 224)
    poles_with_discs = name in ("ellipsoid", "bumpy_sphere")
    ringed = sparse_jacobian.ring_nonlinear_matrix(system, u)
    assert (ringed is not None) == poles_with_discs
    assert colors < grid.shape[0] and colors <= 30
    if poles_with_discs:
        full = sparse_jacobian.nonlinear_matrix(system, u)
        assert sparse_jacobian._probing(system, 1)[2].max() + 1 >= grid.shape[0]
        difference = abs(ringed[0] - full).max()
        assert difference <= 1e-13 * abs(full).max()


def test_a_ring_coupling_beyond_the_discs_falls_back_to_the_full_coloring():
    """Eq. (43) plus ε⟨v⟩ on the ellipsoid: the ring rows' least squares do not fit (their
    rows reach every cell), so the ring probing gives None, as every pattern does."""
    grid = GEOMETRIES["ellipsoid"].make_grid((16, 8), method="fd")
    system = SteadySystem(MeanCoupling(**EQ43), grid)
    u = np.random.default_rng(9).normal(size=grid.shape)
    assert sparse_jacobian.ring_nonlinear_matrix(system, u) is None
    assert sparse_jacobian.jacobian_matrix(system, u) is None


@pytest.mark.slow
def test_the_100k_scenes_model_is_assembled_exactly(tmp_path):
    """Eq. (34) with the Table I material of experiments/ellipsoid_hexagons_100k.yaml on a
    small ellipsoid, built from a scene as ``sandbox steady`` builds it."""
    from sandbox.config import load_scene
    from sandbox.plan import make_plan
    from sandbox.yamlio import dump_yaml

    scene = {
        "geometry": {"kind": "ellipsoid", "a": 10, "b": 12.5, "c": 15},
        "grid": {"shape": [32, 16], "method": "fd", "resolution_check": False},
        "model": {
            "equation": "eq34",
            "material": {"kappa": 0.08, "eta": 0.329, "nu": -0.5, "c1": 0.0188, "sigma_e": 0.3},
        },
        "initial": {"kind": "random", "amplitude": 1.0, "seed": 0},
    }
    path = tmp_path / "scene.yaml"
    path.write_text(dump_yaml(scene))
    plan = make_plan(load_scene(str(path), steady=True))
    system = SteadySystem(plan.model, plan.grid)
    u = plan.state.data
    matrix, _ = sparse_jacobian.jacobian_matrix(system, u)
    exact = dense_jacobian(system, u)
    assert np.max(np.abs(matrix.toarray() - exact)) <= 1e-13 * np.max(np.abs(exact))


class WiderCoupling(SphereWrinklingPDE):
    """Eq. (43) plus N'v ∋ ε Δ(u Δv): two Laplacians, beyond the pattern of one."""

    def nonlinear_rate(self, state_array, grid, laplace_u=None, du=None):
        u = np.asarray(state_array, dtype=float)
        ops = grid.operators
        return super().nonlinear_rate(u, grid, laplace_u, du) + 0.5e-3 * ops.laplace(
            u * ops.laplace(u)
        )

    def nonlinear_jvp(self, state_array, direction, grid):
        u, v = (np.asarray(a, dtype=float) for a in (state_array, direction))
        ops = grid.operators
        extra = ops.laplace(v * ops.laplace(u) + u * ops.laplace(v))
        return super().nonlinear_jvp(u, v, grid) + 0.5e-3 * extra


class MeanCoupling(SphereWrinklingPDE):
    """Eq. (43) plus N'v ∋ ε ⟨v⟩: every cell coupled to every other."""

    def nonlinear_jvp(self, state_array, direction, grid):
        v = np.asarray(direction, dtype=float)
        return super().nonlinear_jvp(state_array, v, grid) + 1e-3 * np.mean(v)


def test_a_wider_stencil_is_assembled_on_the_wider_pattern():
    grid = GEOMETRIES["torus"].make_grid((16, 8), method="fd")
    system = SteadySystem(WiderCoupling(**EQ43), grid)
    u = np.random.default_rng(3).normal(size=grid.shape)
    narrow = sparse_jacobian._probing(system, 1)[2].max() + 1
    matrix, colors = sparse_jacobian.jacobian_matrix(system, u)
    assert colors > narrow  # the first pattern failed the check
    exact = dense_jacobian(system, u)
    assert np.max(np.abs(matrix.toarray() - exact)) <= 1e-13 * np.max(np.abs(exact))


def test_where_probing_does_not_apply_the_old_preconditioner_is_kept():
    """A non-local N' (fails the check on both patterns), the spectral torus and plane
    (no sparse Δ): build gives None, and the system's preconditioner is (L − s)^{-1}."""
    rng = np.random.default_rng(4)
    cases = [
        (MeanCoupling(**EQ43), GEOMETRIES["torus"].make_grid((16, 8), method="fd")),
        (model_of("eq43", None), GEOMETRIES["torus"].make_grid((16, 8))),
        (model_of("eq43", None), GEOMETRIES["plane"].make_grid((16, 8))),
    ]
    for model, grid in cases:
        system = SteadySystem(model, grid)
        u = rng.normal(size=grid.shape)
        assert sparse_jacobian.build(system, u, None) is None
        f = rng.normal(size=grid.shape)
        old = system.shifted_inverse()(f)
        assert np.array_equal(system.preconditioner(u)(f), old)


def test_the_preconditioner_inverts_the_shifted_jacobian():
    grid = GEOMETRIES["ellipsoid"].make_grid((32, 16), method="fd")
    system = SteadySystem(model_of("eq34", GEOMETRIES["ellipsoid"]), grid)
    rng = np.random.default_rng(5)
    u, f = rng.normal(size=grid.shape), rng.normal(size=grid.shape)
    jacobian = system.jacobian(u)
    for shift in (None, 0.05):
        built = sparse_jacobian.build(system, u, shift)
        assert built.info["border"] == 0  # the triaxial ellipsoid has no symmetry
        x = built(f)
        s = 0.0 if shift is None else shift
        assert system.norm(jacobian(x) - s * x - f) <= 1e-9 * system.norm(f)
        assert built.info["factor_entries"] > 0 and built.info["factor_s"] >= 0


def test_with_phase_conditions_it_inverts_j_minus_the_symmetry_term():
    """On the torus the rotation's direction g borders the LU: M f = x − g⟨g, f⟩/scale
    with [[J, g], [gᵀW, 0]] [x; μ] = [f; 0], the inverse of J − scale g gᵀW up to J g."""
    geometry = GEOMETRIES["torus"]
    grid = geometry.make_grid((32, 16), method="fd")
    system = SteadySystem(model_of("eq34", geometry), grid)
    theta1 = grid.operators.coordinates[0]
    rng = np.random.default_rng(6)
    u = np.cos(3 * theta1) + 0.1 * rng.normal(size=grid.shape)
    directions, names = symmetry_directions(system, u)
    assert names == ["d_theta1"]
    built = sparse_jacobian.build(system, u, None)
    assert built.info["border"] == 1
    g = directions[0]
    _, scale = system.linear_extent
    jacobian = system.jacobian(u)
    f = rng.normal(size=grid.shape)
    x = built(f)
    regular = jacobian(x) - scale * g * system.inner(g, x)
    slack = system.norm(jacobian(g)) * abs(system.inner(g, f)) / scale
    assert system.norm(regular - f) <= 1e-8 * system.norm(f) + 2 * slack
    assert system.inner(g, x) == pytest.approx(-system.inner(g, f) / scale, rel=1e-8)


@pytest.fixture(scope="module")
def ellipsoid_steady_state():
    """A steady state of Eq. (34) on the 10 : 12.5 : 15 ellipsoid (48 × 24), from random
    data by a time integration and Newton (to t = 10000, where Newton converges in 3 steps:
    from t = 3000 or 6000 the state still coarsens, and whether the pseudo-time steps
    reach a steady state in 300 steps depends on round-off)."""
    geometry = GEOMETRIES["ellipsoid"]
    grid = geometry.make_grid((48, 24), method="fd")
    model = model_of("eq34", geometry)
    start = SurfaceScalarField(grid, 0.1 * np.random.default_rng(1).normal(size=grid.shape))
    guess = model.solve(start, t_range=10000, dt=5.0, solver="sbdf2", tracker=None)
    found = steady.solve(model, guess, tol=1e-11)
    return model, grid, found


@pytest.mark.slow
def test_newton_converges_quadratically_in_few_krylov_iterations(
    ellipsoid_steady_state, monkeypatch
):
    model, grid, found = ellipsoid_steady_state
    u_star = found.u.data
    theta1, theta2 = grid.operators.coordinates
    bump = np.sin(theta2) ** 2 * np.cos(2 * theta1) + np.cos(theta2)
    start = u_star + 0.02 * np.sqrt(np.mean(u_star**2)) * bump
    guess = SurfaceScalarField(grid, start)
    new = steady.solve(model, guess, tol=1e-10, globalisation="line_search")
    assert new.pseudo_steps == 0 and all(step == 1 for step in new.step_lengths)
    assert max(new.krylov_iterations) <= 5
    r = new.residuals
    assert len(r) <= 6
    for before, after in itertools.pairwise(r[:-1]):  # quadratic up to the last
        assert after <= 10 * before**2 / r[0] + 1e-12
    scale = np.max(np.abs(u_star))
    assert np.max(np.abs(new.u.data - u_star)) <= 1e-8 * scale
    monkeypatch.setattr(sparse_jacobian, "build", lambda system, u, shift: None)
    old = steady.solve(model, guess, tol=1e-10, globalisation="line_search")
    assert max(old.krylov_iterations) > 3 * max(new.krylov_iterations)
    assert np.max(np.abs(old.u.data - u_star)) <= 1e-7 * scale
    assert math.isfinite(old.residual)


def test_a_builds_counted_cost_is_deterministic_and_weighs_its_parts():
    """build_iterations = (colors + 1 + FACTOR_WORK flops/n) / (1 + SOLVE_WORK entries/n),
    from counts alone: two builds at the same state report the same, and the budget of
    rebuild_budget grows by BUILD_SHARE of it (0: the flat rule, unchanged)."""
    from sandbox.steady import system as steady_system

    grid = GEOMETRIES["ellipsoid"].make_grid((32, 16), method="fd")
    system = SteadySystem(model_of("eq34", GEOMETRIES["ellipsoid"]), grid)
    u = np.random.default_rng(7).normal(size=grid.shape)
    first, second = (sparse_jacobian.build(system, u, None) for _ in range(2))
    info, n = first.info, system.size
    work = info["colors"] + 1 + sparse_jacobian.FACTOR_WORK * info["factor_flops"] / n
    assert info["build_work"] == pytest.approx(work, rel=1e-15)
    apply = sparse_jacobian.SOLVE_WORK * info["factor_entries"] / n
    assert first.build_iterations == pytest.approx(work / (1 + apply), rel=1e-15)
    assert info["factor_flops"] >= info["factor_entries"]
    assert second.build_iterations == first.build_iterations
    assert second.info["factor_flops"] == info["factor_flops"]
    flat = steady_system.REBUILD_BASE + 6 * steady_system.REBUILD_PER_DECADE
    assert steady_system.rebuild_budget(1e-6) == flat
    extra = steady_system.BUILD_SHARE * first.build_iterations
    assert steady_system.rebuild_budget(1e-6, first.build_iterations) == pytest.approx(flat + extra)


@pytest.mark.parametrize(("cost", "rebuilt"), [(0.0, True), (200.0, False)])
def test_an_expensive_preconditioner_is_kept_through_a_slower_solve(monkeypatch, cost, rebuilt):
    """A solve to 1e-6 that applied M 40 times: over the flat budget (30), so a cheap M
    is rebuilt at the next request; one whose build costs 200 iterations has 30 + 100
    and is kept."""
    grid = GEOMETRIES["ellipsoid"].make_grid((16, 8), method="fd")
    system = SteadySystem(model_of("eq43", None), grid)
    builds = []

    def build(system, u, shift):
        builds.append(shift)
        return sparse_jacobian.SparseLU(lambda f: np.array(f), 0.0, {}, cost)

    monkeypatch.setattr(sparse_jacobian, "build", build)
    u = np.random.default_rng(8).normal(size=grid.shape)
    first = system.preconditioner(u, tol=1e-6)
    for _ in range(40):
        first(u)
    again = system.preconditioner(u, tol=1e-6)
    assert len(builds) == (2 if rebuilt else 1)
    assert (again is first) is not rebuilt


@pytest.mark.slow
def test_a_newton_run_with_the_cost_rule_is_bit_reproducible(ellipsoid_steady_state):
    """The rule counts, it does not time: the same solve twice (fresh preconditioner
    caches) gives the same iterates bit for bit."""
    model, grid, found = ellipsoid_steady_state
    theta1, theta2 = grid.operators.coordinates
    bump = np.sin(theta2) ** 2 * np.cos(2 * theta1) + np.cos(theta2)
    guess = SurfaceScalarField(grid, found.u.data * (1 + 0.05 * bump))
    runs = [steady.solve(model, guess, tol=1e-10) for _ in range(2)]
    assert runs[0].krylov_iterations == runs[1].krylov_iterations
    assert runs[0].residuals == runs[1].residuals
    assert np.array_equal(runs[0].u.data, runs[1].u.data)


def test_a_solve_stalled_with_a_kept_preconditioner_goes_on_with_a_fresh_one():
    """``kept_preconditioner`` gives no refresh for an M just built and a rebuilding one for
    a kept M. A bordered solve with a kept M that has not converged after PATIENCE ×
    rebuild_budget iterations solves for the residual left with the M its refresh builds at
    this state and adds it: it meets its tolerance on the true residual, in at most the
    iterations of a solve with that M alone beyond the patience, and it agrees with that
    solve. Without a refresh the slow solve runs on. The stale M is the identity, the fresh
    one the LU."""
    grid = GEOMETRIES["ellipsoid"].make_grid((16, 8), method="fd")
    system = SteadySystem(model_of("eq43", None), grid)
    u = 0.3 * np.random.default_rng(9).normal(size=grid.shape)
    built, refresh = system.kept_preconditioner(u, tol=1e-6)
    assert refresh is None
    kept, refresh = system.kept_preconditioner(u, tol=1e-6)
    assert kept is built and refresh is not None
    assert refresh() is not built
    jacobian, rhs, tol = system.jacobian(u), system.rate(u), 1e-8
    fresh = sparse_jacobian.build(system, u, None)
    refreshed = []

    def rebuild():
        refreshed.append(True)
        return fresh

    patience = math.ceil(newton.PATIENCE * newton.rebuild_budget(tol))
    stale = np.array
    solved = newton.bordered_solve(system, jacobian, rhs, None, tol, stale, refresh=rebuild)
    direct = newton.bordered_solve(system, jacobian, rhs, None, tol, fresh)
    assert refreshed == [True] and solved.converged and direct.converged
    assert patience < solved.iterations <= patience + direct.iterations
    left = system.norm(rhs - jacobian(solved.delta))
    assert left <= tol * system.norm(rhs)
    scale = system.norm(direct.delta)
    assert system.norm(solved.delta - direct.delta) <= 1e-6 * scale
    slow = newton.bordered_solve(system, jacobian, rhs, None, tol, stale)
    assert slow.iterations > patience
