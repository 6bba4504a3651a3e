"""An energy-stable, linearly stabilised semi-implicit scheme (``stabilized``).

The models are gradient flows of E(u) = ½⟨u, −L u⟩ + F(u). Split −L = P − Q with P, Q ≥ 0
polynomials of Δ (for μ ≤ 0 the eigenvalues of Δ, −L(μ) = γ2μ² − γ0μ + a):

    P = γ2Δ² − [γ0 > 0] γ0Δ + max(a, 0)   (convex part, implicit)
    Q = −[γ0 < 0] γ0Δ... i.e. Q = P + L ≥ 0  (concave part, explicit)

and step (Eyre's convex splitting with the stabilisation of Shen & Yang 2010)

    (u' − u)/h = −P u' + Q u + N(u) − S (u' − u),   S = s ≥ 0,

solved as (1/h + s + P) u' = (1/h + s + Q) u + N(u) — one diagonal division in spectral
bases, one sparse LU on finite-volume grids. For S at least half the Lipschitz constant
of the nonlinear force, E(u') ≤ E(u) at every h. The scheme enforces it: a step whose
discrete energy would rise is repeated with s raised to max(4s, ‖N(u') − N(u)‖/‖u' − u‖)
(the measured Lipschitz ratio along the step), so the energy never increases, at any
dt; s relaxes by 5 % per accepted step to regain accuracy as the dynamics slows down.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from geometries.fields import SurfaceScalarField

from .base import Array, StepFailureError, StiffSolver

MAX_RETRIES = 40


class StabilizedSolver(StiffSolver):
    """Energy-stable stabilised semi-implicit Euler."""

    name: ClassVar[str] = "stabilized"
    order: ClassVar[int] = 1
    splits_stiffness: ClassVar[bool] = False  # its own shift s keeps the energy in check
    supports_time_dependence: ClassVar[bool] = False  # E(u, t) may rise with t itself

    def __init__(self, pde, **options):
        super().__init__(pde, **options)
        self.implicit: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.explicit: tuple[float, float, float] = (0.0, 0.0, 0.0)
        self.energy_shift = 0.0
        """The stabilisation s of the energy safeguard (raised where E would rise)."""
        self._energy: float | None = None

    def prepare(self, grid, basis) -> None:
        super().prepare(grid, basis)
        gamma0, gamma2, a = self.pde.linear_coefficients
        self.implicit = (max(a, 0.0), -gamma0 if gamma0 > 0 else 0.0, gamma2)
        self.explicit = (max(-a, 0.0), gamma0 if gamma0 < 0 else 0.0, 0.0)

    def reset(self) -> None:
        self.energy_shift = 0.0
        self._energy: float | None = None

    def perturbed(self) -> None:
        self._energy = None  # the noise moved the state: its energy is measured afresh

    def _energy_of(self, coefficients: Array) -> float:
        return self.pde.energy(SurfaceScalarField(self.grid, self.basis.backward(coefficients)))

    def step(self, coefficients: Array, dt: float, n_u: Array) -> tuple[Array, None]:
        if self._energy is None:
            self._energy = self._energy_of(coefficients)
        explicit = self.basis.apply(self.explicit, coefficients)
        p0, p1, p2 = self.implicit
        for _ in range(MAX_RETRIES):
            s = self.energy_shift
            rhs = (1 / dt + s) * coefficients + explicit + n_u
            new = self.basis.solve((1 / dt + s + p0, p1, p2), rhs, coefficients)
            if not np.all(np.isfinite(new)):
                return new, None  # the base class reports the blow-up
            energy = self._energy_of(new)
            if not np.isfinite(energy):
                raise StepFailureError(f"the energy is no longer finite ({energy})")
            if energy <= self._energy + 1e-12 * max(1.0, abs(self._energy)):
                self._energy = energy
                self.energy_shift *= 0.95
                return new, None
            change = np.linalg.norm(new - coefficients)
            lipschitz = np.linalg.norm(self.nonlinear(new) - n_u) / change if change else 0.0
            self.energy_shift = max(4 * s, float(lipschitz), 1e-8)
            self.info["stabilization_raised"] = self.info.get("stabilization_raised", 0) + 1
        msg = f"no stabilisation up to s={self.energy_shift:.3g} keeps the energy from rising"
        raise StepFailureError(msg)
