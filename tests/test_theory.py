"""Checks of sandbox.theory against exact identities and the seed's printed numbers."""

from __future__ import annotations

import re

import numpy as np
import pytest

from sandbox import theory as th

# Fig. S1 (docs/seed_conventions.md): R/h = 80, Ef = 2100 kPa, Es = 230 kPa, elastomer nu = 0.5.
KAPPA_S1 = 1 / 80
ETA_S1 = 3 * 230 / 2100  # 0.3286
NU_S1 = 0.5
C1 = 0.0188
# Coefficients printed in the caption of Fig. S1.
GAMMA0_S1, A_S1, C_S1 = -0.08, 0.0151, 0.0095

KEYS = ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")


def printed(digits: int) -> float:
    """Half a unit in the last place of a number printed with ``digits`` decimals."""
    return 0.5 * 10.0**-digits


# ----------------------------------------------------------------- Table I / (44)
@pytest.mark.parametrize("eta", [0.05, ETA_S1, 1.0, 3.0])
@pytest.mark.parametrize("nu", [0.0, 0.3, 0.5])
def test_table1_planar_limit_reproduces_eqs_49_54_55(eta, nu):
    t = th.table1(0.0, eta, nu, C1, 0.0)
    assert set(KEYS) <= set(t)
    # Eq. (49)
    assert t["gamma0"] == pytest.approx(-(eta ** (2 / 3)) / 6, rel=1e-14)
    assert t["gamma0"] == pytest.approx(th.planar_gamma0(eta), rel=1e-14)
    # Eq. (54): at Sigma_e = 0 the coefficient a sits exactly at the onset a_c
    assert t["a"] == pytest.approx(eta ** (4 / 3) / 12, rel=1e-14)
    assert t["a"] == pytest.approx(th.critical_a(t["gamma0"]), rel=1e-14)
    assert t["a"] == pytest.approx(th.planar_critical_a(eta), rel=1e-14)
    # Eq. (55): the substrate term (Es/Ef)(1 - nu^2) a_tilde of Eq. (44) is that a_c
    a_tilde = th.substrate_a_tilde(eta, nu)
    assert a_tilde == pytest.approx(eta ** (1 / 3) / (4 * (1 - nu**2)), rel=1e-14)
    assert (eta / 3) * (1 - nu**2) * a_tilde == pytest.approx(t["a"], rel=1e-14)
    assert t["b"] == 0.0 and t["Gamma1"] == 0.0 and t["Gamma2"] == 0.0
    assert t["gamma2"] == pytest.approx(1 / 12)


@pytest.mark.parametrize("sigma_e", [-0.1, 0.0, 0.7, 2.5])
def test_table1_is_eq44_with_eqs_50_55_77_at_kappa_zero(sigma_e):
    eta, nu = 0.7, 0.45
    t = th.table1(0.0, eta, nu, C1, sigma_e)
    e44 = th.sphere_coefficients(
        0.0,
        th.planar_critical_strain(eta, nu),
        eta / 3,
        nu,
        th.substrate_a_tilde(eta, nu),
        t["a2_tilde"],
        th.c_tilde_from_c1(C1, eta, nu),
        sigma_e,
    )
    for key in KEYS:
        assert e44[key] == pytest.approx(t[key], rel=1e-13, abs=1e-16), key


def test_table1_a2_tilde_is_eq70_with_u_star_of_eq66():
    kappa = np.array([0.0, 0.01, 0.05, 0.1])
    t = th.table1(kappa, 0.4, 0.3, 0.02, 0.0)
    us = th.u_star(t["gamma0"], t["c"], t["Gamma2"])
    np.testing.assert_allclose(t["a2_tilde"], th.a2_tilde(us, 0.4), rtol=1e-13)
    np.testing.assert_allclose(
        t["a2_tilde"], th.table1_a2_tilde(t["gamma0"], t["c"], t["Gamma2"], 0.4)
    )


def test_table1_agrees_with_eq44_and_eq57_to_order_kappa3():
    eta, nu = ETA_S1, NU_S1
    errors = []
    for kappa in (0.01, 0.005):
        t = th.table1(kappa, eta, nu, C1, 0.0)
        e44 = th.sphere_coefficients(
            kappa,
            th.critical_strain(kappa, eta, nu),
            eta / 3,
            nu,
            th.substrate_a_tilde(eta, nu),
            0.0,
            th.c_tilde_from_c1(C1, eta, nu),
            0.0,
        )
        for key in ("b", "Gamma1", "Gamma2"):
            assert e44[key] == pytest.approx(t[key], rel=1e-14)
        errors.append([abs(e44[k] - t[k]) for k in ("gamma0", "a", "c")])
    # the differences are O(kappa^4): halving kappa divides them by ~16
    ratios = np.array(errors[0]) / np.array(errors[1])
    np.testing.assert_allclose(ratios, 16.0, rtol=0.02)


