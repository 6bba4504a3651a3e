"""Exponential time differencing: L exactly, N by Runge–Kutta stages (Cox & Matthews 2002).

With λ the eigenvalues of L in a diagonal basis, E = e^{hλ}, φ_k = φ_k(hλ) (see
:mod:`.phi`) and N_x = N(x):

- ``etd1``:   u' = E u + h φ1 N_u                                          (order 1)
- ``etdrk2``: a = E u + h φ1 N_u;  u' = a + h φ2 (N_a − N_u)                (order 2)
  (N_a at the step's end t + h)
  The correction h φ2 (N_a − N_u) is the difference to ETD1: the embedded error
  estimate of ``adaptive=True``.
- ``etdrk4``: E2 = e^{hλ/2}, q = (h/2) φ1(hλ/2)
    a = E2 u + q N_u,  b = E2 u + q N_a,  c = E2 a + q (2N_b − N_u),
    u' = E u + h [f1 N_u + 2 f2 (N_a + N_b) + f3 N_c]                      (order 4)
  with f1 = φ1 − 3φ2 + 4φ3, f2 = φ2 − 2φ3, f3 = 4φ3 − φ2 (Kassam & Trefethen 2005);
  N_a, N_b at t + h/2, N_c at t + h.

For a time-dependent N(u, t) (ramped coefficients, :mod:`sandbox.models.ramp`) each
stage's N is evaluated at that stage's time, so the orders above hold for it too.

A linear problem (N = 0) is solved exactly at any dt.
"""

from __future__ import annotations

from typing import ClassVar

import numba as nb
import numpy as np

from .base import Array, StiffSolver
from .phi import phi


@nb.njit(cache=True)
def _exponential_euler(e, phi1, coefficients, n_u, out):  # pragma: no cover - compiled
    """out = e c + φ1 N for real e, φ1 and complex c, N (flat arrays), in one pass: the
    products of a real and a complex number, as numpy forms them, bit for bit."""
    for k in range(out.size):
        c, n = coefficients[k], n_u[k]
        out[k] = complex(
            e[k] * c.real + phi1[k] * n.real,
            e[k] * c.imag + phi1[k] * n.imag,
        )


def exponential_euler(e: Array, phi1: Array, coefficients: Array, n_u: Array) -> Array:
    """e c + φ1 N (the ETD1 update; real e, φ1 per coefficient)."""
    coefficients, n_u = np.asarray(coefficients), np.asarray(n_u)
    if not (np.iscomplexobj(coefficients) and np.iscomplexobj(n_u)):
        return e * coefficients + phi1 * n_u  # real bases (finite volumes' eigenvectors)
    out = np.empty(coefficients.shape, dtype=complex)
    flat = (np.ascontiguousarray(a).reshape(-1) for a in (e, phi1, coefficients, n_u))
    _exponential_euler(*flat, out.reshape(-1))
    return out


class ETD1Solver(StiffSolver):
    """Exponential Euler (ETD1)."""

    name: ClassVar[str] = "etd1"
    order: ClassVar[int] = 1
    needs_diagonal: ClassVar[bool] = True

    def precompute(self, dt: float) -> dict[str, Array]:
        z = dt * self.linear_eigenvalues()
        return {"E": phi(z, 0), "phi1": dt * phi(z, 1)}

    def step(self, coefficients: Array, dt: float, n_u: Array) -> tuple[Array, None]:
        f = self.functions(dt)
        return exponential_euler(f["E"], f["phi1"], coefficients, n_u), None


class ETDRK2Solver(StiffSolver):
    """Second-order exponential Runge–Kutta (ETDRK2), adaptive with the ETD1 embedding."""

    name: ClassVar[str] = "etdrk2"
    order: ClassVar[int] = 2
    error_order: ClassVar[int] = 1  # the estimate is that of the embedded first-order step
    needs_diagonal: ClassVar[bool] = True
    supports_adaptive: ClassVar[bool] = True

    def precompute(self, dt: float) -> dict[str, Array]:
        z = dt * self.linear_eigenvalues()
        return {"E": phi(z, 0), "phi1": dt * phi(z, 1), "phi2": dt * phi(z, 2)}

    def step(self, coefficients: Array, dt: float, n_u: Array) -> tuple[Array, Array]:
        f = self.functions(dt)
        a = exponential_euler(f["E"], f["phi1"], coefficients, n_u)
        correction = f["phi2"] * (self.nonlinear(a, dt) - n_u)
        return a + correction, correction


class ETDRK4Solver(StiffSolver):
    """Fourth-order exponential Runge–Kutta (Cox–Matthews ETDRK4)."""

    name: ClassVar[str] = "etdrk4"
    order: ClassVar[int] = 4
    needs_diagonal: ClassVar[bool] = True

    def precompute(self, dt: float) -> dict[str, Array]:
        z = dt * self.linear_eigenvalues()
        phi1, phi2, phi3 = (phi(z, k) for k in (1, 2, 3))
        return {
            "E": phi(z, 0),
            "E2": phi(z / 2, 0),
            "q": dt / 2 * phi(z / 2, 1),
            "f1": dt * (phi1 - 3 * phi2 + 4 * phi3),
            "f2": dt * (phi2 - 2 * phi3),
            "f3": dt * (4 * phi3 - phi2),
        }

    def step(self, coefficients: Array, dt: float, n_u: Array) -> tuple[Array, None]:
        f = self.functions(dt)
        u = coefficients
        half = f["E2"] * u
        a = half + f["q"] * n_u
        n_a = self.nonlinear(a, dt / 2)
        b = half + f["q"] * n_a
        n_b = self.nonlinear(b, dt / 2)
        c = f["E2"] * a + f["q"] * (2 * n_b - n_u)
        n_c = self.nonlinear(c, dt)
        return f["E"] * u + f["f1"] * n_u + 2 * f["f2"] * (n_a + n_b) + f["f3"] * n_c, None
