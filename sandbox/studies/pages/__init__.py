"""The studies' pages: the words and the figure of each study's report, written from what
its numerical module computed (:class:`sandbox.studies.Result`).

Each study ``<name>`` of :data:`sandbox.studies.STUDIES` has its numerical module
``sandbox.studies.<name>`` (``compute(ds) -> Result``, ``check(ds, reference) -> table``:
the tables and the figure's data, no sentences) and its page module here,
``sandbox.studies.pages.<name>``, which defines

- ``findings(result) -> list[str]``: the sentences stating agreement and disagreement;
- ``figure(result) -> matplotlib.figure.Figure``;
- ``check_findings(table) -> list[str]``: the sentences on a ``check`` table.

Imports run one way: a page module reads its numerical module's constants and helpers,
a numerical module never imports a page. :func:`page` puts the two together into a
:class:`sandbox.studies.Report`, and :func:`markdown` writes that as the ``.md`` page.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from .. import Report, Result

__all__ = ["markdown", "page"]


def page(result: Result, check: pd.DataFrame | None = None) -> Report:
    """The report of a study's ``result``: its findings and figure from the study's page
    module; with ``check`` (the study's check table of a rerun against a reference), the
    check's findings after the others and the table as ``tables["check"]``."""
    from .. import Report

    module = importlib.import_module(f"{__name__}.{result.study}")
    findings = module.findings(result)
    figure = module.figure(result)
    tables = dict(result.tables)
    if check is not None:
        findings.extend(module.check_findings(check))
        tables["check"] = check
    return Report(result.study, result.table, findings, figure, dict(result.notes), tables)


def markdown(report: Report, title: str) -> str:
    """A report as a Markdown page: title, findings, notes and the table."""
    lines = [f"# {title}", "", *(f"- {finding}" for finding in report.findings), ""]
    if report.notes:
        lines += ["| setting | value |", "| --- | --- |"]
        lines += [f"| {key} | {value} |" for key, value in report.notes.items()]
        lines.append("")
    header = list(report.table.columns)
    lines += ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for row in report.table.itertuples(index=False):
        lines.append("| " + " | ".join(_cell(v) for v in row) + " |")
    return "\n".join(lines) + "\n"


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
