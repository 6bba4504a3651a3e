"""Eq. (43) (sandbox.models.SphereWrinklingPDE): gradient flow of the energy (37), linear
dispersion, the L + N split, pruning of inactive terms, energy decay and validation."""

from __future__ import annotations

import math

import numpy as np
import pde
import pytest
from scipy.special import sph_harm_y

import geometries
from sandbox.models import SphereWrinklingPDE, spectral_basis

GAMMA2 = 1.0 / 12.0
# Fig. S1 (gamma0, a, c) with b, Gamma1, Gamma2 scaled up from Table I so that they matter
FULL = {
    "gamma0": -0.08,
    "gamma2": GAMMA2,
    "a": 0.0151,
    "b": 0.05,
    "c": 0.0095,
    "Gamma1": 0.5,
    "Gamma2": 0.1,
}
LINEAR = {**FULL, "b": 0.0, "c": 0.0, "Gamma1": 0.0, "Gamma2": 0.0}


# --- smooth fields ------------------------------------------------------------------------
def real_harmonic(grid, l: int, m: int) -> np.ndarray:
    """Real spherical harmonic Y_lm (cos for m > 0, sin for m < 0) at the cell centres."""
    theta1, theta2 = grid.coordinate_arrays
    y = sph_harm_y(l, abs(m), theta2, theta1)
    if m == 0:
        return y.real
    return math.sqrt(2) * (y.real if m > 0 else y.imag)


def fourier_mode(grid, p: int, q: int, phase: float = 0.0) -> np.ndarray:
    """cos(k·x + phase) with k = 2π(p/Lx, q/Ly) on a periodic box."""
    (x, y), ((_, lx), (_, ly)) = grid.coordinate_arrays, grid.axes_bounds
    return np.cos(2 * np.pi * (p * x / lx + q * y / ly) + phase)


def smooth_field(grid, seed: int, amplitude: float = 1.0) -> np.ndarray:
    """Random combination of low modes (degree l <= 4, or |p|, |q| <= 3), max |u| = amplitude."""
    rng = np.random.default_rng(seed)
    value = np.zeros(grid.shape)
    if grid.geometry.kind == "sphere":
        for l in range(5):
            for m in range(-l, l + 1):
                value += rng.normal() * real_harmonic(grid, l, m)
    else:
        for p in range(-3, 4):
            for q in range(4):
                value += rng.normal() * fourier_mode(grid, p, q, rng.uniform(0, 2 * np.pi))
    return amplitude * value / np.max(np.abs(value))


def sphere_grid(radius: float = 10.0, shape=(64, 32), method: str = "spectral"):
    return geometries.Sphere(radius).make_grid(shape, method=method)


def plane_grid(shape=(64, 64)):
    return geometries.Plane(40.0, 30.0).make_grid(shape, method="spectral")


GRIDS = {"sphere": sphere_grid, "plane": plane_grid}


def integral(grid, data) -> float:
    return float(np.sum(grid.cell_volumes * data))


# --- gradient flow ----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", sorted(GRIDS))
def test_rate_is_minus_variational_derivative_of_energy(kind):
    """(E(u+εv) − E(u−εv))/(2ε) = −∫ v ∂t u dω for all coefficients nonzero."""
    grid = GRIDS[kind]()
    u = smooth_field(grid, 1, amplitude=1.5)
    v = smooth_field(grid, 2)
    eps = 1e-4

    def directional(model):
        e_plus = model.energy(pde.ScalarField(grid, u + eps * v))
        e_minus = model.energy(pde.ScalarField(grid, u - eps * v))
        return (e_plus - e_minus) / (2 * eps), integral(
            grid, v * model.evolution_rate(pde.ScalarField(grid, u)).data
        )

    model = SphereWrinklingPDE(**FULL)
    derivative, projected_rate = directional(model)
    error = abs(derivative + projected_rate) / abs(projected_rate)
    assert error < 1e-6, error
    # the Γ terms matter: without them the directional derivative changes by > 10 %
    plain, _ = directional(SphereWrinklingPDE(**{**FULL, "Gamma1": 0.0, "Gamma2": 0.0}))
    assert abs(derivative - plain) > 0.1 * abs(derivative)
    # and so does each one
    for name in ("Gamma1", "Gamma2", "b"):
        without, _ = directional(SphereWrinklingPDE(**{**FULL, name: 0.0}))
        assert abs(derivative - without) > 1e-3 * abs(derivative), name


# --- linear dispersion --------------------------------------------------------------------------
SPHERE_MODES = [(0, 0), (1, 0), (2, -1), (5, 3), (12, -7), (20, 0), (31, 31)]
PLANE_MODES = [(0, 1), (1, 0), (3, -2), (7, 5), (-15, 11)]