# ------------------------------------------------------------------------ (33c)
@pytest.mark.parametrize("radius", [5.0, 16.0, 80.0, 1000.0])
def test_eq33c_on_sphere_reproduces_eq38_and_eq44(radius):
    gbar, nu, at, a2, s, ct, r = -0.03, 0.37, 0.21, -0.006, 0.8, 0.013, 0.11
    H, K = -1 / radius, 1 / radius**2
    # Eq. (36)
    inv = th.curvature_invariants(H, K)
    assert inv["R"] == pytest.approx(2 / radius**2, rel=1e-14)
    assert inv["S"] == pytest.approx(-2 / radius**3, rel=1e-14)
    assert inv["T"] == pytest.approx(2 / radius**4, rel=1e-14)
    loc = th.local_coefficients(H, K, gbar, nu, at, a2, s, ct, r)
    loc36 = th.local_coefficients(
        H,
        K,
        gbar,
        nu,
        at,
        a2,
        s,
        ct,
        r,
        R=2 / radius**2,
        S=-2 / radius**3,
        T=2 / radius**4,
    )
    # Eq. (38) with h = 1, written out
    e38 = {
        "gamma0": gbar * (1 + nu) + 1 / (3 * radius**2),
        "gamma2": 1 / 12,
        "a": 2 * (1 + gbar) * (1 + nu) / radius**2
        + 1 / (3 * radius**4)
        + r * (1 - nu**2) * at
        + a2 * s,
        "b": 3 * (1 + nu) / radius**3,
        "c": (1 + nu) / radius**4 + 2 * r * (1 - nu**2) * ct,
    }
    e44 = th.sphere_coefficients(1 / radius, gbar, r, nu, at, a2, ct, s)
    for key, value in e38.items():
        assert loc[key] == pytest.approx(value, rel=1e-12), key
        assert loc36[key] == pytest.approx(value, rel=1e-12), key
        assert e44[key] == pytest.approx(value, rel=1e-12), key


def test_eq33c_plane_and_general_surface():
    gbar, nu, at, a2, s, ct, r = -0.03, 0.5, 0.2, -0.006, 0.8, 0.01, 0.1
    flat = th.local_coefficients(0.0, 0.0, gbar, nu, at, a2, s, ct, r)
    assert flat["gamma0"] == pytest.approx(gbar * (1 + nu))
    assert flat["a"] == pytest.approx(r * (1 - nu**2) * at + a2 * s)
    assert flat["b"] == 0.0
    assert flat["c"] == pytest.approx(2 * r * (1 - nu**2) * ct)
    # saddle with principal curvatures k1, k2 (torus inner equator, R1=80, R2=16)
    k1, k2 = 1 / 64, -1 / 16
    H, K = (k1 + k2) / 2, k1 * k2
    inv = th.curvature_invariants(H, K)
    assert inv["R"] == pytest.approx(k1**2 + k2**2, rel=1e-14)
    assert inv["S"] == pytest.approx(k1**3 + k2**3, rel=1e-14)
    assert inv["T"] == pytest.approx(k1**4 + k2**4, rel=1e-14)
    loc = th.local_coefficients(H, K, gbar, nu, at, a2, s, ct, r, laplace_R=1e-5)
    R, S = k1**2 + k2**2, k1**3 + k2**3
    assert loc["b"] == pytest.approx(-1.5 * ((1 - nu) * S + 2 * nu * H * R), rel=1e-14)
    a_no_lap = th.local_coefficients(H, K, gbar, nu, at, a2, s, ct, r)["a"]
    assert a_no_lap - loc["a"] == pytest.approx(1e-5 / 12, rel=1e-9)


def test_eq45_units_map_eq44_to_eq38():
    h, radius = 0.375, 20.0  # Fig. S1 experiment, mm
    gbar, nu, r, at, a2, s = -0.05, 0.5, 0.11, 0.2, -0.007, 0.6
    dimless = th.sphere_coefficients(h / radius, gbar, r, nu, at, a2, 0.0, s)
    phys = th.to_physical(dimless, h)
    e38 = {
        "gamma0": h * gbar * (1 + nu) + h**3 / (3 * radius**2),
        "gamma2": h**3 / 12,
        "a": 2 * h * (1 + gbar) * (1 + nu) / radius**2
        + h**3 / (3 * radius**4)
        + r * (1 - nu**2) * at / h
        + a2 * s / h,
        "b": 3 * h * (1 + nu) / radius**3,
        "c": h * (1 + nu) / radius**4,
        "Gamma1": h * (1 + nu) / (2 * radius),
        "Gamma2": h * (1 + nu) / (2 * radius**2),
    }
    for key, value in e38.items():
        assert phys[key] == pytest.approx(value, rel=1e-12), key
    back = th.to_dimensionless(phys, h)
    for key in KEYS:
        assert back[key] == pytest.approx(dimless[key], rel=1e-12)
    assert th.sphere_radius(h / radius, h) == pytest.approx(radius)
    assert th.physical_length(2.0, h) == pytest.approx(0.75)
    assert th.physical_time(10.0, h, 2.0) == pytest.approx(7.5)
    with pytest.raises(ValueError, match="kappa_bar"):
        th.to_physical({"kappa_bar": 1.0}, h)


