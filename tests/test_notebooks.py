"""The documentation's notebooks (docs/notebooks/*.md, jupytext Markdown) run from top to
bottom in a fresh kernel, as a reader would run them (issue 24).

Each notebook checks its own results with asserts (a failed cell fails the test); each keeps
what it writes in a temporary folder, which it removes, and none touches the network. They
run on small grids: each is allowed 60 s of execution, the four together 4 minutes
(measured, not asserted: speed is a benchmark's business; the limits here are the kernel's
timeouts that keep a hung notebook from hanging the suite).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "docs" / "notebooks").glob("*.md"))
CELL_TIMEOUT = 120
"""Seconds a single cell may take before the kernel is stopped (a hang, not a slow run)."""


def test_the_four_notebooks_are_there():
    names = {path.stem for path in NOTEBOOKS}
    assert names == {"first_run", "sweep_xarray", "geometry_plugin", "fig_s1"}


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    jupytext = pytest.importorskip("jupytext", reason="the docs extra is not installed")
    nbclient = pytest.importorskip("nbclient", reason="the docs extra is not installed")
    pytest.importorskip("ipykernel", reason="the docs extra is not installed")

    notebook = jupytext.read(path)
    assert sum(cell.cell_type == "code" for cell in notebook.cells) >= 3
    # the kernel inherits this environment: no display, and the notebook's own temporary
    # folders under tmp_path (removed by pytest) rather than the system's
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    client = nbclient.NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT,
        kernel_name="python3",
        resources={"metadata": {"path": str(ROOT)}},
    )
    before = set(os.listdir(ROOT))
    client.execute()
    errors = [
        output
        for cell in notebook.cells
        if cell.cell_type == "code"
        for output in cell.get("outputs", [])
        if output.get("output_type") == "error"
    ]
    assert not errors
    # nothing left in the repository (the notebooks write under their temporary folders)
    assert set(os.listdir(ROOT)) == before
