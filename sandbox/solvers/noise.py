"""Additive space–time white noise for the stiff solvers: ``model.noise: {strength, seed}``.

The stochastic equation is ∂t u = L u + N(u) + ξ with Gaussian white noise of the surface,

    ⟨ξ(x, t) ξ(x′, t′)⟩ = σ² δ_S(x − x′) δ(t − t′),   σ = ``strength``,

δ_S the delta function of the surface measure dω (∫ δ_S(x − x′) dω(x′) = 1). Integrated
over a step of size dt and averaged over a grid cell of area dA, ξ has variance σ²·dt/dA:
the increment of cell i is ΔW_i = σ sqrt(dt/dA_i) Z_i, Z_i independent standard normals
(:meth:`Noise.increment`). The state lives in the solver's basis (spectral coefficients
or cell values), so the increment is ``basis.forward(ΔW)``: where the basis has as many
functions as the grid has cells (Fourier on planes, finite volumes) each cell gets the
full σ²·dt/dA; where it has fewer (spherical harmonics on a latitude–longitude grid:
(lmax + 1)² ≈ n1·n2/2) the increment is the white noise projected onto the resolved
modes, and every mode orthonormal in L²(dω) gets variance σ²·dt (the l = 0 mode ū, the
area mean, gets σ²·dt/A), which is what the continuum equation gives each resolved mode.

**One step.** :class:`~sandbox.solvers.base.StiffSolver` adds the increment once per
accepted main step, after the scheme's deterministic step from u_n (Lie splitting):
u_{n+1} = Φ_dt(u_n) + ΔW_n. The deterministic schemes keep their linear stability (the
noise is a forcing, not part of the recursion), the adaptive error control judges the
deterministic step only, and a rejected step draws nothing. For a damped linear mode
∂t u = −a u + ξ an exact exponential step gives the stationary variance
σ²·dt/(dA (1 − e^{−2a·dt})) per cell, the continuum's σ²/(2a·dA) to O(a·dt): the time step
must resolve the damping of the modes whose fluctuations matter (a·dt ≪ 1); a stiff mode
(a·dt ≫ 1) holds just the last increment, σ²·dt/dA.

**Seeded, stateless draws.** The increment of the step that starts at t with size dt is
drawn from a generator seeded by (seed, ⌊t/dt + ½⌋, the step size's rung ⌊64 log2 dt⌉):
it depends on the step only, not on how many draws came before, so frames between steps,
the time-error estimate and a resumed run of fixed steps (from a frame on a step) draw
the same numbers as an unbroken run, bit for bit. A frame at a time t + g between two
main steps (0 < g < dt) gets the Brownian bridge of the next step's increment,
(g/dt) ΔW + sqrt(g(dt − g)/dt) Z′ (:meth:`Noise.bridge`; Z′ from a stream of its own), so
that its noise has variance σ²·g/dA and agrees with the path the main steps take.

**Time-error estimate.** The shadow steps of :mod:`.accuracy` retrace a window with the
same increments, each doubled step adding the sum of its two main steps' ΔW (no new
draw). The estimate is then the pathwise (strong) error along the run's own noise path:
the deterministic error plus the error of adding each increment at its step's end
instead of through the flow within it, (e^{dt L} − 1)ΔW, which is largest at the stiff,
grid-scale modes. A noisy run therefore reads a larger estimate than the same run
without noise, and Richardson's 2^p − 1 (order p of the deterministic scheme) does not
describe that part (its strong order is lower): read it as an indicator of dt, not as
the error of a statistic.

Off unless ``model.noise`` is given (a scene without it resolves, is stored and computes
exactly as before); strength 0 draws nothing. Refused where there is no time: steady
states and branches (``sandbox steady``, ``sandbox continue``) of a stochastic equation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from geometries.validation import checked_number, merged_with_defaults

Array = np.ndarray

__all__ = ["NOISE_KEYS", "Noise", "check_noise"]

NOISE_KEYS: dict[str, Any] = {"strength": None, "seed": 0}
"""The keys of ``model.noise`` and their defaults (None: required)."""

_MASK = (1 << 64) - 1


@dataclass(frozen=True)
class Noise:
    """Additive white noise of strength σ on the surface (module docstring).

    Args:
        strength: σ ≥ 0 (units of h / sqrt(τ_h) times a length: ⟨ξξ⟩ = σ² δ_S δ(t − t′)).
        seed: integer ≥ 0; one seed, one noise path.
    """

    strength: float
    seed: int = 0

    def __post_init__(self) -> None:
        if not (isinstance(self.strength, int | float) and math.isfinite(self.strength)):
            raise ValueError(f"strength={self.strength!r} must be a finite number >= 0")
        if self.strength < 0:
            raise ValueError(f"strength={self.strength!r} must be >= 0")
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
            raise ValueError(f"seed={seed!r} must be an integer >= 0 (and < 2**63)")

    @property
    def active(self) -> bool:
        """Whether it draws anything (strength > 0)."""
        return self.strength > 0

    def _normal(self, grid: Any, t: float, dt: float, stream: int) -> Array:
        index = math.floor(t / dt + 0.5) & _MASK
        rung = round(64 * math.log2(dt)) & _MASK
        sequence = np.random.SeedSequence([self.seed, index, rung, stream])
        return np.random.Generator(np.random.PCG64(sequence)).standard_normal(tuple(grid.shape))

    def increment(self, grid: Any, t: float, dt: float) -> Array:
        """ΔW of the step [t, t + dt] on the grid's cells: σ sqrt(dt/dA_i) Z_i."""
        area = np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), tuple(grid.shape))
        return self.strength * np.sqrt(dt / area) * self._normal(grid, t, dt, 0)

    def bridge(self, grid: Any, t: float, dt: float, gap: float) -> Array:
        """The noise over [t, t + gap] of the step [t, t + dt] (0 ≤ gap ≤ dt): the Brownian
        bridge (gap/dt) ΔW + sqrt(gap (dt − gap)/dt) Z′ of that step's ΔW, variance σ²·gap/dA."""
        if gap >= dt:
            return self.increment(grid, t, dt)
        area = np.broadcast_to(np.asarray(grid.cell_volumes, dtype=float), tuple(grid.shape))
        spread = self.strength * np.sqrt(gap * (dt - gap) / dt / area)
        return (gap / dt) * self.increment(grid, t, dt) + spread * self._normal(grid, t, dt, 1)

    def as_dict(self) -> dict[str, Any]:
        return {"strength": float(self.strength), "seed": int(self.seed)}


