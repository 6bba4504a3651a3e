"""Steady states (Newton–Krylov with phase conditions) and their stability, against exact results.

- the flat state on a sphere: J = L, whose eigenvalues are L's symbol at −l(l+1)/R²,
  σ_l = γ0(−l(l+1)/R²) − γ2(l(l+1)/R²)² − a, each 2l + 1 times;
- the standard Swift–Hohenberg equation ∂t u = εu − (1 + Δ)²u + gu² − u³ written as
  Eq. (43) (γ0 = −2, γ2 = 1, a = 1 − ε, b = −g, c = 1, Γ = 0) on a periodic box that fits
  one hexagon cell: Newton from a time-integrated guess equals a long time integration,
  converges quadratically, and the translations are its 2 symmetry modes;
- a hexagon state on a sphere: the 3 rotations are its symmetry modes;
- no convergence raises with the residual history; the CLI writes its file and refuses
  bad input with exit status 2.
"""

from __future__ import annotations

import importlib
import itertools
import math
from pathlib import Path

import netCDF4
import numpy as np
import pytest

import geometries
from geometries.fields import SurfaceScalarField
from sandbox import steady
from sandbox.cli import main
from sandbox.models import SphereWrinklingPDE
from sandbox.patterns.synthetic import known_pattern
from sandbox.steady.stability import self_adjoint
from sandbox.steady.system import SteadySystem

EPSILON, G = 0.1, 1.0
SH = {"gamma0": -2.0, "gamma2": 1.0, "a": 1 - EPSILON, "b": -G, "c": 1.0}
LX, LY = 4 * math.pi, 4 * math.pi / math.sqrt(3)  # one rectangular cell of hexagons, k = 1


def hexagons(grid, amplitude: float = 0.3) -> np.ndarray:
    """cos k1·x + cos k2·x + cos k3·x about the box centre (even in x and y there, so the
    flow keeps the translations pinned)."""
    x, y = grid.coordinate_arrays
    x, y = x - LX / 2, y - LY / 2
    root = math.sqrt(3) / 2
    return amplitude * (np.cos(x) + np.cos(x / 2 + root * y) + np.cos(x / 2 - root * y))


@pytest.fixture(scope="module")
def plane_hexagons():
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    model = SphereWrinklingPDE(**SH)
    start = SurfaceScalarField(grid, hexagons(grid))
    guess = model.solve(start, t_range=4, dt=0.5, solver="etdrk4", tracker=None)
    long = model.solve(guess, t_range=300, dt=0.5, solver="etdrk4", tracker=None)
    return model, guess, long


def test_flat_sphere_eigenvalues_are_the_linear_rates_with_multiplicity():
    radius, a = 7.5, 0.9
    grid = geometries.Sphere(radius).make_grid((48, 24))
    model = SphereWrinklingPDE(-2.0, 1.0, a, b=-1.0, c=1.0)
    result = steady.solve(model, SurfaceScalarField(grid, np.zeros(grid.shape)))
    assert result.newton_iterations == 0 and result.residual == 0
    found = steady.stability(model, result.u, k=20, system=result.system)
    degree = np.arange(24)
    mu = -degree * (degree + 1) / radius**2
    rates = -2.0 * mu - mu**2 - a  # L's symbol γ0μ − γ2μ² − a at μ = −l(l+1)/R²
    order = np.argsort(-rates)
    first, second = degree[order[:2]]
    assert (first, second) == (7, 6)
    (top, count), (next_value, _) = found.multiplicities[:2]
    assert count == 2 * first + 1
    assert top.real == pytest.approx(rates[first], abs=1e-9)
    assert next_value.real == pytest.approx(rates[second], abs=1e-9)
    assert np.max(found.residuals) < 1e-8
    assert found.symmetry_modes == 0  # the generators act trivially on u = 0
    assert found.unstable_modes == 20 and not found.complete  # a lower bound


@pytest.mark.slow
def test_plane_newton_equals_long_time_integration(plane_hexagons):
    model, guess, long = plane_hexagons
    result = steady.solve(model, guess, tol=1e-12)
    difference = np.max(np.abs(result.u.data - long.data)) / np.max(np.abs(long.data))
    assert difference <= 1e-8
    assert result.symmetries == ["d_x", "d_y"]
    assert max(result.krylov_iterations) <= 30
    # quadratic convergence: each late residual at most C × the previous one squared
    # (above the rounding floor ~1e-12, which the last step of tol=1e-12 reaches)
    history = result.residuals
    late = [(r0, r1) for r0, r1 in itertools.pairwise(history) if r0 < 1e-1 and r1 > 1e-11]
    assert len(late) >= 2
    assert all(r1 <= 100 * r0**2 for r0, r1 in late)


