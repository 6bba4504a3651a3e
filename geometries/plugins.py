"""Entry-point registries: how plugins (geometries, models) come in without editing the repo.

A plugin package declares, in its pyproject.toml, an entry point in a group, e.g.

    [project.entry-points."sandbox.geometries"]
    spheroid = "my_package.spheroid:Spheroid"

and :class:`PluginRegistry` finds it by name. The built-in plugins are declared the same
way in this repository's pyproject.toml and are also known without installation, so a
source checkout works. Loading a name imports only that plugin's module.
"""

from __future__ import annotations

from importlib import import_module
from importlib.metadata import entry_points

from .validation import did_you_mean

__all__ = ["PluginRegistry"]


class PluginRegistry:
    """The classes of one entry-point group, by name.

    Args:
        group: the entry-point group (e.g. ``"sandbox.models"``).
        builtin: name → ``"module:Class"`` of the plugins that ship with the sandbox.
        base: the class every plugin must subclass.
        what: what a plugin is, in words ("geometry kind", "model equation").
    """

    def __init__(self, group: str, builtin: dict[str, str], base: type, what: str):
        self.group, self.builtin, self.base, self.what = group, dict(builtin), base, what

    def targets(self) -> dict[str, str]:
        """Every known name and the ``module:Class`` that implements it, sorted by name."""
        targets = dict(self.builtin)
        targets.update({ep.name: ep.value for ep in entry_points(group=self.group)})
        return dict(sorted(targets.items()))

    def load(self, name: str) -> type:
        """The class registered as ``name`` (KeyError with a did-you-mean if unknown;
        TypeError if the entry point is not a subclass of ``base``)."""
        targets = self.targets()
        if not isinstance(name, str) or name not in targets:
            hint = did_you_mean(name, targets)
            msg = f"unknown {self.what} {name!r}; available: {sorted(targets)}{hint}"
            raise KeyError(msg)
        module, _, attribute = targets[name].partition(":")
        cls = getattr(import_module(module), attribute)
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            msg = (
                f"entry point {targets[name]!r} of group {self.group!r} is not a "
                f"{self.base.__name__} subclass"
            )
            raise TypeError(msg)
        return cls
