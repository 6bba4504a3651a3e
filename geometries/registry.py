"""Finding geometries by name: the entry-point group ``sandbox.geometries``.

A plugin package declares, in its pyproject.toml,

    [project.entry-points."sandbox.geometries"]
    spheroid = "my_package.spheroid:Spheroid"

and ``geometries.get("spheroid", a=40, c=60)`` builds it; nothing in this repository is
edited. The built-in surfaces are declared the same way; they are also known without
installation so that a source checkout works (:class:`~geometries.plugins.PluginRegistry`,
which the sandbox's models use too).
"""

from __future__ import annotations

from typing import Any

from .base import Geometry
from .grid import set_geometry_factory
from .kinds import GROUP, KINDS  # noqa: F401  (GROUP: the group, named here as before)

GEOMETRIES = KINDS
"""The registry of the group (:mod:`geometries.kinds`: the names, known without importing
any surface)."""


def available() -> dict[str, str]:
    """Names of all known geometries and the ``module:Class`` that implements each."""
    return GEOMETRIES.targets()


def geometry_class(kind: str) -> type[Geometry]:
    """The Geometry subclass registered as ``kind`` (KeyError with a did-you-mean)."""
    return GEOMETRIES.load(kind)


def get(kind: str, **parameters: Any) -> Geometry:
    """Build the geometry registered as ``kind`` with the given parameters."""
    cls = geometry_class(kind)
    try:
        return cls(**parameters)
    except TypeError as err:
        msg = f"geometry {kind!r}: {err}"
        raise TypeError(msg) from None


# SurfaceGrid.from_state rebuilds geometries through this registry; the grid layer, below
# this one, gets the lookup here instead of importing it
set_geometry_factory(get)