# ------------------------------------------------------------------ onset (47)-(58)
def test_critical_wavenumber_and_wavelength():
    assert th.critical_wavenumber(-0.08) == pytest.approx(np.sqrt(0.48), rel=1e-14)
    assert abs(th.critical_wavenumber(-0.08) - 0.69) < printed(2)
    assert abs(th.critical_wavelength(-0.08) - 9.1) < printed(1)
    assert th.critical_wavelength(-0.08) == pytest.approx(2 * np.pi / np.sqrt(0.48))
    # k_c maximises the linear growth rate; sigma(k_c) = 0 at a = a_c (54)
    k = np.linspace(0.01, 2.0, 20001)
    rate = th.linear_growth_rate(k, -0.08, 0.0)
    assert k[np.argmax(rate)] == pytest.approx(th.critical_wavenumber(-0.08), abs=1e-4)
    kc = th.critical_wavenumber(-0.08)
    assert th.linear_growth_rate(kc, -0.08, th.critical_a(-0.08)) == pytest.approx(0.0, abs=1e-16)
    assert th.critical_a(-0.08) == pytest.approx(3 * 0.08**2, rel=1e-14)


@pytest.mark.parametrize("eta", [0.01, ETA_S1, 1.0, 10.0])
def test_elastic_wavelength_equals_lambda_c_of_eq49(eta):
    lam_el = th.elastic_wavelength(eta)
    assert lam_el == pytest.approx(2 * np.pi * (1 / eta) ** (1 / 3), rel=1e-14)
    assert th.critical_wavelength(th.planar_gamma0(eta)) == pytest.approx(lam_el, rel=1e-14)


def test_planar_strain_and_critical_stress():
    eta, nu, Ef = 0.4, 0.3, 2100.0
    gp = th.planar_critical_strain(eta, nu)
    assert gp * (1 + nu) == pytest.approx(th.planar_gamma0(eta), rel=1e-14)  # (44),(49)
    # (51) -> (52) -> (53) at k_sigma = 3/2
    sc = th.critical_stress(Ef, eta, nu, k_sigma=1.0)
    assert sc == pytest.approx(Ef / (1 - nu) * gp, rel=1e-14)
    assert th.critical_stress(Ef, eta, nu) == pytest.approx(
        th.elastic_critical_stress(Ef, eta, nu), rel=1e-14
    )
    assert th.elastic_critical_stress(Ef, eta, nu) == pytest.approx(
        -Ef / (4 * (1 - nu**2)) * eta ** (2 / 3), rel=1e-14
    )


def test_curved_gamma0_solves_onset_condition_eq56():
    eta, nu = ETA_S1, NU_S1
    assert th.curved_gamma0(0.0, eta, nu) == pytest.approx(th.planar_gamma0(eta))
    for kappa in (0.005, 0.02, 0.1, 0.3):
        g0 = th.curved_gamma0(kappa, eta, nu)
        coeffs = th.sphere_coefficients(
            kappa,
            th.critical_strain(kappa, eta, nu),
            eta / 3,
            nu,
            th.substrate_a_tilde(eta, nu),
            0.0,
            0.0,
            0.0,
        )
        assert coeffs["gamma0"] == pytest.approx(g0, rel=1e-13)
        # (56): gamma0^2 / (4 gamma2 a_c) = 1, exactly (the kappa^4/3 term matters)
        assert g0**2 / (4 * th.GAMMA2 * coeffs["a"]) == pytest.approx(1.0, rel=1e-12)
        assert abs(g0) > abs(th.planar_gamma0(eta))  # wavelength reduction


def test_eq58_is_expansion_of_eq57():
    eta, nu = ETA_S1, NU_S1
    gp = th.planar_critical_strain(eta, nu)
    err = []
    for kappa in (0.004, 0.002):
        exact = th.critical_strain(kappa, eta, nu) / gp
        approx = th.critical_strain_ratio(kappa, eta, nu)
        assert approx == pytest.approx(1 + 12 * kappa**2 * 1.5 / eta ** (4 / 3))
        err.append(abs(exact - approx))
    assert err[0] / err[1] == pytest.approx(16.0, rel=0.02)  # error O(kappa^4)


