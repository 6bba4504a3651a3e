"""The basis in which the Laplace–Beltrami operator Δ of a grid is diagonal.

Stiff solvers treat the linear part L = γ0Δ − γ2Δ² − a of Eqs. (43)/(64) exactly, which
is cheap where Δ is diagonal: spherical harmonics on spectral sphere grids, the 2-D real
FFT on spectral plane grids. The operator family of the grid knows its basis
(:meth:`geometries.operators.base.OperatorFamily.diagonal_basis`); the torus (metric
depending on θ2) and finite-volume grids have none, and :func:`spectral_basis` says so.
"""

from __future__ import annotations

from geometries.operators.base import DiagonalBasis

__all__ = ["spectral_basis"]


def spectral_basis(grid) -> DiagonalBasis:
    """The basis of ``grid`` in which Δ is diagonal, or a ValueError if it has none."""
    basis = grid.operators.diagonal_basis()
    if basis is None:
        msg = (
            f"the Laplace–Beltrami operator is not diagonal in a spectral basis on "
            f"{grid.geometry!r} with method={grid.method!r}: only spectral sphere grids "
            "(spherical harmonics) and spectral plane grids (2-D FFT) have such a basis"
        )
        raise ValueError(msg)
    return basis
