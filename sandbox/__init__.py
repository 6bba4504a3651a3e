"""Wrinkling sandbox: generalized Swift-Hohenberg theory on curved surfaces.

The names a notebook needs, without deep imports::

    import sandbox
    ds = sandbox.run("experiments/quickstart.yaml")  # checked, run, in memory (xarray)
    ds = sandbox.run(scene, output="out/q.nc", callback=lambda state, t: ...)
    ds = sandbox.open("out/q.nc")                    # verified, then xarray.open_dataset
    sandbox.pattern(ds), sandbox.wavelength(ds)

models      SphereWrinklingPDE (Eq. 43), SurfaceWrinklingPDE (Eq. 34), NormalFormPDE
            (Eq. 65), model_class, theory
solvers     ETD1Solver, ETDRK2Solver, ETDRK4Solver, SBDF2Solver, StabilizedSolver
            (also by name through py-pde: solver="etdrk4"), NumericalBlowupError
trackers    NetCDFWriter, ProgressLine, StatisticsTracker, SteadyStateStop,
            ResolutionGuard, PatternTracker, BlowupGuard
scenes      load_scene, validate, make_plan, Plan, run_scene, SceneError
analysis    open_result, wavelength, pattern, regional_statistics, grid_of, classify
python API  run, open, to_xarray (sandbox.api: a scene to an xarray.Dataset; a file; a
            py-pde storage)

Every name is imported on first use (PEP 562), so ``import sandbox`` imports neither
py-pde nor numba and ``sandbox --help`` or a refused scene's message does not wait for
them. The stiff solvers are registered with py-pde by name where every solve comes from:
importing :mod:`sandbox.models` (any model, a model plugin too) imports
:mod:`sandbox.solvers`, whose classes register themselves.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    "SphereWrinklingPDE": "sandbox.models",
    "SurfaceWrinklingPDE": "sandbox.models",
    "NormalFormPDE": "sandbox.models",
    "model_class": "sandbox.models",
    "theory": "sandbox.theory",
    "ETD1Solver": "sandbox.solvers",
    "ETDRK2Solver": "sandbox.solvers",
    "ETDRK4Solver": "sandbox.solvers",
    "SBDF2Solver": "sandbox.solvers",
    "StabilizedSolver": "sandbox.solvers",
    "NumericalBlowupError": "sandbox.solvers",
    "NetCDFWriter": "sandbox.trackers",
    "ProgressLine": "sandbox.trackers",
    "StatisticsTracker": "sandbox.trackers",
    "SteadyStateStop": "sandbox.trackers",
    "ResolutionGuard": "sandbox.trackers",
    "PatternTracker": "sandbox.trackers",
    "BlowupGuard": "sandbox.trackers",
    "load_scene": "sandbox.config",
    "validate": "sandbox.config",
    "SceneError": "sandbox.config",
    "run_scene": "sandbox.experiment",
    "make_plan": "sandbox.plan",
    "Plan": "sandbox.plan",
    "open_result": "sandbox.analysis",
    "wavelength": "sandbox.analysis",
    "pattern": "sandbox.analysis",
    "regional_statistics": "sandbox.analysis",
    "grid_of": "sandbox.analysis",
    "classify": "sandbox.patterns",
    "run": "sandbox.api",
    "open": "sandbox.api",
    "to_xarray": "sandbox.api",
}

# ``open`` is left out of ``from sandbox import *``: it would shadow the builtin
__all__ = ["__version__", *sorted(set(_LAZY) - {"open"})]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'sandbox' has no attribute {name!r}")
    module = import_module(_LAZY[name])
    value = module if name == "theory" else getattr(module, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
