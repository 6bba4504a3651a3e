"""YAML 1.2 in and out, safely and within limits: scene files, sweep files, stored configs.

Scene files are data. They are read with ruamel.yaml's safe loader in YAML 1.2, where
``1e-4`` and ``1.0e300`` are numbers and ``off``, ``on``, ``yes``, ``no`` are strings
(YAML 1.1 loaders such as PyYAML read the first as strings and the second as booleans);
duplicate keys are an error. Before the text is parsed its size is bounded
(:data:`MAX_BYTES`), and after it the data are walked once with every alias expanded, so
a "billion laughs" file is refused after :data:`MAX_NODES` nodes instead of exhausting
memory in whatever expands it later; recursive aliases are refused too. A ``%YAML``
directive other than ``%YAML 1.2`` is refused (ruamel would honour ``%YAML 1.1``).

:func:`dump_yaml` writes what :func:`read_yaml` reads back to equal data (the ``config``
attribute of every result file).
"""

from __future__ import annotations

import io
from typing import Any

MAX_BYTES = 1 << 20
"""Largest scene or sweep file read (1 MiB; the seed's scenes are a few hundred bytes)."""
MAX_NODES = 100_000
"""Most values (scalars, lists, mappings) a file may hold once its aliases are expanded."""


class YAMLError(ValueError):
    """Text that is not acceptable YAML 1.2 data; the message says why and where."""


def _yaml(typ: str = "safe"):
    from ruamel.yaml import YAML

    yaml = YAML(typ=typ, pure=True)
    yaml.version = (1, 2)
    yaml.allow_duplicate_keys = False
    return yaml


def read_yaml(text: str | bytes) -> Any:
    """The data of a YAML 1.2 document (raises :class:`YAMLError`)."""
    from ruamel.yaml.error import MarkedYAMLError
    from ruamel.yaml.error import YAMLError as RuamelError

    if isinstance(text, bytes):
        if len(text) > MAX_BYTES:
            raise YAMLError(f"the file has {len(text)} bytes; at most {MAX_BYTES} are read")
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as err:
            msg = f"not UTF-8 text (byte {err.object[err.start]:#04x} at offset {err.start})"
            raise YAMLError(msg) from None
    if len(text.encode("utf-8", "surrogatepass")) > MAX_BYTES:
        raise YAMLError(f"the text is longer than {MAX_BYTES} bytes")
    _check_directives(text)
    try:
        data = _yaml().load(io.StringIO(text))
    except MarkedYAMLError as err:
        mark = err.problem_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = err.problem or err.context or str(err).splitlines()[0]
        raise YAMLError(f"not valid YAML: {problem}{where}") from None
    except RuamelError as err:
        raise YAMLError(f"not valid YAML: {str(err).splitlines()[0]}") from None
    except RecursionError:
        raise YAMLError("not valid YAML: nested too deeply") from None
    _count_nodes(data)
    return data


def _check_directives(text: str) -> None:
    """Refuse a ``%YAML`` directive other than ``%YAML 1.2``: the parser would honour
    ``%YAML 1.1`` (``010`` read as 8, ``1:30`` as 90, ``off`` as false), so that the
    same text would mean other values than the YAML 1.2 of docs/guide/scenes.md says."""
    for number, line in enumerate(text.lstrip("\ufeff").splitlines(), start=1):
        if not line.startswith("%YAML") or not (len(line) == 5 or line[5].isspace()):
            continue
        words = line[5:].split("#", 1)[0].split()
        version = words[0] if words else ""
        if version != "1.2" or len(words) > 1:
            shown = " ".join(["%YAML", *words])
            raise YAMLError(
                f"the directive {shown!r} (line {number}): scene and sweep files are read as "
                "YAML 1.2 only; remove the directive (or write %YAML 1.2)"
            )


def _count_nodes(data: Any) -> None:
    """Walk ``data`` with shared (aliased) parts expanded; refuse big or recursive data."""
    count = 0
    stack: list[tuple[Any, tuple[int, ...]]] = [(data, ())]
    while stack:
        value, ancestors = stack.pop()
        count += 1
        if count > MAX_NODES:
            msg = f"more than {MAX_NODES} values once aliases are expanded (an alias bomb?)"
            raise YAMLError(msg)
        if isinstance(value, dict | list):
            if id(value) in ancestors:
                raise YAMLError("a recursive alias (a value that contains itself)")
            children = value.values() if isinstance(value, dict) else value
            inner = (*ancestors, id(value))
            stack.extend((child, inner) for child in children)


def dump_yaml(data: Any) -> str:
    """YAML text of plain data (dicts, lists, strings, numbers, booleans, None).

    Written with YAML 1.1's quoting (``'off'``, ``'yes'``, ``1.0e+300``), so that YAML 1.2
    and 1.1 readers (PyYAML, other tools) read the same values; without a directive."""
    yaml = _yaml()
    yaml.version = (1, 1)
    yaml.default_flow_style = None
    stream = io.StringIO()
    yaml.dump(data, stream)
    text = stream.getvalue()
    return text.removeprefix("%YAML 1.1\n---\n")
