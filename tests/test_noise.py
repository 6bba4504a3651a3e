"""Additive white noise (model.noise, sandbox.solvers.noise): the stationary variance of
damped linear modes against σ²/(2a·dA), the surface measure, seeded bit-reproducibility,
off by default, validation and refusal for steady states."""

from __future__ import annotations

import math

import numpy as np
import pde
import pytest

import geometries
from geometries.fields import SurfaceScalarField
from sandbox.config import SceneError, validate
from sandbox.models import SphereWrinklingPDE
from sandbox.solvers.noise import Noise

# ∂t u = −a u + ξ: γ0 = 0 and a vanishing γ2 (no coupling between cells at these grids)
LINEAR = dict(gamma0=0.0, gamma2=1e-12, a=1.0, b=0.0, c=0.0, Gamma1=0.0, Gamma2=0.0)


def _frames(grid, solver, dt, t_end, every, noise, **kwargs):
    model = SphereWrinklingPDE(**LINEAR)
    storage = pde.MemoryStorage()
    state = SurfaceScalarField(grid, np.zeros(grid.shape))
    final = model.solve(
        state,
        t_range=t_end,
        dt=dt,
        solver=solver,
        tracker=[storage.tracker(interrupts=every)],
        noise=noise,
        **kwargs,
    )
    return np.array(storage.times), np.array(storage.data), final


def _stationary(times, data, settle=5.0):
    """Mean of u² over the frames after ``settle`` (a = 1: e^{−10} of the start left;
    frames 2 apart, correlation e^{−2}), with its standard error sqrt(2/n) var."""
    sample = data[times >= settle - 1e-9]
    var = float(np.mean(sample**2))
    return var, var * math.sqrt(2 / sample.size), sample


@pytest.mark.parametrize(
    ("solver", "discrete", "t_end"),
    [
        # exponential Euler: σ² dt/(dA (1 − e^{−2a dt}))
        ("etd1", lambda dt: dt / (1 - math.exp(-2 * dt)), 45.0),
        # stabilised semi-implicit Euler (a implicit): σ² dt/(dA (1 − (1 + a dt)^−2))
        pytest.param(
            "stabilized", lambda dt: dt / (1 - (1 + dt) ** -2), 85.0, marks=pytest.mark.slow
        ),
    ],
)
def test_stationary_variance_of_a_damped_mode_per_cell(solver, discrete, t_end):
    """Per cell σ²/(2a·dA) = 0.5 (σ = 1, a = 1, dA = 1): the scheme's own stationary
    variance within 4 sampling errors, the continuum's within that and O(a·dt)."""
    dt = 0.02
    grid = geometries.Plane(32.0, 32.0).make_grid((32, 32), "spectral")
    times, data, _ = _frames(grid, solver, dt, t_end, 2.0, Noise(1.0, seed=11))
    var, error, _ = _stationary(times, data)
    assert var == pytest.approx(discrete(dt), abs=4 * error)
    assert var == pytest.approx(0.5, abs=4 * error + 0.5 * 2 * dt)


@pytest.mark.slow
def test_stationary_variance_sbdf2():
    """SBDF2 takes the increment as a forcing of its step, not into its history: 0.4975 ±
    0.0016 at dt = 0.01 (the AR(2) of the scheme: 0.4962); adding ΔW after the step gave
    1.13."""
    dt = 0.02
    grid = geometries.Plane(32.0, 32.0).make_grid((32, 32), "spectral")
    times, data, _ = _frames(grid, "sbdf2", dt, 85.0, 2.0, Noise(1.0, seed=12))
    var, error, _ = _stationary(times, data)
    assert var == pytest.approx(0.5, abs=4 * error + 0.5 * 2 * dt)


@pytest.mark.slow
def test_surface_measure_on_a_sphere():
    """Finite volumes on a sphere: a cell of area dA has variance σ²/(2a·dA); the polar
    rings' cells are ~10× smaller than the equator's and fluctuate ~10× more."""
    grid = geometries.Sphere(10.0).make_grid((32, 16), "fd")
    times, data, _ = _frames(grid, "etd1", 0.02, 65.0, 2.0, Noise(2.0, seed=5))
    _, _, sample = _stationary(times, data)
    area = np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), grid.shape)
    scaled = np.mean(sample**2, axis=0) * area * 2 / 2.0**2  # 1 per cell in theory
    per_ring = scaled.mean(axis=0)
    discrete = 0.02 / (1 - math.exp(-0.04)) * 2  # the scheme's own, scaled likewise
    error = discrete * math.sqrt(2 / (sample.shape[0] * grid.shape[0]))
    np.testing.assert_allclose(per_ring, discrete, atol=4.5 * error)
    assert area[0, 0] < area[0, 8] / 8  # the test covers cells of very different areas


