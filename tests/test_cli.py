"""The ``sandbox`` command line."""

from __future__ import annotations

import subprocess
import sys


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sandbox.cli", *args], capture_output=True, text=True, check=False
    )


def test_info_lists_geometries_methods_and_operators():
    result = run_cli("info")
    assert result.returncode == 0, result.stderr
    for name in (
        "plane",
        "sphere",
        "torus",
        "surface_of_revolution",
        "spectral",
        "fd",
        "bilaplace",
        "curvature_laplace",
    ):
        assert name in result.stdout


def test_unknown_command_is_a_usage_error_without_traceback():
    result = run_cli("frobnicate")
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "invalid choice" in result.stderr
