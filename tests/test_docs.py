"""The documentation site builds offline and without a warning (issue 24): MkDocs in strict
mode, the API pages generated from the docstrings, the scene-key tables from the schema in
the code (docs/_hooks/sandbox_docs.py), every link inside the repository."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _hooks():
    sys.path.insert(0, str(ROOT / "docs" / "_hooks"))
    try:
        import sandbox_docs
    finally:
        sys.path.remove(str(ROOT / "docs" / "_hooks"))
    return sandbox_docs


@pytest.mark.slow
def test_site_builds_strict(tmp_path: Path):
    pytest.importorskip("mkdocs", reason="the docs extra is not installed")
    pytest.importorskip("mkdocstrings_handlers.python", reason="the docs extra is not installed")
    site = tmp_path / "site"
    build = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert build.returncode == 0, build.stderr[-4000:]
    assert "WARNING" not in build.stderr, build.stderr[-4000:]
    # the pages the issue asks for, with their generated content
    api = (site / "api" / "api" / "index.html").read_text(encoding="utf-8")
    assert 'id="sandbox.api.run"' in api and 'id="sandbox.api.to_xarray"' in api
    scenes = (site / "guide" / "scenes" / "index.html").read_text(encoding="utf-8")
    keys = (
        "grid.points_per_wavelength",
        "protocol.continuation.kick.amplitude",
        "model.noise.seed",
    )
    for key in keys:
        assert f"<code>{key}</code>" in scenes
    assert "<!-- scene-keys -->" not in scenes
    for page in ("seed_conventions", "notebooks/fig_s1", "studies/hexagons_sphere_sweep.hexagons"):
        assert (site / page / "index.html").is_file()
    # no Sphinx role left as text in the API pages (the hook makes them references)
    for path in (site / "api").rglob("*.html"):
        text = re.sub(r"<pre.*?</pre>", "", path.read_text(encoding="utf-8"), flags=re.S)
        assert not re.search(r":(func|class|mod|meth|attr):<code>", text), path


def test_every_scene_key_of_the_code_is_documented():
    """The generated table's two sides agree: the schema's keys and the documented ones."""
    hooks = _hooks()
    from sandbox.yamlio import read_yaml

    documented = set(read_yaml(hooks.DATA.read_text(encoding="utf-8")))
    assert documented == set(hooks.schema_keys())


def test_scene_key_table_reads_defaults_from_the_code(monkeypatch):
    """A default changed in the code changes the table (nothing in it is typed twice)."""
    hooks = _hooks()
    from sandbox import config

    monkeypatch.setitem(config.SCHEMA["trackers"], "pattern", False)
    row = next(r for r in hooks.scene_keys_table().splitlines() if "`trackers.pattern`" in r)
    assert row.split("|")[2].strip() == "`false`"


def test_docs_link_nothing_outside_the_repository():
    for path in (ROOT / "docs").rglob("*.md"):
        text = path.read_text(encoding="utf-8")
        assert "../shared" not in text and "/work/" not in text, path
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "../shared" not in readme