def check_single_mode(grid, u, k_squared):
    model = SphereWrinklingPDE(**LINEAR)
    gamma0, gamma2, a = model.linear_coefficients
    sigma = -gamma0 * k_squared - gamma2 * k_squared**2 - a
    rate = model.evolution_rate(pde.ScalarField(grid, u)).data
    scale = max(abs(gamma0) * k_squared, gamma2 * k_squared**2, abs(a)) * np.max(np.abs(u))
    error_rate = np.max(np.abs(rate - sigma * u)) / scale
    basis = spectral_basis(grid)
    symbol = model.linear_symbol(grid)
    coefficients = basis.forward(u)
    index = np.unravel_index(np.argmax(np.abs(coefficients)), coefficients.shape)
    error_symbol = abs(symbol[index] - sigma) / (scale / np.max(np.abs(u)))
    error_apply = np.max(np.abs(basis.apply(symbol, u) - sigma * u)) / scale
    return max(error_rate, error_symbol, error_apply)


@pytest.mark.parametrize(("l", "m"), SPHERE_MODES)
def test_linear_dispersion_sphere(l, m):
    grid = sphere_grid()
    k_squared = l * (l + 1) / grid.geometry.radius**2
    error = check_single_mode(grid, real_harmonic(grid, l, m), k_squared)
    assert error < 1e-10, error


@pytest.mark.parametrize(("p", "q"), PLANE_MODES)
def test_linear_dispersion_plane(p, q):
    grid = plane_grid()
    (_, lx), (_, ly) = grid.axes_bounds
    k_squared = (2 * np.pi * p / lx) ** 2 + (2 * np.pi * q / ly) ** 2
    error = check_single_mode(grid, fourier_mode(grid, p, q, 0.3), k_squared)
    assert error < 1e-10, error


def test_linear_symbol_sphere_formula():
    grid = sphere_grid()
    model = SphereWrinklingPDE(**FULL)
    l = grid.operators.degree  # degree of each a_lm (ducc0 ordering)
    ll = l * (l + 1.0) / grid.geometry.radius**2
    expected = FULL["gamma0"] * (-ll) - FULL["gamma2"] * ll**2 - FULL["a"]
    np.testing.assert_allclose(model.linear_symbol(grid), expected, rtol=1e-13, atol=1e-16)
    assert model.linear_symbol(grid).shape == grid.operators.analysis(np.zeros(grid.shape)).shape


@pytest.mark.parametrize(
    "make",
    [
        lambda: geometries.Torus(3.0, 1.0).make_grid((32, 16), method="spectral"),
        lambda: sphere_grid(shape=(32, 16), method="fd"),
        lambda: geometries.Plane(10.0, 10.0).make_grid((16, 16), method="fd"),
    ],
    ids=["torus-spectral", "sphere-fd", "plane-fd"],
)
def test_linear_symbol_without_diagonal_basis_raises(make):
    with pytest.raises(ValueError, match="not diagonal"):
        SphereWrinklingPDE(**FULL).linear_symbol(make())


# --- the L + N split ----------------------------------------------------------------------------
@pytest.mark.parametrize("kind", sorted(GRIDS))
def test_linear_plus_nonlinear_is_rate(kind):
    grid = GRIDS[kind]()
    rng = np.random.default_rng(5)
    if kind == "sphere":  # band-limited random data (all degrees up to lmax)
        data = grid.operators.synthesis(grid.operators.analysis(rng.normal(size=grid.shape)))
    else:  # white noise, Nyquist modes included
        data = rng.normal(size=grid.shape)
    model = SphereWrinklingPDE(**FULL)
    rate = model.evolution_rate(pde.ScalarField(grid, data)).data
    split = spectral_basis(grid).apply(model.linear_symbol(grid), data)
    # the discrete rate is L u + P N(u), P the projection onto the grid's basis
    split += grid.operators.project(model.nonlinear_rate(data, grid))
    error = np.max(np.abs(split - rate)) / np.max(np.abs(rate))
    assert error < 1e-12, error
    assert model.linear_coefficients == (FULL["gamma0"], FULL["gamma2"], FULL["a"])


def test_numba_backend_matches_numpy():
    """The numba rhs (operators called in objmode) and a short numba solve match numpy.

    (The expression string also parses with ``pde.PDE({"u": model.expression})`` and gives
    the same rate, but py-pde takes ~20 s to prepare it, too slow for this file.)
    """
    grid = sphere_grid(5.0, (32, 16))
    model = SphereWrinklingPDE(**FULL)
    state = pde.ScalarField(grid, smooth_field(grid, 3))
    rate = model.evolution_rate(state).data
    numba_rhs = model.make_pde_rhs(state, backend="numba")
    np.testing.assert_array_equal(numba_rhs(state.data.copy(), 0.0), rate)
    kwargs = {"t_range": 0.05, "dt": 0.01, "solver": "euler", "tracker": None}
    np.testing.assert_allclose(
        model.solve(state, backend="numba", **kwargs).data,
        model.solve(state, backend="numpy", **kwargs).data,
        rtol=0,
        atol=1e-13,
    )


