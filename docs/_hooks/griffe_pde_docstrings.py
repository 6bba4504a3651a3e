"""A griffe extension (mkdocs.yml: mkdocstrings ``extensions``): docstrings that py-pde
completes at import time.

py-pde's decorators (``pde.tools.plotting.plot_on_axes`` and its kin) replace placeholders
such as ``{PLOT_ARGS}`` in the docstring of the method they wrap. griffe reads the source,
where the placeholder is still there; this extension gives such a function the docstring
Python sees, the one ``help()`` shows.
"""

from __future__ import annotations

import importlib
import inspect
import re
from typing import Any

import griffe

PLACEHOLDER = re.compile(r"\{[A-Z][A-Z_]+\}")


class PdeDocstrings(griffe.Extension):
    """Fill in py-pde's docstring placeholders from the imported object."""

    def on_function_instance(self, *, func: griffe.Function, **_: Any) -> None:
        if func.docstring is None or not PLACEHOLDER.search(func.docstring.value):
            return
        obj = _imported(func.path)
        doc = inspect.getdoc(obj) if obj is not None else None
        if doc and not PLACEHOLDER.search(doc):
            func.docstring.value = doc


def _imported(path: str) -> Any:
    """The object at the dotted ``path``, imported (None where it cannot be)."""
    parts = path.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for name in parts[cut:]:
            obj = getattr(obj, name, None)
        return obj
    return None
