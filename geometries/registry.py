"""Finding geometries by name: the entry-point group ``sandbox.geometries``.

A plugin package declares, in its pyproject.toml,

    [project.entry-points."sandbox.geometries"]
    spheroid = "my_package.spheroid:Spheroid"

and ``geometries.get("spheroid", a=40, c=60)`` builds it; nothing in this repository is
edited. The built-in surfaces are declared the same way; they are also known without
installation so that a source checkout works.
"""

from __future__ import annotations

import difflib
from importlib import import_module
from importlib.metadata import entry_points
from typing import Any

from .base import Geometry

GROUP = "sandbox.geometries"
_BUILTIN = {
    "plane": "geometries.plane:Plane",
    "sphere": "geometries.sphere:Sphere",
    "torus": "geometries.torus:Torus",
    "surface_of_revolution": "geometries.revolution:SurfaceOfRevolution",
}


def _targets() -> dict[str, str]:
    targets = dict(_BUILTIN)
    targets.update({ep.name: ep.value for ep in entry_points(group=GROUP)})
    return targets


def _load(target: str) -> type[Geometry]:
    module, _, attr = target.partition(":")
    cls = getattr(import_module(module), attr)
    if not (isinstance(cls, type) and issubclass(cls, Geometry)):
        msg = f"entry point {target!r} of group {GROUP!r} is not a Geometry subclass"
        raise TypeError(msg)
    return cls


def available() -> dict[str, str]:
    """Names of all known geometries and the ``module:Class`` that implements each."""
    return dict(sorted(_targets().items()))


def geometry_class(kind: str) -> type[Geometry]:
    """The Geometry subclass registered as ``kind``."""
    targets = _targets()
    if kind not in targets:
        close = difflib.get_close_matches(str(kind), targets, n=1)
        hint = f" Did you mean {close[0]!r}?" if close else ""
        msg = f"unknown geometry kind {kind!r}; available: {sorted(targets)}.{hint}"
        raise KeyError(msg)
    return _load(targets[kind])


def get(kind: str, **parameters: Any) -> Geometry:
    """Build the geometry registered as ``kind`` with the given parameters."""
    cls = geometry_class(kind)
    try:
        return cls(**parameters)
    except TypeError as err:
        msg = f"geometry {kind!r}: {err}"
        raise TypeError(msg) from None
