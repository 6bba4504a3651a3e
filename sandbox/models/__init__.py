"""PDE models of the wrinkling sandbox (py-pde PDE classes with energies and L + N splits).

Models are plugins (entry-point group ``sandbox.models``, :mod:`.registry`); each
declares its scene name and its coefficients (:mod:`.coefficients`).

Modules:
    base            :class:`WrinklingPDE`, the gradient flow ∂t u = L u + N(u) they share
    eq43            :class:`SphereWrinklingPDE`, Eq. (43) with its energy (37)
    eq34            :class:`SurfaceWrinklingPDE`, Eq. (34) with its energy (33b)
    normal_form     :func:`swift_hohenberg_pde` (Eq. 64) and :class:`NormalFormPDE` (Eq. 65)
    ramp            :class:`RampedPDE`: coefficients of a ramped parameter, L_0 + N(u, t)
    coefficients    :class:`Coefficients`, :func:`coefficient`: declared coefficients;
                    :class:`TableI`, the material route of Table I
    registry        :func:`model_class`, :func:`available`: models by name
    spectral_basis  :func:`spectral_basis`, the basis in which Δ of a grid is diagonal

Importing the package registers the stiff solvers (:mod:`sandbox.solvers`) with py-pde, so
that ``model.solve(state, t_range, dt, solver="etdrk4")`` works for every model here and
every model plugin (they subclass :class:`WrinklingPDE`, which comes in through here).
"""

# every model comes through this package, so its solves find the stiff solvers by name
# (solver="etdrk4"): the first name of sandbox.solvers imports (registers) them all
from ..solvers import registered  # noqa: F401
from .base import WrinklingPDE
from .coefficients import Coefficients, TableI, coefficient
from .eq34 import Eq34Coefficients, SurfaceWrinklingPDE
from .eq43 import Eq43Coefficients, SphereWrinklingPDE
from .normal_form import NormalFormCoefficients, NormalFormPDE, swift_hohenberg_pde
from .ramp import LinearRamp, RampedPDE
from .registry import available, model_class
from .spectral_basis import spectral_basis

__all__ = [
    "Coefficients",
    "Eq34Coefficients",
    "Eq43Coefficients",
    "LinearRamp",
    "NormalFormCoefficients",
    "NormalFormPDE",
    "RampedPDE",
    "SphereWrinklingPDE",
    "SurfaceWrinklingPDE",
    "TableI",
    "WrinklingPDE",
    "available",
    "coefficient",
    "model_class",
    "spectral_basis",
    "swift_hohenberg_pde",
]