@pytest.mark.slow
def test_plane_hexagons_have_two_symmetry_modes(plane_hexagons):
    model, guess, _ = plane_hexagons
    result = steady.solve(model, guess)
    found = steady.stability(model, result.u, k=4, system=result.system)
    assert found.symmetry_modes == 2
    assert list(found.symmetry[:2]) == [True, True]
    assert found.unstable_modes == 0
    assert np.max(found.residuals) < 1e-8


def test_no_convergence_raises_with_the_history():
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    model = SphereWrinklingPDE(**{**SH, "a": -5.0})
    with pytest.raises(steady.NewtonError, match="per iteration") as caught:
        steady.solve(model, SurfaceScalarField(grid, hexagons(grid)), max_iterations=3)
    assert len(caught.value.history) == 4


@pytest.mark.slow
def test_sphere_hexagons_have_three_symmetry_modes():
    grid = geometries.Sphere(8.0).make_grid((64, 32))
    model = SphereWrinklingPDE(**SH)
    start = SurfaceScalarField(grid, known_pattern("hexagons", grid, 1.0, 0.3))
    guess = model.solve(start, t_range=200, dt=0.5, solver="etdrk4", tracker=None)
    result = steady.solve(model, guess)
    assert result.symmetries == ["L_x", "L_y", "L_z"]
    assert result.residual <= 1e-10
    found = steady.stability(model, result.u, k=6, system=result.system)
    assert found.symmetry_modes == 3
    assert found.unstable_modes == 0


@pytest.mark.slow
def test_davidson_equals_arnoldi_on_a_sphere_pattern_and_a_warm_start_saves_products():
    """The two eigensolvers give the same leading eigenvalues of a hexagon state on Gauss
    rings (where J is self-adjoint in the weights, so "auto" takes Davidson), to their
    residuals; started from the eigenvectors of the same state Davidson needs a fraction
    of the products with J (along a branch the previous point's start it)."""
    grid = geometries.Sphere(8.0).make_grid((64, 32), nodes="gauss_legendre")
    model = SphereWrinklingPDE(**SH)
    start = SurfaceScalarField(grid, known_pattern("hexagons", grid, 1.0, 0.3))
    guess = model.solve(start, t_range=200, dt=0.5, solver="etdrk4", tracker=None)
    result = steady.solve(model, guess)
    davidson = steady.stability(model, result.u, k=8, system=result.system)
    arnoldi = steady.stability(model, result.u, k=8, system=result.system, method="arnoldi")
    assert (davidson.method, arnoldi.method) == ("davidson", "arnoldi")
    scale = davidson.scale
    assert np.max(davidson.residuals) <= 1e-8 * scale
    np.testing.assert_allclose(
        davidson.eigenvalues.real, arnoldi.eigenvalues.real, atol=1e-8 * scale
    )
    assert davidson.symmetry_modes == arnoldi.symmetry_modes == 3
    assert davidson.unstable_modes == arnoldi.unstable_modes == 0
    assert davidson.products < arnoldi.products / 2
    warm = steady.stability(model, result.u, k=8, system=result.system, start=davidson.eigenvectors)
    np.testing.assert_allclose(warm.eigenvalues.real, davidson.eigenvalues.real, atol=1e-8 * scale)
    assert warm.products < davidson.products / 3


@pytest.mark.slow
def test_aliased_rotation_modes_are_symmetry_modes_not_unstable_ones(tmp_path):
    """Table I hexagons at R = 40 h on 192 × 96 Gauss rings (the quickstart from hexagons
    to t = 4000, Σe = 0.6, as benchmarks/steady_newton.py): the rotations about x and y
    are symmetries of the continuous equation only, so their eigenvalues leave zero by the
    aliasing (1.9e-5, −5.8e-6, −2.5e-5 × scale, above ZERO_TOL) and their eigenvectors
    span{G u} by 0.6–1.5 %. They are the 3 symmetry modes, within twice the spread of
    GᵀJG, and the state is stable."""
    import xarray as xr

    from sandbox.config import load_scene
    from sandbox.plan import make_plan

    quickstart = Path(__file__).resolve().parent.parent / "experiments" / "quickstart.yaml"
    overrides = [
        "initial.kind=hexagons",
        "initial.amplitude=1.0",
        "grid.nodes=gauss_legendre",
        "time.t_end=4000",
        "trackers.steady_state=null",
        "trackers.progress=false",
    ]
    out = tmp_path / "guess.nc"
    assert (
        main(
            ["run", str(quickstart), "-o", str(out), *[a for o in overrides for a in ("--set", o)]]
        )
        == 0
    )
    plan = make_plan(load_scene(quickstart, overrides, steady=True))
    with xr.open_dataset(out) as ds:
        guess = SurfaceScalarField(plan.grid, np.asarray(ds["u"].isel(time=-1).values, dtype=float))
    result = steady.solve(plan.model, guess)
    found = steady.stability(plan.model, result.u, k=8, system=result.system)
    assert found.method == "davidson"
    near_zero = found.eigenvalues[:3].real / found.scale
    assert np.max(np.abs(near_zero)) > 1e-5  # beyond ZERO_TOL: the old test counted one
    assert found.symmetry_modes == 3 and list(found.symmetry[:3]) == [True, True, True]
    assert found.unstable_modes == 0


