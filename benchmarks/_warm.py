"""The state the per-step benchmarks time from: an ``etd1`` stepper warmed on band-limited
random data (RMS 0.5), past the first steps, where max|u| still moves."""

from __future__ import annotations

from typing import Any

import numpy as np

DT = 1.0
WARM_STEPS = 20


def warm_etd1(grid: Any, model: Any, dt: float = DT) -> tuple[Any, Any, float]:
    """(state, stepper, t reached) after :data:`WARM_STEPS` ETD1 steps of ``model``."""
    import pde

    from sandbox.solvers import registered
    from sandbox.solvers.linear import laplacian_basis

    basis = laplacian_basis(grid)
    rng = np.random.default_rng(1)
    u0 = basis.backward(basis.forward(rng.standard_normal(grid.shape)))
    u0 *= 0.5 / np.std(u0)
    state = pde.ScalarField(grid, u0.copy())
    stepper = registered()["etd1"](model).make_stepper(state, dt)
    return state, stepper, stepper(state, 0.0, WARM_STEPS * dt)
