"""Stability of the stiff solvers in hard regimes: dt far above the explicit limit, high
curvature (R = 5h), a fat torus, strong nonlinearity (Σe = 5), large random initial data,
and a genuine finite-time blow-up (which must end in NumericalBlowupError, never NaN).

Coefficients come from Table I (:func:`sandbox.theory.table1`, η = 0.329, ν = 0.5,
c1 = 0.0188) unless a test says otherwise; lengths are in units of the film thickness.
"""

from __future__ import annotations

import re
import time

import numpy as np
import pde
import pytest

import geometries
import sandbox.solvers  # noqa: F401  (registers the solvers with py-pde)
from sandbox import theory
from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE
from sandbox.solvers import NumericalBlowupError
from sandbox.solvers.linear import laplacian_basis

ETA, NU, C1 = 0.329, 0.5, theory.C1
EXPONENTIAL = ("etd1", "etdrk2", "etdrk4")
STIFF = (*EXPONENTIAL, "sbdf2", "stabilized")
BLOWUP_NEEDLES = ("t=", "step", "dt=", "Remedy")


# --- helpers ------------------------------------------------------------------------------
def table1(kappa: float, sigma_e: float) -> dict[str, float]:
    """The coefficients of Eq. (43) from Table I (without ã2)."""
    coefficients = theory.table1(kappa, ETA, NU, C1, sigma_e)
    coefficients.pop("a2_tilde")
    return coefficients


def plane_wave_amplitude(coefficients: dict[str, float]) -> float:
    """Swift–Hohenberg stripe amplitude √(4(a_c − a)/3c), a_c = γ0²/4γ2."""
    a_c = theory.critical_a(coefficients["gamma0"], coefficients["gamma2"])
    return float(np.sqrt(4 * (a_c - coefficients["a"]) / (3 * coefficients["c"])))


def band_limited_sphere(grid, lmax: int, amplitude: float, seed: int) -> pde.ScalarField:
    """Random spherical-harmonic field of degree ≤ lmax with max |u| = amplitude."""
    ops = grid.operators
    rng = np.random.default_rng(seed)
    alm = np.zeros(ops.degree.shape, dtype=complex)
    low = ops.degree <= lmax
    alm[low] = rng.normal(size=low.sum()) + 1j * rng.normal(size=low.sum())
    alm[: ops.lmax + 1] = alm[: ops.lmax + 1].real  # m = 0 coefficients are real
    u = ops.synthesis(alm)
    return pde.ScalarField(grid, amplitude * u / np.abs(u).max())


def smooth_periodic(grid, modes: tuple[int, int], amplitude: float, seed: int):
    """Random sum of low Fourier modes (plane, torus) with max |u| = amplitude."""
    rng = np.random.default_rng(seed)
    (lo1, hi1), (lo2, hi2) = grid.geometry.axes_bounds
    t1, t2 = grid.coordinate_arrays
    x1, x2 = 2 * np.pi * (t1 - lo1) / (hi1 - lo1), 2 * np.pi * (t2 - lo2) / (hi2 - lo2)
    u = sum(
        rng.normal()
        * np.cos(
            rng.integers(-modes[0], modes[0] + 1) * x1
            + rng.integers(-modes[1], modes[1] + 1) * x2
            + rng.uniform(0, 2 * np.pi)
        )
        for _ in range(20)
    )
    return pde.ScalarField(grid, amplitude * u / np.abs(u).max())


