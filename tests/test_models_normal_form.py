"""Eqs. (64)-(66): the SH reduction, the normal form and the hexagon amplitude (72)."""

from __future__ import annotations

import numpy as np
import pde
import pytest

import geometries
from geometries.fields import SurfaceScalarField
from sandbox import theory
from sandbox.models import NormalFormPDE, SphereWrinklingPDE, swift_hohenberg_pde

# Fig. S1: gamma0, a, c printed; b, Gamma1, Gamma2 from Table I (kappa = 1/80, nu = 0.5)
FIG_S1 = {
    "gamma0": -0.08,
    "gamma2": 1 / 12,
    "a": 0.0151,
    "b": 8.789e-6,
    "c": 0.0095,
    "Gamma1": 9.375e-3,
    "Gamma2": 1.172e-4,
}


def hexagon_box(k_c: float, n: int = 32) -> pde.grids.base.GridBase:
    """The periodic box commensurate with the hexagons of Eq. (71)."""
    return geometries.Plane(4 * np.pi / k_c, 4 * np.pi / (np.sqrt(3) * k_c)).make_grid((n, n))


def test_normal_form_is_the_rescaled_swift_hohenberg_equation():
    """rate_64(u*φ(k_c x)) = u* (dT/dt) rate_65(φ)(X) on commensurate boxes."""
    sh = swift_hohenberg_pde(**FIG_S1)
    nf, scales = NormalFormPDE.from_coefficients(**FIG_S1)
    k_c, u_star = scales["k_c"], scales["u_star"]
    grid_u = geometries.Plane(30 * 2 * np.pi / k_c, 20 * 2 * np.pi / k_c).make_grid((128, 96))
    grid_phi = geometries.Plane(30 * 2 * np.pi, 20 * 2 * np.pi).make_grid((128, 96))
    rng = np.random.default_rng(3)
    phi = SurfaceScalarField.random_normal(grid_phi, rng=rng).smooth(2.0)
    phi /= np.abs(phi.data).max()
    rate_u = sh.evolution_rate(pde.ScalarField(grid_u, u_star * phi.data)).data
    rate_phi = nf.evolution_rate(phi).data
    np.testing.assert_allclose(
        rate_u, u_star * scales["time_scale"] * rate_phi, atol=1e-12 * np.abs(rate_u).max()
    )
    assert nf.parameters == {
        "A": pytest.approx(0.7865, abs=1e-4),
        "B": pytest.approx(0.3334, abs=1e-4),
    }


def test_hexagon_amplitude_72_is_the_one_mode_fixed_point_of_eq64():
    """Projected on the hexagon of Eq. (71), the rate of Eq. (64) vanishes at −A_H (72)
    and has the sign that restores it on either side (B > 0: hexagons of dimples)."""
    sh = swift_hohenberg_pde(**FIG_S1)
    nf = theory.normal_form(**FIG_S1)
    amplitude = theory.hexagon_amplitude(nf["B"], nf["u_star"], nf["A"])
    grid = hexagon_box(float(nf["k_c"]))
    x, y = grid.coordinate_arrays

    def projected_growth(amp: float) -> float:
        u = theory.hexagon_field(x, y, amp, nf["k_c"])
        return float(np.sum(u * sh.evolution_rate(pde.ScalarField(grid, u)).data) / np.sum(u * u))

    assert abs(projected_growth(-amplitude)) < 1e-12
    assert projected_growth(-0.9 * amplitude) > 0 > projected_growth(-1.1 * amplitude)


def test_normal_form_energy_decreases_and_parameters_round_trip():
    model = NormalFormPDE(A=0.8, B=0.3)
    assert NormalFormPDE(**model.parameters).parameters == model.parameters
    grid = geometries.Plane(8 * np.pi, 8 * np.pi).make_grid((32, 32))
    state = pde.ScalarField.random_normal(grid, std=0.1, rng=np.random.default_rng(1))
    storage = pde.MemoryStorage()
    model.solve(
        state, t_range=1.0, dt=1e-3, solver="euler", backend="numpy", tracker=storage.tracker(0.1)
    )
    energies = [model.energy(field) for field in storage]
    assert np.all(np.diff(energies) <= 0), energies


