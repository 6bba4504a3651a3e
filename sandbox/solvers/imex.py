"""Implicit–explicit multistep: L implicit, N extrapolated (Ascher, Ruuth & Wetton 1995).

``sbdf2``:  (3u_{n+1} − 4u_n + u_{n−1}) / (2h) = L u_{n+1} + 2N_n − N_{n−1},
i.e. u_{n+1} = (3 − 2hL)⁻¹ [4u_n − u_{n−1} + 2h(2N_n − N_{n−1})], started by one
IMEX-Euler step u_1 = (1 − hL)⁻¹ (u_0 + hN_0). Additive noise ΔW of a step
(:mod:`.noise`) is a forcing ΔW/h of that step, not extrapolated: it adds
(3 − 2hL)⁻¹ 2ΔW after a BDF2 step and (1 − hL)⁻¹ ΔW after the Euler start
(:meth:`SBDF2Solver.noise_response`). Adding ΔW itself after the step would feed it
into the history 4u_n − u_{n−1}, whose impulse response sums to 3/2: the stationary
variance of a damped mode came out 2.25× too large (1.13 for 0.50).
(3 − 2hL) is diagonal in spectral bases and one sparse LU factorisation, reused for every
step, on finite-volume grids.
"""

from __future__ import annotations

from typing import ClassVar

from .base import Array, StiffSolver
from .linear import Polynomial


def _shifted(polynomial: Polynomial, shift: float, scale: float) -> Polynomial:
    """shift − scale · p(Δ) as a polynomial."""
    p0, p1, p2 = polynomial
    return (shift - scale * p0, -scale * p1, -scale * p2)


class SBDF2Solver(StiffSolver):
    """Second-order semi-implicit backward differentiation (SBDF2), fixed dt."""

    name: ClassVar[str] = "sbdf2"
    order: ClassVar[int] = 2

    def __init__(self, pde, **options):
        super().__init__(pde, **options)
        self._history: tuple[Array, Array, float] | None = None
        """(u_{n−1}, N_{n−1}, dt) of the previous step."""
        self._bdf2 = False  # whether the last step was a BDF2 step (else the Euler start)

    def reset(self) -> None:
        self._history = None

    def step(self, coefficients: Array, dt: float, n_u: Array) -> tuple[Array, None]:
        history = self._history
        self._bdf2 = not (history is None or history[2] != dt)
        if not self._bdf2:
            rhs = coefficients + dt * n_u
            new = self.basis.solve(_shifted(self.linear, 1.0, dt), rhs, coefficients)
        else:  # an iterative solve starts from the extrapolation 2u_n − u_{n−1}
            previous, n_previous, _ = history
            rhs = 4 * coefficients - previous + 2 * dt * (2 * n_u - n_previous)
            guess = 2 * coefficients - previous
            new = self.basis.solve(_shifted(self.linear, 3.0, 2 * dt), rhs, guess)
        self._history = (coefficients, n_u, dt)
        return new, None

    def noise_response(self, increment: Array, dt: float) -> Array:
        """The last step's response to the forcing ΔW/dt: (3 − 2hL)⁻¹ 2ΔW after a BDF2
        step, (1 − hL)⁻¹ ΔW after the Euler start."""
        if self._bdf2:
            return self.basis.solve(_shifted(self.linear, 3.0, 2 * dt), 2 * increment)
        return self.basis.solve(_shifted(self.linear, 1.0, dt), increment)
