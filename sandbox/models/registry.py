"""Finding models by name: the entry-point group ``sandbox.models``.

A model plugin is one module with a :class:`~sandbox.models.base.WrinklingPDE` subclass
that declares its ``equation`` name and ``Coefficients``, and an entry point::

    [project.entry-points."sandbox.models"]
    drift43 = "my_package.drift:DriftPDE"

Then ``model: {equation: drift43, coefficients: {...}}`` in a scene builds it, and
``sandbox info`` lists it; nothing in this repository is edited. The seed's models
(eq43, eq34, normal-form) come in the same way.
"""

from __future__ import annotations

from geometries.plugins import PluginRegistry

from .base import WrinklingPDE

GROUP = "sandbox.models"
MODELS = PluginRegistry(
    GROUP,
    {
        "eq43": "sandbox.models.eq43:SphereWrinklingPDE",
        "eq34": "sandbox.models.eq34:SurfaceWrinklingPDE",
        "normal-form": "sandbox.models.normal_form:NormalFormPDE",
    },
    WrinklingPDE,
    "model equation",
)


def available() -> dict[str, str]:
    """Names of all known models and the ``module:Class`` that implements each."""
    return MODELS.targets()


def model_class(equation: str) -> type[WrinklingPDE]:
    """The model class registered as ``equation`` (KeyError with a did-you-mean)."""
    cls = MODELS.load(equation)
    if cls.equation != equation:
        msg = f"{cls.__name__} declares equation {cls.equation!r}, registered as {equation!r}"
        raise TypeError(msg)
    return cls