def test_self_adjoint_probe_tells_the_sphere_uniform_rings_apart():
    """The weights make P L P self-adjoint on Gauss rings, Fourier grids and finite
    volumes, not on the sphere's uniform (Fejér) rings: there "auto" takes Arnoldi."""
    model = SphereWrinklingPDE(**SH)
    cases = {
        "plane": (geometries.Plane(LX, LY).make_grid((32, 20)), True),
        "torus": (geometries.Torus(10.0, 4.0).make_grid((64, 24)), True),
        "gauss": (geometries.Sphere(7.5).make_grid((48, 24), nodes="gauss_legendre"), True),
        "fd": (geometries.Sphere(7.5).make_grid((48, 24), method="fd"), True),
        "uniform": (geometries.Sphere(7.5).make_grid((48, 24)), False),
    }
    for name, (grid, expected) in cases.items():
        assert self_adjoint(SteadySystem(model, grid)) is expected, name


def test_an_unknown_eigensolver_is_refused():
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    model = SphereWrinklingPDE(**SH)
    state = SurfaceScalarField(grid, hexagons(grid))
    with pytest.raises(ValueError, match="method: 'lanczos' is not one of auto, davidson"):
        steady.stability(model, state, k=4, method="lanczos")


@pytest.mark.slow
def test_pseudo_transient_continuation_reaches_a_steady_state_the_line_search_cannot():
    """A random start coarsening at t = 60 on an R = 8 sphere: Newton's line search
    stalls; "auto" goes on by pseudo-time steps to a stable state (3 rotation modes, no
    unstable one), a relative equilibrium whose drift along the rotations is the Gauss
    grid's symmetry breaking (small), and which the flow keeps."""
    grid = geometries.Sphere(8.0).make_grid((64, 32))
    model = SphereWrinklingPDE(**SH)
    rng = np.random.default_rng(0)
    start = SurfaceScalarField(grid, 0.01 * rng.standard_normal(grid.shape))
    guess = model.solve(start, t_range=60, dt=0.5, solver="etdrk4", tracker=None)
    with pytest.raises(steady.NewtonError, match="line search"):
        steady.solve(model, guess, tol=1e-8, globalisation="line_search")
    result = steady.solve(model, guess, tol=1e-8)
    assert result.residual <= 1e-8 and result.pseudo_steps > 0
    assert len(result.pseudo_times) == result.pseudo_steps
    assert 0 < result.drift < 1e-6
    # the steps end as Newton's: a full one, or a pseudo-time step 1000 times the first
    assert result.step_lengths[-1] == 1.0 or result.pseudo_times[-1] > 1e3 * result.pseudo_times[0]
    found = steady.stability(model, result.u, k=6, system=result.system)
    assert found.symmetry_modes == 3 and found.unstable_modes == 0
    later = model.solve(result.u, t_range=50, dt=0.5, solver="etdrk4", tracker=None)
    moved = np.max(np.abs(later.data - result.u.data)) / np.max(np.abs(result.u.data))
    assert moved < 1e-4


def test_a_tolerance_below_the_rounding_floor_is_refused_with_a_remedy():
    """tol = 1e-17 is below what F's rounding allows (~1e-14 here): Newton stops as soon as
    its steps no longer halve the residual, names the floor and a tolerance above it, and
    keeps the last iterate (not 25 iterations of nothing, nor pseudo-time steps)."""
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    model = SphereWrinklingPDE(**SH)
    with pytest.raises(
        steady.NewtonError, match=r"rounding floor .* \(--tol 1e-1[0-4]\)"
    ) as caught:
        steady.solve(model, SurfaceScalarField(grid, hexagons(grid)), tol=1e-17)
    assert len(caught.value.history) < 20
    assert min(caught.value.history) < 1e-12
    assert caught.value.state is not None and caught.value.state.shape == grid.shape


