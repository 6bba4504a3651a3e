r"""Coefficients that change in time: a control parameter ramped linearly.

A ramp moves a control parameter p (a coefficient of Eq. 43 or 34, or a Table I input
such as Σe, which Table I turns into the coefficients) linearly in time,

    p(t) = p0 + (p1 − p0) · clip((t − t0) / duration, 0, 1),

and the model at time t is the model of p(t), M_t: ∂t u = L_t u + N_t(u) with
L_t = γ0(t)Δ − γ2(t)Δ² − a(t). The stiff solvers need a constant linear part, so
:class:`RampedPDE` keeps L_0 = L_{t0} (the ramp's start) and moves the time-dependent
deviation into the nonlinear part,

.. math::

    \partial_t u = L_0 u + N(u, t), \qquad
    N(u, t) = N_t(u) + \delta\gamma_0(t)\, \Delta u - \delta a(t)\, u,
    \qquad \delta x(t) = x(t) - x(t_0),

which is exact: the exponential schemes stay exact on L_0 and evaluate N(u, t) at their
stage times (:mod:`sandbox.solvers.base`), so they keep their orders 1, 2, 4
(tests/test_protocols.py measures them). γ2 multiplies Δ²: its deviation would make N
as stiff as L, so a ramp must keep γ2 fixed (Table I does: γ2 = 1/12). After the ramp
(t ≥ t0 + duration) p stays at p1.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pde

from .base import WrinklingPDE
from .coefficients import Coefficients

Array = np.ndarray

CACHED_MODELS = 8
"""Models of recent control values kept (the stages of one step share their times)."""


@dataclass(frozen=True)
class LinearRamp:
    """p(t) = start + (end − start) · clip((t − t0) / duration, 0, 1)."""

    start: float
    end: float
    duration: float
    t0: float = 0.0
    name: str = "p"
    """What p is (a scene key), for descriptions."""

    def __post_init__(self) -> None:
        for field in ("start", "end", "duration", "t0"):
            value = getattr(self, field)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"LinearRamp: {field}={value!r} must be a finite number")
        if self.duration <= 0:
            raise ValueError(f"LinearRamp: duration={self.duration!r} must be > 0")

    def value(self, t: float) -> float:
        """p(t) (p0 before t0, p1 after the ramp)."""
        fraction = min(max((float(t) - self.t0) / self.duration, 0.0), 1.0)
        if fraction == 1.0:
            return float(self.end)
        return float(self.start + (self.end - self.start) * fraction)

    @property
    def rate(self) -> float:
        """dp/dt during the ramp."""
        return (self.end - self.start) / self.duration


class RampedPDE(WrinklingPDE):
    """∂t u = L_0 u + N(u, t): the model of a control parameter p(t) that is ramped.

    Args:
        model_at: the model of a control value p (e.g. rebuilt from a scene's model
            section with p in place); called for the values the stages need (the last
            few are cached).
        ramp: the schedule p(t).

    Raises:
        ValueError: γ2 differs between the ends of the ramp (Δ² cannot go in N).
    """

    explicit_time_dependence = True

    def __init__(self, model_at: Callable[[float], WrinklingPDE], ramp: LinearRamp):
        super().__init__()
        self.ramp = ramp
        self._model_at = model_at
        self._models: dict[float, WrinklingPDE] = {}
        self.reference = self.model_of(ramp.start)
        """The model at the ramp's start: its L is the constant L_0."""
        final = self.model_of(ramp.end)
        gamma2, gamma2_end = self.reference.linear_coefficients[1], final.linear_coefficients[1]
        if gamma2 != gamma2_end:
            msg = (
                f"RampedPDE: γ2 changes from {gamma2!r} to {gamma2_end!r} along the ramp of "
                f"{ramp.name}; γ2 multiplies Δ² and must stay fixed (ramp another parameter)"
            )
            raise ValueError(msg)
        self._ends = (self.reference, final)
        self._gamma0_varies = self.reference.linear_coefficients[0] != final.linear_coefficients[0]

    @classmethod
    def build(cls, coefficients: Coefficients, geometry: Any) -> RampedPDE:
        msg = "RampedPDE is made from a model factory and a LinearRamp, not from coefficients"
        raise TypeError(msg)

    # --- the model at a time -----------------------------------------------------------------
    def model_of(self, value: float) -> WrinklingPDE:
        """The model at control value ``value`` (cached)."""
        value = float(value)
        model = self._models.get(value)
        if model is None:
            if len(self._models) >= CACHED_MODELS:
                self._models.pop(next(iter(self._models)))
            model = self._models[value] = self._model_at(value)
        return model

    def model_at_time(self, t: float | None) -> WrinklingPDE:
        """The model M_t of p(t) (None: the ramp's start)."""
        return self.reference if t is None else self.model_of(self.ramp.value(t))

    def deviation(self, t: float | None) -> tuple[float, float, float]:
        """(δγ0, δγ2, δa) of L_t − L_0 (δγ2 is 0 by construction)."""
        now, start = self.model_at_time(t).linear_coefficients, self.reference.linear_coefficients
        return now[0] - start[0], now[1] - start[1], now[2] - start[2]

    # --- description ---------------------------------------------------------------------------
    @property
    def coefficients(self) -> Coefficients:
        """The coefficients at the ramp's start."""
        return self.reference.coefficients

    @property
    def description(self) -> dict[str, Any]:
        description = dict(self.reference.description)
        description["ramp"] = {
            "key": self.ramp.name,
            "from": self.ramp.start,
            "to": self.ramp.end,
            "duration": self.ramp.duration,
            "t0": self.ramp.t0,
            "coefficients_at_end": self._ends[1].coefficients.as_dict(),
        }
        return description

    @property
    def parameters(self) -> dict[str, Any]:
        return dict(getattr(self.reference, "parameters", {}))

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.reference!r}, {self.ramp!r})"

    def unbounded_growth(self) -> str | None:
        for model in self._ends:
            reason = model.unbounded_growth()
            if reason is not None:
                return reason
        return None

    # --- the L_0 + N(u, t) split -----------------------------------------------------------------
    @property
    def linear_coefficients(self) -> tuple[float, float, float]:
        """(γ0, γ2, a) of L_0, the model's at the ramp's start."""
        return self.reference.linear_coefficients

    def nonlinear_uses_laplace(self) -> bool:
        return self._gamma0_varies or any(m.nonlinear_uses_laplace() for m in self._ends)

    def nonlinear_uses_gradient(self) -> bool:
        return any(m.nonlinear_uses_gradient() for m in self._ends)

    def nonlinear_rate(
        self,
        state_array: Array,
        grid,
        laplace_u: Array | None = None,
        du: Array | None = None,
        t: float | None = None,
    ) -> Array:
        """N(u, t) = N_t(u) + δγ0(t) Δu − δa(t) u (t None: the ramp's start)."""
        model = self.model_at_time(t)
        delta_gamma0, delta_gamma2, delta_a = self.deviation(t)
        if delta_gamma2 != 0:  # pragma: no cover - refused at construction for the ends
            raise ValueError(f"RampedPDE: γ2 changed by {delta_gamma2!r} at t={t!r}")
        u = np.asarray(state_array, dtype=float)
        if delta_gamma0 != 0 and laplace_u is None:
            laplace_u = grid.operators.laplace(u)
        rate = model.nonlinear_rate(u, grid, laplace_u=laplace_u, du=du)
        if delta_gamma0 != 0:
            rate = rate + delta_gamma0 * laplace_u
        if delta_a != 0:
            rate = rate - delta_a * u
        return rate

    def nonlinear_stiffness(
        self,
        state_array: Array,
        grid,
        laplace_u: Array | None = None,
        du: Array | None = None,
        t: float | None = None,
    ) -> tuple[float, float]:
        """Those of M_t with the deviation's: C gains −δa, D gains δγ0 (bounds)."""
        sigma0, sigma1 = self.model_at_time(t).nonlinear_stiffness(state_array, grid, laplace_u, du)
        delta_gamma0, _, delta_a = self.deviation(t)
        return max(0.0, sigma0 + delta_a), max(0.0, sigma1 + delta_gamma0)

    # --- rate and energy at a time -------------------------------------------------------------
    def evolution_rate(self, state: pde.ScalarField, t: float = 0) -> pde.ScalarField:
        """∂t u of M_t (equal to L_0 u + N(u, t))."""
        return self.model_at_time(t).evolution_rate(state, t)

    def make_evolution_rate(self, state: pde.ScalarField, backend: Any) -> Callable:
        """``rhs(state_data, t)`` for py-pde's numpy backend (M_t at each call)."""
        if getattr(backend, "name", backend) != "numpy":
            msg = f"{type(self).__name__} has a rate for the numpy backend only"
            raise NotImplementedError(msg)
        grid = state.grid

        def rhs(state_data: Array, t: float = 0) -> Array:
            return self.model_at_time(t)._rate_array(state_data, grid)

        return rhs

    def energy(self, state: pde.ScalarField, t: float | None = None) -> float:
        """The energy of M_t (t None: the ramp's start)."""
        return self.model_at_time(t).energy(state)
