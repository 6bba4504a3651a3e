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
        base: the class every plugin must subclass, or its ``"module:Class"`` (imported
            only when a plugin is loaded, so that the names are known without it).
        what: what a plugin is, in words ("geometry kind", "model equation").
    """

    def __init__(self, group: str, builtin: dict[str, str], base: type | str, what: str):
        self.group, self.builtin, self._base, self.what = group, dict(builtin), base, what

    @property
    def base(self) -> type:
        """The class every plugin must subclass."""
        if isinstance(self._base, str):
            self._base = _attribute(self._base)
        return self._base

    def targets(self) -> dict[str, str]:
        """Every known name and the ``module:Class`` that implements it, sorted by name."""
        targets = dict(self.builtin)
        targets.update({ep.name: ep.value for ep in entry_points(group=self.group)})
        return dict(sorted(targets.items()))

    def unknown(self, name: object, targets: dict[str, str] | None = None) -> str | None:
        """What is wrong with ``name`` where it is no known name (the names available and
        a did-you-mean), else None; no plugin is imported. ``targets``: those of
        :meth:`targets`, where the caller has them already."""
        targets = self.targets() if targets is None else targets
        if isinstance(name, str) and name in targets:
            return None
        hint = did_you_mean(name, targets)
        return f"unknown {self.what} {name!r}; available: {sorted(targets)}{hint}"

    def load(self, name: str) -> type:
        """The class registered as ``name`` (KeyError with a did-you-mean if unknown;
        TypeError if the entry point is not a subclass of ``base``)."""
        targets = self.targets()
        problem = self.unknown(name, targets)
        if problem is not None:
            raise KeyError(problem)
        cls = _attribute(targets[name])
        if not (isinstance(cls, type) and issubclass(cls, self.base)):
            msg = (
                f"entry point {targets[name]!r} of group {self.group!r} is not a "
                f"{self.base.__name__} subclass"
            )
            raise TypeError(msg)
        return cls


def _attribute(target: str) -> object:
    """The object a ``"module:Class"`` names (its module imported)."""
    module, _, attribute = target.partition(":")
    return getattr(import_module(module), attribute)
