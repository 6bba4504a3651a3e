"""Geometry kinds by name: the entry-point group ``sandbox.geometries`` and the built-in surfaces.

:data:`KINDS` knows every name (the built-in ones and those of installed plugin packages)
without importing any surface, py-pde or numba, so that a scene's ``geometry.kind`` is
checked before anything is built (:func:`sandbox.scene.check_sections`);
:mod:`geometries.registry` loads and builds them.
"""

from __future__ import annotations

from .plugins import PluginRegistry

GROUP = "sandbox.geometries"
KINDS = PluginRegistry(
    GROUP,
    {
        "plane": "geometries.plane:Plane",
        "sphere": "geometries.sphere:Sphere",
        "torus": "geometries.torus:Torus",
        "surface_of_revolution": "geometries.revolution:SurfaceOfRevolution",
    },
    "geometries.base:Geometry",
    "geometry kind",
)