def test_bit_reproducible_and_frames_do_not_change_the_path():
    grid = geometries.Plane(16.0, 16.0).make_grid((16, 16), "spectral")
    model = SphereWrinklingPDE(gamma0=-0.5, gamma2=1.0, a=0.1, b=0.0, c=1.0, Gamma1=0, Gamma2=0)
    start = SurfaceScalarField(grid, np.zeros(grid.shape))

    def final(seed, every, solver="etdrk2", **kw):
        storage = pde.MemoryStorage()
        tracker = [storage.tracker(interrupts=every)]
        out = model.solve(
            start.copy(), t_range=3.0, dt=0.1, solver=solver, tracker=tracker,
            noise=Noise(0.3, seed=seed), **kw,
        )  # fmt: skip
        return out.data, storage

    a, _ = final(7, 1.0)
    b, _ = final(7, 0.37)  # frames between steps: Brownian bridges on copies
    c, _ = final(8, 1.0)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.std(a) > 0.01
    for solver in ("etd1", "etdrk4", "sbdf2", "stabilized"):
        x, _ = final(7, 1.0, solver)
        y, _ = final(7, 0.37, solver)
        np.testing.assert_array_equal(x, y)
    adaptive, _ = final(7, 0.5, adaptive=True)
    again, _ = final(7, 0.5, adaptive=True)
    np.testing.assert_array_equal(adaptive, again)


def test_off_by_default_is_bitwise_unchanged():
    grid = geometries.Plane(16.0, 16.0).make_grid((16, 16), "spectral")
    model = SphereWrinklingPDE(gamma0=-0.5, gamma2=1.0, a=0.1, b=0.0, c=1.0, Gamma1=0, Gamma2=0)
    u0 = 0.1 * np.random.default_rng(0).normal(size=grid.shape)
    runs = [
        model.solve(SurfaceScalarField(grid, u0.copy()), t_range=2.0, dt=0.1, solver="etdrk2", **kw)
        for kw in ({}, {"noise": None}, {"noise": Noise(0.0, seed=3)})
    ]
    for other in runs[1:]:
        np.testing.assert_array_equal(runs[0].data, other.data)


SCENE = {
    "geometry": {"kind": "plane", "Lx": 32, "Ly": 32},
    "grid": {"shape": [32, 32], "resolution_check": False},
    "model": {"coefficients": {"gamma0": 0.0, "gamma2": 1e-12, "a": 1.0}},
    "time": {"t_end": 1.0},
}


def _scene(noise=None, **kw):
    raw = {k: dict(v) if isinstance(v, dict) else v for k, v in SCENE.items()}
    raw["model"] = dict(raw["model"])
    if noise is not None:
        raw["model"]["noise"] = noise
    return validate(raw, "<test>", **kw)


def test_scene_without_noise_is_stored_as_before():
    scene = _scene()
    assert "noise" not in scene.config["model"]
    assert scene.checked.noise is None
    noisy = _scene({"strength": 0.5})
    assert noisy.config["model"]["noise"] == {"strength": 0.5, "seed": 0}
    assert noisy.checked.noise == Noise(0.5, 0)


@pytest.mark.parametrize(
    ("noise", "message"),
    [
        ({"strength": -0.1}, "model.noise.strength: -0.1 must be >= 0"),
        ({"strength": float("nan")}, "model.noise.strength: nan is not a finite number"),
        ({"seed": 1}, "model.noise.strength: required"),
        ({"strength": 1, "seed": -2}, "model.noise.seed: -2 must be an integer >= 0"),
        ({"strength": 1, "sead": 2}, "did you mean 'seed'"),
        (0.1, "model.noise: 0.1 must be a mapping {strength: s, seed: n}"),
    ],
)
def test_bad_noise_is_refused_naming_the_key(noise, message):
    with pytest.raises(SceneError) as err:
        _scene(noise)
    assert message in str(err.value)


def test_noise_refused_for_steady_states():
    with pytest.raises(SceneError) as err:
        _scene({"strength": 0.1}, steady=True)
    assert "model.noise" in str(err.value) and "sandbox steady / continue" in str(err.value)