# ------------------------------------------- the resonant-triad projection of Eq. (43)
def test_triad_projection_is_the_galerkin_limit_of_eq43():
    """Projected on the hexagon of Eq. (71), the rate of Eq. (43) itself (Γ terms and all)
    vanishes at −A_H of Eq. (72) with the triad B and u*, and on the plane wave cos(k_c x)
    at the amplitude (68) with the triad u*: the triad coefficients b + (3/2)Γ1k_c²,
    c + (2/3)Γ2k_c² are exact there. The seed's averages (63a,b) are not."""
    eq43 = dict(FIG_S1, Gamma1=4 * FIG_S1["Gamma1"], Gamma2=16 * FIG_S1["Gamma2"])  # R = 20
    model = SphereWrinklingPDE(**eq43)
    k_c = float(theory.critical_wavenumber(eq43["gamma0"]))
    grid = hexagon_box(k_c)
    x, y = grid.coordinate_arrays

    def projected_growth(u: np.ndarray) -> float:
        rate = model.evolution_rate(pde.ScalarField(grid, u)).data
        return float(np.sum(u * rate) / np.sum(u * u))

    for reduction, exact in (("triad", True), ("averaged", False)):
        nf = theory.normal_form(**eq43, reduction=reduction)
        amplitude = theory.hexagon_amplitude(nf["B"], nf["u_star"], nf["A"])
        hexagon = theory.hexagon_field(x, y, -amplitude, k_c)
        stripe = theory.plane_wave_amplitude(nf["u_star"], nf["A"]) * np.cos(k_c * x) + 0 * y
        growth = [projected_growth(hexagon), projected_growth(stripe)]
        if exact:
            np.testing.assert_allclose(growth, 0.0, atol=1e-13)
        else:
            assert min(abs(g) for g in growth) > 1e-5, growth


def fundamental_amplitude(u: np.ndarray, grid, k_c: float) -> float:
    """A of u ≈ A Σ_j cos(k_j·x) (Eq. 71): the RMS Fourier coefficient on |k| = k_c, × 2."""
    n1, n2 = grid.shape
    spectrum = np.fft.fft2(u) / u.size
    k1 = 2 * np.pi * np.fft.fftfreq(n1, grid.geometry.Lx / n1)
    k2 = 2 * np.pi * np.fft.fftfreq(n2, grid.geometry.Ly / n2)
    ring = np.abs(np.hypot(k1[:, None], k2[None, :]) - k_c) < 1e-6 * k_c
    assert ring.sum() == 6  # the three modes of the triad and their conjugates
    return float(2 * np.sqrt(np.mean(np.abs(spectrum[ring]) ** 2)))


@pytest.mark.slow
@pytest.mark.parametrize("radius", [80.0, 40.0])
def test_planar_eq43_hexagons_follow_the_triad_b(radius):
    """A seeded planar run of Eq. (43) (Fig. S1's γ0, a, c; Table I's b, Γ1, Γ2 at R/h)
    from weak hexagons plus noise to steady state on a box of 2 × 2 hexagon cells: the
    amplitude of its k_c modes is Eq. (72) with the triad B to 0.5 % (R = 80) and 5 %
    (R = 40), with the seed's B 10 % and 23 % off."""
    import sandbox.solvers  # noqa: F401 - registers the solvers

    table = theory.table1(1 / radius, 0.329, 0.5, 0.0188, 0.6)
    eq43 = dict(FIG_S1, b=table["b"], Gamma1=table["Gamma1"], Gamma2=table["Gamma2"])
    k_c = float(theory.critical_wavenumber(eq43["gamma0"]))
    grid = geometries.Plane(8 * np.pi / k_c, 8 * np.pi / (np.sqrt(3) * k_c)).make_grid((32, 32))
    x, y = grid.coordinate_arrays
    noise = 0.01 * np.random.default_rng(0).normal(size=grid.shape)
    state = pde.ScalarField(grid, theory.hexagon_field(x, y, -0.3, k_c) + noise)
    model = SphereWrinklingPDE(**eq43)
    result = model.solve(state, t_range=1500, dt=2.0, solver="etdrk4", tracker=None)
    assert np.abs(model.evolution_rate(result).data).max() < 1e-5  # steady
    measured = fundamental_amplitude(result.data, grid, k_c)
    error = {}
    for reduction in theory.REDUCTIONS:
        nf = theory.normal_form(**eq43, reduction=reduction)
        predicted = theory.hexagon_amplitude(nf["B"], nf["u_star"], nf["A"])
        error[reduction] = abs(measured / predicted - 1)
    assert error["triad"] < (0.005 if radius == 80 else 0.05), error
    assert error["averaged"] > 2 * error["triad"] + 0.05, error