# --- pruning ----------------------------------------------------------------------------------
PRUNED = {"gamma0": -0.08, "gamma2": GAMMA2, "a": 0.0151, "b": 0.0, "c": 0.0095}
GRADIENT_METHODS = (
    "gradient",
    "gradient_squared",
    "covariant_gradient",
    "quadratic_form",
    "contracted_gradient",
)


def count_gradient_calls(monkeypatch, operators) -> dict[str, int]:
    calls = dict.fromkeys(GRADIENT_METHODS, 0)
    for name in GRADIENT_METHODS:
        original = getattr(operators, name)

        def counted(*args, _name=name, _original=original, **kwargs):
            calls[_name] += 1
            return _original(*args, **kwargs)

        monkeypatch.setattr(operators, name, counted)
    return calls


@pytest.mark.parametrize(
    "make",
    [lambda: sphere_grid(5.0, (32, 16)), lambda: sphere_grid(5.0, (32, 16), "fd"), plane_grid],
    ids=["sphere-spectral", "sphere-fd", "plane-spectral"],
)
def test_inactive_terms_are_not_evaluated(monkeypatch, make):
    grid = make()
    calls = count_gradient_calls(monkeypatch, grid.operators)
    model = SphereWrinklingPDE(**PRUNED, Gamma1=0.0, Gamma2=0.0)
    assert model.active_terms == ("laplace", "bilaplace", "linear", "cubic")
    assert "gradient" not in model.expression
    assert "u**2" not in model.expression
    state = pde.ScalarField(grid, smooth_field(grid, 4))
    model.evolution_rate(state)
    model.nonlinear_rate(state.data, grid)
    model.energy(state)
    model.solve(state, t_range=0.02, dt=0.01, solver="euler", backend="numpy", tracker=None)
    assert sum(calls.values()) == 0, calls
    assert not grid.operators.built_tensors() & {"curvature", "third_form"}
    # positive control: the counters do see the gradient once Γ1 is switched on
    SphereWrinklingPDE(**PRUNED, Gamma1=0.01).evolution_rate(state)
    assert sum(calls.values()) > 0


def test_active_terms_and_parameters():
    model = SphereWrinklingPDE(**FULL)
    assert model.active_terms == (
        "laplace",
        "bilaplace",
        "linear",
        "quadratic",
        "cubic",
        "Gamma1",
        "Gamma2",
    )
    assert model.parameters == FULL
    assert SphereWrinklingPDE(**model.parameters).parameters == FULL
    minimal = SphereWrinklingPDE(0.0, GAMMA2, 0.0)
    assert minimal.active_terms == ("bilaplace",)
    assert minimal.expression == f"-{GAMMA2!r} * bilaplace(u)"


# --- energy decay -------------------------------------------------------------------------------
def test_energy_decreases_along_euler_solve():
    grid = sphere_grid(5.0, (32, 16))
    model = SphereWrinklingPDE(**{**FULL, "Gamma1": 0.2, "Gamma2": 0.05})
    state = pde.ScalarField(grid, smooth_field(grid, 6, amplitude=1.0))
    storage = pde.MemoryStorage()
    model.solve(
        state,
        t_range=2.0,
        dt=0.01,
        solver="euler",
        backend="numpy",
        tracker=storage.tracker(0.1),
    )
    energies = np.array([model.energy(field) for field in storage])
    assert len(energies) >= 20
    assert np.all(np.diff(energies) <= 0), np.diff(energies)
    assert energies[-1] < energies[0] - 1e-3 * abs(energies[0])


# --- validation -----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("gamma0", "abc"),
        ("a", float("nan")),
        ("c", float("inf")),
        ("b", None),
        ("Gamma1", 1j),
        ("Gamma2", True),
        ("gamma2", [1.0]),
    ],
)
def test_bad_coefficient_names_it(name, value):
    with pytest.raises(ValueError, match=rf"{name}={value!r}".replace("[", r"\[")):
        SphereWrinklingPDE(**{**FULL, name: value})


@pytest.mark.parametrize("value", [0.0, -GAMMA2])
def test_non_positive_gamma2_is_ill_posed(value):
    with pytest.raises(ValueError, match=r"gamma2=.*ill-posed"):
        SphereWrinklingPDE(**{**FULL, "gamma2": value})