def test_the_cli_offers_every_globalisation():
    from sandbox.cli import build_parser

    steady_parser = build_parser()._subparsers._group_actions[0].choices["steady"]
    option = next(a for a in steady_parser._actions if a.dest == "globalisation")
    assert tuple(option.choices) == steady.newton.GLOBALISATIONS


def test_unknown_globalisation_is_refused():
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    model = SphereWrinklingPDE(**SH)
    with pytest.raises(ValueError, match="globalisation: 'trust_region' is not one of"):
        steady.solve(model, SurfaceScalarField(grid, hexagons(grid)), globalisation="trust_region")


@pytest.mark.slow
def test_torus_state_has_one_symmetry_mode():
    grid = geometries.Torus(10.0, 4.0).make_grid((128, 40))
    model = SphereWrinklingPDE(**SH)
    start = SurfaceScalarField(grid, known_pattern("hexagons", grid, 1.0, 0.3))
    guess = model.solve(start, t_range=600, dt=0.5, solver="etdrk4", tracker=None)
    result = steady.solve(model, guess)
    assert result.symmetries == ["d_theta1"]
    found = steady.stability(model, result.u, k=4, system=result.system)
    assert found.symmetry_modes == 1
    assert found.unstable_modes == 0


SCENE = f"""\
geometry: {{kind: plane, Lx: {LX!r}, Ly: {LY!r}}}
grid: {{shape: [32, 20], method: spectral}}
model:
  equation: eq43
  coefficients: {{gamma0: -2.0, gamma2: 1.0, a: {1 - EPSILON!r}, b: {-G!r}, c: 1.0}}
initial: {{kind: expression, expression: "0.3*(cos(x - {LX / 2!r}) + cos((x - {LX / 2!r})/2 + \
sqrt(3)*(y - {LY / 2!r})/2) + cos((x - {LX / 2!r})/2 - sqrt(3)*(y - {LY / 2!r})/2))"}}
time: {{t_end: 100}}
"""


def test_cli_writes_the_steady_file_and_refuses_bad_input(tmp_path, capsys):
    scene = tmp_path / "hexagons.yaml"
    scene.write_text(SCENE, encoding="utf-8")
    out = tmp_path / "steady.nc"
    assert main(["steady", str(scene), "-o", str(out), "--eigenvalues", "4"]) == 0
    with netCDF4.Dataset(out) as ds:
        assert ds["u"].shape == (1, 32, 20)
        assert set(ds.variables) >= {"x", "y", "residual", "newton_iterations"}
        assert float(ds["residual"][-1]) <= 1e-10
        assert int(ds["symmetry_modes"][...]) == 2
        assert int(ds["unstable_modes"][...]) == 0
        assert len(ds["eigenvalues_real"][:]) == 4 and len(ds["eigenvalues_imag"][:]) == 4
        assert "eq43" in ds.config and ds.py_pde_version
        assert ds.eigensolver == "davidson" and ds.eigensolver_products > 0  # plane: Fourier
    capsys.readouterr()
    again = ["-o", str(out), "--overwrite", "--eigenvalues", "0"]
    assert main(["steady", str(scene), *again, "--globalisation", "pseudo_transient"]) == 0
    with netCDF4.Dataset(out) as ds:
        assert ds.pseudo_transient_steps > 0 and float(ds["residual"][-1]) <= 1e-10
    capsys.readouterr()
    with pytest.raises(SystemExit):  # argparse names the choices
        main(["steady", str(scene), *again, "--globalisation", "trust_region"])
    assert "line_search" in capsys.readouterr().err
    assert main(["steady", str(scene), "-o", str(out)]) == 2  # exists
    refusal = capsys.readouterr().err
    assert "exists; use --overwrite" in refusal and "--resume" not in refusal
    assert main(["steady", str(scene), "-o", str(tmp_path / "x.nc"), "--eigenvalues", "-1"]) == 2
    assert main(["steady", str(scene), "--set", "grid.shape=[2, 2]", "-o", "y.nc"]) == 2
    bad = ["--set", "model.coefficients.a=-5.0", "-o", str(tmp_path / "z.nc")]
    assert main(["steady", str(scene), *bad, "--eigenvalues", "0"]) == 3
    assert "per iteration" in capsys.readouterr().err


