"""Shared fixtures: small grids of every geometry and operator family."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import matplotlib
import pytest

import geometries

matplotlib.use("Agg")

GRIDS = {
    "plane-spectral": (lambda: geometries.Plane(20.0, 30.0), (32, 48), "spectral"),
    "plane-fd": (lambda: geometries.Plane(20.0, 30.0), (32, 48), "fd"),
    "sphere-spectral": (lambda: geometries.Sphere(5.0), (64, 32), "spectral"),
    "sphere-fd": (lambda: geometries.Sphere(5.0), (64, 32), "fd"),
    "torus-spectral": (lambda: geometries.Torus(3.0, 1.0), (64, 32), "spectral"),
    "torus-fd": (lambda: geometries.Torus(3.0, 1.0), (64, 32), "fd"),
}


@pytest.fixture(params=sorted(GRIDS))
def surface_grid(request):
    """A grid of each geometry with each operator family."""
    make_geometry, shape, method = GRIDS[request.param]
    return make_geometry().make_grid(shape, method=method)


def install_plugin(
    folder: Path, monkeypatch, module: str, source: str, group: str, entry: str
) -> None:
    """Install a plugin distribution on sys.path: ``module``.py and, in its dist-info, the
    entry point ``entry`` (``name = module:Class``) of ``group`` — as ``pip install`` would.
    The caller removes ``module`` from ``sys.modules`` afterwards."""
    (folder / f"{module}.py").write_text(textwrap.dedent(source))
    dist = folder / f"{module}-0.1.dist-info"
    dist.mkdir()
    name = module.replace("_", "-")
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[{group}]\n{entry}\n")
    monkeypatch.syspath_prepend(str(folder))
    importlib.invalidate_caches()


def run_cli(*args: str, cwd: Path | None = None, **options) -> subprocess.CompletedProcess:
    """``sandbox ARGS`` in a fresh interpreter (``python -m sandbox.cli``), as a user runs it:
    its exit status, stdout and stderr as text, never raising on a non-zero status.
    ``options`` go to ``subprocess.run`` (``env``, ``timeout``, ``preexec_fn`` ...)."""
    return subprocess.run(
        [sys.executable, "-m", "sandbox.cli", *args],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        **options,
    )


def sandbox_info(plugin_folder: Path) -> subprocess.CompletedProcess:
    """``sandbox info`` in a fresh interpreter that sees the plugins in ``plugin_folder``."""
    path = f"{plugin_folder}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"
    return subprocess.run(
        [sys.executable, "-m", "sandbox.cli", "info"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": path},
    )


@pytest.fixture
def plugins(tmp_path, monkeypatch):
    """``plugins(module, source, group, entry)`` installs an outside plugin for one test."""
    installed: list[str] = []

    def install(module: str, source: str, group: str, entry: str) -> Path:
        install_plugin(tmp_path, monkeypatch, module, source, group, entry)
        installed.append(module)
        return tmp_path

    yield install
    for module in installed:
        sys.modules.pop(module, None)