# ----------------------------------------------------------- normal form (59)-(66)
def test_averages_eq60_eq62():
    kc, amp, G1 = 0.7, 0.4, 0.01
    x = np.linspace(0, 2 * np.pi / kc, 4096, endpoint=False)
    u = amp * np.cos(kc * x)
    ux, uxx = -amp * kc * np.sin(kc * x), -(kc**2) * u
    gamma1_term = G1 * (ux**2 + 2 * u * uxx)
    assert gamma1_term.mean() == pytest.approx(-0.5 * G1 * amp**2 * kc**2, rel=1e-12)
    sh = th.swift_hohenberg_coefficients(gamma0=-(kc**2) / 6, Gamma1=G1)
    # (63a): the equivalent quadratic force has the same wavelength average (62)
    assert (-sh["quadratic"] * u**2).mean() == pytest.approx(gamma1_term.mean())


def test_normal_form_eq65_is_eq64_rescaled():
    """u = u* phi(k_c x) in Eq. (64) equals u* dT/dt times Eq. (65), pointwise."""
    g0, a, b, c, G1, G2 = -0.0803, 0.0154, 8.8e-6, 0.009, 9.4e-3, 1.2e-4
    nf = th.normal_form(gamma0=g0, a=a, b=b, c=c, Gamma1=G1, Gamma2=G2)
    sh = th.swift_hohenberg_coefficients(gamma0=g0, a=a, b=b, c=c, Gamma1=G1, Gamma2=G2)
    kc, us = nf["k_c"], nf["u_star"]
    X = np.linspace(0, 20, 57)
    modes = [(0.3, 1.0, 0.1), (0.2, 0.7, 1.3), (0.15, 1.9, -0.4)]
    phi = sum(m * np.cos(q * X + p) for m, q, p in modes)
    phi2 = sum(-(q**2) * m * np.cos(q * X + p) for m, q, p in modes)
    phi4 = sum(q**4 * m * np.cos(q * X + p) for m, q, p in modes)
    u, lap_u, bilap_u = us * phi, us * kc**2 * phi2, us * kc**4 * phi4
    rate64 = g0 * lap_u - th.GAMMA2 * bilap_u - a * u - sh["quadratic"] * u**2 - sh["cubic"] * u**3
    rate65 = th.normal_form_rate(phi, phi2, phi4, nf["A"], nf["B"])
    np.testing.assert_allclose(rate64, us * nf["time_scale"] * rate65, rtol=1e-12, atol=1e-18)
    assert nf["time_scale"] == pytest.approx(3 * g0**2)  # T = gamma0^2 t/(4 gamma2)
    # the short forms printed in (66), A corrected to a/(3 gamma0^2)
    assert nf["A"] == pytest.approx(a / (3 * g0**2), rel=1e-14)
    assert nf["u_star"] == pytest.approx(np.sqrt(g0**2 / (c / 3 + G2 * abs(g0))))
    assert nf["B"] == pytest.approx(nf["u_star"] * (b / 3 + 2 * abs(g0) * G1) / g0**2)
    long_B = 2 * sh["quadratic"] / np.sqrt(g0**2 / th.GAMMA2 * sh["cubic"])
    assert nf["B"] == pytest.approx(long_B, rel=1e-13)


# --------------------------------------------------------------------- Fig. S1
def test_fig_s1_table1_coefficients():
    t = th.table1(KAPPA_S1, ETA_S1, NU_S1, C1, 0.6)
    assert abs(t["gamma0"] - (-0.0803)) < printed(4)
    assert abs(t["b"] - 8.8e-6) < 0.05e-6
    assert abs(t["Gamma1"] - 9.4e-3) < 0.05e-3
    assert abs(t["Gamma2"] - 1.2e-4) < 0.05e-4
    assert t["b"] == pytest.approx(4.5 / 80**3, rel=1e-14)
    assert t["Gamma1"] == pytest.approx(0.75 / 80, rel=1e-14)
    assert t["Gamma2"] == pytest.approx(0.75 / 80**2, rel=1e-14)
    # the caption's gamma0 = -0.08 and c = 0.0095 are Table I's to 0.4 % and 6 %
    assert t["gamma0"] == pytest.approx(GAMMA0_S1, rel=0.005)
    assert t["c"] == pytest.approx(C_S1, rel=0.07)


