"""The Swift–Hohenberg reduction of Eq. (43): Eq. (64) and its normal form (65).

Replacing the Γ terms by their one-mode values (Eq. 63), Γ1[(∇u)² + 2uΔu] ≈ −Γ1k_c²u²
and Γ2[u(∇u)² + u²Δu] ≈ −½Γ2k_c²u³, turns Eq. (43) into the Swift–Hohenberg equation

    ∂t u = γ0Δu − γ2Δ²u − au − (b + Γ1k_c²)u² − (c + Γ2k_c²/2)u³,         (64)

and with u = u*φ, X = k_c x, T = γ0²t/(4γ2) into the normal form

    ∂_T φ = −2Δ_Xφ − Δ_X²φ − Aφ − Bφ² − φ³,                               (65)

the gradient flow of E = ∫[−(∇φ)² + ½(Δφ)² + A/2 φ² + B/3 φ³ + φ⁴/4]. Both are Eq. (43)
with other coefficients and Γ1 = Γ2 = 0, so they reuse :class:`SphereWrinklingPDE`;
A, B, u*, k_c come from :func:`sandbox.theory.normal_form` (Eq. 66).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from sandbox import theory

from .coefficients import Coefficients, coefficient
from .eq43 import Eq43Coefficients, SphereWrinklingPDE


def swift_hohenberg_pde(**coefficients: float) -> SphereWrinklingPDE:
    """Eq. (64): the SH equation approximating Eq. (43) with these coefficients
    (keywords of :class:`~sandbox.models.eq43.Eq43Coefficients`)."""
    eq43 = Eq43Coefficients(**coefficients)
    sh = theory.swift_hohenberg_coefficients(**eq43.as_dict())
    return SphereWrinklingPDE(eq43.gamma0, eq43.gamma2, eq43.a, b=sh["quadratic"], c=sh["cubic"])


@dataclass(frozen=True, kw_only=True)
class NormalFormCoefficients(Coefficients):
    """Coefficients of the normal form (65) (lengths in units of 1/k_c)."""

    A: float = coefficient(doc="reduced linear coefficient a/a_c (flat state stable for A > 1)")
    B: float = coefficient(doc="reduced quadratic coefficient (B > 0: hexagons of dimples)")


class NormalFormPDE(SphereWrinklingPDE):
    """Eq. (65): ∂_T φ = −2Δ_Xφ − Δ_X²φ − Aφ − Bφ² − φ³, lengths in units of 1/k_c.

    Args:
        A: the reduced linear coefficient a/a_c (flat state stable for A > 1).
        B: the reduced quadratic coefficient (B > 0 selects hexagons of dimples).
    """

    equation: ClassVar[str] = "normal-form"
    Coefficients: ClassVar[type[Coefficients]] = NormalFormCoefficients
    takes_table1: ClassVar[bool] = False

    def __init__(self, A: float, B: float):
        self._normal_form = NormalFormCoefficients(A=A, B=B)
        super().__init__(gamma0=-2.0, gamma2=1.0, a=A, b=B, c=1.0)
        self.A, self.B = self.a, self.b

    @classmethod
    def build(cls, coefficients: Coefficients, geometry: Any) -> NormalFormPDE:
        return cls(**coefficients.as_dict())

    @classmethod
    def pattern_wavelength(cls, coefficients: Coefficients) -> float:
        """2π: lengths are in units of 1/k_c."""
        return 2 * math.pi

    @classmethod
    def nonlinearity(cls, coefficients: Coefficients, geometry: Any) -> float:
        """|B| itself."""
        return abs(coefficients.B)

    @property
    def coefficients(self) -> NormalFormCoefficients:
        return self._normal_form

    @property
    def parameters(self) -> dict[str, float]:
        """``NormalFormPDE(**parameters)`` is a copy."""
        return {"A": self.A, "B": self.B}

    def __repr__(self) -> str:
        return f"{type(self).__name__}(A={self.A!r}, B={self.B!r})"

    @classmethod
    def from_coefficients(cls, **coefficients: float) -> tuple[NormalFormPDE, dict[str, float]]:
        """The normal form of Eq. (43) with these coefficients (keywords of
        :class:`~sandbox.models.eq43.Eq43Coefficients`) and its scales (Eq. 66).

        Returns the model and a dict with ``u_star`` (u = u*φ), ``k_c`` (X = k_c x) and
        ``time_scale`` (dT/dt = γ0²/(4γ2)).
        """
        nf = theory.normal_form(**Eq43Coefficients(**coefficients).as_dict())
        scales = {key: float(nf[key]) for key in ("u_star", "k_c", "time_scale")}
        return cls(float(nf["A"]), float(nf["B"])), scales