def laplacian_eigenvalues(grid) -> np.ndarray:
    """Eigenvalues of Δ on the grid, from the brief's formulas (not the library)."""
    if isinstance(grid.geometry, geometries.Sphere):
        n1, n2 = grid.shape
        degree = np.arange(min(n2 - 1, (n1 - 1) // 2) + 1)
        return -degree * (degree + 1.0) / grid.geometry.radius**2
    (lo1, hi1), (lo2, hi2) = grid.geometry.axes_bounds
    k1 = 2 * np.pi * np.fft.fftfreq(grid.shape[0], (hi1 - lo1) / grid.shape[0])
    k2 = 2 * np.pi * np.fft.fftfreq(grid.shape[1], (hi2 - lo2) / grid.shape[1])
    return -(k1[:, None] ** 2 + k2[None, :] ** 2).ravel()


def explicit_limit(coefficients: dict[str, float], grid) -> float:
    """Forward-Euler stability limit 2/max|λ| of L = γ0Δ − γ2Δ² − a on the grid."""
    mu = laplacian_eigenvalues(grid)
    lam = coefficients["gamma0"] * mu - coefficients["gamma2"] * mu**2 - coefficients["a"]
    return 2.0 / float(np.max(np.abs(lam)))


def run(model, state, t_end, dt, solver, interval=None, **kwargs):
    """Solve; return the final field and the saved fields (every ``interval``)."""
    storage = pde.MemoryStorage()
    tracker = None if interval is None else storage.tracker(interval)
    result = model.solve(
        state.copy(), t_range=t_end, dt=dt, solver=solver, tracker=tracker, **kwargs
    )
    return result, list(storage)


def energies(model, fields) -> np.ndarray:
    return np.array([model.energy(field) for field in fields])


def non_increasing(values: np.ndarray) -> bool:
    return bool(np.all(np.diff(values) <= 1e-10 * np.abs(values[:-1]) + 1e-12))


# --- 1. dt = 100x the explicit limit ------------------------------------------------------
SPHERE_RADIUS = 12.0


def stiff_scene(name: str):
    """(model, grid, coefficients) of the sphere (R = 12h) and plane (36h box) scenes."""
    if name == "sphere":
        coefficients = table1(1 / SPHERE_RADIUS, 1.0)
        grid = geometries.Sphere(SPHERE_RADIUS).make_grid((96, 48))  # lmax 47, 9 points/λc
    else:
        coefficients = table1(0.0, 1.0)
        grid = geometries.Plane(36.0, 36.0).make_grid((32, 32))  # 8 points/λc
    return SphereWrinklingPDE(**coefficients), grid, coefficients


def initial_state(grid, amplitude: float, seed: int = 0) -> pde.ScalarField:
    if isinstance(grid.geometry, geometries.Sphere):
        return band_limited_sphere(grid, 12, amplitude, seed)
    return smooth_periodic(grid, (4, 4), amplitude, seed)


def test_explicit_limits_of_the_stiff_scenes():
    """The estimate 2/max|λ| uses the grid's Laplacian eigenvalues (brief's formulas)."""
    for scene, expected in (("sphere", 0.1076), ("plane", 0.1050)):
        _, grid, coefficients = stiff_scene(scene)
        mu = laplacian_eigenvalues(grid)
        assert mu.min() == pytest.approx(laplacian_basis(grid).eigenvalues.min(), rel=1e-12)
        assert explicit_limit(coefficients, grid) == pytest.approx(expected, rel=1e-3)


@pytest.mark.parametrize(("scene", "solver"), [(s, n) for s in ("sphere", "plane") for n in STIFF])
def test_dt_100x_the_explicit_limit_stays_bounded(scene, solver):
    """On the sphere (Table I, κ = 1/12) the pattern saturates at max|u| ≈ 13.5 ≈ R, where
    N is stiff (σ0 ≈ 5, σ1 ≈ 0.4): bounded through the automatic stabilising shift."""
    model, grid, coefficients = stiff_scene(scene)
    dt = 100 * explicit_limit(coefficients, grid)
    # |u| > 2R would put the film through the far side of the sphere (and there the Γ2
    # term of Eq. 37 dominates); on the plane 10x the stripe amplitude √(4(a_c−a)/3c)
    bound = 2 * SPHERE_RADIUS if scene == "sphere" else 10 * plane_wave_amplitude(coefficients)
    state = initial_state(grid, 0.5)
    result, saved = run(model, state, 50 * dt, dt, solver, interval=10 * dt)
    amplitudes = [float(np.abs(field.data).max()) for field in saved]
    assert len(saved) == 6
    assert np.all(np.isfinite(result.data))
    assert max(amplitudes) < bound, (amplitudes, bound)
    assert amplitudes[-1] > 0.5, amplitudes  # a pattern grew (no spurious decay)
    if scene == "sphere":  # etdrk4 at dt = 0.5 saturates at max|u| = 13.6 (t = 2000)
        assert amplitudes[-1] == pytest.approx(13.6, rel=0.1), amplitudes


def test_stabilization_shifts_the_split_only_where_n_is_stiff():
    """At 100x the explicit limit the shift S = s0 − s1Δ switches on; at a small dt it
    stays zero and the run is the unshifted scheme, bit for bit."""
    model, grid, coefficients = stiff_scene("sphere")
    limit = explicit_limit(coefficients, grid)
    state = initial_state(grid, 0.5)
    _, info = model.solve(
        state.copy(), 20 * limit * 100, dt=100 * limit, solver="etdrk4", tracker=None, ret_info=True
    )
    s0, s1 = info["solver"]["stabilization"]
    assert s0 > 1 and s1 > 0.1, (s0, s1)
    results = {}
    for mode in ("auto", "off"):
        results[mode], info = model.solve(
            state.copy(),
            20 * limit,
            dt=limit,
            solver="etdrk4",
            tracker=None,
            ret_info=True,
            stabilization=mode,
        )
        assert info["solver"]["stabilization"] == [0.0, 0.0]
    np.testing.assert_array_equal(results["auto"].data, results["off"].data)


@pytest.mark.parametrize("solver", ["etdrk4", "sbdf2"])
def test_without_stabilization_explicit_n_blows_up_at_100x(solver):
    """Why the shift exists: with N fully explicit the stiff saturated pattern explodes."""
    model, grid, coefficients = stiff_scene("sphere")
    dt = 100 * explicit_limit(coefficients, grid)
    with pytest.raises(NumericalBlowupError):
        run(model, initial_state(grid, 0.5), 50 * dt, dt, solver, stabilization="off")


def test_fixed_stabilization_and_bad_values():
    model, grid, coefficients = stiff_scene("sphere")
    dt = 100 * explicit_limit(coefficients, grid)
    result, info = model.solve(
        initial_state(grid, 0.5),
        50 * dt,
        dt=dt,
        solver="etd1",
        tracker=None,
        ret_info=True,
        stabilization=(8.0, 1.0),
    )
    assert info["solver"]["stabilization"] == [8.0, 1.0]
    # over-stabilised: bounded, but the growth slows (the price of a large S at large dt)
    assert 0.5 < np.abs(result.data).max() < 2 * SPHERE_RADIUS
    for bad in ("sometimes", (-1.0, 0.0), ("a", 1), (1.0,)):
        with pytest.raises(ValueError, match="stabilization"):
            model.solve(
                initial_state(grid, 0.5), dt, dt=dt, solver="etd1", tracker=None, stabilization=bad
            )


def noise(grid, std: float) -> pde.ScalarField:
    return pde.ScalarField.random_normal(grid, std=std, rng=np.random.default_rng(1))


@pytest.mark.parametrize("scene", ["sphere", "plane"])
def test_dt_100x_in_the_linear_regime_matches_a_small_dt_reference(scene):
    model, grid, coefficients = stiff_scene(scene)
    dt = 100 * explicit_limit(coefficients, grid)
    small = noise(grid, 1e-6)  # every mode of the grid, the stiffest included
    t_end = 5 * dt
    reference, _ = run(model, small, t_end, dt / 20, "etdrk4")
    scale = np.abs(reference.data).max()
    for solver in EXPONENTIAL:  # exact on L: only the O(1e-6) nonlinearity differs
        result, _ = run(model, small, t_end, dt, solver)
        error = np.abs(result.data - reference.data).max() / scale
        assert error < 1e-3, (solver, error)
    for solver in ("sbdf2", "stabilized"):  # not exact on L, but finite and bounded
        result, _ = run(model, small, t_end, dt, solver)
        assert np.all(np.isfinite(result.data))
        assert np.abs(result.data).max() < 10 * scale


@pytest.mark.parametrize("scene", ["sphere", "plane"])
def test_explicit_euler_at_the_same_dt_explodes(scene):
    """The case is genuinely stiff: py-pde's forward Euler at dt = 100x its limit."""
    model, grid, coefficients = stiff_scene(scene)
    dt = 100 * explicit_limit(coefficients, grid)
    small = noise(grid, 1e-6)  # the same data as the stiff schemes get above
    with np.errstate(over="ignore", invalid="ignore"):
        euler = model.solve(
            small.copy(), t_range=5 * dt, dt=dt, solver="euler", backend="numpy", tracker=None
        )
    amplitude = np.abs(euler.data).max()
    assert not np.isfinite(amplitude) or amplitude > 1e6 * np.abs(small.data).max(), amplitude


# --- 2. high curvature: R/h = 5 -----------------------------------------------------------
KAPPA_HIGH = 0.2
HIGH = table1(KAPPA_HIGH, 0.6)  # Γ1 = 0.15, Γ2 = 0.03, b = 0.036, γ0 = −0.318


def high_curvature_scene():
    sphere = geometries.Sphere(1 / KAPPA_HIGH)
    grid = sphere.make_grid((96, 48))  # lmax 47; (64, 32) is under-resolved (see report)
    return sphere, grid, SphereWrinklingPDE(**HIGH)


@pytest.mark.slow
def test_high_curvature_sphere_relaxes_to_a_pattern():
    _, grid, model = high_curvature_scene()
    state = band_limited_sphere(grid, 10, 0.1, seed=4)
    t_end = 120.0
    runs = {
        "etdrk2": run(
            model, state, t_end, 0.5, "etdrk2", t_end / 20, adaptive=True, rtol=1e-4, atol=1e-6
        ),
        "stabilized": run(model, state, t_end, 0.5, "stabilized", t_end / 20),
    }
    drops = {}
    for solver, (result, saved) in runs.items():
        energy = energies(model, saved)
        assert len(saved) == 21
        assert all(np.all(np.isfinite(field.data)) for field in saved), solver
        assert np.abs(result.data).max() < 4 / KAPPA_HIGH, solver  # bounded (|u| ≲ 2R)
        assert np.abs(result.data).max() > 1.0, solver  # a pattern, not the flat state
        # steady-ish: the last quarter changes E by < 3 % of the total drop
        drops[solver] = energy[0] - energy[-1]
        assert drops[solver] > 0
        assert abs(energy[-1] - energy[15]) < 0.03 * drops[solver], (solver, energy)
        if solver == "stabilized":
            assert non_increasing(energy), np.diff(energy)
    # the energy-stable scheme does not freeze: it relaxes about as far as the accurate one
    assert drops["stabilized"] > 0.8 * drops["etdrk2"], drops


@pytest.mark.slow
@pytest.mark.parametrize(
    ("solver", "options"),
    [("etdrk4", {}), ("stabilized", {}), ("etdrk2", {"adaptive": True, "rtol": 1e-6})],
)
def test_high_curvature_eq34_follows_eq43(solver, options):
    """Eq. (34) on Sphere(5) equals Eq. (43) with Γ1 = (1+ν)κ/2, Γ2 = (1+ν)κ²/2."""
    sphere, grid, model43 = high_curvature_scene()
    assert model43.Gamma1 == pytest.approx((1 + NU) * KAPPA_HIGH / 2)
    assert model43.Gamma2 == pytest.approx((1 + NU) * KAPPA_HIGH**2 / 2)
    model34 = SurfaceWrinklingPDE(
        sphere, HIGH["gamma0"], HIGH["gamma2"], HIGH["a"], HIGH["c"], NU, b=HIGH["b"]
    )
    state = band_limited_sphere(grid, 10, 0.1, seed=4)
    _, saved43 = run(model43, state, 10.0, 0.1, solver, 2.0, **options)
    _, saved34 = run(model34, state, 10.0, 0.1, solver, 2.0, **options)
    assert len(saved43) == len(saved34) == 6
    for field43, field34 in zip(saved43, saved34, strict=True):
        error = np.abs(field34.data - field43.data).max() / np.abs(field43.data).max()
        assert error <= 1e-8, error


# --- 3. fat torus R2/R1 = 0.9 -------------------------------------------------------------
TORUS_R1, TORUS_R2 = 20.0, 18.0  # inner equator 2h from the axis
TORUS_SHAPE = (160, 80)
FIG_S2 = {"gamma0": -0.079, "gamma2": 1 / 12, "a": 0.016, "c": 0.075, "nu": 0.5}


def test_fat_torus_grid_resolves_the_pattern():
    """≥ 6 points per λc on the outer equator (the binding one) and around θ2."""
    wavelength = theory.critical_wavelength(FIG_S2["gamma0"])
    n1, n2 = TORUS_SHAPE
    outer = 2 * np.pi * (TORUS_R1 + TORUS_R2) / n1
    inner = 2 * np.pi * (TORUS_R1 - TORUS_R2) / n1
    poloidal = 2 * np.pi * TORUS_R2 / n2
    assert wavelength / outer >= 6 and wavelength / poloidal >= 6
    assert wavelength / inner > 100  # the inner equator is the best-resolved circle


@pytest.mark.slow
@pytest.mark.parametrize(
    ("method", "solver"),
    [
        ("spectral", "etdrk2"),
        ("spectral", "sbdf2"),
        ("spectral", "stabilized"),
        ("fd", "sbdf2"),
        ("fd", "stabilized"),
    ],
)
def test_fat_torus_runs(method, solver):
    torus = geometries.Torus(TORUS_R1, TORUS_R2)
    grid = torus.make_grid(TORUS_SHAPE, method=method)
    model = SurfaceWrinklingPDE(torus, **FIG_S2)
    state = smooth_periodic(grid, (8, 6), 0.5, seed=5)
    options = {"adaptive": True, "rtol": 1e-3, "atol": 1e-6} if solver == "etdrk2" else {}
    result, saved = run(model, state, 300.0, 1.0, solver, 30.0, **options)
    energy = energies(model, saved)
    assert len(saved) == 11
    assert all(np.all(np.isfinite(field.data)) for field in saved)
    amplitude = np.abs(result.data).max()
    assert 1.0 < amplitude < 5.0, amplitude  # wrinkles formed (measured 2.24–2.27)
    # they form first where K < 0: on the inner equator θ2 = π (measured θ2 = 3.02–3.18)
    peak = np.unravel_index(np.argmax(np.abs(result.data)), grid.shape)
    theta2 = grid.coordinate_arrays[1][peak]
    assert abs(theta2 - np.pi) < 0.5, theta2
    assert energy[-1] < energy[0]
    if solver == "stabilized":
        assert non_increasing(energy), np.diff(energy)


# --- 4. strong nonlinearity Σe = 5 ---------------------------------------------------------
@pytest.mark.parametrize(
    ("solver", "options"),
    [("etdrk2", {"adaptive": True}), ("etdrk4", {}), ("sbdf2", {}), ("stabilized", {})],
)
def test_strong_nonlinearity_saturates_at_the_labyrinth_amplitude(solver, options):
    sigma_e = 5.0
    coefficients = table1(1 / 80, sigma_e)
    assert coefficients["a"] < 0 < theory.critical_a(coefficients["gamma0"], 1 / 12)
    grid = geometries.Plane(54.0, 54.0).make_grid((48, 48))  # 6 λc, 8 points/λc
    model = SphereWrinklingPDE(**coefficients)
    state = pde.ScalarField.random_normal(grid, std=0.1, rng=np.random.default_rng(8))
    result, saved = run(model, state, 400.0, 1.0, solver, 40.0, **options)
    amplitudes = np.array([np.abs(field.data).max() for field in saved])
    assert np.all(np.isfinite(result.data))
    half_peak_to_peak = theory.labyrinth_peak_to_peak(sigma_e) / 2  # √Σe
    assert half_peak_to_peak / 2 < amplitudes[-1] < 2 * half_peak_to_peak, amplitudes
    assert abs(amplitudes[-1] / amplitudes[-2] - 1) < 0.02, amplitudes  # saturated
    # the first harmonic carries √Σe: √2·rms within 10 %
    rms = np.sqrt(np.mean(result.data**2))
    assert np.sqrt(2) * rms == pytest.approx(half_peak_to_peak, rel=0.1)


# --- 5. large random initial amplitude ----------------------------------------------------
LARGE_SCENES = {
    "sphere": lambda: (
        geometries.Sphere(12.0).make_grid((96, 48)),
        SphereWrinklingPDE(**table1(1 / 12, 1.0)),
    ),
    "plane": lambda: (
        geometries.Plane(36.0, 36.0).make_grid((32, 32)),
        SphereWrinklingPDE(**table1(0.0, 1.0)),
    ),
}
RELAX, BOUNDED = "relaxes", "bounded"
LARGE_SOLVERS = ("etd1", "etdrk2", "etdrk2-adaptive", "etdrk4", "sbdf2", "stabilized")
# measured at dt = 0.5 (≈ 5x the explicit limit), t = 100, seed 7. Without the stabilising
# shift the explicit nonlinear terms (3c u² ~ 3·0.009·(4·std)²) made every fixed-dt scheme
# with explicit N blow up within a few steps (except on the plane at std 5). With it all
# relax, except etdrk4 on the sphere at std 20: bounded (max|u| 19.6 < 2R) but drifting
# (E rises from 5.5e3 to 1.3e5 over t = 10..100; an etdrk4 run at dt = 0.02 relaxes to
# E = 2.9e3, max|u| 14.8, as sbdf2 does at dt = 0.5: E = 2.9e3, max|u| 14.6)
LARGE_OUTCOMES = {
    ("sphere", 5.0): dict.fromkeys(LARGE_SOLVERS, RELAX),
    ("sphere", 20.0): {**dict.fromkeys(LARGE_SOLVERS, RELAX), "etdrk4": BOUNDED},
    ("plane", 5.0): dict.fromkeys(LARGE_SOLVERS, RELAX),
    ("plane", 20.0): dict.fromkeys(LARGE_SOLVERS, RELAX),
}


@pytest.mark.slow
@pytest.mark.parametrize(("scene", "std"), sorted(LARGE_OUTCOMES))
def test_large_random_initial_amplitude(scene, std):
    grid, model = LARGE_SCENES[scene]()
    state = pde.ScalarField.random_normal(grid, std=std, rng=np.random.default_rng(7))
    observed = {}
    for name in LARGE_OUTCOMES[scene, std]:
        solver, _, variant = name.partition("-")
        options = {"adaptive": True} if variant else {}
        result, saved = run(model, state, 100.0, 0.5, solver, 10.0, **options)
        energy = energies(model, saved)
        assert np.all(np.isfinite(result.data)), name
        assert np.abs(result.data).max() < np.abs(state.data).max(), name
        if scene == "sphere":
            assert np.abs(result.data).max() < 2 * 12.0, name
        observed[name] = RELAX if energy[-1] < 1e-2 * energy[0] else BOUNDED
        if solver == "stabilized":
            assert non_increasing(energy), (name, np.diff(energy))
    assert observed == LARGE_OUTCOMES[scene, std]


# --- 6. genuine finite-time blow-up ------------------------------------------------------
BLOWUP_SOLVERS = [
    ("etd1", {}),
    ("etdrk2", {}),
    ("etdrk2", {"adaptive": True}),
    ("etdrk4", {}),
    ("sbdf2", {}),
    ("stabilized", {}),
]


def blowup_scene(scene: str):
    """c < 0: u³ drives finite-time blow-up (the energy is unbounded below)."""
    if scene == "sphere":
        grid = geometries.Sphere(12.0).make_grid((96, 48))
    else:
        grid = geometries.Plane(36.0, 36.0).make_grid((32, 32))
    model = SphereWrinklingPDE(-0.08, 1 / 12, 0.0151, c=-0.05)
    state = pde.ScalarField.random_normal(grid, std=0.5, rng=np.random.default_rng(3))
    return model, state


@pytest.mark.slow
@pytest.mark.parametrize("scene", ["plane", "sphere"])
@pytest.mark.parametrize(("solver", "options"), BLOWUP_SOLVERS)
def test_genuine_blowup_ends_in_numerical_blowup_error(scene, solver, options):
    model, state = blowup_scene(scene)
    start = time.perf_counter()
    with pytest.raises(NumericalBlowupError) as info:
        model.solve(state, t_range=1000.0, dt=0.5, solver=solver, tracker=None, **options)
    assert time.perf_counter() - start < 30  # no hang (adaptive: ~1400 steps to dt_min)
    error = info.value
    message = str(error)
    assert all(needle in message for needle in BLOWUP_NEEDLES), message
    assert re.search(r"\bt=\d", message), message  # the time itself, not only "dt="
    assert 0 < error.t < 500 and error.step > 0, (error.t, error.step)  # long before 1000
    assert f"t={error.t:.6g}" in message and f"step {error.step}" in message
    assert error.last_state is not None and np.all(np.isfinite(error.last_state))
    if not options:
        assert error.dt == 0.5 and f"dt={error.dt:.3g}" in message


@pytest.mark.parametrize(("solver", "options"), BLOWUP_SOLVERS)
def test_blowup_guard_applies_max_amplitude_at_every_step(solver, options):
    model, state = blowup_scene("plane")
    with pytest.raises(NumericalBlowupError) as info:
        model.solve(
            state,
            t_range=1000.0,
            dt=0.5,
            solver=solver,
            tracker=None,
            max_amplitude=10.0,
            **options,
        )
    assert info.value.last_state is not None
    assert np.abs(info.value.last_state).max() <= 10.0
