r"""Continuous symmetries of the surfaces, as generators acting on a state u.

A continuous symmetry group of the equation moves a steady state u along a curve of
steady states, so J(u) has the null vectors G u (G: the group's generators); Newton's
corrections and the stability count must leave them out. The generators here are the
isometries of the built-in surfaces, which every model of the sandbox inherits (the
coefficients are constants or fields of the curvature, which the isometries keep):

- a round sphere (the sphere, an ellipsoid with a = b = c; θ1 = φ, θ2 = θ): the
  angular-momentum operators (real form, r × ∇)
      L_x u = −sin φ ∂_θ u − cot θ cos φ ∂_φ u,
      L_y u =  cos φ ∂_θ u − cot θ sin φ ∂_φ u,
      L_z u =  ∂_φ u;
- axisymmetric surfaces (torus, surfaces of revolution, a spheroid ellipsoid a = b, a
  bumpy sphere with m = 0): the rotation about the axis, ∂_θ1 u;
- plane (periodic box): the translations ∂_x u, ∂_y u.

Each geometry declares which of these it has (``round``, ``axisymmetric``,
``translations`` of :class:`~geometries.base.Geometry`); nothing here names a kind.

They act through the grid's covariant gradient (spectral: exact for band-limited u; on
the sphere L_x, L_y, L_z keep each degree l, so P G u = G u there) and are projected.
:func:`symmetry_directions` turns them into an orthonormal basis of span{G_k u} (area
inner product), dropping generators that act trivially on u (u = 0, an axisymmetric
u for L_z) or that repeat others.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

Array = np.ndarray

ACTION_RTOL = 1e-6
"""Directions G u with a singular value below this × the largest are dropped."""


def generators(grid) -> dict[str, Callable[[Array], Array]]:
    """The symmetry generators of the grid's surface: name → (u ↦ G u), possibly empty.

    The geometry declares its own isometries (:class:`~geometries.base.Geometry`'s
    ``round``, ``axisymmetric`` and ``translations``), so a new surface plugin touches
    nothing here: a round sphere in polar coordinates has L_x, L_y, L_z, an axisymmetric
    surface (torus, surface of revolution, spheroid) ∂_θ1, a flat one its translations."""
    geometry = grid.geometry
    operators = grid.operators
    if getattr(geometry, "round", False):
        phi, theta = grid.coordinate_arrays
        sin_phi, cos_phi = np.sin(phi), np.cos(phi)
        cot_theta = np.cos(theta) / np.sin(theta)

        def rotation(axis: str) -> Callable[[Array], Array]:
            def act(u: Array) -> Array:
                d_phi, d_theta = operators.covariant_gradient(u)
                if axis == "x":
                    return -sin_phi * d_theta - cot_theta * cos_phi * d_phi
                if axis == "y":
                    return cos_phi * d_theta - cot_theta * sin_phi * d_phi
                return np.array(d_phi)

            return act

        return {f"L_{axis}": rotation(axis) for axis in ("x", "y", "z")}
    axes = tuple(getattr(geometry, "translations", ()))
    if getattr(geometry, "axisymmetric", False):
        axes = (0, *[k for k in axes if k != 0])
    return {f"d_{grid.axes[k]}": _derivative(operators, k) for k in axes}


def _derivative(operators, axis: int) -> Callable[[Array], Array]:
    def act(u: Array) -> Array:
        return np.array(operators.covariant_gradient(u)[axis])

    return act


def symmetry_directions(system, u: Array) -> tuple[Array, list[str]]:
    """An area-orthonormal basis of span{P G_k u}, shape ``(m, n1, n2)``, and the names of
    the generators whose action it spans (m ≤ their number; 0 for u = 0).

    Args:
        system: the :class:`~sandbox.steady.system.SteadySystem`.
        u: grid values.
    """
    acting = generators(system.grid)
    u = np.asarray(u, dtype=float).reshape(system.shape)
    if not acting or not np.any(u):
        return np.zeros((0, *system.shape)), []
    names = list(acting)
    actions = np.array([system.project(acting[name](u)) for name in names])
    flat = np.array([system.to_krylov(a) for a in actions])  # rows: √w G_k u
    left, values, right = np.linalg.svd(flat, full_matrices=False)
    if values[0] == 0:
        return np.zeros((0, *system.shape)), []
    keep = values > ACTION_RTOL * values[0]
    basis = right[keep]  # orthonormal rows in Krylov coordinates
    directions = np.array([system.from_krylov(row) for row in basis])
    # name the generators that carry the kept directions (largest weights first)
    weights = np.abs(left[:, keep]) * values[keep]
    spanned = [names[i] for i in np.argsort(-weights.max(axis=1))[: int(keep.sum())]]
    return directions, sorted(spanned)