def check_noise(
    section: Any, problems: list[str], *, steady: bool = False, where: str = "model.noise"
) -> Noise | None:
    """The :class:`Noise` of a scene's ``model.noise`` (None with the problems appended):
    a mapping ``{strength: σ ≥ 0, seed: integer ≥ 0 [0]}``; refused for steady states
    (``steady``: ``sandbox steady`` / ``continue``)."""
    if steady:
        problems.append(
            f"{where}: {section!r}: steady states and branches are those of the "
            "deterministic equation; a stochastic one (noise) has none. Remove model.noise "
            "for sandbox steady / continue (sandbox run integrates it in time)"
        )
        return None
    if not isinstance(section, dict):
        problems.append(
            f"{where}: {section!r} must be a mapping {{strength: s, seed: n}} with s >= 0 "
            "(the white noise's strength: variance s^2 dt/dA per cell and step) and an "
            "integer seed >= 0; leave model.noise out for none"
        )
        return None
    own: list[str] = []
    section = merged_with_defaults(section, NOISE_KEYS, f"{where}.", own)
    strength, seed = section["strength"], section["seed"]
    if strength is None:
        own.append(f"{where}.strength: required, but missing (a number >= 0)")
    else:
        checked_number(own, f"{where}.strength", strength, minimum=0.0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        own.append(f"{where}.seed: {seed!r} must be an integer >= 0 (and < 2**63)")
    problems.extend(own)
    if own:
        return None
    return Noise(float(strength), int(seed))
