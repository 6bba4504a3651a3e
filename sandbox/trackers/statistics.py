"""Frame statistics of a run: energy, amplitude and the L2 norm of the evolution rate.

Plain functions on ``(model, field)`` (the model may be ``None`` where it is not needed)
and :class:`FrameStatistics`, which computes all of them with one evaluation of the
evolution rate. ``field`` is a :class:`pde.ScalarField` on a surface grid; integrals use
the grid's cell volumes, so ``∫ f dω = Σ f · cell_volumes``.

    energy(model, field)      E of the model (Eq. 37 / 33b), ``model.energy(field)``
    amplitude(model, field)   max u − min u (peak to peak, in units of h)
    rate_l2(model, field)     sqrt(∫ (∂t u)² dω / ∫ dω), the area-RMS of the evolution rate
    spectral_tail(field)      ∫ (P u)² dω / ∫ u² dω, P: the top third of the resolved modes
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = [
    "TAIL_FRACTION",
    "FrameStatistics",
    "amplitude",
    "area_rms",
    "energy",
    "rate_l2",
    "spectral_tail",
]

TAIL_FRACTION = 2 / 3
"""Modes with wavenumber above this fraction of the largest resolved one form the tail."""


def _volumes(grid) -> np.ndarray:
    return np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), grid.shape)


def area_rms(grid, values: np.ndarray) -> float:
    """sqrt(∫ values² dω / ∫ dω) with the cell volumes of ``grid`` (NaN if not finite)."""
    volumes = _volumes(grid)
    values = np.asarray(values, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):
        mean_square = float(np.sum(volumes * values * values) / np.sum(volumes))
    return math.sqrt(mean_square) if math.isfinite(mean_square) else math.nan


def energy(model, field, t: float = 0.0) -> float:
    """The model's energy E[u] (``model.energy(field)``; ``model.energy(field, t)`` for a
    time-dependent model, whose energy is that of its coefficients at t); NaN where u is
    not finite."""
    if not np.all(np.isfinite(field.data)):
        return math.nan
    if getattr(model, "explicit_time_dependence", False):
        return float(model.energy(field, t))
    return float(model.energy(field))


def amplitude(model, field) -> float:
    """Peak-to-peak amplitude max u − min u of ``field`` (``model`` is not used).

    NaN where u is not finite. This is the U_H, U_L of Eqs. (79), (80) for hexagons and
    labyrinths.
    """
    data = np.asarray(field.data)
    if not np.all(np.isfinite(data)):
        return math.nan
    return float(data.max() - data.min())


def rate_l2(model, field, t: float = 0.0) -> float:
    """Area-RMS of the evolution rate: sqrt(∫ (∂t u)² dω / ∫ dω).

    For the gradient flows of the sandbox dE/dt = −∫ (∂t u)² dω, so
    rate_l2² · area is the rate at which the energy decreases; it goes to zero at a
    steady state. NaN where u or the rate is not finite.
    """
    if not np.all(np.isfinite(field.data)):
        return math.nan
    with np.errstate(over="ignore", invalid="ignore"):
        rate = model.evolution_rate(field, t)
    return area_rms(field.grid, rate.data)


def spectral_tail(field) -> float:
    """Share of ∫u² dω held by the top third of the modes the grid resolves.

    The modes are the eigenfunctions of the grid's discrete Laplacian (spherical
    harmonics, Fourier modes, the θ1-mode eigenvectors of the torus and of finite
    volumes on surfaces of revolution); the tail is the modes with wavenumber
    k = √|μ| ≥ :data:`TAIL_FRACTION` · k_max. A resolved pattern keeps it small; an
    under-resolved one piles energy up there (aliasing). NaN where the grid has no
    eigenbasis (finite volumes whose Δ varies along θ1) or u is not finite or zero.
    """
    from sandbox.solvers.linear import laplacian_basis

    data = np.asarray(field.data, dtype=float)
    if not np.all(np.isfinite(data)):
        return math.nan
    basis = laplacian_basis(field.grid)
    if not basis.diagonal:
        return math.nan
    wavenumber_squared = np.abs(basis.eigenvalues)
    tail = wavenumber_squared >= TAIL_FRACTION**2 * float(wavenumber_squared.max())
    coefficients = basis.forward(data)
    high = basis.backward(np.where(tail, coefficients, 0))
    volumes = _volumes(field.grid)
    total = float(np.sum(volumes * data * data))
    return float(np.sum(volumes * high * high)) / total if total > 0 else math.nan


@dataclass(frozen=True)
class FrameStatistics:
    """Statistics of one frame: t, E, max u − min u, area-RMS of ∂t u, and u's range.

    Make one with :meth:`compute`, which evaluates the evolution rate once.
    """

    t: float
    energy: float
    amplitude: float
    rate_l2: float
    u_min: float
    u_max: float
    finite: bool

    @classmethod
    def compute(
        cls,
        model,
        field,
        t: float = 0.0,
        *,
        with_energy: bool = True,
        with_rate: bool = True,
    ) -> FrameStatistics:
        """Statistics of ``field`` at time ``t``; skipped quantities are NaN.

        Args:
            model: the PDE (``energy`` and ``evolution_rate``); may be None when
                ``with_energy`` and ``with_rate`` are False.
            field: the state (a ScalarField; only read).
            t: its time.
            with_energy: compute E (one energy evaluation).
            with_rate: compute rate_l2 (one evaluation of the evolution rate).
        """
        data = np.asarray(field.data)
        finite = bool(np.all(np.isfinite(data)))
        if not finite:
            nan = math.nan
            return cls(float(t), nan, nan, nan, nan, nan, False)
        u_min, u_max = float(data.min()), float(data.max())
        e = energy(model, field, t) if with_energy else math.nan
        r = rate_l2(model, field, t) if with_rate else math.nan
        return cls(float(t), e, u_max - u_min, r, u_min, u_max, True)

    def as_dict(self) -> dict[str, Any]:
        """The statistics as a plain dict."""
        return asdict(self)

    def line(self) -> str:
        """A one-line summary: ``E=… amp=… rate=…``."""
        return f"E={self.energy:.6g} amp={self.amplitude:.4g} rate={self.rate_l2:.3g}"
