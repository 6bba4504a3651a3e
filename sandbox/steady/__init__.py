"""Steady states of the models and their stability (issue 21, items 1–2).

Modules:
    system: :class:`SteadySystem`: F(u) = P(Lu + N(u)), its exact Jacobian and the
               preconditioner (L − s)^{-1}
    symmetry: the surfaces' symmetry generators (sphere rotations, axial rotation,
               plane translations) and the phase-condition directions
    newton: :func:`solve`: Newton–Krylov with phase conditions and a line search
    stability: :func:`stability`: the leading eigenvalues of J, symmetry modes apart
    subspace: the axisymmetric (θ1-independent) subspace of Newton and continuation
    output: the ``sandbox steady`` result file

Continuation builds on :func:`~.newton.bordered_solve` (one more border row: the
arclength) and :func:`stability` (eigenvalues crossing zero along a branch).
"""

from .newton import NewtonError, SteadyState, bordered_solve, solve
from .stability import Stability, stability
from .symmetry import generators, symmetry_directions
from .system import SteadySystem

__all__ = [
    "NewtonError",
    "Stability",
    "SteadyState",
    "SteadySystem",
    "bordered_solve",
    "generators",
    "solve",
    "stability",
    "symmetry_directions",
]
