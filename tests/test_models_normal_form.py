"""Eqs. (64)-(66): the SH reduction, the normal form and the hexagon amplitude (72)."""

from __future__ import annotations

import numpy as np
import pde
import pytest

import geometries
from sandbox import theory
from sandbox.models import NormalFormPDE, swift_hohenberg_pde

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
    phi = pde.ScalarField.random_normal(grid_phi, rng=rng).smooth(2.0)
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
