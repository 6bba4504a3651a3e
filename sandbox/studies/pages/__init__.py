"""The studies' pages: the words and the figure of each study's report, written from what
its numerical module computed (:class:`sandbox.studies.Result`).

Each study ``<name>`` of :data:`sandbox.studies.STUDIES` has its numerical module
``sandbox.studies.<name>`` (``compute(ds) -> Result``, ``check(ds, reference) -> table``:
the tables and the figure's data, no sentences) and its page module here,
``sandbox.studies.pages.<name>``, which defines

- ``findings(result) -> list[str]``: the sentences stating agreement and disagreement;
- ``figure(result) -> matplotlib.figure.Figure``;
- ``check_findings(table) -> list[str]``: the sentences on a ``check`` table;
- optionally ``confirmation_findings(table) -> list[str]``: the sentences on the reruns
  put together (:func:`sandbox.studies.confirm`); :func:`confirmation_findings` here
  otherwise.

Imports run one way: a page module reads its numerical module's constants and helpers,
a numerical module never imports a page. :func:`page` puts the two together into a
:class:`Report`, and :func:`markdown` writes that as the ``.md`` page; :func:`report`
and :func:`write_report` (``sandbox report``) compute a result file's study and write its
page, tables and figure.
"""

from __future__ import annotations

import importlib
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...received import RUN_HEADER, open_dataset, verify_header
from ...sweep.combined import check_combined
from .. import ASPECTS, STUDIES, ReportError, Result, confirm, run_files, study_of
from ..branch import STUDY as BRANCH
from ..branch import compute as compute_branch
from ..branch import is_branch
from .files import guard_outputs, replace_file, study_data

if TYPE_CHECKING:
    import matplotlib.figure
    import pandas as pd
    import xarray as xr

__all__ = [
    "Report",
    "confirmation_findings",
    "markdown",
    "page",
    "report",
    "rerun_in_words",
    "write_report",
]


@dataclass
class Report:
    """What a study reports: a table, its figure and the findings in words."""

    study: str
    table: pd.DataFrame
    """One row per measured point, the theory's numbers beside the simulation's."""
    findings: list[str]
    """Sentences stating agreement and disagreement, with their numbers."""
    figure: matplotlib.figure.Figure
    notes: dict[str, Any] = field(default_factory=dict)
    """Settings and provenance (resolution, runs, wall time, seeds)."""
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    """Further tables by name, written as ``<stem>.<study>.<name>.csv``."""

    def markdown(self, title: str) -> str:
        """The report as a Markdown page: title, findings, notes and the table."""
        return markdown(self, title)


def page(
    result: Result, check: pd.DataFrame | None = None, also: Sequence[pd.DataFrame] = ()
) -> Report:
    """The report of a study's ``result``: its findings and figure from the study's page
    module; with ``check`` (the study's check table of a rerun against a reference), the
    check's findings after the others and the table as ``tables["check"]``; with
    ``also`` (the check tables of further reruns of the same points, e.g. at a tighter
    time step), theirs as ``tables["check_2"]``, ... and all of them put together
    (:func:`sandbox.studies.confirm`: a point is confirmed only where it survives a finer
    grid, a longer time and a tighter time step) as ``tables["confirmed"]``; a study whose
    check compares several conclusions (its ``CHECK_PARTS``: a verdict column each) has
    each confirmed on its own there too (``confirmed: <part>``)."""
    module = importlib.import_module(f"{__name__}.{result.study}")
    findings = module.findings(result)
    figure = module.figure(result)
    tables = dict(result.tables)
    if check is not None:
        numbers = importlib.import_module(f"sandbox.studies.{result.study}")
        findings.extend(module.check_findings(check))
        tables["check"] = check
        for k, other in enumerate(also, start=2):
            findings.extend(f"Rerun {k}: {text}" for text in module.check_findings(other))
            tables[f"check_{k}"] = other
        parts = getattr(numbers, "CHECK_PARTS", ())  # conclusions confirmed one by one
        confirmed = confirm([check, *also], numbers.CHECK_KEYS, numbers.CHECK_VERDICT, parts=parts)
        words = getattr(module, "confirmation_findings", None)
        if words is None:
            findings.extend(confirmation_findings(confirmed, numbers.CHECK_KEYS))
        else:
            findings.extend(words(confirmed))
        tables["confirmed"] = confirmed
    return Report(result.study, result.table, findings, figure, dict(result.notes), tables)


def rerun_in_words(table: pd.DataFrame) -> str:
    """What the reruns of a check table changed (its :data:`~sandbox.studies.ASPECTS`
    columns), e.g. "on finer grids for longer" or "at a tighter time step (rtol 0.001 →
    rtol 0.0001)"."""
    if not len(table) or not all(aspect in table for aspect in ASPECTS):
        return "with the same settings"
    parts = []
    if table["finer grid"].any():
        parts.append("on finer grids")
    if table["longer"].any():
        parts.append("for longer")
    if table["tighter time step"].any():
        pairs = zip(table["time step"], table["time step rerun"], strict=True)
        steps = sorted({f"{before} → {after}" for before, after in pairs})
        parts.append(f"at a tighter time step ({', '.join(steps)})")
    return " ".join(parts) if parts else "with the same grid, horizon and time step"