def test_fig_s1_excess_stress_and_normal_form():
    t = th.table1(KAPPA_S1, ETA_S1, NU_S1, C1, 0.0)
    # Sigma_e from the printed a, gamma0, c through Table I's a(Sigma_e)
    sigma_e = th.excess_stress_from_coefficients(A_S1, GAMMA0_S1, C_S1, KAPPA_S1, ETA_S1, NU_S1)
    assert abs(sigma_e - 0.60) < printed(2)
    nf = th.normal_form(
        gamma0=GAMMA0_S1, a=A_S1, b=t["b"], c=C_S1, Gamma1=t["Gamma1"], Gamma2=t["Gamma2"]
    )
    assert abs(nf["A"] - 0.79) < printed(2)
    assert abs(nf["B"] - 0.33) < printed(2)
    assert abs(nf["u_star"] - 1.42) < printed(2)
    amp = th.hexagon_amplitude(nf["B"], nf["u_star"], nf["A"])
    assert abs(amp - 0.41) < printed(2)
    U_H = th.hexagon_peak_to_peak(amp)
    assert abs(U_H - 1.8) < printed(1)
    assert U_H == pytest.approx(4.5 * amp)
    # Eq. (69) gives Sigma_e = 0.57 for the same numbers: the two differ at O(kappa^2)
    s69 = th.excess_stress_from_normal_form(nf["A"], nf["u_star"])
    assert s69 == pytest.approx(sigma_e, rel=0.06)


def test_fig_s1_phase():
    bounds = th.phase_boundaries(KAPPA_S1, C1)
    assert th.rho(C1) == pytest.approx(2829.3, abs=0.1)
    assert abs(bounds["hexagon_bistable"] - 0.44) < printed(2)
    assert abs(bounds["bistable_labyrinth"] - 1.77) < printed(2)
    # Sigma_e = 0.6 is in (76c): bistable, where hexagons (Fig. S1) are stable
    assert th.predicted_phase(KAPPA_S1, 0.6) == "bistable"
    assert "hexagons" in th.stable_states(KAPPA_S1, 0.6)
    assert th.stable_states(KAPPA_S1, 0.6) == ("hexagons", "labyrinths")


# ------------------------------------------------------------- phases (75)-(77)
def test_phase_boundaries_rho_kappa2():
    kappa = np.array([0.0, 0.01, 0.05])
    b = th.phase_boundaries(kappa, 0.02)
    np.testing.assert_allclose(b["hexagon_bistable"], kappa**2 / 0.02**2, rtol=1e-14)
    np.testing.assert_allclose(b["bistable_labyrinth"], 4 * kappa**2 / 0.02**2)
    np.testing.assert_allclose(b["hexagon_lower"], -(kappa**2) / (20 * 0.02**2))
    assert th.rho() == pytest.approx(1 / 0.0188**2)
    for eta, nu in [(0.1, 0.0), (0.33, 0.5), (2.0, 0.3)]:
        ct = th.c_tilde_from_c1(C1, eta, nu)
        assert th.rho_from_c_tilde(eta, nu, ct) == pytest.approx(th.rho(C1), rel=1e-13)
        # c of Eq. (44) with c~ of Eq. (77) is Table I's c (kappa -> 0)
        c44 = th.sphere_coefficients(0.0, 0.0, eta / 3, nu, 0.0, 0.0, ct, 0.0)["c"]
        assert c44 == pytest.approx(th.table1(0.0, eta, nu, C1, 0.0)["c"], rel=1e-13)


@pytest.mark.parametrize(
    ("kappa", "sigma_e", "phase"),
    [
        (KAPPA_S1, -0.5, "flat"),
        (KAPPA_S1, 0.0, "flat"),
        (KAPPA_S1, -0.01, "flat"),  # subcritical hexagons also stable here
        (KAPPA_S1, 0.2, "hexagons"),
        (KAPPA_S1, 0.6, "bistable"),
        (KAPPA_S1, 1.7, "bistable"),
        (KAPPA_S1, 2.0, "labyrinths"),
        (0.0, 0.1, "labyrinths"),
        (0.05, 5.0, "hexagons"),
        (0.05, 20.0, "bistable"),
        (0.05, 40.0, "labyrinths"),
    ],
)
def test_predicted_phase(kappa, sigma_e, phase):
    assert th.predicted_phase(kappa, sigma_e) == phase


def test_predicted_phase_arrays_and_stable_states():
    out = th.predicted_phase(np.full(4, KAPPA_S1), np.array([-1.0, 0.3, 1.0, 3.0]))
    assert list(out) == ["flat", "hexagons", "bistable", "labyrinths"]
    assert th.stable_states(KAPPA_S1, -0.01) == ("flat", "hexagons")
    assert th.stable_states(KAPPA_S1, -0.03) == ("flat",)
    assert th.stable_states(KAPPA_S1, 0.3) == ("hexagons",)
    assert th.stable_states(KAPPA_S1, 2.0) == ("labyrinths",)
    assert th.stable_states(0.0, 0.5) == ("labyrinths",)


def test_normal_form_phases_eq75():
    B = 0.3
    cases = {
        1.1: "flat",
        1.0: "flat",
        0.95: "hexagons",
        0.7: "bistable",
        0.4: "labyrinths",
    }
    for A, phase in cases.items():
        assert th.predicted_phase_normal_form(A, B) == phase
    b = th.normal_form_phase_boundaries(B)
    assert b["hexagon_bistable"] == pytest.approx(4 / 3 * 0.09)
    assert b["bistable_labyrinth"] == pytest.approx(16 / 3 * 0.09)
    assert b["hexagon_lower"] == pytest.approx(-0.09 / 15)


