"""Surfaces for the wrinkling sandbox: geometry, py-pde grids and operators.

Public names (docs/guide/geometries.md): :class:`Plane`, :class:`Sphere`, :class:`Torus`,
:class:`SurfaceOfRevolution`, :func:`get`, :func:`available`; the base class
:class:`Geometry` for plugins and the py-pde grid :class:`SurfaceGrid`.

The names are imported on first use (PEP 562): ``import geometries``, or one of its
light modules (:mod:`.validation`, :mod:`.kinds`, :mod:`.expressions`), imports neither
py-pde nor numba, so that a scene's section checks do not wait for them. The first name
used imports them all, the registry too (which installs the factory through which
:meth:`SurfaceGrid.from_state` rebuilds a geometry).
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "Geometry",
    "Plane",
    "Sphere",
    "SurfaceGrid",
    "SurfaceOfRevolution",
    "Torus",
    "available",
    "geometry_class",
    "get",
]


def __getattr__(name: str) -> Any:
    if name not in __all__:
        raise AttributeError(f"module 'geometries' has no attribute {name!r}")
    from .base import Geometry
    from .grid import SurfaceGrid
    from .plane import Plane
    from .registry import available, geometry_class, get  # installs the grids' factory
    from .revolution import SurfaceOfRevolution
    from .sphere import Sphere
    from .torus import Torus

    names = {
        "Geometry": Geometry,
        "Plane": Plane,
        "Sphere": Sphere,
        "SurfaceGrid": SurfaceGrid,
        "SurfaceOfRevolution": SurfaceOfRevolution,
        "Torus": Torus,
        "available": available,
        "geometry_class": geometry_class,
        "get": get,
    }
    globals().update(names)
    return names[name]


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
