"""Analytic results of the seed theory (supplement of Stoop et al., Nat. Mater. 2015).

Plain functions, numpy only, for equations (33c), (44)-(82) and Table I of the seed
(read with the corrections of ``docs/seed_conventions.md``).
Everything is dimensionless, with lengths in units of the film thickness h (κ = h/R,
η = 3Es/Ef, γ2 = 1/12), unless a function says otherwise. Functions accept floats and
numpy arrays (broadcasting); a 0-d result is returned as a Python ``float``.

Coefficients of the model
    table1                  Table I (coefficients of Eqs. 43/64 from κ, η, ν, c1, Σe)
    table1_a2_tilde         Table I: ã2 = −η^{4/3}(c + 3|γ0|Γ2)/(48 γ0²)
    sphere_coefficients     Eq. (44): coefficients from (κ, γ̄, Es/Ef, ν, ã, ã2, c̃, Σe)
    local_coefficients      Eq. (33c): γ0, γ2, a, b, c from local curvature H, K
    curvature_invariants    Eq. (26c-e): R, S, T from H and K
    to_physical             Eq. (45): dimensionless coefficients -> physical units
    to_dimensionless        inverse of Eq. (45)
    physical_length         Eq. (45): u -> h u (any length)
    sphere_radius           Eq. (45): R = h/κ
    physical_time           Eq. (45): t -> μ h t

Onset of wrinkling
    critical_wavenumber     Eq. (47a): k_c = sqrt(|γ0|/(2γ2))
    critical_wavelength     Eq. (47b): λ_c = 2π/k_c
    linear_growth_rate      linearisation of Eq. (43) behind (47a) and (54)
    elastic_wavelength      Eq. (48): λ_el = 2π (Ef/3Es)^{1/3}
    planar_gamma0           Eq. (49): γ0 = −η^{2/3}/6
    planar_critical_strain  Eq. (50): γ̄_p = −η^{2/3}/(6(1+ν))
    critical_stress         Eqs. (51)/(52): σ_c = −(k_σ/6) Ef/(1−ν²) η^{2/3}
    elastic_critical_stress Eq. (53): σ_c^el = −Ef/(4(1−ν²)) η^{2/3}
    critical_a              Eq. (54): a_c = γ0²/(4γ2)
    planar_critical_a       Eq. (54): a_c = η^{4/3}/12
    substrate_a_tilde       Eq. (55): ã = η^{1/3}/(4(1−ν²))
    curved_gamma0           Eq. (57): γ0(κ) at the onset on a sphere
    critical_strain         Eq. (57) solved for γ̄ (exact in κ)
    critical_strain_ratio   Eq. (58): γ̄/γ̄_p = 1 + 12κ²(1+ν)η^{−4/3}

Swift-Hohenberg reduction
    REDUCTIONS              the Γ-term factors of (63a,b) and of the resonant-triad projection
    swift_hohenberg_coefficients  Eqs. (63a,b)/(64): effective quadratic and cubic terms
    u_star, normal_form_A, normal_form_B, normal_form  Eq. (66) (normal form (65))
    normal_form_rate        right-hand side of Eq. (65)
    classical_plane_wave_amplitude  Eq. (67): A_el = sqrt(Σe)
    plane_wave_amplitude    Eq. (68)
    normal_form_A_from_excess_stress  Eq. (69) (plane-wave matching)
    excess_stress_from_normal_form    Eq. (69) inverted
    excess_stress_from_coefficients   Table I's a(Σe) inverted
    a2_tilde                Eq. (70) (plane-wave matching) or (74) (hexagon matching)
    hexagon_amplitude       Eq. (72)
    classical_hexagon_amplitude       Eq. (73)
    normal_form_A_hexagon_matching    Eq. (74)
    hexagon_field           Eq. (71)

Phase diagram and hysteresis
    normal_form_phase_boundaries  Eq. (75): bounds on 1−A
    predicted_phase_normal_form   Eq. (75)
    rho                     ρ = 1/c1² (Eqs. 76e + 77)
    rho_from_c_tilde        Eq. (76e): ρ = 1/[η^{1/3}(1−ν)c̃]²
    c_tilde_from_c1         Eq. (77): c̃ = c1/((1−ν)η^{1/3})
    phase_boundaries        Eq. (76): −ρκ²/20, ρκ², 4ρκ²
    projected_phase_boundaries    Eq. (76) with the triad projection: −9ρκ²/80, 9ρκ²/4, 9ρκ²
    excess_stress_phase_boundaries  Eq. (75) in Σe with Table I, not expanded in κ
    predicted_phase         Eq. (76): "flat", "hexagons", "bistable", "labyrinths"
    stable_states           states stable at (κ, Σe), Eqs. (76)/(82)
    hexagon_amplitude_from_excess_stress  Eq. (78)
    hexagon_peak_to_peak    Eq. (79): U_H = 9A/2
    labyrinth_peak_to_peak  Eq. (80): U_L = 2 sqrt(Σe)
    b_u_star_leading_order  Eq. (81): B u* ≈ 3κ/(4c1)
    hysteresis_shifts       Eq. (82): δΣe = κ²/(20c1²), δU_H = 9κ/(10c1)

Constants: GAMMA2 = 1/12, C1 = 0.0188 (the seed's fit of c1), PHASES (the names
returned by ``predicted_phase``).

Readings of the extracted text that differ from the print are stated in the docstrings
of ``normal_form`` (A and T of Eq. 66), ``local_coefficients`` (units of c̃) and
``predicted_phase`` (names of the phases of Eq. 76).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "C1",
    "GAMMA2",
    "PHASES",
    "REDUCTIONS",
    "a2_tilde",
    "b_u_star_leading_order",
    "c_tilde_from_c1",
    "classical_hexagon_amplitude",
    "classical_plane_wave_amplitude",
    "critical_a",
    "critical_strain",
    "critical_strain_ratio",
    "critical_stress",
    "critical_wavelength",
    "critical_wavenumber",
    "curvature_invariants",
    "curved_gamma0",
    "elastic_critical_stress",
    "elastic_wavelength",
    "excess_stress_from_coefficients",
    "excess_stress_from_normal_form",
    "excess_stress_phase_boundaries",
    "hexagon_amplitude",
    "hexagon_amplitude_from_excess_stress",
    "hexagon_field",
    "hexagon_peak_to_peak",
    "hysteresis_shifts",
    "labyrinth_peak_to_peak",
    "linear_growth_rate",
    "local_coefficients",
    "normal_form",
    "normal_form_A",
    "normal_form_A_from_excess_stress",
    "normal_form_A_hexagon_matching",
    "normal_form_B",
    "normal_form_phase_boundaries",
    "normal_form_rate",
    "phase_boundaries",
    "physical_length",
    "physical_time",
    "planar_critical_a",
    "planar_critical_strain",
    "planar_gamma0",
    "plane_wave_amplitude",
    "predicted_phase",
    "predicted_phase_normal_form",
    "projected_phase_boundaries",
    "rho",
    "rho_from_c_tilde",
    "sphere_coefficients",
    "sphere_radius",
    "stable_states",
    "substrate_a_tilde",
    "swift_hohenberg_coefficients",
    "table1",
    "table1_a2_tilde",
    "to_dimensionless",
    "to_physical",
    "u_star",
]

FloatOrArray = float | np.ndarray

#: γ2 = 1/12, the bending coefficient in units h = 1 (Eq. 44).
GAMMA2: float = 1.0 / 12.0
#: c1 = 0.0188 ± 0.0002, the seed's fit to experiment (below Eq. 77).
C1: float = 0.0188

PHASES: tuple[str, str, str, str] = ("flat", "hexagons", "bistable", "labyrinths")

#: How the Γ terms of Eq. (43) enter the SH equation (64): (q, r) in the effective
#: quadratic coefficient b + q Γ1 k_c² and cubic coefficient c + r Γ2 k_c².
#: "averaged": the seed's wavelength averages of a plane wave, Eqs. (60)-(63): (1, 1/2).
#: "triad": the resonant-triad (Galerkin) projection onto the hexagon modes of Eq. (71),
#: derived in :func:`swift_hohenberg_coefficients`: (3/2, 2/3).
REDUCTIONS: dict[str, tuple[float, float]] = {"averaged": (1.0, 0.5), "triad": (1.5, 2.0 / 3.0)}

# Powers of h in Eq. (45): physical = dimensionless * h**power.
_H_POWER: dict[str, int] = {
    "gamma0": 1,
    "gamma2": 3,
    "a": -1,
    "b": -2,
    "c": -3,
    "Gamma1": 0,
    "Gamma2": -1,
}
# Keys that are dimensionless in both unit systems and pass through Eq. (45) unchanged.
_H_INVARIANT: frozenset[str] = frozenset({"a2_tilde"})


# --------------------------------------------------------------------------- helpers
def _out(x: ArrayLike) -> FloatOrArray:
    arr = np.asarray(x, dtype=float)
    return float(arr) if arr.ndim == 0 else arr


def _arr(x: ArrayLike) -> np.ndarray:
    return np.asarray(x, dtype=float)


def _require(name: str, value: ArrayLike, ok: np.ndarray, requirement: str) -> None:
    """Raise ValueError naming ``name`` and the offending value unless ``ok`` holds."""
    ok = np.asarray(ok, dtype=bool)
    if not np.all(ok):
        arr = np.asarray(value, dtype=float)
        bad = arr if arr.ndim == 0 else np.broadcast_to(arr, ok.shape)[~ok].ravel()[0]
        raise ValueError(f"{name} must be {requirement}, got {name}={float(bad)!r}")


def _check_kappa(kappa: ArrayLike) -> np.ndarray:
    k = _arr(kappa)
    _require("kappa", k, np.isfinite(k) & (k >= 0), "finite and >= 0 (kappa = h/R)")
    return k


def _check_positive(name: str, value: ArrayLike) -> np.ndarray:
    v = _arr(value)
    _require(name, v, np.isfinite(v) & (v > 0), "finite and > 0")
    return v


def _check_nu(nu: ArrayLike) -> np.ndarray:
    v = _arr(nu)
    _require("nu", v, (v > -1) & (v <= 0.5), "a Poisson ratio in (-1, 0.5]")
    return v


def _check_nonzero(name: str, value: ArrayLike) -> np.ndarray:
    v = _arr(value)
    _require(name, v, np.isfinite(v) & (v != 0), "finite and nonzero")
    return v


def _reduction(reduction: str) -> tuple[float, float]:
    """(q, r) of :data:`REDUCTIONS`, or a ValueError naming the valid ones."""
    try:
        return REDUCTIONS[reduction]
    except (KeyError, TypeError):
        valid = ", ".join(repr(k) for k in REDUCTIONS)
        raise ValueError(f"reduction must be one of {valid}, got reduction={reduction!r}") from None


def _sqrt_or_nan(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    return np.where(x >= 0, np.sqrt(np.where(x >= 0, x, 0.0)), np.nan)


# ------------------------------------------------------------------ Table I and (44)
def table1_a2_tilde(
    gamma0: ArrayLike, c: ArrayLike, Gamma2: ArrayLike, eta: ArrayLike
) -> FloatOrArray:
    """Table I: ã2 = −η^{4/3} (c + 3|γ0| Γ2) / (48 γ0²).

    This is Eq. (70), ã2 = −3γ2 η^{4/3}/(4u*²), with u* of Eq. (66) and γ2 = 1/12
    inserted (1/u*² = (c/3 + Γ2|γ0|)/γ0²).
    """
    g0 = _check_nonzero("gamma0", gamma0)
    e = _check_positive("eta", eta)
    return _out(-(e ** (4 / 3)) * (_arr(c) + 3 * np.abs(g0) * _arr(Gamma2)) / (48 * g0**2))


def table1(
    kappa: ArrayLike,
    eta: ArrayLike,
    nu: ArrayLike,
    c1: ArrayLike,
    sigma_e: ArrayLike,
) -> dict[str, FloatOrArray]:
    """Table I: coefficients of Eq. (43) from (κ, η, ν, c1, Σe), η = 3Es/Ef, κ = h/R.

    γ0 = −η^{2/3}/6 − [2(1+ν)/η^{2/3} − 1/3] κ²       (Eq. 57 to O(κ²))
    γ2 = 1/12
    a  = η^{4/3}/12 + (6(1+ν) − η^{2/3}) κ²/3 + ã2 Σe
    b  = 3(1+ν) κ³
    c  = 2(1+ν) η^{2/3} c1 / 3                         (c̃ of Eq. 77 in Eq. 44)
    Γ1 = (1+ν) κ/2
    Γ2 = (1+ν) κ²/2
    ã2 = −η^{4/3} (c + 3|γ0| Γ2) / (48 γ0²)            (Eq. 70 with u* of Eq. 66)

    These are Eq. (44) with γ̄ from Eq. (57), ã from Eq. (55), c̃ from Eq. (77), kept to
    O(κ³) (the κ⁴ terms of a and c are dropped). Returns a dict with keys gamma0,
    gamma2, a, b, c, Gamma1, Gamma2 and a2_tilde.

    Raises ValueError for kappa < 0, eta <= 0, c1 <= 0 or nu outside (−1, 0.5].
    """
    k = _check_kappa(kappa)
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    c1_ = _check_positive("c1", c1)
    s = _arr(sigma_e)
    e23 = e ** (2 / 3)
    e43 = e ** (4 / 3)
    gamma0 = -e23 / 6 - (2 * (1 + n) / e23 - 1 / 3) * k**2
    c = 2 * (1 + n) * e23 * c1_ / 3
    Gamma1 = (1 + n) * k / 2
    Gamma2 = (1 + n) * k**2 / 2
    a2 = -e43 * (c + 3 * np.abs(gamma0) * Gamma2) / (48 * gamma0**2)
    a = e43 / 12 + (6 * (1 + n) - e23) * k**2 / 3 + a2 * s
    b = 3 * (1 + n) * k**3
    return {
        "gamma0": _out(gamma0),
        "gamma2": GAMMA2,
        "a": _out(a),
        "b": _out(b),
        "c": _out(c),
        "Gamma1": _out(Gamma1),
        "Gamma2": _out(Gamma2),
        "a2_tilde": _out(a2),
    }


def sphere_coefficients(
    kappa: ArrayLike,
    gamma_bar: ArrayLike,
    Es_over_Ef: ArrayLike,
    nu: ArrayLike,
    a_tilde: ArrayLike,
    a2_tilde: ArrayLike,
    c_tilde: ArrayLike,
    sigma_e: ArrayLike,
) -> dict[str, FloatOrArray]:
    """Eq. (44): dimensionless coefficients of Eq. (43) on a sphere, κ = h/R.

    γ0 = γ̄(1+ν) + κ²/3
    γ2 = 1/12
    a  = 2(1+γ̄)(1+ν)κ² + κ⁴/3 + (Es/Ef)(1−ν²) ã + ã2 Σe
    b  = 3(1+ν)κ³
    c  = (1+ν)κ⁴ + 2 (Es/Ef)(1−ν²) c̃
    Γ1 = (1+ν)κ/2,   Γ2 = (1+ν)κ²/2

    The inputs are the parameters (46) plus the excess stress Σe of Eq. (32a).
    """
    k = _check_kappa(kappa)
    g = _arr(gamma_bar)
    r = _check_positive("Es_over_Ef", Es_over_Ef)
    n = _check_nu(nu)
    at, a2, ct, s = _arr(a_tilde), _arr(a2_tilde), _arr(c_tilde), _arr(sigma_e)
    sub = r * (1 - n**2)
    return {
        "gamma0": _out(g * (1 + n) + k**2 / 3),
        "gamma2": GAMMA2,
        "a": _out(2 * (1 + g) * (1 + n) * k**2 + k**4 / 3 + sub * at + a2 * s),
        "b": _out(3 * (1 + n) * k**3),
        "c": _out((1 + n) * k**4 + 2 * sub * ct),
        "Gamma1": _out((1 + n) * k / 2),
        "Gamma2": _out((1 + n) * k**2 / 2),
    }


def curvature_invariants(H: ArrayLike, K: ArrayLike) -> dict[str, FloatOrArray]:
    """Eqs. (26c)-(26e) (as corrected in docs/seed_conventions.md): R, S, T from H and K.

    R = b^α_β b^β_α = 4H² − 2K = k1² + k2²
    S = 2H(4H² − 3K) = k1³ + k2³
    T = k1⁴ + k2⁴ = R² − 2K²
    (H = (k1 + k2)/2 and K = k1 k2 with the seed's outward-normal sign convention.)
    """
    h_, k_ = _arr(H), _arr(K)
    R = 4 * h_**2 - 2 * k_
    return {
        "R": _out(R),
        "S": _out(2 * h_ * (4 * h_**2 - 3 * k_)),
        "T": _out(R**2 - 2 * k_**2),
    }


def local_coefficients(
    H: ArrayLike,
    K: ArrayLike,
    gamma_bar: ArrayLike,
    nu: ArrayLike,
    a_tilde: ArrayLike,
    a2_tilde: ArrayLike,
    sigma_e: ArrayLike,
    c_tilde: ArrayLike,
    Es_over_Ef: ArrayLike,
    *,
    R: ArrayLike | None = None,
    S: ArrayLike | None = None,
    T: ArrayLike | None = None,
    laplace_R: ArrayLike = 0.0,
) -> dict[str, FloatOrArray]:
    """Eq. (33c) in units h = 1: γ0, γ2, a, b, c from the local curvature.

    γ0 = γ̄(1+ν) + R/6
    γ2 = 1/12
    a  = (1 − ν + γ̄ + νγ̄) R + 4νH² + (R² − ΔR)/12 + (Es/Ef)(1−ν²) ã + ã2 Σe
    b  = −(3/2) [(1−ν) S + 2ν H R]
    c  = (1/2) [(1−ν) T + ν R²] + 2 (Es/Ef)(1−ν²) c̃

    H, K are the mean and Gaussian curvature (outward normal, docs/seed_conventions.md),
    in units 1/h;
    R, S, T default to Eqs. (26c-e) from H and K (``curvature_invariants``); ΔR is the
    Laplace–Beltrami of the field R (zero where R is constant, as on the sphere).

    Reading: the print of (33c) is consistent. On the sphere (H = −1/R, K = 1/R²,
    R = 2/R², S = −2/R³, T = 2/R⁴, Eq. 36) it reduces exactly to Eq. (38), hence with
    R = 1/κ to Eq. (44); the curvature-dependent parts of a and b are what produce
    2(1+γ̄)(1+ν)κ² + κ⁴/3 and 3(1+ν)κ³. Only the units of c̃ need care: Eq. (31) has
    c̃ u⁴/h³, so in physical units the c̃-term of c carries 1/h³ (the print omits it);
    with h = 1, as here, that makes no difference.
    """
    n = _check_nu(nu)
    r = _check_positive("Es_over_Ef", Es_over_Ef)
    h_, k_ = _arr(H), _arr(K)
    inv = curvature_invariants(h_, k_)
    R_ = _arr(inv["R"] if R is None else R)
    S_ = _arr(inv["S"] if S is None else S)
    T_ = _arr(inv["T"] if T is None else T)
    g = _arr(gamma_bar)
    sub = r * (1 - n**2)
    gamma0 = g * (1 + n) + R_ / 6
    a = (
        (1 - n + g + n * g) * R_
        + 4 * n * h_**2
        + (R_**2 - _arr(laplace_R)) / 12
        + sub * _arr(a_tilde)
        + _arr(a2_tilde) * _arr(sigma_e)
    )
    b = -1.5 * ((1 - n) * S_ + 2 * n * h_ * R_)
    c = 0.5 * ((1 - n) * T_ + n * R_**2) + 2 * sub * _arr(c_tilde)
    return {
        "gamma0": _out(gamma0),
        "gamma2": GAMMA2,
        "a": _out(a),
        "b": _out(b),
        "c": _out(c),
    }


# ------------------------------------------------------------------------ Eq. (45)
def to_physical(coefficients: Mapping[str, ArrayLike], h: float) -> dict[str, FloatOrArray]:
    """Eq. (45): dimensionless coefficients (units h = 1) -> physical units.

    γ0 -> h γ0, γ2 -> h³ γ2, a -> a/h, b -> b/h², c -> c/h³, Γ1 -> Γ1, Γ2 -> Γ2/h.
    The key a2_tilde (dimensionless in both systems) is copied; any other key raises
    ValueError.
    """
    h_ = float(_check_positive("h", h))
    out: dict[str, FloatOrArray] = {}
    for key, value in coefficients.items():
        if key in _H_POWER:
            out[key] = _out(_arr(value) * h_ ** _H_POWER[key])
        elif key in _H_INVARIANT:
            out[key] = _out(value)
        else:
            raise ValueError(f"unknown coefficient key {key!r} (expected {sorted(_H_POWER)})")
    return out


def to_dimensionless(coefficients: Mapping[str, ArrayLike], h: float) -> dict[str, FloatOrArray]:
    """Inverse of Eq. (45): physical coefficients -> units h = 1."""
    return to_physical(coefficients, 1.0 / float(_check_positive("h", h)))


def physical_length(x: ArrayLike, h: float) -> FloatOrArray:
    """Eq. (45): u -> h u (any length measured in units of h, e.g. u, λ, U_H)."""
    return _out(_arr(x) * float(_check_positive("h", h)))


def sphere_radius(kappa: ArrayLike, h: float) -> FloatOrArray:
    """Eq. (45) with Eq. (42): R = h/κ."""
    k = _check_kappa(kappa)
    _require("kappa", k, k > 0, "> 0 for a finite radius")
    return _out(float(_check_positive("h", h)) / k)


def physical_time(t: ArrayLike, h: float, mu: float) -> FloatOrArray:
    """Eq. (45): t -> μ h t, with μ = ρ(1−ν²)/(τ0 Ef) of Eq. (40b)."""
    return _out(_arr(t) * float(_check_positive("h", h)) * float(_check_positive("mu", mu)))


# ------------------------------------------------------------- onset, Eqs. (47)-(58)
def critical_wavenumber(gamma0: ArrayLike, gamma2: ArrayLike = GAMMA2) -> FloatOrArray:
    """Eq. (47a): k_c = sqrt(|γ0| / (2 γ2)) = sqrt(6|γ0|) for γ2 = 1/12."""
    g2 = _check_positive("gamma2", gamma2)
    return _out(np.sqrt(np.abs(_arr(gamma0)) / (2 * g2)))


def critical_wavelength(gamma0: ArrayLike, gamma2: ArrayLike = GAMMA2) -> FloatOrArray:
    """Eq. (47b): λ_c = 2π/k_c = 2π/sqrt(6|γ0|) (γ2 = 1/12), in units of h."""
    g0 = _check_nonzero("gamma0", gamma0)
    return _out(2 * np.pi / _arr(critical_wavenumber(g0, gamma2)))


def linear_growth_rate(
    k: ArrayLike, gamma0: ArrayLike, a: ArrayLike, gamma2: ArrayLike = GAMMA2
) -> FloatOrArray:
    """Growth rate of u = ε e^{ikx} in Eq. (43) linearised about u = 0, κ -> 0.

    σ(k) = −γ0 k² − γ2 k⁴ − a. Its maximum over k lies at k_c of Eq. (47a), where
    σ(k_c) = γ0²/(4γ2) − a, which vanishes at a = a_c of Eq. (54).
    """
    k_ = _arr(k)
    return _out(-_arr(gamma0) * k_**2 - _arr(gamma2) * k_**4 - _arr(a))


def elastic_wavelength(eta: ArrayLike) -> FloatOrArray:
    """Eq. (48): λ_el = 2π (Ef/(3Es))^{1/3} = 2π η^{−1/3} (units h = 1), η = 3Es/Ef."""
    e = _check_positive("eta", eta)
    return _out(2 * np.pi * e ** (-1 / 3))


def planar_gamma0(eta: ArrayLike) -> FloatOrArray:
    """Eq. (49): γ0 = −(1/6)(3Es/Ef)^{2/3} = −η^{2/3}/6 (from λ_c = λ_el)."""
    e = _check_positive("eta", eta)
    return _out(-(e ** (2 / 3)) / 6)


def planar_critical_strain(eta: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (50): γ̄_p = −(3Es/Ef)^{2/3} / (6(1+ν)) (Eq. 44 with κ -> 0 and Eq. 49)."""
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    return _out(-(e ** (2 / 3)) / (6 * (1 + n)))


def critical_stress(
    Ef: ArrayLike, eta: ArrayLike, nu: ArrayLike, k_sigma: ArrayLike = 1.5
) -> FloatOrArray:
    """Eqs. (51)/(52): σ_c = k_σ Ef γ̄_p/(1−ν) = −(k_σ/6) Ef/(1−ν²) (3Es/Ef)^{2/3}.

    In the units of Ef. With k_σ = 3/2 (default) it equals Eq. (53).
    """
    n = _check_nu(nu)
    return _out(-_arr(k_sigma) / 6 * _arr(Ef) / (1 - n**2) * _check_positive("eta", eta) ** (2 / 3))


def elastic_critical_stress(Ef: ArrayLike, eta: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (53): σ_c^el = −Ef/(4(1−ν²)) (3Es/Ef)^{2/3} (classical wrinkling)."""
    n = _check_nu(nu)
    return _out(-_arr(Ef) / (4 * (1 - n**2)) * _check_positive("eta", eta) ** (2 / 3))


def critical_a(gamma0: ArrayLike, gamma2: ArrayLike = GAMMA2) -> FloatOrArray:
    """Eq. (54): a_c = γ0²/(4γ2) = 3γ0² for γ2 = 1/12 (wrinkling needs a < a_c)."""
    g2 = _check_positive("gamma2", gamma2)
    return _out(_arr(gamma0) ** 2 / (4 * g2))


def planar_critical_a(eta: ArrayLike) -> FloatOrArray:
    """Eq. (54) with Eq. (49): a_c = (1/12)(3Es/Ef)^{4/3} = η^{4/3}/12."""
    return _out(_check_positive("eta", eta) ** (4 / 3) / 12)


def substrate_a_tilde(eta: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (55): ã = (3Es/Ef)^{1/3} / (4(1−ν²)), so that (Es/Ef)(1−ν²)ã = a_c (54)."""
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    return _out(e ** (1 / 3) / (4 * (1 - n**2)))


def curved_gamma0(kappa: ArrayLike, eta: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (57): γ0 = κ²/3 − (1/6) sqrt((3Es/Ef)^{4/3} + 24(1+ν)κ²).

    The negative root of the onset condition (56), γ0² = 4γ2 a_c(κ), with a from
    Eq. (44) at Σe = 0, ã from Eq. (55) and γ̄(1+ν) = γ0 − κ²/3 (the κ⁴/3 term of a
    cancels the κ⁴ terms exactly). κ = 0 gives Eq. (49); to O(κ²) it is Table I's γ0.
    """
    k = _check_kappa(kappa)
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    return _out(k**2 / 3 - np.sqrt(e ** (4 / 3) + 24 * (1 + n) * k**2) / 6)


def critical_strain(kappa: ArrayLike, eta: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (57) solved for the critical strain: γ̄ = (γ0 − κ²/3)/(1+ν) (Eq. 44).

    γ̄ = −sqrt(η^{4/3} + 24(1+ν)κ²) / (6(1+ν)), exact in κ within the model.
    """
    k = _check_kappa(kappa)
    n = _check_nu(nu)
    return _out((_arr(curved_gamma0(k, eta, n)) - k**2 / 3) / (1 + n))


def critical_strain_ratio(kappa: ArrayLike, eta: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (58): γ̄/γ̄_p = 1 + 12κ²(1+ν)(Ef/(3Es))^{4/3}, the expansion of (57) in κ²."""
    k = _check_kappa(kappa)
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    return _out(1 + 12 * k**2 * (1 + n) * e ** (-4 / 3))


# --------------------------------------------------- SH reduction, Eqs. (59)-(74)
def swift_hohenberg_coefficients(
    *,
    gamma0: ArrayLike,
    gamma2: ArrayLike = GAMMA2,
    a: ArrayLike = 0.0,
    b: ArrayLike = 0.0,
    c: ArrayLike = 0.0,
    Gamma1: ArrayLike = 0.0,
    Gamma2: ArrayLike = 0.0,
    reduction: str = "averaged",
) -> dict[str, FloatOrArray]:
    """Eqs. (63a,b) and (64): the standard SH equation that approximates Eq. (43).

    Keyword-only, in the canonical order of Eq. (43)'s coefficients (γ0, γ2, a, b, c,
    Γ1, Γ2), as :func:`normal_form` and the models take them.

    ∂t u = γ0Δu − γ2Δ²u − a u − (b + q Γ1 k_c²) u² − (c + r Γ2 k_c²) u³        (64)

    with k_c² = |γ0|/(2γ2) and (q, r) = ``REDUCTIONS[reduction]``:

    * ``"averaged"`` (the seed, q = 1, r = 1/2): the wavelength averages of a plane wave,
      Γ1[(∇u)² + 2uΔu] ≈ −Γ1 k_c² u² (63a), Γ2[u(∇u)² + u²Δu] ≈ −½ Γ2 k_c² u³ (63b).
    * ``"triad"`` (q = 3/2, r = 2/3): the resonant-triad (Galerkin) projection onto the
      hexagon modes u = Σ_j (A_j e^{ik_j·x} + c.c.), |k_j| = k_c, k1 + k2 + k3 = 0
      (so k_i·k_j = −k_c²/2), of Eq. (71). The e^{ik1·x} components are
      u² → 2Ā2Ā3;  (∇u)² → 2(−ik2)·(−ik3)Ā2Ā3 = −2 k2·k3 Ā2Ā3 = k_c² Ā2Ā3, i.e.
      (∇u)² ≡ (k_c²/2) u²;  2uΔu = −2k_c² u² exactly on |k| = k_c; so
      Γ1[(∇u)² + 2uΔu] ≡ (½ − 2) Γ1 k_c² u² = −(3/2) Γ1 k_c² u².
      Cubic: u²Δu = −k_c² u³ exactly; u(∇u)² gives k_c²A1|A1|² against 3A1|A1|² from u³
      (self term) and 2k_c²A1|Aj|² against 6A1|Aj|² (cross term, any angle): both
      u(∇u)² ≡ (k_c²/3) u³, so Γ2[u(∇u)² + u²Δu] ≡ −(2/3) Γ2 k_c² u³.
      Self and cross terms keep the SH ratio 1 : 2, so the three-mode (triad and plane
      wave) Galerkin equations of Eq. (43) are exactly those of Eq. (64) with these
      coefficients: the hexagon amplitude (72) and the stability bounds (75) hold with
      them (the projected rate of Eq. 43 vanishes at (72) to 1e-17,
      tests/test_models_normal_form.py). The harmonics, which neither keeps, make the
      rest of the difference to a run of Eq. (43): its k_c amplitude is (72) with the
      triad B to 0.4 % at R = 80 h and 5 % at R = 40 h (the seed's B: 10 % and 23 %).
      Relative to the seed the Γ1 term is ×3/2 and the Γ2 term ×4/3
      (``docs/seed_conventions.md``).

    Returns gamma0, gamma2, a, quadratic = b + qΓ1k_c², cubic = c + rΓ2k_c².
    """
    q, r = _reduction(reduction)
    kc2 = _arr(critical_wavenumber(gamma0, gamma2)) ** 2
    return {
        "gamma0": _out(gamma0),
        "gamma2": _out(gamma2),
        "a": _out(a),
        "quadratic": _out(_arr(b) + q * _arr(Gamma1) * kc2),
        "cubic": _out(_arr(c) + r * _arr(Gamma2) * kc2),
    }


def u_star(
    gamma0: ArrayLike,
    c: ArrayLike,
    Gamma2: ArrayLike,
    gamma2: ArrayLike = GAMMA2,
    *,
    reduction: str = "averaged",
) -> FloatOrArray:
    """Eq. (66): u* = sqrt(γ0² / (4γ2 (c + Γ2 k_c²/2))) = sqrt(γ0² / (c/3 + Γ2|γ0|)).

    The second form holds for γ2 = 1/12. φ = u/u* in the normal form (65). With
    ``reduction="triad"`` the cubic coefficient is c + (2/3)Γ2k_c²
    (:func:`swift_hohenberg_coefficients`).
    """
    g0 = _check_nonzero("gamma0", gamma0)
    g2 = _check_positive("gamma2", gamma2)
    sh = swift_hohenberg_coefficients(gamma0=g0, gamma2=g2, c=c, Gamma2=Gamma2, reduction=reduction)
    cubic = _arr(sh["cubic"])
    _require("c", cubic, cubic > 0, "such that the cubic coefficient c + r*Gamma2*k_c**2 > 0")
    return _out(np.sqrt(g0**2 / (4 * g2 * cubic)))


def normal_form_A(a: ArrayLike, gamma0: ArrayLike, gamma2: ArrayLike = GAMMA2) -> FloatOrArray:
    """Eq. (66): A = a/a_c = 4aγ2/γ0² = a/(3γ0²) for γ2 = 1/12.

    Reading: the print continues "= 3a/γ0²"; with γ2 = 1/12, 4γ2 = 1/3, so the correct
    last form is a/(3γ0²) (consistent with a_c = 3γ0² of Eq. 54 and with A ≈ 0.79 for
    Fig. S1). A does not depend on the reduction of the Γ terms.
    """
    g0 = _check_nonzero("gamma0", gamma0)
    return _out(_arr(a) / _arr(critical_a(g0, gamma2)))


def normal_form_B(
    gamma0: ArrayLike,
    b: ArrayLike,
    c: ArrayLike,
    Gamma1: ArrayLike,
    Gamma2: ArrayLike,
    gamma2: ArrayLike = GAMMA2,
    *,
    reduction: str = "averaged",
) -> FloatOrArray:
    """Eq. (66): B = 2(b + Γ1k_c²)/sqrt((γ0²/γ2)(c + Γ2k_c²/2)) = u*(b/3 + 2|γ0|Γ1)/γ0².

    Equivalently B = 4γ2 u* (b + Γ1 k_c²)/γ0²; the last form holds for γ2 = 1/12.
    ``reduction="triad"`` (the resonant-triad projection, :func:`swift_hohenberg_coefficients`):

        B = 4γ2 u* (b + (3/2)Γ1k_c²)/γ0² = u*(b/3 + 3|γ0|Γ1)/γ0²,
        u* = sqrt(γ0²/(4γ2(c + (2/3)Γ2k_c²))) = sqrt(γ0²/(c/3 + (4/3)Γ2|γ0|)),

    which is 3/2 × the seed's B to leading order in κ (Γ2 = O(κ²) only moves u*).
    """
    g0 = _check_nonzero("gamma0", gamma0)
    g2 = _check_positive("gamma2", gamma2)
    sh = swift_hohenberg_coefficients(
        gamma0=g0, gamma2=g2, b=b, c=c, Gamma1=Gamma1, Gamma2=Gamma2, reduction=reduction
    )
    us = _arr(u_star(g0, c, Gamma2, g2, reduction=reduction))
    return _out(4 * g2 * us * _arr(sh["quadratic"]) / g0**2)


def normal_form(
    *,
    gamma0: ArrayLike,
    gamma2: ArrayLike = GAMMA2,
    a: ArrayLike = 0.0,
    b: ArrayLike = 0.0,
    c: ArrayLike = 0.0,
    Gamma1: ArrayLike = 0.0,
    Gamma2: ArrayLike = 0.0,
    reduction: str = "averaged",
) -> dict[str, FloatOrArray]:
    """Eq. (66): the rescaling of the SH equation (64) to the normal form (65).

    Keyword-only, in the canonical order of Eq. (43)'s coefficients (γ0, γ2, a, b, c,
    Γ1, Γ2); ``reduction`` picks the SH equation (64): the seed's averages ("averaged")
    or the resonant-triad projection ("triad", see :func:`swift_hohenberg_coefficients`).

    ∂_T φ = −2Δ_X φ − Δ_X² φ − A φ − B φ² − φ³                                 (65)
    with φ = u/u*, Δ_X = Δ/k_c² (X = k_c x), T = γ0² t/(4γ2) = 3γ0² t, and
    u* = sqrt(γ0²/(4γ2 cubic)), A = a/a_c = 4aγ2/γ0², B = 4γ2 u* quadratic/γ0²
    (seed: quadratic = b + Γ1k_c², cubic = c + Γ2k_c²/2).

    Readings: (i) the print has T = 4γ2 t/γ0² = t/(3γ0²); substituting u = u*φ and
    Δ = k_c² Δ_X into (64) gives ∂_t u = u* γ0²/(4γ2) [...] with the bracket (65), so
    the time scale is T = γ0² t/(4γ2) (the printed ratio is upside down; it does not
    affect A, B, u* or any steady state). (ii) A = a/(3γ0²), not 3a/γ0² (see
    ``normal_form_A``). Returns A, B, u_star, k_c, time_scale (dT/dt = γ0²/(4γ2)).
    """
    g0 = _check_nonzero("gamma0", gamma0)
    g2 = _check_positive("gamma2", gamma2)
    return {
        "A": normal_form_A(a, g0, g2),
        "B": normal_form_B(g0, b, c, Gamma1, Gamma2, g2, reduction=reduction),
        "u_star": u_star(g0, c, Gamma2, g2, reduction=reduction),
        "k_c": critical_wavenumber(g0, g2),
        "time_scale": _out(g0**2 / (4 * g2)),
    }


def normal_form_rate(
    phi: ArrayLike,
    laplace_phi: ArrayLike,
    bilaplace_phi: ArrayLike,
    A: ArrayLike,
    B: ArrayLike,
) -> FloatOrArray:
    """Eq. (65): ∂_T φ = −2Δ_X φ − Δ_X² φ − Aφ − Bφ² − φ³ (derivatives in X = k_c x)."""
    p = _arr(phi)
    return _out(-2 * _arr(laplace_phi) - _arr(bilaplace_phi) - _arr(A) * p - _arr(B) * p**2 - p**3)


def classical_plane_wave_amplitude(sigma_e: ArrayLike) -> FloatOrArray:
    """Eq. (67): A_el = sqrt(Σe) (planar wrinkling, units of h); NaN for Σe < 0."""
    return _out(_sqrt_or_nan(_arr(sigma_e)))


def plane_wave_amplitude(u_star_: ArrayLike, A: ArrayLike) -> FloatOrArray:
    """Eq. (68): amplitude of u = A cos(k_c x) in Eq. (64): (2/√3) u* sqrt(1 − A).

    NaN for A > 1 (no plane-wave branch).
    """
    return _out(2 / np.sqrt(3) * _arr(u_star_) * _sqrt_or_nan(1 - _arr(A)))


def normal_form_A_from_excess_stress(sigma_e: ArrayLike, u_star_: ArrayLike) -> FloatOrArray:
    """Eq. (69): A = a/a_c = 1 − 3Σe/(4u*²) (Eq. 68 equated with Eq. 67)."""
    us = _check_positive("u_star", u_star_)
    return _out(1 - 3 * _arr(sigma_e) / (4 * us**2))


def excess_stress_from_normal_form(A: ArrayLike, u_star_: ArrayLike) -> FloatOrArray:
    """Eq. (69) inverted: Σe = 4u*²(1 − A)/3."""
    us = _check_positive("u_star", u_star_)
    return _out(4 * us**2 * (1 - _arr(A)) / 3)


def excess_stress_from_coefficients(
    a: ArrayLike,
    gamma0: ArrayLike,
    c: ArrayLike,
    kappa: ArrayLike,
    eta: ArrayLike,
    nu: ArrayLike,
) -> FloatOrArray:
    """Table I's a(Σe) inverted: Σe = [a − η^{4/3}/12 − (6(1+ν) − η^{2/3})κ²/3] / ã2.

    ã2 = −η^{4/3}(c + 3|γ0|Γ2)/(48γ0²) is evaluated with the given γ0 and c (which may
    be a scene's printed values rather than Table I's) and Γ2 = (1+ν)κ²/2. Differs from
    ``excess_stress_from_normal_form`` by O(κ²) unless γ0 is Table I's: Table I keeps
    the κ² terms of a but Eq. (69) uses a_c = 3γ0².
    """
    k = _check_kappa(kappa)
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    a0 = e ** (4 / 3) / 12 + (6 * (1 + n) - e ** (2 / 3)) * k**2 / 3
    a2 = _arr(table1_a2_tilde(gamma0, c, (1 + n) * k**2 / 2, e))
    return _out((_arr(a) - a0) / a2)


def a2_tilde(
    u_star_: ArrayLike,
    eta: ArrayLike,
    matching: str = "plane-wave",
    nu: ArrayLike | None = None,
    gamma2: ArrayLike = GAMMA2,
) -> FloatOrArray:
    """Eq. (70) or the hexagon alternative from Eq. (74), with a_c = η^{4/3}/12 (54).

    matching="plane-wave" (the seed's choice, Eq. 70): ã2 = −3γ2 η^{4/3} / (4u*²).
    matching="hexagon" (Eqs. 74 with 44, 54): ã2 = −15γ2 η^{4/3} / ((11+6ν−5ν²) u*²),
    which needs ``nu``.
    """
    us = _check_positive("u_star", u_star_)
    e43 = _check_positive("eta", eta) ** (4 / 3)
    g2 = _check_positive("gamma2", gamma2)
    if matching == "plane-wave":
        return _out(-3 * g2 * e43 / (4 * us**2))
    if matching == "hexagon":
        if nu is None:
            raise ValueError("nu is required for matching='hexagon', got nu=None")
        n = _check_nu(nu)
        return _out(-15 * g2 * e43 / ((11 + 6 * n - 5 * n**2) * us**2))
    raise ValueError(f"matching must be 'plane-wave' or 'hexagon', got matching={matching!r}")


def hexagon_field(x: ArrayLike, y: ArrayLike, amplitude: ArrayLike, k_c: ArrayLike) -> FloatOrArray:
    """Eq. (71): u_H = A [cos(k_c x) + 2 cos(k_c x/2) cos(√3 k_c y/2)].

    Its maximum is 3A (at the origin) and its minimum −3A/2, so max − min = 9A/2 (79).
    """
    kx = _arr(k_c) * _arr(x)
    ky = _arr(k_c) * _arr(y)
    return _out(_arr(amplitude) * (np.cos(kx) + 2 * np.cos(kx / 2) * np.cos(np.sqrt(3) * ky / 2)))


def hexagon_amplitude(B: ArrayLike, u_star_: ArrayLike, A: ArrayLike) -> FloatOrArray:
    """Eq. (72): A_H = (2/15) [B u* + sqrt((B u*)² + 15 u*² (1 − A))].

    NaN where the square root has no real value (no hexagon branch).
    """
    bu = _arr(B) * _arr(u_star_)
    return _out(2 / 15 * (bu + _sqrt_or_nan(bu**2 + 15 * _arr(u_star_) ** 2 * (1 - _arr(A)))))


def classical_hexagon_amplitude(sigma_e: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (73): A_el = 2 sqrt(Σe) / sqrt(11 + 6ν − 5ν²) (planar hexagons)."""
    n = _check_nu(nu)
    return _out(2 * _sqrt_or_nan(_arr(sigma_e)) / np.sqrt(11 + 6 * n - 5 * n**2))


def normal_form_A_hexagon_matching(
    sigma_e: ArrayLike, u_star_: ArrayLike, nu: ArrayLike
) -> FloatOrArray:
    """Eq. (74): A = 1 − 15Σe/((11 + 6ν − 5ν²) u*²) (Eq. 72 at B = 0 equal to 73)."""
    us = _check_positive("u_star", u_star_)
    n = _check_nu(nu)
    return _out(1 - 15 * _arr(sigma_e) / ((11 + 6 * n - 5 * n**2) * us**2))


# ----------------------------------------------- phase diagram, Eqs. (75)-(82)
def normal_form_phase_boundaries(B: ArrayLike) -> dict[str, FloatOrArray]:
    """Eq. (75): the bounds on 1 − A that separate the phases of the normal form (65).

    flat: 1−A ≤ 0; hexagons: −B²/15 < 1−A < 4B²/3; bistable: 4B²/3 < 1−A < 16B²/3;
    labyrinths: 16B²/3 < 1−A. Returns hexagon_lower = −B²/15, hexagon_bistable = 4B²/3,
    bistable_labyrinth = 16B²/3.
    """
    b2 = _arr(B) ** 2
    return {
        "hexagon_lower": _out(-b2 / 15),
        "hexagon_bistable": _out(4 * b2 / 3),
        "bistable_labyrinth": _out(16 * b2 / 3),
    }


def _classify(x: np.ndarray, low: np.ndarray, high: np.ndarray) -> str | np.ndarray:
    phase = np.select(
        [x <= 0, x < low, x <= high],
        [PHASES[0], PHASES[1], PHASES[2]],
        default=PHASES[3],
    )
    return str(phase) if phase.ndim == 0 else phase


def predicted_phase_normal_form(A: ArrayLike, B: ArrayLike) -> str | np.ndarray:
    """Eq. (75): phase of the normal form (65) at (A, B).

    "flat" for 1−A ≤ 0, "hexagons" for 0 < 1−A < 4B²/3, "bistable" for
    4B²/3 ≤ 1−A ≤ 16B²/3, "labyrinths" above. The overlap of (75a) and (75b) at
    −B²/15 < 1−A ≤ 0 (subcritical hexagons) is reported as "flat", the state from which
    the system starts; see ``stable_states``. Returns a str, or an array of str.
    """
    x = 1 - _arr(A)
    bounds = normal_form_phase_boundaries(B)
    return _classify(x, _arr(bounds["hexagon_bistable"]), _arr(bounds["bistable_labyrinth"]))


def rho(c1: ArrayLike = C1) -> FloatOrArray:
    """Eqs. (76e) with (77): ρ = 1/c1² (≈ 2829 for c1 = 0.0188)."""
    return _out(1 / _check_positive("c1", c1) ** 2)


def rho_from_c_tilde(eta: ArrayLike, nu: ArrayLike, c_tilde: ArrayLike) -> FloatOrArray:
    """Eq. (76e): ρ = 1 / [η^{1/3} (1−ν) c̃]²."""
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    return _out(1 / (e ** (1 / 3) * (1 - n) * _check_positive("c_tilde", c_tilde)) ** 2)


def c_tilde_from_c1(c1: ArrayLike, eta: ArrayLike, nu: ArrayLike) -> FloatOrArray:
    """Eq. (77): c̃ = c1 / ((1−ν) η^{1/3}), which makes ρ = 1/c1² independent of η, ν."""
    e = _check_positive("eta", eta)
    n = _check_nu(nu)
    return _out(_check_positive("c1", c1) / ((1 - n) * e ** (1 / 3)))


def phase_boundaries(
    kappa: ArrayLike, c1: ArrayLike = C1, *, reduction: str = "averaged"
) -> dict[str, FloatOrArray]:
    """Eq. (76): the phase boundaries in Σe, to leading order in κ, with ρ = 1/c1².

    hexagon_lower = −ρκ²/20 (= −δΣe, Eq. 82), hexagon_bistable = ρκ²,
    bistable_labyrinth = 4ρκ². They follow from Eq. (75), 1−A = B² × {−1/15, 4/3, 16/3},
    with 1−A = 3Σe/(4u*²) (69) and B u* ≈ 3κ/(4c1) (81): Σe = (4/3)(B u*)² × {−1/15,
    4/3, 16/3}. ``reduction="triad"`` uses the B of the resonant-triad projection,
    B u* ≈ 9κ/(8c1), and gives 9/4 × these (:func:`projected_phase_boundaries`).
    """
    k = _check_kappa(kappa)
    bu = _arr(b_u_star_leading_order(k, c1, reduction=reduction))
    bounds = normal_form_phase_boundaries(bu)  # (75) in units of u*²: 1−A = c_i (B u*)²/u*²
    return {key: _out(4 / 3 * _arr(value)) for key, value in bounds.items()}


def projected_phase_boundaries(*, kappa: ArrayLike, c1: ArrayLike = C1) -> dict[str, FloatOrArray]:
    """Eq. (76) with the resonant-triad B: −9ρκ²/80, 9ρκ²/4, 9ρκ² (ρ = 1/c1²).

    The projection of Γ1[(∇u)² + 2uΔu] onto the hexagon triad gives the quadratic
    coefficient b + (3/2)Γ1k_c² where the seed's average (63a) gives b + Γ1k_c²
    (:func:`swift_hohenberg_coefficients`), so B u* ≈ 9κ/(8c1) instead of 3κ/(4c1) (81),
    and every boundary (4/3)(Bu*)² × {−1/15, 4/3, 16/3} moves by (3/2)² = 9/4:
    hexagon_lower = −9ρκ²/80, hexagon_bistable = 9ρκ²/4, bistable_labyrinth = 9ρκ².
    Σe keeps the meaning of Table I (its a(Σe), matched by Eq. 70); only B changes.
    """
    return phase_boundaries(kappa, c1, reduction="triad")


def excess_stress_phase_boundaries(
    *,
    kappa: ArrayLike,
    eta: ArrayLike,
    nu: ArrayLike = 0.5,
    c1: ArrayLike = C1,
    reduction: str = "averaged",
) -> dict[str, FloatOrArray]:
    """Eq. (75) in Σe with Table I's coefficients, not expanded in κ.

    B (and u*) of Eq. (66) from Table I at (κ, η, ν, c1) (they do not depend on Σe),
    with the seed's averages (``"averaged"``) or the resonant-triad projection
    (``"triad"``, :func:`swift_hohenberg_coefficients`); the bounds 1−A = B² × {−1/15,
    4/3, 16/3} of Eq. (75); and the Σe at which Table I's a(Σe) gives A = a/a_c there
    (:func:`excess_stress_from_coefficients`). As κ → 0 they tend to
    :func:`phase_boundaries` (Eq. 76) and :func:`projected_phase_boundaries`.
    Returns hexagon_lower, hexagon_bistable, bistable_labyrinth.
    """
    t = table1(kappa, eta, nu, c1, 0.0)
    eq43 = {key: t[key] for key in ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")}
    B = normal_form(**eq43, reduction=reduction)["B"]
    a_c = _arr(critical_a(t["gamma0"], t["gamma2"]))
    return {
        key: excess_stress_from_coefficients(
            (1 - _arr(bound)) * a_c, t["gamma0"], t["c"], kappa, eta, nu
        )
        for key, bound in normal_form_phase_boundaries(B).items()
    }


def predicted_phase(
    kappa: ArrayLike, sigma_e: ArrayLike, c1: ArrayLike = C1, *, reduction: str = "averaged"
) -> str | np.ndarray:
    """Eq. (76): wrinkling phase at curvature κ = h/R and excess stress Σe, ρ = 1/c1².

    "flat"        Σe ≤ 0                   (76a)
    "hexagons"    0 < Σe < ρκ²             (76b)
    "bistable"    ρκ² ≤ Σe ≤ 4ρκ²          (76c)
    "labyrinths"  Σe > 4ρκ²                (76d)

    Names: (76b) extends hexagons down to −ρκ²/20, overlapping (76a); on that overlap
    both states are stable (the subcritical hysteresis of Eq. 82) and the unwrinkled
    state is returned. "bistable" means hexagons and labyrinths are both stable:
    hexagons formed at lower Σe stay stable up to 4ρκ², labyrinths formed at higher Σe
    stay stable down to ρκ² (see ``stable_states``). For example κ = 1/80, Σe = 0.6
    (Fig. S1) lies between ρκ² ≈ 0.44 and 4ρκ² ≈ 1.77 and is "bistable" by Eq. (76),
    a region in which the hexagons of Fig. S1 are stable. At κ = 0 every Σe > 0 is
    "labyrinths". ``reduction="triad"``: the boundaries of
    :func:`projected_phase_boundaries` (9/4 × those above).
    Returns a str for scalar input, an array of str otherwise.
    """
    k = _check_kappa(kappa)
    s = _arr(sigma_e)
    bounds = phase_boundaries(k, c1, reduction=reduction)
    return _classify(s, _arr(bounds["hexagon_bistable"]), _arr(bounds["bistable_labyrinth"]))


def stable_states(
    kappa: float, sigma_e: float, c1: float = C1, *, reduction: str = "averaged"
) -> tuple[str, ...]:
    """The states stable at (κ, Σe) by Eq. (76) with the hysteresis of Eq. (82).

    flat: Σe ≤ 0; hexagons: −ρκ²/20 < Σe < 4ρκ² (κ > 0); labyrinths: Σe > ρκ².
    E.g. ("flat", "hexagons") for −δΣe < Σe ≤ 0 and ("hexagons", "labyrinths") in the
    bistable phase. ``reduction="triad"``: the boundaries of
    :func:`projected_phase_boundaries`. Scalars only.
    """
    if np.ndim(kappa) or np.ndim(sigma_e) or np.ndim(c1):
        raise ValueError(f"stable_states takes scalars, got kappa={kappa!r}, sigma_e={sigma_e!r}")
    bounds = phase_boundaries(kappa, c1, reduction=reduction)
    s = float(sigma_e)
    states = []
    if s <= 0:
        states.append("flat")
    if bounds["hexagon_lower"] < s < bounds["bistable_labyrinth"]:
        states.append("hexagons")
    if s > bounds["hexagon_bistable"] and s > 0:
        states.append("labyrinths")
    return tuple(states)


def hexagon_amplitude_from_excess_stress(sigma_e: ArrayLike, B_u_star: ArrayLike) -> FloatOrArray:
    """Eq. (78): A_H = (2/15) [B u* + sqrt((B u*)² + 45Σe/4)] (Eq. 72 with Eq. 69).

    NaN below Σe = −4(Bu*)²/45 (= −δΣe of Eq. 82 with Bu* of Eq. 81).
    """
    bu = _arr(B_u_star)
    return _out(2 / 15 * (bu + _sqrt_or_nan(bu**2 + 45 * _arr(sigma_e) / 4)))


def hexagon_peak_to_peak(amplitude: ArrayLike) -> FloatOrArray:
    """Eq. (79): U_H = max u_H − min u_H = 9A/2 (u_H of Eq. 71 spans −3A/2 to 3A)."""
    return _out(4.5 * _arr(amplitude))


def labyrinth_peak_to_peak(sigma_e: ArrayLike) -> FloatOrArray:
    """Eq. (80): U_L = max u_L − min u_L = 2 sqrt(Σe) (Eqs. 68, 69); NaN for Σe < 0."""
    return _out(2 * _sqrt_or_nan(_arr(sigma_e)))


def b_u_star_leading_order(
    kappa: ArrayLike, c1: ArrayLike = C1, *, reduction: str = "averaged"
) -> FloatOrArray:
    """Eq. (81): B u* ≈ 3κ/(4c1), to first order in κ with Table I's coefficients.

    From Eq. (66): B u* = 4γ2u*²(b + qΓ1k_c²)/γ0² ≈ qΓ1k_c²/c = 6qΓ1|γ0|/c with
    |γ0| = η^{2/3}/6, c = 2(1+ν)η^{2/3}c1/3, Γ1 = (1+ν)κ/2: B u* ≈ 3qκ/(4c1), where
    q = 1 for the seed's average (63a) and q = 3/2 for the resonant-triad projection
    (``reduction="triad"``: B u* ≈ 9κ/(8c1)).
    """
    q, _ = _reduction(reduction)
    return _out(3 * q * _check_kappa(kappa) / (4 * _check_positive("c1", c1)))


def hysteresis_shifts(kappa: ArrayLike, c1: ArrayLike = C1) -> dict[str, FloatOrArray]:
    """Eq. (82): δΣe = κ²/(20c1²), δU_H = 9κ/(10c1).

    δΣe is where the root of Eq. (78) vanishes (Σe = −4(Bu*)²/45 with Eq. 81) and
    δU_H = U_H(Σe = 0) = (9/2)(4/15)Bu* with Eq. (81). Returns sigma_e and U_H.
    """
    k = _check_kappa(kappa)
    c1_ = _check_positive("c1", c1)
    return {"sigma_e": _out(k**2 / (20 * c1_**2)), "U_H": _out(9 * k / (10 * c1_))}