def test_eq76_is_leading_order_of_eq75_with_table1():
    """Sigma_e at the (75) boundaries, with exact A, B of Table I, -> rho kappa^2."""
    eta, nu = 0.5, 0.3
    rel_err = []
    for kappa in (2e-3, 1e-3):
        t = th.table1(kappa, eta, nu, C1, 0.0)
        nf = th.normal_form(**{k: t[k] for k in ("gamma0", "a", "b", "c", "Gamma1", "Gamma2")})
        bu = nf["B"] * nf["u_star"]
        rel_err.append(abs(bu / th.b_u_star_leading_order(kappa, C1) - 1))  # (81)
        bounds75 = th.normal_form_phase_boundaries(nf["B"])
        bounds76 = th.phase_boundaries(kappa, C1)
        for key in ("hexagon_lower", "hexagon_bistable", "bistable_labyrinth"):
            s = th.excess_stress_from_normal_form(1 - bounds75[key], nf["u_star"])
            assert s == pytest.approx(bounds76[key], rel=0.05), key
    assert rel_err[1] < rel_err[0] < 0.05  # (81) becomes exact as kappa -> 0


# ----------------------------------------------------- amplitudes (67)-(74), (78)-(82)
@pytest.mark.parametrize("u_star", [0.5, 1.42, 3.0])
@pytest.mark.parametrize("sigma_e", [0.0, 0.3, 2.0])
def test_amplitude_matching_eqs_67_to_74(u_star, sigma_e):
    A = th.normal_form_A_from_excess_stress(sigma_e, u_star)  # (69)
    assert th.plane_wave_amplitude(u_star, A) == pytest.approx(
        th.classical_plane_wave_amplitude(sigma_e), abs=1e-14
    )
    assert th.excess_stress_from_normal_form(A, u_star) == pytest.approx(sigma_e, abs=1e-14)
    # (72) with (69) is (78); U_L of (80) is twice the plane-wave amplitude
    for bu in (0.0, 0.47):
        assert th.hexagon_amplitude(bu / u_star, u_star, A) == pytest.approx(
            th.hexagon_amplitude_from_excess_stress(sigma_e, bu), rel=1e-13, abs=1e-15
        )
    assert th.labyrinth_peak_to_peak(sigma_e) == pytest.approx(2 * np.sqrt(sigma_e))
    # hexagon matching: (74) makes (72) at B = 0 equal (73)
    A_hex = th.normal_form_A_hexagon_matching(sigma_e, u_star, 0.5)
    assert th.hexagon_amplitude(0.0, u_star, A_hex) == pytest.approx(
        th.classical_hexagon_amplitude(sigma_e, 0.5), abs=1e-14
    )
    # (70) is (69) with a = a_c A (54): a~2 Sigma_e = a_c (A - 1)
    eta = 0.33
    ac = th.planar_critical_a(eta)
    assert th.a2_tilde(u_star, eta) * sigma_e == pytest.approx(ac * (A - 1), abs=1e-15)
    assert th.a2_tilde(u_star, eta, "hexagon", nu=0.5) * sigma_e == pytest.approx(
        ac * (A_hex - 1), abs=1e-15
    )


def test_hexagon_field_peak_to_peak_eq79():
    kc, amp = 0.69, 0.41
    x, y = np.meshgrid(np.linspace(-10, 10, 801), np.linspace(-10, 10, 801))
    u = th.hexagon_field(x, y, amp, kc)
    assert u.max() == pytest.approx(3 * amp, rel=1e-9)
    assert u.min() == pytest.approx(-1.5 * amp, rel=1e-3)
    assert th.hexagon_peak_to_peak(amp) == pytest.approx(4.5 * amp)


def test_hysteresis_shifts_eq82():
    for kappa in (1 / 80, 0.03):
        shifts = th.hysteresis_shifts(kappa, C1)
        assert shifts["sigma_e"] == pytest.approx(kappa**2 / (20 * C1**2), rel=1e-14)
        assert shifts["U_H"] == pytest.approx(9 * kappa / (10 * C1), rel=1e-14)
        bu = th.b_u_star_leading_order(kappa, C1)
        assert bu == pytest.approx(3 * kappa / (4 * C1))
        # delta U_H = U_H(Sigma_e = 0) from (78), (79)
        U0 = th.hexagon_peak_to_peak(th.hexagon_amplitude_from_excess_stress(0.0, bu))
        assert U0 == pytest.approx(shifts["U_H"], rel=1e-13)
        # the hexagon branch (78) ends at Sigma_e = -delta Sigma_e = lower bound (76b)
        s_end = -shifts["sigma_e"]
        assert th.phase_boundaries(kappa, C1)["hexagon_lower"] == pytest.approx(s_end)
        assert np.isfinite(th.hexagon_amplitude_from_excess_stress(s_end * 0.999, bu))
        assert np.isnan(th.hexagon_amplitude_from_excess_stress(s_end * 1.001, bu))
    # Fig. S1 numbers: delta Sigma_e = 0.022, delta U_H = 0.60
    s1 = th.hysteresis_shifts(KAPPA_S1, C1)
    assert s1["sigma_e"] == pytest.approx(0.0221, abs=5e-5)
    assert s1["U_H"] == pytest.approx(0.598, abs=5e-4)


