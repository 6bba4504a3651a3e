"""MkDocs hooks of the documentation site (mkdocs.yml: ``hooks``).

- The docstrings are written with Sphinx roles (``:func:`~sandbox.api.run```); MkDocs renders
  Markdown, where such a role would stay as text. :func:`on_page_content` turns each into a
  cross-reference, resolved by mkdocs-autorefs where the target has an API page and plain
  code where it has none (an optional reference: no warning).
- ``<!-- scene-keys -->``, ``<!-- model-coefficients -->`` and ``<!-- geometry-parameters -->``
  in a page are replaced by tables generated from the code: every key of the scene schema
  (``sandbox.config.SCHEMA`` and the sub-schemas it is made of) with its default, and the
  meaning and valid values from ``docs/_data/scene_keys.yaml``. A key of the code without a
  meaning there, or a meaning there for a key the code does not have, is a warning, so the
  strict build (tests/test_docs.py) fails when the two drift apart.
"""

from __future__ import annotations

import html
import inspect
import logging
import math
import re
from pathlib import Path
from typing import Any

log = logging.getLogger("mkdocs.hooks.sandbox_docs")

DATA = Path(__file__).resolve().parent.parent / "_data" / "scene_keys.yaml"

ROLE = re.compile(
    r":(?:py:)?(?:func|class|mod|meth|attr|data|exc|obj|const|term|ref):"
    r"<code>(~?)([\w.]+)(?:\(\))?</code>"
)
"""A Sphinx role as Markdown renders it: ``:func:<code>~a.b</code>``."""

MARKERS = ("<!-- scene-keys -->", "<!-- model-coefficients -->", "<!-- geometry-parameters -->")


def _role(match: re.Match) -> str:
    short, target = match.group(1), match.group(2)
    title = target.rsplit(".", 1)[-1] if short else target
    if "." not in target:
        return f"<code>{html.escape(title)}</code>"
    return (
        f'<autoref identifier="{html.escape(target)}" optional>'
        f"<code>{html.escape(title)}</code></autoref>"
    )


def on_page_content(html_text: str, **_: Any) -> str:
    """Sphinx roles in rendered docstrings become cross-references."""
    return ROLE.sub(_role, html_text)


def on_page_markdown(markdown: str, **_: Any) -> str:
    """Replace the table markers by the tables generated from the code."""
    if not any(marker in markdown for marker in MARKERS):
        return markdown
    if "<!-- scene-keys -->" in markdown:
        markdown = markdown.replace("<!-- scene-keys -->", scene_keys_table())
    if "<!-- model-coefficients -->" in markdown:
        markdown = markdown.replace("<!-- model-coefficients -->", model_coefficients_tables())
    if "<!-- geometry-parameters -->" in markdown:
        markdown = markdown.replace("<!-- geometry-parameters -->", geometry_parameters_table())
    return markdown


# --- the scene keys -------------------------------------------------------------------------------
def schema_keys() -> dict[str, Any]:
    """Every dotted key of a scene file with its default from the code (``REQUIRED`` where the
    schema has none; the geometry's parameters and the model's coefficients have tables of
    their own)."""
    from sandbox.branch_spec import DEFAULTS as BRANCH
    from sandbox.config import SCHEMA, TRACKER_KEYS
    from sandbox.protocol import KEYS as PROTOCOL
    from sandbox.protocol import KICK_KEYS
    from sandbox.solvers.noise import NOISE_KEYS
    from sandbox.solvers.options import ACCURACY_KEYS

    keys: dict[str, Any] = {}
    for section, defaults in SCHEMA.items():
        for key, default in defaults.items():
            keys[f"{section}.{key}"] = default
    for name, defaults in TRACKER_KEYS.items():
        for key, default in defaults.items():
            keys[f"trackers.{name}.{key}"] = default
    for key, default in ACCURACY_KEYS.items():
        keys[f"solver.accuracy.{key}"] = default
    for kind, defaults in PROTOCOL.items():
        for key, default in defaults.items():
            keys[f"protocol.{kind}.{key}"] = default
    keys["protocol.continuation.kick"] = None
    for key, default in KICK_KEYS.items():
        keys[f"protocol.continuation.kick.{key}"] = default
    keys["model.noise"] = None
    for key, default in NOISE_KEYS.items():
        keys[f"model.noise.{key}"] = default
    for key, default in BRANCH.items():
        keys[f"continuation.{key}"] = default
    return keys