def confirmation_findings(table: pd.DataFrame, keys: list[str]) -> list[str]:
    """How many points of a :func:`~sandbox.studies.confirm` table survive all three
    reruns, which were not rerun on one of them, and which changed on one."""

    def named(rows: pd.DataFrame) -> str:
        return "; ".join(
            ", ".join(f"{key} = {_cell(row[key])}" for key in keys)
            for row in rows.to_dict("records")
        )

    n, confirmed = len(table), int(table["confirmed"].sum())
    findings = [
        "Confirmed (kept on a finer grid, for longer and at a tighter time step): "
        f"{confirmed} of {n}."
    ]
    for aspect in ASPECTS:
        column = table[f"kept: {aspect}"]
        missing = table[column.isna()]
        changed = table[column.eq(False)]
        if len(missing) == n:
            findings.append(f"No point was rerun {ASPECT_WORDS[aspect]}: none is confirmed.")
        elif len(missing):
            findings.append(f"Not rerun {ASPECT_WORDS[aspect]}: {named(missing)}.")
        if len(changed):
            findings.append(f"Changed {ASPECT_WORDS[aspect]}: {named(changed)}.")
    return findings


ASPECT_WORDS = {
    "finer grid": "on a finer grid",
    "longer": "for longer",
    "tighter time step": "at a tighter time step (rtol/10 or a dt cap)",
}
"""Each of :data:`~sandbox.studies.ASPECTS` as the findings write it."""


def markdown(report: Report, title: str) -> str:
    """A report as a Markdown page: title, findings, notes and the table."""
    lines = [f"# {title}", "", *(f"- {finding}" for finding in report.findings), ""]
    if report.notes:
        lines += ["| setting | value |", "| --- | --- |"]
        lines += [f"| {key} | {value} |" for key, value in report.notes.items()]
        lines.append("")
    shown = report.table.drop(columns=["file"], errors="ignore")  # the .csv keeps the paths
    header = list(shown.columns)
    lines += ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for row in shown.itertuples(index=False):
        lines.append("| " + " | ".join(_cell(v) for v in row) + " |")
    return "\n".join(lines) + "\n"


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def report(
    ds: xr.Dataset, reference: xr.Dataset | None = None, also: Sequence[xr.Dataset] = ()
) -> Report:
    """The report of the study ``ds`` belongs to (:func:`study_of`); with ``reference``
    (a result of the same study), also the study's ``check`` of ``ds`` against it (a
    rerun of some points at finer resolution and longer times): a ``check`` table; with
    ``also`` (further reruns of points of ``reference``, e.g. at a tighter time step),
    their checks and all of them put together (:func:`page`)."""
    name = study_of(ds)
    module = importlib.import_module(f"sandbox.studies.{name}")
    if also and reference is None:
        raise ReportError("further reruns (--also) are checked against a --reference result")
    if reference is not None:
        if study_of(reference) != name:
            msg = f"the reference is a {study_of(reference)!r} result, not a {name!r} one"
            raise ReportError(msg)
        if not hasattr(module, "check"):
            raise ReportError(f"the {name} study has no check against a reference result")
    for other in also:
        if study_of(other) != name:
            msg = f"a further rerun is a {study_of(other)!r} result, not a {name!r} one"
            raise ReportError(msg)
    computed = study_data(name, lambda: module.compute(ds))
    if reference is None:
        return page(computed)
    checks = study_data(name, lambda: [module.check(other, reference) for other in also])
    return page(computed, study_data(name, lambda: module.check(ds, reference)), checks)


