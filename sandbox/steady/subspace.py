r"""Invariant subspaces of the steady-state problem: solving F(u) = 0 among the axisymmetric u.

A surface of revolution (the sphere, the torus, a ``surface_of_revolution``) is invariant
under the rotation R_α: θ1 ↦ θ1 + α about its axis, and so is every model on it (the
coefficients are constants or fields of the curvature, which R_α keeps: :mod:`.symmetry`).
F commutes with R_α, F(R_α u) = R_α F(u), so the fixed-point space of the rotations,

    X₀ = {u : R_α u = u for every α} = {u independent of θ1}    (the Fourier mode m = 0),

is invariant: F(X₀) ⊂ X₀ and J(u) X₀ ⊂ X₀ for u ∈ X₀. A steady state in X₀ (the ring
state: the axisymmetric stripe pattern) may be unstable to modes m ≠ 0, and Newton in the
full space, or pseudo-time steps, then leave X₀ on the rounding errors those modes amplify
(R = 40 h, Σe = 0.5 ρκ²: a θ1-dependent part by the third Newton step). Restricted to X₀,
Newton solves F(u) = 0 with every update projected by

    Π u = (1/2π) ∫₀^{2π} u(θ1, θ2) dθ1,

on the grid the mean over the θ1 nodes: exactly the m = 0 part where they are equally
spaced and the cell volumes do not depend on θ1 (both are checked: :func:`subspace_of`).
Π is the area-orthogonal projection onto X₀, commutes with the grid's projection P (the
spherical harmonics' m = 0 part keeps each degree) and with J(u), u ∈ X₀, so the
restricted Newton steps are those of F|X₀.

In X₀ no continuous symmetry is left that keeps X₀ (L_z u = 0 there; L_x u, L_y u are
the modes m = ±1, outside it): :meth:`Subspace.directions` drops the phase conditions
whose directions have no part in X₀. The stability of a state found in X₀ is NOT
restricted (:mod:`.stability` runs in the full space): its unstable modes m ≠ 0 are the
point of computing it.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Array = np.ndarray

SUBSPACES = ("axisymmetric",)
"""The names of the invariant subspaces (``continuation.subspace``, ``--subspace``)."""
UNIFORM_RTOL = 1e-12
"""The θ1 nodes are equally spaced, and the cell volumes θ1-independent, to this."""
DIRECTION_RTOL = 1e-6
"""A phase-condition direction whose part in X₀ has norm below this is dropped."""
DEPARTURE_TOL = 1e-10
"""A guess farther than this from X₀ (max |u − Π u| / max |u|) is restricted to it with a
warning (:meth:`Subspace.guess`)."""


class SubspaceError(ValueError):
    """An unknown subspace, or one the geometry or grid does not have."""


@dataclass(frozen=True)
class Subspace:
    """The θ1-independent fields X₀ of a grid of a surface of revolution (module docstring).

    Attributes:
        name: ``"axisymmetric"``.
        axis: the grid axis of θ1 (0).
    """

    name: str = "axisymmetric"
    axis: int = 0

    def restrict(self, u: Array) -> Array:
        """Π u: the mean over θ1, broadcast back (exactly θ1-independent; a u that already
        is is returned as it is, so that Π Π = Π to the last bit)."""
        u = np.asarray(u, dtype=float)
        first = np.take(u, [0], axis=self.axis)
        if np.array_equal(u, np.broadcast_to(first, u.shape)):
            return u.copy()
        return np.broadcast_to(u.mean(axis=self.axis, keepdims=True), u.shape).copy()

    def guess(self, u: Array) -> Array:
        """Π u of a starting state, with a warning where it is not in X₀ (farther than
        :data:`DEPARTURE_TOL`): the solve starts from its θ1 mean."""
        departure = self.departure(u)
        if departure > DEPARTURE_TOL:
            warnings.warn(
                f"subspace {self.name!r}: the initial state is not in it (max |u - Pi u| / "
                f"max |u| = {departure:.2e}); starting from its theta1 mean",
                stacklevel=2,
            )
        return self.restrict(u)

    def departure(self, u: Array) -> float:
        """max |u − Π u| / max |u| (0 for u = 0): how far u is from X₀."""
        u = np.asarray(u, dtype=float)
        size = float(np.max(np.abs(u))) if u.size else 0.0
        return float(np.max(np.abs(u - self.restrict(u)))) / size if size > 0 else 0.0

    def operator(self, linear: Callable[[Array], Array]) -> Callable[[Array], Array]:
        """v ↦ Π linear(Π v): a linear map (J, J − 1/τ, a preconditioner) restricted to X₀."""

        def restricted(v: Array) -> Array:
            return self.restrict(linear(self.restrict(v)))

        return restricted

    def directions(self, system, directions: Array) -> Array:
        """An area-orthonormal basis of Π span{g_k} (``directions``: orthonormal g_k),
        leaving out the directions with no part in X₀ (L_x u, L_y u of an axisymmetric u)."""
        if not len(directions):
            return directions
        parts = np.array([system.to_krylov(self.restrict(g)) for g in directions])
        _, values, right = np.linalg.svd(parts, full_matrices=False)
        keep = values > DIRECTION_RTOL
        return np.array([self.restrict(system.from_krylov(row)) for row in right[keep]]).reshape(
            (int(keep.sum()), *system.shape)
        )


def problem(name: object, geometry=None, grid=None) -> str | None:
    """Why ``name`` is not a subspace of ``geometry`` and ``grid`` (each checked where
    given): a sentence naming the value and what is valid, or None where it is one (a
    ``name`` of None: no subspace)."""
    if name is None:
        return None
    if not isinstance(name, str) or name not in SUBSPACES:
        return f"{name!r} is not a subspace; valid: {list(SUBSPACES)} (or null: none)"
    if geometry is None:
        return None
    kind = getattr(geometry, "kind", None)
    if not getattr(geometry, "axisymmetric", False):  # the geometry's own declaration
        return (
            f"{name!r} needs a surface with the rotation θ1 → θ1 + α about its axis "
            "(sphere, torus, surface_of_revolution, an ellipsoid with a = b, a bumpy_sphere "
            f"with m = 0); geometry {kind!r} has none"
        )
    if grid is None:
        return None
    if getattr(grid, "axes", None) is None or len(tuple(grid.shape)) != 2:
        return f"{name!r} needs a (θ1, θ2) grid; this grid has no θ1 axis"
    theta1 = np.asarray(grid.coordinate_arrays[0], dtype=float)[:, 0]
    spacing = np.diff(theta1)
    weights = np.asarray(grid.cell_volumes, dtype=float) * np.ones(tuple(grid.shape))
    uniform = len(spacing) == 0 or np.ptp(spacing) <= UNIFORM_RTOL * abs(spacing[0])
    even = np.ptp(weights, axis=0).max() <= UNIFORM_RTOL * np.abs(weights).max()
    if not (uniform and even):
        return f"{name!r} needs θ1 nodes equally spaced with θ1-independent cell volumes"
    return None


def subspace_of(grid, name: str | None) -> Subspace | None:
    """The :class:`Subspace` ``name`` of ``grid`` (None: no subspace).

    Raises:
        SubspaceError: an unknown name, or a grid it does not fit (:func:`problem`)."""
    why = problem(name, grid.geometry, grid)
    if why is not None:
        raise SubspaceError(f"subspace: {why}")
    return None if name is None else Subspace(name)
