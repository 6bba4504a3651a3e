"""The stabilising shift S = s0 − s1Δ of the split ∂t u = (L − S)u + (N(u) + Su).

N is explicit in every scheme of the sandbox, and where the pattern is large its
linearisation N'(u)v = D(u)Δv + … + C(u)v can be far stiffer than 1/dt (on a sphere of
R = 12h at |u| ≈ R: D ≈ 0.4, C ≈ −5). Shifting the split by S (s0, s1 ≥ 0) is exact in
continuous time, so every scheme stays consistent and of its order, while the explicit
part loses the stiffness that S absorbs (stabilised ETD and IMEX schemes, e.g. Du, Ju,
Li & Qiao, SIAM Review 63, 2021).

:class:`StabilizingShift` holds the shift a solver uses and, in ``auto`` mode, follows the
model's stiffness σ0 = max(0, −min C), σ1 = max(0, max D)
(:meth:`~sandbox.models.base.WrinklingPDE.nonlinear_stiffness`), measured on the state
at the start of a step whenever max|u| has moved by 5 % since the last measurement and
every 20 steps: s0 = σ0 once dt·σ0 > :data:`STIFF_STEP`, s1 = σ1 once dt·σ1·ρ(Δ) >
:data:`STIFF_STEP` (ρ: the largest |eigenvalue| of the discrete Δ), rounded up to the
ladder 2^(k/2). It is raised at once and lowered only once 4× larger than needed, so the
per-dt functions of hL are recomputed only a few times. Below the threshold S = 0 and
the schemes are exactly the unshifted ones; a linear problem (N = 0) is never shifted.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = ["STIFF_STEP", "StabilizingShift", "parse_stabilization"]

STIFF_STEP = 4.0
"""dt·σ above which the stabilising shift switches on. The shift costs accuracy where it
is not needed (planar SH, σ0 ≈ 2: etdrk4 at dt = 1 has error 6.8e-4 unshifted, 1.2e-2
shifted), and explicit N is still stable at dt·σ0 ≈ 4 there; the blow-ups it prevents
start at dt·σ ≈ 5–70 (tests/test_solver_stability.py)."""

REMEASURE_STEPS = 20
"""Steps after which the stiffness is measured again even if max|u| has not moved."""
REMEASURE_CHANGE = 0.05
"""Relative change of max|u| after which the stiffness is measured again."""


class StabilizingShift:
    """The shift (s0, s1) a solver uses, and the stiffness it follows in auto mode.

    Args:
        stabilization: "auto", "off", or a fixed pair [s0, s1] ≥ 0
            (:func:`parse_stabilization`).
        enabled: False for schemes with a safeguard of their own: S stays 0.
    """

    def __init__(self, stabilization: Any = "auto", *, enabled: bool = True):
        auto, fixed = parse_stabilization(stabilization)
        self.auto, self.fixed = (auto, fixed) if enabled else (False, (0.0, 0.0))
        self.value: tuple[float, float] = self.fixed
        self.stiffness: tuple[float, float] = (0.0, 0.0)
        self.measured_at: tuple[float, int] | None = None
        """(max|u|, step) of the last measurement."""
        self.raised = 0
        self.lowered = 0

    def restart(self) -> None:
        """Back to the fixed shift and no measurement (a new stepper)."""
        self.value, self.stiffness, self.measured_at = self.fixed, (0.0, 0.0), None
        self.raised = self.lowered = 0

    def wants_measurement(self, amplitude: float, step: int) -> bool:
        """Whether to measure the stiffness at a state of this max|u| at this step (for
        the auto shift, and for the adaptive step's bound): it follows the amplitude of
        the pattern, and measuring costs about one evaluation of N (Eq. 34), so only
        when the amplitude moved or it is due."""
        last = self.measured_at
        due = last is None or step - last[1] >= REMEASURE_STEPS
        moved = last is not None and abs(amplitude - last[0]) > REMEASURE_CHANGE * last[0]
        if due or moved:
            self.measured_at = (amplitude, step)
            return True
        return False

    def follow(self, dt: float, spectral_radius: float) -> bool:
        """Set the shift that the measured stiffness needs at step size dt: raised at once,
        lowered once 4× larger than needed. Returns whether it changed."""
        if not self.auto:
            return False
        sigma0, sigma1 = self.stiffness
        wanted = (
            _ladder(sigma0) if dt * sigma0 > STIFF_STEP else 0.0,
            _ladder(sigma1) if dt * sigma1 * spectral_radius > STIFF_STEP else 0.0,
        )
        old = self.value
        new = tuple(w if (w > s or 4 * w < s) else s for w, s in zip(wanted, old, strict=True))
        if new == old:
            return False
        if any(n > s for n, s in zip(new, old, strict=True)):
            self.raised += 1
        else:
            self.lowered += 1
        self.value = (float(new[0]), float(new[1]))
        return True


def _ladder(value: float) -> float:
    """The smallest 2^(k/2) ≥ value (0 for value ≤ 0)."""
    if value <= 0:
        return 0.0
    return 2.0 ** (math.ceil(2 * math.log2(value) - 1e-12) / 2)


def parse_stabilization(value: Any) -> tuple[bool, tuple[float, float]]:
    """(auto, fixed shift) from a ``stabilization`` value: "auto", "off" or [s0, s1] with
    s0, s1 ≥ 0; a ValueError naming the value and what is valid otherwise (the solvers and
    the scene validation share it)."""
    if value == "off":
        return False, (0.0, 0.0)
    if value == "auto":
        return True, (0.0, 0.0)
    pair = isinstance(value, list | tuple) and len(value) == 2
    if pair and all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v >= 0
        for v in value
    ):
        return False, (float(value[0]), float(value[1]))
    msg = (
        f"{value!r} is not valid; use auto (shift the split where N is stiff at dt), off, "
        "or [s0, s1] with s0, s1 >= 0 (S = s0 - s1 Δ)"
    )
    raise ValueError(msg)
