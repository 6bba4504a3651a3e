"""Start-up: ``sandbox --help`` and ``import sandbox`` import neither py-pde, numba nor scipy
(the deterministic stand-in for their time, which benchmarks/cli_startup.py measures), every
public name is still there, and the solvers are registered before any solve by name."""

from __future__ import annotations

import json
import subprocess
import sys

import sandbox

HEAVY = ("pde", "numba", "scipy")

PUBLIC = """BlowupGuard ETD1Solver ETDRK2Solver ETDRK4Solver NetCDFWriter NormalFormPDE
NumericalBlowupError PatternTracker Plan ProgressLine ResolutionGuard SBDF2Solver SceneError
SphereWrinklingPDE StabilizedSolver StatisticsTracker SteadyStateStop SurfaceWrinklingPDE
classify grid_of load_scene make_plan model_class open_result pattern regional_statistics
run run_scene theory to_xarray validate wavelength""".split()
"""The package's names before its imports were made lazy (``open`` besides: not in *)."""


def _fresh(code: str) -> dict:
    """Run ``code`` in a fresh interpreter; it prints one JSON line last, returned here."""
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def _heavy_after(code: str) -> dict:
    return _fresh(
        f"import json, sys\n{code}\n"
        f"print(json.dumps({{'heavy': [m for m in {HEAVY!r} if m in sys.modules]}}))"
    )


def test_sandbox_help_imports_neither_pde_nor_numba_nor_scipy():
    found = _heavy_after(
        "import contextlib, io\n"
        "from sandbox.cli import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):\n"
        "    main(['--help'])\n"
        "assert 'usage: sandbox' in out.getvalue() and 'export' in out.getvalue(), out.getvalue()"
    )
    assert found["heavy"] == []


def test_import_sandbox_imports_neither_pde_nor_numba_nor_scipy():
    assert _heavy_after("import sandbox")["heavy"] == []
    assert _heavy_after("import sandbox.cli")["heavy"] == []


def test_every_public_name_is_importable_from_the_package():
    names = [name for name in sandbox.__all__ if name != "__version__"]
    assert names == PUBLIC  # open: sandbox.open, left out of * (the builtin)
    for name in [*names, "open"]:
        exec(f"from sandbox import {name}", {})
        assert getattr(sandbox, name) is not None
    assert sandbox.open.__module__ == "sandbox.api" and sandbox.theory.__name__ == "sandbox.theory"
    assert set(names) <= set(dir(sandbox))


def test_a_model_imported_alone_solves_by_solver_name():
    """Importing a model (here through the package's lazy name) registers the stiff solvers
    with py-pde; ETDRK4 on the linear Eq. (43) (b = c = 0) is exact: u(t) = exp(σ t) u0,
    σ = −γ0 k² − γ2 k⁴ − a."""
    found = _fresh(
        "import json, math\n"
        "import numpy as np\n"
        "import geometries\n"
        "from pde.solvers import registered_solvers\n"
        "from sandbox import SphereWrinklingPDE\n"
        "from geometries.fields import SurfaceScalarField\n"
        "names = sorted(n for n in ('etd1', 'etdrk2', 'etdrk4', 'sbdf2', 'stabilized')\n"
        "               if n in registered_solvers())\n"
        "g0, g2, a = -0.08, 0.25, 0.02\n"
        "model = SphereWrinklingPDE(gamma0=g0, gamma2=g2, a=a)\n"
        "grid = geometries.Plane(40.0, 40.0).make_grid((32, 32))\n"
        "k = 2 * math.pi * 3 / 40\n"
        "u0 = SurfaceScalarField(grid, 1e-3 * np.cos(k * grid.cell_coords[..., 0]))\n"
        "u = model.solve(u0, t_range=10.0, dt=0.5, solver='etdrk4', tracker=None)\n"
        "exact = math.exp(10.0 * (-g0 * k**2 - g2 * k**4 - a)) * u0.data\n"
        "print(json.dumps({'names': names, 'error': float(np.abs(u.data - exact).max())}))"
    )
    assert found["names"] == ["etd1", "etdrk2", "etdrk4", "sbdf2", "stabilized"]
    assert found["error"] < 1e-14  # of an amplitude 1e-3 grown by 0.86
