"""The solver's own sequence of steps, and the ladder its adaptive step sizes stand on.

:class:`MainSequence` is where the main sequence stands (state, time, step number) and
the state before it, so that a failed step can hand back the last state within bounds
with its own time. Fixed steps are counted from the start time t0, so their times
t0 + k·dt do not accumulate rounding.

:class:`StepLadder` chooses adaptive step sizes on the geometric ladder dt0·2^(k/4): the
usual controller's proposal 0.9·ratio^(−1/(p+1)) (clipped to [0.2, 2]) rounded to the
nearest rung, so the functions of hL that a scheme precomputes per step size are reused
instead of recomputed after every change.
"""

from __future__ import annotations

import math

import numpy as np

Array = np.ndarray

__all__ = ["NONLINEAR_STEP", "MainSequence", "StepLadder"]

NONLINEAR_STEP = 2.0
"""Largest dt·σ of an adaptive step, σ = σ0 + σ1·k_c² the stiffness of N at the scale of
the pattern (:meth:`~sandbox.solvers.base.StiffSolver.nonlinear_step_limit`). The embedded
error estimate sees how far the state moves in a step, not how well the explicit N
represents the slow growth of a perturbation: near a saddle the state hardly moves, the
controller grows dt to dt·σ ≈ 70, and the explicit stages (with the shift they then need)
turn a slow growth into decay. A stripes start on a sphere of R = 80 h (Σe = 0.5 ρκ²,
384 × 192) stays labyrinths at rtol = 1e-3 without a bound and with a bound of 8, and
becomes hexagons by t = 10⁴ with 4, 2 and 1, as with rtol = 1e-4 and 1e-5 and fixed steps
of 2.5 (tests/test_accuracy.py). 2 keeps a margin of 4 to the failure; it costs the
quickstart 1.2× the steps (1 would cost 2.2×)."""


class MainSequence:
    """Where the main sequence of steps stands, and the state before that.

    ``rate``: N (unshifted, basis coordinates) at the current state where it has been
    evaluated: the check of an accepted state, which the next step starts from."""

    def __init__(self, coefficients: Array, t: float, step: int = 0):
        self.coefficients, self.t, self.t0 = coefficients, t, t
        self.step = step
        self.fixed_steps = 0
        self.previous: tuple[Array, float, int] | None = None
        self.rate: Array | None = None

    def advance(
        self, coefficients: Array, t: float, rate: Array | None, *, fixed: bool = False
    ) -> None:
        self.previous = (self.coefficients, self.t, self.step)
        self.coefficients, self.t, self.rate = coefficients, t, rate
        self.step += 1
        self.fixed_steps += fixed


class StepLadder:
    """Adaptive step sizes dt0·2^(k/4) within [dt_min, dt_max].

    Args:
        dt0: the first step (the ladder's origin).
        dt_min, dt_max: bounds of the step.
        error_order: order p of the embedded error estimate.
    """

    def __init__(self, dt0: float, dt_min: float, dt_max: float, error_order: int):
        self.dt0, self.dt_min, self.dt_max = float(dt0), float(dt_min), float(dt_max)
        self.error_order = int(error_order)
        self.next = self.dt0
        """The step size the next step tries."""

    def propose(self, dt: float, ratio: float) -> float:
        """After a step of size dt with error ratio ``ratio`` (≤ 1: accepted), the rung
        nearest to the controller's proposal; it becomes :attr:`next`. A ratio of 0 (the
        step was exact: a linear state such as u ≡ 0 or a decayed one, where the embedded
        estimate vanishes) grows the step by the most allowed."""
        growth = math.inf if ratio == 0 else 0.9 * ratio ** (-1 / (self.error_order + 1))
        factor = min(2.0, max(0.2, growth))
        proposal = min(max(dt * factor, self.dt_min), self.dt_max)
        rung = round(4 * math.log2(proposal / self.dt0))
        self.next = self.dt0 * 2 ** (rung / 4)
        return self.next

    def cap(self, limit: float) -> float:
        """Keep :attr:`next` at or below ``limit`` (the highest rung there, not below
        dt_min); returns it."""
        if self.next > limit:
            rung = math.floor(4 * math.log2(max(limit, self.dt_min) / self.dt0) + 1e-9)
            self.next = max(self.dt0 * 2 ** (rung / 4), self.dt_min)
        return self.next
