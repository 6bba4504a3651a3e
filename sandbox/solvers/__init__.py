"""Stiff solvers for the wrinkling models, registered with py-pde by name.

They come in through the entry-point group ``sandbox.solvers`` (:data:`.base.SOLVERS`),
so an outside package adds one without editing this one; :func:`registered` lists them.

Importing this package registers ``etd1``, ``etdrk2`` (adaptive with ``adaptive=True``),
``etdrk4``, ``sbdf2`` and ``stabilized`` (energy-stable), so that
``model.solve(state, t_range, dt, solver="etdrk4")`` works as for py-pde's own solvers.

Modules: :mod:`.phi` (φ-functions), :mod:`.linear` (bases in which L is cheap),
:mod:`.base` (stepping loop, dt control, blow-up guard), :mod:`.exponential`,
:mod:`.imex`, :mod:`.stabilized`.
"""

from .base import NumericalBlowupError, RunInterrupted, StiffSolver, registered, solver_class
from .exponential import ETD1Solver, ETDRK2Solver, ETDRK4Solver
from .imex import SBDF2Solver
from .stabilized import StabilizedSolver

__all__ = [
    "ETD1Solver",
    "ETDRK2Solver",
    "ETDRK4Solver",
    "NumericalBlowupError",
    "RunInterrupted",
    "SBDF2Solver",
    "StabilizedSolver",
    "StiffSolver",
    "registered",
    "solver_class",
]
