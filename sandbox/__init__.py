"""Wrinkling sandbox: generalized Swift-Hohenberg theory on curved surfaces.

Importing the package registers the stiff solvers with py-pde by name (``etd1``,
``etdrk2``, ``etdrk4``, ``sbdf2``, ``stabilized``), so that ``model.solve(state, ...,
solver="etdrk4")`` works wherever a model comes from.
"""

__version__ = "0.1.0"

from . import solvers  # noqa: F401  (registers the solvers with py-pde)
