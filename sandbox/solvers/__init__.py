"""Stiff solvers for the wrinkling models, registered with py-pde by name.

They come in through the entry-point group ``sandbox.solvers`` (:data:`.base.SOLVERS`),
so an outside package adds one without editing this one; :func:`registered` lists them.

The first use of a name of this package (``from sandbox.solvers import registered``)
imports every built-in solver, which registers ``etd1``, ``etdrk2`` (adaptive with
``adaptive=True``), ``etdrk4``, ``sbdf2`` and ``stabilized`` (energy-stable), so that
``model.solve(state, t_range, dt, solver="etdrk4")`` works as for py-pde's own solvers;
importing :mod:`sandbox.models` (every model comes from there) does that too. The names
are imported on first use (PEP 562) so that the ``solver`` section's checks
(:mod:`.options`, :func:`sandbox.scene.check_sections`) import neither py-pde nor numba;
where py-pde is imported already, importing the package registers the solvers at once
(``import pde`` then ``import sandbox.solvers``: ``solver="etdrk4"`` works).

Modules: :mod:`.phi` (φ-functions), :mod:`.linear` (bases in which L is cheap),
:mod:`.base` (stepping loop, dt control, blow-up guard), :mod:`.exponential`,
:mod:`.imex`, :mod:`.stabilized`, :mod:`.options` (the ``solver`` section).
"""

from __future__ import annotations

import sys
from typing import Any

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


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module 'sandbox.solvers' has no attribute {name!r}")
    from .base import NumericalBlowupError, RunInterrupted, StiffSolver, registered, solver_class
    from .exponential import ETD1Solver, ETDRK2Solver, ETDRK4Solver
    from .imex import SBDF2Solver
    from .stabilized import StabilizedSolver

    names = {
        "ETD1Solver": ETD1Solver,
        "ETDRK2Solver": ETDRK2Solver,
        "ETDRK4Solver": ETDRK4Solver,
        "NumericalBlowupError": NumericalBlowupError,
        "RunInterrupted": RunInterrupted,
        "SBDF2Solver": SBDF2Solver,
        "StabilizedSolver": StabilizedSolver,
        "StiffSolver": StiffSolver,
        "registered": registered,
        "solver_class": solver_class,
    }
    globals().update(names)
    return names[name]


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


if "pde" in sys.modules:  # py-pde is loaded: registering the solvers costs little now
    __getattr__("registered")