# --- the pattern-aware preconditioner (sandbox.steady.preconditioner) -------------------------
def test_band_galerkin_matrix_is_the_discrete_multiplication():
    """M[f] of the band's real spherical harmonics equals the band coefficients of the grid
    product f·v (exact where f·v is band-limited), and M[1] = I."""
    from sandbox.steady.preconditioner import SphericalBand

    grid = geometries.Sphere(7.0).make_grid((64, 32))
    operators = grid.operators
    rng = np.random.default_rng(0)
    coefficients = operators.analysis(rng.standard_normal(grid.shape))
    coefficients[operators.degree > 6] = 0  # f of degree <= 6: f·v is exact on the grid
    f = operators.synthesis(coefficients)
    band = SphericalBand(operators, np.arange(3, 9))
    x = rng.standard_normal(band.size)
    v = operators.synthesis(band.scatter(x, np.zeros(len(operators.degree), dtype=complex)))
    assert band.gather(operators.analysis(v)) == pytest.approx(x, abs=1e-12)
    product = band.gather(operators.analysis(f * v))
    assert np.max(np.abs(band.multiplication(f) @ x - product)) <= 1e-12 * np.max(np.abs(product))
    assert np.max(np.abs(band.multiplication(np.ones(grid.shape)) - np.eye(band.size))) < 1e-12


