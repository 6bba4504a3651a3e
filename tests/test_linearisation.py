"""``nonlinear_jvp`` (N'(u)v, exact) of every model against difference quotients of N.

N of Eqs. (43), (34) and the normal form is a cubic polynomial in u and its derivatives,
so the fourth-order centred quotient

    [−N(u + 2hv) + 8N(u + hv) − 8N(u − hv) + N(u − 2hv)] / (12h)

has no truncation error: it equals N'(u)v to rounding (about 1e-12 here), and any term
missing from or wrong in the linearisation shows at its own size. Fields are smooth
random ones (heat-kernel filtered), on the plane, the sphere and the torus, with
spectral and finite-volume operators.
"""

from __future__ import annotations

import numpy as np
import pytest

import geometries
from geometries.fields import SurfaceScalarField
from sandbox.models import NormalFormPDE, SphereWrinklingPDE, SurfaceWrinklingPDE
from sandbox.models.ramp import LinearRamp, RampedPDE

EQ43 = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.015, "b": 0.01, "c": 0.01}
MATERIAL = {
    "gamma_bar": -0.05,
    "a_tilde": 0.03,
    "a2_tilde": -0.01,
    "sigma_e": 0.5,
    "c_tilde": 0.002,
    "Es_over_Ef": 0.01,
}

GRIDS = {
    "plane": lambda method: geometries.Plane(20.0, 16.0).make_grid((32, 24), method=method),
    "sphere": lambda method: geometries.Sphere(6.0).make_grid((32, 16), method=method),
    "torus": lambda method: geometries.Torus(8.0, 3.0).make_grid((32, 16), method=method),
}


def smooth_field(grid, seed: int, size: float = 2.0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    field = SurfaceScalarField(grid, rng.standard_normal(grid.shape)).smooth(1.0)
    data = grid.operators.project(field.data)
    return size * data / np.max(np.abs(data))


def relative_error(model, grid) -> float:
    """‖exact − quotient‖ / ‖exact‖ (area-weighted) at random smooth u, v."""
    u, v = smooth_field(grid, 1), smooth_field(grid, 2, 1.0)
    h = 1e-3

    def rate(w: np.ndarray) -> np.ndarray:
        return model.nonlinear_rate(w, grid)

    quotient = (-rate(u + 2 * h * v) + 8 * rate(u + h * v) - 8 * rate(u - h * v)) / (12 * h)
    quotient += rate(u - 2 * h * v) / (12 * h)
    exact = model.nonlinear_jvp(u, v, grid)
    volumes = grid.cell_volumes
    norm = np.sqrt(np.sum(volumes * exact**2))
    assert norm > 0
    return float(np.sqrt(np.sum(volumes * (exact - quotient) ** 2)) / norm)


def models(geometry) -> dict:
    found = {
        "eq43": SphereWrinklingPDE(**EQ43, Gamma1=0.05, Gamma2=0.01),
        "eq43-polynomial": SphereWrinklingPDE(**EQ43),
        "normal-form": NormalFormPDE(0.5, 0.3),
        "eq34": SurfaceWrinklingPDE(geometry, nu=0.3, **EQ43),
        "eq34-nu0": SurfaceWrinklingPDE(geometry, nu=0.0, **EQ43),
    }
    if geometry.kind == "torus":
        found["eq34-local"] = SurfaceWrinklingPDE.with_local_coefficients(
            geometry, nu=0.4, **MATERIAL
        )
    return found


@pytest.mark.parametrize("method", ["spectral", "fd"])
@pytest.mark.parametrize("surface", sorted(GRIDS))
def test_jvp_is_the_derivative_of_the_nonlinear_rate(surface, method):
    grid = GRIDS[surface](method)
    for name, model in models(grid.geometry).items():
        assert relative_error(model, grid) < 1e-9, name


def test_jvp_at_the_flat_state_is_the_linear_coefficient():
    """At u = 0 N'(0)v = 0 for Eq. (43) and (34) with constant coefficients: J = L there."""
    grid = GRIDS["sphere"]("spectral")
    v = smooth_field(grid, 3)
    for model in models(grid.geometry).values():
        assert np.max(np.abs(model.nonlinear_jvp(np.zeros(grid.shape), v, grid))) == 0.0


def test_ramped_model_has_no_linearisation():
    geometry = geometries.Sphere(6.0)
    ramp = RampedPDE(lambda a: SphereWrinklingPDE(**{**EQ43, "a": a}), LinearRamp(0.01, 0.02, 10.0))
    grid = geometry.make_grid((16, 8))
    with pytest.raises(NotImplementedError, match="exact linearisation"):
        ramp.nonlinear_jvp(np.zeros(grid.shape), np.zeros(grid.shape), grid)
