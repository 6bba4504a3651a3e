"""Shared fixtures: small grids of every geometry and operator family."""

from __future__ import annotations

import matplotlib
import pytest

import geometries

matplotlib.use("Agg")

GRIDS = {
    "plane-spectral": (lambda: geometries.Plane(20.0, 30.0), (32, 48), "spectral"),
    "plane-fd": (lambda: geometries.Plane(20.0, 30.0), (32, 48), "fd"),
    "sphere-spectral": (lambda: geometries.Sphere(5.0), (64, 32), "spectral"),
    "sphere-fd": (lambda: geometries.Sphere(5.0), (64, 32), "fd"),
    "torus-spectral": (lambda: geometries.Torus(3.0, 1.0), (64, 32), "spectral"),
    "torus-fd": (lambda: geometries.Torus(3.0, 1.0), (64, 32), "fd"),
}


@pytest.fixture(params=sorted(GRIDS))
def surface_grid(request):
    """A grid of each geometry with each operator family."""
    make_geometry, shape, method = GRIDS[request.param]
    return make_geometry().make_grid(shape, method=method)