@pytest.mark.slow
def test_pattern_preconditioner_keeps_newton_steps_under_30_krylov(monkeypatch):
    """A Table I hexagon state on R = 20 h (128 × 64, Σe = 0.6, from a time integration):
    with the linear part's inverse every Newton step takes 43–88 Krylov iterations; with
    the two-level preconditioner at most 30 (measured 5–28), to the same steady state."""
    from sandbox import theory
    from sandbox.steady.system import SteadySystem

    radius = 20.0
    table = theory.table1(kappa=1 / radius, eta=0.329, nu=0.5, c1=0.0188, sigma_e=0.6)
    model = SphereWrinklingPDE(
        **{k: table[k] for k in ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")}
    )
    grid = geometries.Sphere(radius).make_grid((128, 64))
    k_c = math.sqrt(-table["gamma0"] / (2 * table["gamma2"]))
    start = SurfaceScalarField(grid, known_pattern("hexagons", grid, k_c, 1.0))
    guess = model.solve(start, t_range=2000, dt=4.0, solver="etdrk2", tracker=None)
    new = steady.solve(model, guess)
    assert new.residual <= 1e-10
    assert max(new.krylov_iterations) <= 30
    monkeypatch.setattr(
        SteadySystem,
        "preconditioner",
        lambda self, u, shift=None, tol=None: self.shifted_inverse(shift),
    )
    old = steady.solve(model, guess)
    assert max(old.krylov_iterations) > 30  # the case the old preconditioner fails
    scale = np.max(np.abs(new.u.data))
    assert np.max(np.abs(new.u.data - old.u.data)) <= 1e-6 * scale


def test_a_stalled_davidson_widens_its_block_before_arnoldi(monkeypatch):
    """Where Davidson stalls for k with its leading pairs converged (a k that cuts a
    near-degenerate cluster), "auto" asks it for the end of the stalled pair's cluster
    among the stalled block's Ritz values (for k + max(4, k/2), the block, where that
    cluster ends within k or no values are known) and keeps the k rightmost; Arnoldi runs
    where that stalls too, or where nothing had converged. Davidson is
    replaced by a stand-in that stalls as told and then answers with the exact pairs of
    the flat sphere (ARPACK's, shuffled): l = 7 (15 copies), l = 6 (13). The wider block
    starts from the stalled block's Ritz vectors."""
    module = importlib.import_module("sandbox.steady.stability")
    radius, a = 7.5, 0.9
    grid = geometries.Sphere(radius).make_grid((48, 24), nodes="gauss_legendre")
    model = SphereWrinklingPDE(-2.0, 1.0, a, b=-1.0, c=1.0)
    state = SurfaceScalarField(grid, np.zeros(grid.shape))
    exact = steady.stability(model, state, k=27, method="arnoldi")
    shuffle = np.random.default_rng(3).permutation(27)
    asked: list[int] = []
    starts: list = []
    stalled_ritz = exact.eigenvectors[:5]

    def davidson_that_stalls(times: int, leading: int, values=None):
        def davidson(system, u, jacobian, k, start, tol, rng):
            asked.append(k)
            starts.append(start)
            if len(asked) <= times:
                message = "stalled (made to by the test)"
                raise module.DavidsonError(message, leading, stalled_ritz, values)
            chosen = shuffle[shuffle < k]
            return exact.eigenvalues[chosen], exact.eigenvectors[chosen], exact.sigma

        return davidson

    monkeypatch.setattr(module, "_davidson", davidson_that_stalls(1, leading=12))
    found = steady.stability(model, state, k=18)
    assert asked == [18, 27] and found.method == "davidson"
    assert starts[0] is None and starts[1] is stalled_ritz
    degree = np.arange(24)
    mu = -degree * (degree + 1) / radius**2
    rates = -2.0 * mu - mu**2 - a
    first, second = np.argsort(-rates)[:2]
    assert (first, second) == (7, 6)
    expected = np.repeat([rates[first], rates[second]], [15, 3])
    np.testing.assert_allclose(found.eigenvalues.real, expected, atol=1e-9)
    assert np.max(found.residuals) < 1e-8
    for times, leading, calls in ((2, 3, [6, 10]), (1, 0, [6])):
        asked.clear()
        monkeypatch.setattr(module, "_davidson", davidson_that_stalls(times, leading))
        fallen = steady.stability(model, state, k=6)
        assert asked == calls and fallen.method == "arnoldi"
        np.testing.assert_allclose(fallen.eigenvalues.real, rates[first], atol=1e-8)
    # with the stalled block's Ritz values: widened to the end of the stalled pair's
    # cluster (here 3 + 4 = 7, relative spread 1e-4 inside it), not to the whole block (10),
    # which would cut the next cluster
    _, scale = SteadySystem(model, grid).linear_extent
    block_values = scale * np.array([3, 3, 3, 2, 2 * (1 + 1e-4), 2, 2, 1.5, 1.5, 1.0]) * 1e-2
    assert module._cluster_end(block_values, 3, scale) == 7
    assert module._cluster_end(block_values, 0, scale) == 3
    asked.clear()
    monkeypatch.setattr(module, "_davidson", davidson_that_stalls(1, 3, block_values))
    found = steady.stability(model, state, k=6)
    assert asked == [6, 7] and found.method == "davidson"
    np.testing.assert_allclose(found.eigenvalues.real, rates[first], atol=1e-8)
    asked.clear()  # the cluster ends within k: the whole block, as without values
    monkeypatch.setattr(module, "_davidson", davidson_that_stalls(1, 2, block_values))
    steady.stability(model, state, k=6)
    assert asked == [6, 10]


def test_davidson_takes_its_shift_from_a_warm_start_and_reuses_a_kept_one(monkeypatch):
    """On an unstable state (the flat sphere with degree 7 growing) Davidson's σ must lie
    right of the spectrum. Cold, it asks for M at MARGIN × scale first and moves right as
    its Ritz values come in; started from (perturbed) eigenvectors it asks once, at the
    start's rightmost Ritz value + MARGIN × scale, and a kept preconditioner's shift between
    MARGIN/2 and SHIFT_WINDOW × MARGIN right of a new rightmost value serves it unbuilt."""
    module = importlib.import_module("sandbox.steady.stability")
    radius, a = 7.5, -0.05
    grid = geometries.Sphere(radius).make_grid((48, 24), nodes="gauss_legendre")
    model = SphereWrinklingPDE(-2.0, 1.0, a, b=-1.0, c=1.0)
    state = SurfaceScalarField(grid, np.zeros(grid.shape))
    degree = np.arange(24)
    mu = -degree * (degree + 1) / radius**2
    top = float(np.max(-2.0 * mu - mu**2 - a))
    assert top > 0  # degree 7: unstable

    def recorded(system):
        shifts = []
        original = system.preconditioner

        def preconditioner(u, shift=None, *, tol=None):
            shifts.append(shift)
            return original(u, shift, tol=tol)

        monkeypatch.setattr(system, "preconditioner", preconditioner)
        return shifts

    cold_system = SteadySystem(model, grid)
    _, scale = cold_system.linear_extent
    margin = module.MARGIN * scale
    shifts = recorded(cold_system)
    cold = steady.stability(model, state, k=15, system=cold_system)
    np.testing.assert_allclose(cold.eigenvalues.real, top, atol=1e-8 * scale)
    assert shifts[0] == pytest.approx(margin) and len(shifts) >= 2
    assert shifts[-1] >= top + 0.5 * margin
    warm_system = SteadySystem(model, grid)
    shifts = recorded(warm_system)
    noise = np.random.default_rng(4).standard_normal(cold.eigenvectors.shape)
    start = cold.eigenvectors + 1e-3 * noise * np.max(np.abs(cold.eigenvectors))
    warm = steady.stability(model, state, k=15, system=warm_system, start=start)
    np.testing.assert_allclose(warm.eigenvalues.real, top, atol=1e-8 * scale)
    # the perturbed start's Ritz value lies 0.01 margin off the eigenvalue
    assert len(shifts) == 1 and shifts[0] == pytest.approx(top + margin, abs=0.05 * margin)
    assert warm.sigma == shifts[0]
    kept = shifts[0]
    assert kept in warm_system.preconditioners
    assert module._shift_right_of(warm_system, top + 0.25 * margin) == kept
    assert module._shift_right_of(warm_system, top - 0.9 * margin) == kept
    moved = top + 0.6 * margin  # kept < moved + margin / 2: too close to the spectrum
    assert module._shift_right_of(warm_system, moved) == pytest.approx(moved + margin)
    far = top - 1.5 * margin  # kept > far + SHIFT_WINDOW × margin: too far right
    assert module._shift_right_of(warm_system, far) == pytest.approx(far + margin)


def test_symmetry_modes_are_the_eigenpairs_nearest_the_span_one_per_direction():
    """Two directions of span{G u}: of three near-zero eigenvectors within the distance
    tolerance, the two nearest are the symmetry modes (a rotation mode mixed with a soft
    mode shows as a third vector near the span), and a far or large one is none."""
    from sandbox.steady.stability import _symmetry_modes

    class Euclidean:
        @staticmethod
        def inner(f, g):
            return float(np.sum(f * g))

    e = np.eye(5)
    vectors = np.array(
        [
            0.99 * e[0] + 0.14 * e[3],  # distance 0.14
            0.97 * e[1] + 0.24 * e[4],  # 0.24
            0.96 * e[0] + 0.28 * e[4],  # 0.28: within 0.3, but the third nearest
            e[3],  # 1.0
            e[0],  # 0.0, but |λ| above zero
        ]
    )
    eigenvalues = np.array([1e-6, -1e-6, 5e-7, -1e-3, -2e-3])
    chosen = _symmetry_modes(Euclidean(), eigenvalues, vectors, e[:2], 1e-5, 0.3)
    assert chosen.tolist() == [True, True, False, False, False]


def test_an_eigenvalue_counts_as_unstable_only_beyond_its_error():
    """The count: Re λ above its residual (J self-adjoint: the residual bounds its error)
    and RESOLVED_TOL × scale, symmetry modes apart. The R = 80 h ring state's pair at
    Σe = 0.820 (+8.6e-8, scale 0.0335) counts where its residual is 1e-11; the same λ with
    a residual of 1e-7 does not, nor one below 1e-9 × scale, nor a rotation at +1e-12."""
    from sandbox.steady.stability import RESOLVED_TOL, Stability

    scale = 0.0335
    found = Stability(
        eigenvalues=np.array([8.6e-8, 8.6e-8, 0.5 * RESOLVED_TOL * scale, 1e-12, -3e-7]),
        residuals=np.array([1e-11, 1e-7, 0.0, 0.0, 1e-11]),
        eigenvectors=np.zeros((5, 1)),
        symmetry=np.array([False, False, False, True, False]),
        scale=scale,
    )
    assert found.counted().tolist() == [True, False, False, False, False]


def test_davidson_directions_stay_in_the_range_of_the_grid_projection():
    """A new direction that depends on the others leaves only rounding after QR, which lies
    off the range of P (on Gauss rings P keeps (lmax+1)² of the 2·nlat² grid values);
    dropped after an unpivoted QR, its normalised rounding stayed in every later direction:
    vectors with J v ≈ 0, reported as eigenvalues 0 (the R = 40 h ring state)."""
    stability_module = importlib.import_module("sandbox.steady.stability")
    grid = geometries.Sphere(8.0).make_grid((64, 32), nodes="gauss_legendre")
    system = SteadySystem(SphereWrinklingPDE(**SH), grid)
    rng = np.random.default_rng(3)

    def krylov_project(x):
        return system.to_krylov(system.project(system.from_krylov(x)))

    def in_range(count):
        fields = [system.project(rng.standard_normal(grid.shape)) for _ in range(count)]
        return np.stack([system.to_krylov(f) for f in fields], 1)

    against = np.linalg.qr(in_range(20))[0]
    new = in_range(4)
    new[:, 1] = new[:, 0] + 1e-7 * against[:, 0]  # dependent on the first but for rounding
    new[:, 2] = new[:, 3] - new[:, 0]  # dependent on two others: its QR remainder ~1e-16
    q = stability_module._orthonormal(new, against, krylov_project)
    assert q.shape[1] == 2
    off_range = [np.linalg.norm(c - krylov_project(c)) for c in q.T]
    assert max(off_range) <= 1e-10
    np.testing.assert_allclose(q.T @ q, np.eye(q.shape[1]), atol=1e-10)
    assert np.max(np.abs(against.T @ q)) <= 1e-10


def test_kept_preconditioners_serve_a_family_and_are_rebuilt_after_a_slow_solve(monkeypatch):
    """One cache serves the systems of several parameter values (a continuation's); a kept
    M is reused while u stays within KRYLOV_REUSE_RTOL (a Krylov solve's) or REUSE_RTOL
    (Davidson's) and the solve that used it took at most rebuild_budget(tol)
    applications; a shift within SHIFT_RTOL × scale of a kept one takes it."""
    preconditioner_module = importlib.import_module("sandbox.steady.preconditioner")
    system_module = importlib.import_module("sandbox.steady.system")
    builds = []

    def build(system, u, shift):
        builds.append(shift)
        return lambda f: f

    monkeypatch.setattr(preconditioner_module, "build", build)
    grid = geometries.Sphere(8.0).make_grid((32, 16), nodes="gauss_legendre")
    cache = system_module.PreconditionerCache()
    first = SteadySystem(SphereWrinklingPDE(**SH), grid, cache)
    second = SteadySystem(SphereWrinklingPDE(**{**SH, "a": SH["a"] + 0.01}), grid, cache)
    u = np.ones(grid.shape)
    f = np.zeros(grid.shape)
    budget = system_module.rebuild_budget(1e-2)
    assert budget == system_module.REBUILD_BASE + 2 * system_module.REBUILD_PER_DECADE
    m = first.preconditioner(u, tol=1e-2)
    for _ in range(int(budget)):
        m(f)
    assert second.preconditioner(1.05 * u, tol=1e-2) is m  # other p, u within 10 %: kept
    assert len(builds) == 1
    for _ in range(int(budget) + 1):
        m(f)
    rebuilt = second.preconditioner(u, tol=1e-2)  # over the budget: the solve was slow
    assert rebuilt is not m and len(builds) == 2
    assert system_module.KRYLOV_REUSE_RTOL == 0.5 and system_module.REUSE_RTOL == 0.1
    assert second.preconditioner(1.4 * u, tol=1e-2) is rebuilt  # a Krylov solve's: 40 % kept
    assert second.preconditioner(1.6 * u, tol=1e-2) is not rebuilt  # u moved by 60 %
    assert len(builds) == 3
    _, scale = first.linear_extent
    davidson = first.preconditioner(u, 0.003 * scale)
    for _ in range(500):  # Davidson's (no tol): kept however often it was applied
        davidson(f)
    near = second.preconditioner(u, (0.003 + 0.5 * system_module.SHIFT_RTOL) * scale)
    assert near is davidson and len(builds) == 4
    assert second.preconditioner(1.05 * u, 0.003 * scale) is davidson  # within 10 %
    assert second.preconditioner(1.2 * u, 0.003 * scale) is not davidson  # Davidson's: 20 %
    assert len(builds) == 5
    assert second.preconditioner(u, 0.006 * scale) is not davidson
    assert len(builds) == 6


def test_a_bordered_solve_with_an_exact_inverse_converges_in_one_iteration():
    """bordered_solve's right preconditioner eliminates the border exactly (the Schur
    complement S = D − R M C): with M the exact inverse of the operator (L − s on the
    plane at u = 0, diagonal in Fourier modes) and a random border of 3 unknowns, GMRES
    converges in one iteration to a solution of the whole bordered system; the old
    blockdiag(M, 1) left the border to GMRES (7 iterations here)."""
    from sandbox.steady.newton import Border, bordered_solve

    grid = geometries.Plane(LX, LY).make_grid((16, 12))
    model = SphereWrinklingPDE(gamma0=-2.0, gamma2=1.0, a=0.9, b=-0.3, c=1.0)
    system = SteadySystem(model, grid)
    jacobian, shift = system.jacobian(np.zeros(grid.shape)), system.shift

    def shifted(v: np.ndarray) -> np.ndarray:
        return jacobian(v) - shift * system.project(v)

    rng = np.random.default_rng(1)
    border = Border(
        np.array([system.project(c) for c in rng.normal(size=(3, *grid.shape))]),
        np.array([system.project(r) for r in rng.normal(size=(3, *grid.shape))]),
        rng.normal(size=(3, 3)),
        rng.normal(size=3),
    )
    rhs = system.project(rng.normal(size=grid.shape))
    solved = bordered_solve(system, shifted, rhs, border, 1e-10, system.shifted_inverse(shift))
    assert solved.converged and solved.iterations == 1
    state = shifted(solved.delta) + np.tensordot(solved.extra, border.columns, axes=1)
    extra = [system.inner(r, solved.delta) for r in border.rows] + border.corner @ solved.extra
    assert system.norm(state - rhs) <= 1e-9 * system.norm(rhs)
    np.testing.assert_allclose(extra, border.values, atol=1e-9 * np.abs(border.values).max())
