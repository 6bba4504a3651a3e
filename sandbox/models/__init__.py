"""PDE models of the wrinkling sandbox (py-pde PDE classes with energies and L + N splits).

Modules:
    base            :class:`WrinklingPDE`, the gradient flow ∂t u = L u + N(u) they share
    eq43            :class:`SphereWrinklingPDE`, Eq. (43) with its energy (37)
    eq34            :class:`SurfaceWrinklingPDE`, Eq. (34) with its energy (33b)
    normal_form     :func:`swift_hohenberg_pde` (Eq. 64) and :class:`NormalFormPDE` (Eq. 65)
    spectral_basis  :func:`spectral_basis`, the basis in which Δ of a grid is diagonal
    coefficients    :func:`real_coefficient`, validation of model coefficients
"""

from .base import WrinklingPDE
from .eq34 import SurfaceWrinklingPDE
from .eq43 import SphereWrinklingPDE
from .normal_form import NormalFormPDE, swift_hohenberg_pde
from .spectral_basis import SpectralBasis, spectral_basis

__all__ = [
    "NormalFormPDE",
    "SpectralBasis",
    "SphereWrinklingPDE",
    "SurfaceWrinklingPDE",
    "WrinklingPDE",
    "spectral_basis",
    "swift_hohenberg_pde",
]
