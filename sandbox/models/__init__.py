"""PDE models of the wrinkling sandbox (py-pde PDE classes with energies and L + N splits).

Modules:
    eq43            :class:`SphereWrinklingPDE`, Eq. (43) with its energy (37)
    spectral_basis  :func:`spectral_basis`, the basis in which Δ of a grid is diagonal
    coefficients    :func:`real_coefficient`, validation of model coefficients
"""

from .eq43 import SphereWrinklingPDE
from .spectral_basis import SpectralBasis, spectral_basis

__all__ = ["SpectralBasis", "SphereWrinklingPDE", "spectral_basis"]