def write_report(
    path: str | Path,
    out_dir: str | Path | None = None,
    overwrite: bool = False,
    reference: str | Path | None = None,
    also: Sequence[str | Path] = (),
):
    """Write the report of the result file ``path``: ``.md``, ``.csv`` and ``.png`` named
    ``<stem>.<study>.*`` in ``out_dir`` (default: beside the result); returns the paths.
    A study file (``.yaml``, :data:`STUDY_FILE_SUFFIXES`: the bifurcation study,
    :mod:`sandbox.studies.bifurcation`) is reported from the files it names.
    ``reference``: a result file of the same study that ``path`` reruns points of;
    ``also``: further reruns of points of ``reference`` (:func:`report`).

    The result files are checked as data first (:func:`sandbox.sweep.combined.check_combined`);
    a report file that is one of the inputs (through a link or as another name) is
    refused, and each is written beside its place and renamed over it.

    Raises:
        ReportError: no study, an existing report file without ``overwrite``, a report
            file that is an input, or data the study cannot read.
        sandbox.trackers.netcdf.ResultFileError: not a readable result file, or one
            whose header or data are not what the sandbox writes.
    """
    from ...outputs import output_problem, shown

    path = Path(path)
    if path.suffix in STUDY_FILE_SUFFIXES:  # a study file (bifurcation): no result file
        if reference is not None or also:
            raise ReportError(f"{path}: a study file is reported alone (no --reference)")
        return _write_study_file(path, out_dir, overwrite)
    with open_dataset(path) as ds:
        if is_branch(ds):  # a branch of steady states (sandbox continue): no study
            name = BRANCH
            verify_header(ds.attrs, RUN_HEADER, str(path))
        else:
            check_combined(ds, layout=False)  # its header and study, before they are read
            name = study_of(ds)
        folder = Path(out_dir) if out_dir is not None else path.parent
        targets = {kind: folder / f"{path.stem}.{name}.{kind}" for kind in ("md", "csv", "png")}
        for target in targets.values():  # before the report is computed; folders are made
            if problem := output_problem(target, creates_folders=True):
                raise ReportError(f"the report file {shown(target)}: {problem}")
        existing = [str(p) for p in targets.values() if p.exists()]
        if existing and not overwrite:
            raise ReportError(f"{', '.join(existing)} exists; pass --overwrite to replace it")
        if reference is None and also:
            raise ReportError("further reruns (--also) are checked against a --reference")
        if name == BRANCH:
            if reference is not None:
                raise ReportError("a branch file is reported alone (no --reference)")
            inputs = [path]
            guard_outputs(targets.values(), inputs)
            result = page(study_data(name, lambda: compute_branch(ds)))
        else:
            check_combined(ds)  # the variables and coordinates, before the study reads them
            inputs = [path, *run_files(ds).values()]
            if reference is None:
                guard_outputs(targets.values(), inputs)
                result = report(ds)
            else:
                with open_dataset(Path(reference)) as against, ExitStack() as stack:
                    others = [stack.enter_context(open_dataset(Path(other))) for other in also]
                    for other, source in ((against, reference), *zip(others, also, strict=True)):
                        check_combined(other)
                        inputs += [Path(source), *run_files(other).values()]
                    guard_outputs(targets.values(), inputs)
                    result = report(ds, against, others)
    title = STUDIES.get(name, "branch of steady states")
    return _write_files(result, f"{title} ({path.name})", targets, inputs, overwrite)


STUDY_FILE_SUFFIXES = (".yaml", ".yml")
"""A report of a file with these suffixes reads it as a study file
(:func:`sandbox.studies.bifurcation.read_study`)."""


def _write_study_file(path: Path, out_dir: str | Path | None, overwrite: bool):
    """The report of the study file ``path`` (a bifurcation study: its branch files and
    the time-stepping studies' tables are its inputs)."""
    from ...outputs import output_problem, shown
    from .. import bifurcation

    spec = bifurcation.read_study(path)
    folder = Path(out_dir) if out_dir is not None else path.parent
    name = bifurcation.STUDY
    targets = {kind: folder / f"{path.stem}.{name}.{kind}" for kind in ("md", "csv", "png")}
    for target in targets.values():
        if problem := output_problem(target, creates_folders=True):
            raise ReportError(f"the report file {shown(target)}: {problem}")
    existing = [str(p) for p in targets.values() if p.exists()]
    if existing and not overwrite:
        raise ReportError(f"{', '.join(existing)} exists; pass --overwrite to replace it")
    inputs = [path, *(Path(b["path"]) for b in spec["branches"])]
    inputs += [Path(p) for p in spec["time_stepping"].values()]
    guard_outputs(targets.values(), inputs)
    result = page(study_data(name, lambda: bifurcation.compute(spec)))
    return _write_files(result, f"{bifurcation.TITLE} ({path.name})", targets, inputs, overwrite)


def _write_files(result: Report, title: str, targets: dict, inputs: list, overwrite: bool):
    """Write a report's tables, page and figure to ``targets`` (md, csv, png; the further
    tables beside them as ``<stem>.<study>.<table>.csv``), never onto an ``input``."""
    import matplotlib.pyplot as plt

    from ...outputs import output_problem, shown

    folder = targets["md"].parent
    stem = targets["md"].name[: -len(".md")]
    for table in result.tables:
        targets[table] = folder / f"{stem}.{table}.csv"
        if problem := output_problem(targets[table], creates_folders=True):
            raise ReportError(f"the report file {shown(targets[table])}: {problem}")
        if targets[table].exists() and not overwrite:
            raise ReportError(f"{targets[table]} exists; pass --overwrite to replace it")
    guard_outputs(targets.values(), inputs)  # never an input, through a link or not
    folder.mkdir(parents=True, exist_ok=True)
    for table, frame in result.tables.items():  # each replaces its file: never through a link
        replace_file(targets[table], lambda to, frame=frame: frame.to_csv(to, index=False))
    text = result.markdown(title)
    replace_file(targets["md"], lambda to: to.write_text(text, encoding="utf-8"))
    replace_file(targets["csv"], lambda to: result.table.to_csv(to, index=False))
    figure = result.figure
    replace_file(targets["png"], lambda to: figure.savefig(to, dpi=120, bbox_inches="tight"))
    plt.close(result.figure)
    return targets
