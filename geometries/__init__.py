"""Surfaces for the wrinkling sandbox: geometry, py-pde grids and operators.

Public names (docs/guide/geometries.md): :class:`Plane`, :class:`Sphere`, :class:`Torus`,
:class:`SurfaceOfRevolution`, :func:`get`, :func:`available`; the base class
:class:`Geometry` for plugins and the py-pde grid :class:`SurfaceGrid`.
"""

from .base import Geometry
from .grid import SurfaceGrid
from .plane import Plane
from .registry import available, geometry_class, get
from .revolution import SurfaceOfRevolution
from .sphere import Sphere
from .torus import Torus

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
