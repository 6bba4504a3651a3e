r"""Distinct steady states at one parameter by deflation (issue 21, item 3).

Newton from a guess converges to one steady state; deflation (Farrell, Birkisson & Funke,
SIAM J. Sci. Comput. 37, A2026, 2015) makes the known ones repel it: Newton runs on

    G(u) = η(u) F(u),        η(u) = Π_k (‖u − u_k‖^{-q} + σ),

which has F's zeros except the u_k (:func:`~.newton.solve` with ``deflate``). From each
guess of a list (e.g. a branch point plus ε times each of its critical eigenvectors), the
states found so far are deflated, so the guesses cannot all fall back onto the same state.

A state that differs from a known one only by a symmetry of the surface (a rotated copy)
is another zero of F that deflation does not remove; such copies are recognised by their
invariants (energy and RMS, equal to ``rtol``) and reported once.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np
import pde

from geometries.fields import SurfaceScalarField

from .newton import NewtonError, SteadyState, solve

Array = np.ndarray


def invariants(model, state: pde.ScalarField) -> tuple[float, float]:
    """(E(u), RMS of u): equal for states related by an isometry of the surface."""
    data = np.asarray(state.data, dtype=float)
    volumes = np.asarray(state.grid.cell_volumes, dtype=float) * np.ones(data.shape)
    rms = float(np.sqrt(np.sum(volumes * data**2) / np.sum(volumes)))
    return float(model.energy(state)), rms


def _same(first: tuple[float, float], second: tuple[float, float], rtol: float) -> bool:
    return all(
        abs(a - b) <= rtol * max(abs(a), abs(b), 1e-12) for a, b in zip(first, second, strict=True)
    )


def distinct_solutions(
    model,
    guesses: Iterable[pde.ScalarField],
    *,
    known: Sequence[pde.ScalarField] = (),
    rtol: float = 1e-6,
    **newton: object,
) -> list[SteadyState]:
    """The distinct steady states that deflated Newton finds from ``guesses``.

    Args:
        model: the model (with ``nonlinear_jvp``).
        guesses: start states, tried in order.
        known: steady states already known (deflated from the start, never returned).
        rtol: states whose invariants agree to this are one state up to a symmetry.
        **newton: further arguments of :func:`~.newton.solve` (``tol``, ``deflation``...).

    Returns:
        the new states, in the order found (guesses where Newton fails are skipped).
    """
    deflated: list[Array] = [np.asarray(k.data, dtype=float) for k in known]
    seen = [invariants(model, k) for k in known]
    found: list[SteadyState] = []
    for guess in guesses:
        try:
            result = solve(model, guess, deflate=list(deflated), **newton)  # type: ignore[arg-type]
        except NewtonError:
            continue
        deflated.append(np.asarray(result.u.data, dtype=float))
        signature = invariants(model, result.u)
        if any(_same(signature, other, rtol) for other in seen):
            continue
        seen.append(signature)
        found.append(result)
    return found


def perturbed(state: pde.ScalarField, directions: Iterable[Array], size: float):
    """Guesses state ± size × each direction (normalised to unit RMS)."""
    data = np.asarray(state.data, dtype=float)
    for direction in directions:
        direction = np.real(np.asarray(direction))
        scale = float(np.sqrt(np.mean(direction**2))) or 1.0
        for sign in (1.0, -1.0):
            yield SurfaceScalarField(state.grid, data + sign * size * direction / scale)