def test_labyrinth_peak_to_peak_eq80():
    s = np.array([0.0, 0.25, 1.0, 4.0])
    np.testing.assert_allclose(th.labyrinth_peak_to_peak(s), [0.0, 1.0, 2.0, 4.0])
    assert np.isnan(th.labyrinth_peak_to_peak(-0.1))


# --------------------------------------------------------------------- input errors
@pytest.mark.parametrize(
    ("kwargs", "name", "value"),
    [
        ({"kappa": -0.01}, "kappa", "-0.01"),
        ({"kappa": np.array([0.01, -2.0])}, "kappa", "-2.0"),
        ({"c1": 0.0}, "c1", "0.0"),
        ({"c1": -0.0188}, "c1", "-0.0188"),
        ({"eta": 0.0}, "eta", "0.0"),
        ({"eta": -0.3}, "eta", "-0.3"),
        ({"nu": 0.7}, "nu", "0.7"),
    ],
)
def test_table1_rejects_out_of_range(kwargs, name, value):
    args = {"kappa": 0.01, "eta": 0.33, "nu": 0.5, "c1": 0.0188, "sigma_e": 0.5}
    args.update(kwargs)
    with pytest.raises(ValueError, match=rf"{name}.*{re.escape(value)}") as err:
        th.table1(**args)
    assert f"{name}={value}" in str(err.value)


def test_other_functions_reject_out_of_range():
    with pytest.raises(ValueError, match=re.escape("kappa=-0.1")):
        th.predicted_phase(-0.1, 0.5)
    with pytest.raises(ValueError, match=re.escape("c1=0.0")):
        th.predicted_phase(0.01, 0.5, c1=0.0)
    with pytest.raises(ValueError, match=re.escape("c1=-1.0")):
        th.phase_boundaries(0.01, -1.0)
    with pytest.raises(ValueError, match=re.escape("eta=-1.0")):
        th.elastic_wavelength(-1.0)
    with pytest.raises(ValueError, match=re.escape("kappa=-0.5")):
        th.hysteresis_shifts(-0.5)
    with pytest.raises(ValueError, match=re.escape("gamma0=0.0")):
        th.normal_form(gamma0=0.0, a=0.01, c=0.01)
    with pytest.raises(ValueError, match="matching"):
        th.a2_tilde(1.0, 0.3, matching="labyrinth")


# ------------------------------------------- resonant-triad projection of the Γ terms
def test_triad_reduction_coefficients():
    """(63a,b) against the triad projection: Γ1 term ×3/2, Γ2 term ×4/3, b and c kept."""
    g0, b, c, G1, G2 = -0.08, 8.8e-6, 0.0095, 9.4e-3, 1.2e-4
    kc2 = 6 * abs(g0)
    avg = th.swift_hohenberg_coefficients(gamma0=g0, b=b, c=c, Gamma1=G1, Gamma2=G2)
    tri = th.swift_hohenberg_coefficients(
        gamma0=g0, b=b, c=c, Gamma1=G1, Gamma2=G2, reduction="triad"
    )
    assert avg["quadratic"] == pytest.approx(b + G1 * kc2, rel=1e-14)
    assert tri["quadratic"] == pytest.approx(b + 1.5 * G1 * kc2, rel=1e-14)
    assert tri["cubic"] == pytest.approx(c + 2 / 3 * G2 * kc2, rel=1e-14)
    assert (tri["quadratic"] - b) / (avg["quadratic"] - b) == pytest.approx(1.5, rel=1e-14)
    assert (tri["cubic"] - c) / (avg["cubic"] - c) == pytest.approx(4 / 3, rel=1e-14)
    # without Γ terms both reductions are Eq. (64) with b, c as they are
    plain = {"gamma0": g0, "a": 0.015, "b": b, "c": c}
    assert th.normal_form(**plain) == th.normal_form(**plain, reduction="triad")
    # the short forms of B and u* (γ2 = 1/12)
    nf = th.normal_form(gamma0=g0, b=b, c=c, Gamma1=G1, Gamma2=G2, reduction="triad")
    assert nf["u_star"] == pytest.approx(np.sqrt(g0**2 / (c / 3 + 4 / 3 * G2 * abs(g0))))
    assert nf["B"] == pytest.approx(nf["u_star"] * (b / 3 + 3 * abs(g0) * G1) / g0**2)
    with pytest.raises(ValueError, match="reduction must be one of 'averaged', 'triad'"):
        th.normal_form(gamma0=g0, c=c, reduction="galerkin")


