"""Integral identities of the discrete operators on random smooth fields.

∫Δu dω = 0, ∫vΔu dω = −∫∇u·∇v dω, ∫vΔ²u dω = ∫ΔuΔv dω, ∫∇·V dω = 0 and the divergence
form ∫w ∇_β(f T^{αβ}∇_α u) dω = −∫ f T^{αβ} ∂_α u ∂_β w dω for T = a, b, c.
Spectral families hold them to round-off; finite volumes hold the conservative ones to
round-off and the others to their second-order truncation error.
"""

from __future__ import annotations

import numpy as np
import pde
import pytest


def smooth_random_field(grid, seed: int, modes: int = 4) -> np.ndarray:
    """Random low modes of the embedding (of the periodic box's angles on the plane)."""
    rng = np.random.default_rng(seed)
    if grid.geometry.kind == "plane":
        angles = [
            2 * np.pi * c / (hi - lo)
            for c, (lo, hi) in zip(grid.coordinate_arrays, grid.axes_bounds, strict=True)
        ]
        xyz = np.array([np.cos(angles[0]), np.sin(angles[0]), np.cos(angles[1])]) * np.sin(
            angles[1]
        )
    else:
        xyz = grid.geometry.embedding(*grid.coordinate_arrays)
        xyz = xyz / np.max(np.abs(xyz))
    value = np.zeros(grid.shape)
    for _ in range(modes):
        k = rng.normal(size=3) * 1.5
        value += rng.normal() * np.cos(np.einsum("i,i...->...", k, xyz) + rng.uniform(0, 2 * np.pi))
    return value


def integral(grid, data):
    return float(np.sum(grid.cell_volumes * data))


def tolerance(grid) -> float:
    return 1e-10 if grid.method == "spectral" else 3e-2


@pytest.mark.slow
def test_integral_of_laplacian_and_divergence_vanish(surface_grid):
    u = pde.ScalarField(surface_grid, smooth_random_field(surface_grid, 1))
    scale = integral(surface_grid, np.abs(u.laplace(None).data))
    assert abs(u.laplace(None).integral) < 1e-12 * scale
    div = u.gradient(None).divergence(None)
    assert abs(div.integral) < 1e-12 * integral(surface_grid, np.abs(div.data))


def test_green_identity(surface_grid):
    u = pde.ScalarField(surface_grid, smooth_random_field(surface_grid, 2))
    v = pde.ScalarField(surface_grid, smooth_random_field(surface_grid, 3))
    lhs = (v * u.laplace(None)).integral
    rhs = -(u.gradient(None).dot(v.gradient(None))).integral
    assert abs(lhs - rhs) <= tolerance(surface_grid) * abs(rhs)


def test_bilaplace_is_symmetric(surface_grid):
    """∫vΔ²u = ∫ΔuΔv: exact for both families (Δ is self-adjoint in the cell-volume product)."""
    u = pde.ScalarField(surface_grid, smooth_random_field(surface_grid, 4))
    v = pde.ScalarField(surface_grid, smooth_random_field(surface_grid, 5))
    lhs = (v * u.apply_operator("bilaplace", None)).integral
    rhs = (u.laplace(None) * v.laplace(None)).integral
    assert abs(lhs - rhs) <= 1e-10 * abs(rhs)


@pytest.mark.parametrize("tensor", ["metric", "curvature", "third_form"])
def test_divergence_form_integrates_by_parts(surface_grid, tensor):
    ops = surface_grid.operators
    u = smooth_random_field(surface_grid, 6)
    w = smooth_random_field(surface_grid, 7)
    f = 2.0 + np.tanh(smooth_random_field(surface_grid, 8))
    flux_form = ops.divergence_form(u, tensor, weight=f)
    assert (
        abs(integral(surface_grid, flux_form))
        < 1e-12 * integral(surface_grid, np.abs(flux_form)) + 1e-300
    )
    du, dw = ops.covariant_gradient(u), ops.covariant_gradient(w)
    lhs = integral(surface_grid, w * flux_form)
    rhs = -integral(surface_grid, f * np.einsum("a...,ab...,b...->...", du, ops.tensor(tensor), dw))
    if surface_grid.geometry.kind == "plane" and tensor != "metric":
        assert lhs == rhs == 0.0  # the plane is flat: b = c = 0
    else:
        # the pointwise product f T ∇u is not band-limited: a spectral family holds the
        # identity to the truncation of that product (1e-8 here), not to round-off
        spectral_product = 1e-7 if surface_grid.method == "spectral" else tolerance(surface_grid)
        assert abs(lhs - rhs) <= spectral_product * abs(rhs)