def _read_meanings() -> dict[str, dict[str, str]]:
    from sandbox.yamlio import read_yaml

    data = read_yaml(DATA.read_text(encoding="utf-8"))
    return {str(key): value for key, value in data.items()}


def _default(value: Any) -> str:
    if value is None:
        return "—"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, float) and math.isinf(value):
        return "`inf`"
    if isinstance(value, dict):
        inner = ", ".join(f"{k}: {_plain(v)}" for k, v in value.items())
        return f"`{{{inner}}}`"
    return f"`{_plain(value)}`"


def _plain(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)


def _summary(obj: Any) -> str:
    """The first paragraph of ``obj``'s docstring."""
    return (inspect.getdoc(obj) or "").split("\n\n")[0]


def _cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def scene_keys_table() -> str:
    """The table of every scene key: default from the code, meaning and valid values from
    docs/_data/scene_keys.yaml (each side checked against the other)."""
    keys = schema_keys()
    meanings = _read_meanings()
    for key in keys:
        if key not in meanings:
            log.warning("scene key %s (sandbox.config) has no meaning in %s", key, DATA.name)
    for key in meanings:
        if key not in keys:
            log.warning("%s documents %s, which is no scene key of the code", DATA.name, key)
    rows = ["| key | default | meaning | valid |", "| --- | --- | --- | --- |"]
    for key, default in keys.items():
        entry = meanings.get(key, {})
        shown = entry.get("default", _default(default))
        rows.append(
            f"| `{key}` | {_cell(shown)} | {_cell(entry.get('meaning', ''))} "
            f"| {_cell(entry.get('valid', ''))} |"
        )
    return "\n".join(rows) + "\n"


def model_coefficients_tables() -> str:
    """Per registered model, its coefficients as it declares them (name, default, units,
    valid range, meaning), and the Table I inputs of ``model.material``."""
    from sandbox.models.coefficients import TableI, _valid_range
    from sandbox.models.registry import available, model_class

    out = []
    for name in sorted(available()):
        cls = model_class(name)
        out.append(f"**`{name}`** (`{cls.__module__}.{cls.__name__}`): {_cell(_summary(cls))}\n")
        out.append(_coefficient_rows(cls.Coefficients, _valid_range))
    out.append("**`model.material`** (Table I, for `eq43` and `eq34`):\n")
    out.append(_coefficient_rows(TableI, _valid_range))
    return "\n".join(out)


def _coefficient_rows(declaration, valid_range) -> str:
    import dataclasses

    from sandbox.models.coefficients import REQUIRED

    rows = [
        "| coefficient | default | units | valid | meaning |",
        "| --- | --- | --- | --- | --- |",
    ]
    for field in dataclasses.fields(declaration):
        meta = field.metadata
        default = "required" if field.default is REQUIRED else f"`{field.default:g}`"
        rows.append(
            f"| `{field.name}` | {default} | {_cell(meta.get('units', '1'))} "
            f"| {_cell(valid_range(meta))} | {_cell(meta.get('doc', ''))} |"
        )
    return "\n".join(rows) + "\n"


def geometry_parameters_table() -> str:
    """The registered geometries and the parameters their constructors take (the keys of
    ``geometry`` besides ``kind``)."""
    import geometries

    rows = [
        "| `geometry.kind` | class | parameters (keys of `geometry`) | what |",
        "| --- | --- | --- | --- |",
    ]
    for kind, target in sorted(geometries.available().items()):
        cls = geometries.geometry_class(kind)
        parameters = []
        for p in list(inspect.signature(cls.__init__).parameters.values())[1:]:
            if p.default is inspect.Parameter.empty:
                parameters.append(f"`{p.name}`")
            else:
                parameters.append(f"`{p.name}` [{_plain(p.default)}]")
        doc = _summary(cls)
        rows.append(f"| `{kind}` | `{target}` | {', '.join(parameters)} | {_cell(doc)} |")
    return "\n".join(rows) + "\n"