def test_triad_b_of_fig_s1():
    """Fig. S1: B = 0.333 (seed) -> 0.499 (triad); U_H (79) 1.83 -> 2.01."""
    t = th.table1(KAPPA_S1, ETA_S1, NU_S1, C1, 0.0)
    eq43 = dict(gamma0=GAMMA0_S1, a=A_S1, b=t["b"], c=C_S1, Gamma1=t["Gamma1"], Gamma2=t["Gamma2"])
    avg, tri = (th.normal_form(**eq43, reduction=r) for r in ("averaged", "triad"))
    assert abs(tri["B"] - 0.50) < printed(2)
    assert tri["A"] == avg["A"]
    assert tri["u_star"] == pytest.approx(avg["u_star"], rel=1e-3)  # Γ2 = O(κ²)
    U = [
        th.hexagon_peak_to_peak(th.hexagon_amplitude(n["B"], n["u_star"], n["A"]))
        for n in (avg, tri)
    ]
    assert abs(U[0] - 1.83) < printed(2) and abs(U[1] - 2.01) < printed(2)


def test_projected_phase_boundaries_are_9_4_of_eq76():
    kappa = np.array([0.0, 0.01, 1 / 24, 0.05])
    seed = th.phase_boundaries(kappa, 0.02)
    tri = th.projected_phase_boundaries(kappa=kappa, c1=0.02)
    same = th.phase_boundaries(kappa, 0.02, reduction="triad")
    for key in seed:
        np.testing.assert_array_equal(tri[key], same[key])
    r = 1 / 0.02**2
    np.testing.assert_allclose(tri["hexagon_lower"], -9 * r * kappa**2 / 80, rtol=1e-14)
    np.testing.assert_allclose(tri["hexagon_bistable"], 9 * r * kappa**2 / 4, rtol=1e-14)
    np.testing.assert_allclose(tri["bistable_labyrinth"], 9 * r * kappa**2, rtol=1e-14)
    for key in seed:
        np.testing.assert_allclose(tri[key][1:] / seed[key][1:], 2.25, rtol=1e-14)
    assert th.b_u_star_leading_order(0.01, reduction="triad") == pytest.approx(9 * 0.01 / (8 * C1))
    # Fig. S1: Σe = 0.6 is bistable by the seed's B, inside the hexagon phase by the triad B
    assert th.predicted_phase(KAPPA_S1, 0.6) == "bistable"
    assert th.predicted_phase(KAPPA_S1, 0.6, reduction="triad") == "hexagons"
    assert th.stable_states(KAPPA_S1, 0.6, reduction="triad") == ("hexagons",)
    assert th.stable_states(KAPPA_S1, 2.0, reduction="triad") == ("hexagons", "labyrinths")
    assert th.predicted_phase(0.0, 0.1, reduction="triad") == "labyrinths"


@pytest.mark.parametrize("reduction", ["averaged", "triad"])
def test_eq75_in_excess_stress_tends_to_the_leading_order(reduction):
    """The un-expanded Eq. (75) in Σe with Table I tends to Eq. (76) (triad: its 9/4 ×) as
    κ -> 0 with an O(κ) relative error, and the triad boundaries are ~2.25 × the seed's."""
    eta, nu = ETA_S1, NU_S1
    errors = []
    for kappa in (4e-3, 2e-3):
        exact = th.excess_stress_phase_boundaries(kappa=kappa, eta=eta, nu=nu, reduction=reduction)
        leading = th.phase_boundaries(kappa, C1, reduction=reduction)
        errors.append(max(abs(exact[k] / leading[k] - 1) for k in exact))
        # Eq. (75) itself: A = a/a_c of Table I at the returned Σe is on the (75) bound
        t = th.table1(kappa, eta, nu, C1, exact["hexagon_bistable"])
        eq43 = {k: t[k] for k in ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")}
        nf = th.normal_form(**eq43, reduction=reduction)
        assert 1 - nf["A"] == pytest.approx(4 / 3 * nf["B"] ** 2, rel=1e-12)
    assert errors[1] < 0.6 * errors[0] and errors[0] < 0.05, errors
    # the seed's averaged (75) and (76) agree with each other, not with the projection
    seed = th.excess_stress_phase_boundaries(kappa=1 / 80, eta=eta, nu=nu)
    tri = th.excess_stress_phase_boundaries(kappa=1 / 80, eta=eta, nu=nu, reduction="triad")
    for key in seed:
        assert tri[key] / seed[key] == pytest.approx(2.25, rel=0.02)  # 2.22 at R = 80
