"""A scene is checked in two rounds (issue 24, Performance: a refused scene's message at once).

Round 1 (:func:`sandbox.scene.check_sections`) checks each section alone, imports neither
py-pde nor numba (what makes the message fast; benchmarks/cli_startup.py times it), and
reports all its problems in one message; only a scene that passes it gets round 2
(:func:`sandbox.plan.check_scene`: the sections together, the plugins' own checks), again
all at once.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sandbox.config import SceneError, load_scene, validate
from sandbox.scene import check_sections
from sandbox.yamlio import dump_yaml

HEAVY = ("pde", "numba", "scipy", "xarray")
ROOT = Path(__file__).resolve().parents[1]

VALID = {
    "geometry": {"kind": "sphere", "radius": 30},
    "grid": {"shape": [128, 64]},
    "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "a": 0.0151, "c": 0.0095}},
    "time": {"t_end": 10, "save_every": 5},
}
ROUND_1 = {  # one problem per section, each needing no py-pde (and a top-level key)
    **VALID,
    "simulation_box": 3,
    "geometry": {"kind": "sphree", "radius": 30},
    "grid": {"shape": [128, 64], "method": "spectrall"},
    "solver": {"dt": -1.0},
    "time": {"t_end": 10, "save_every": 20},
    "trackers": {"steady_state": {"tol": 0}},
}
ROUND_1_KEYS = [
    "simulation_box",
    "geometry.kind",
    "grid.method",
    "solver.dt",
    "time.save_every",
    "trackers.steady_state.tol",
]
ROUND_2 = {  # problems of the plugins and across sections: found only by round 2
    **VALID,
    "geometry": {"kind": "sphere", "radus": 30},
    "model": {"equation": "eq43", "coefficients": {"gamma0": -0.08, "c": 0.0095}},
    "solver": {"name": "etdrk9"},
}
ROUND_2_KEYS = ["geometry.radus", "model.coefficients.a", "solver.name"]


def _keys(error: SceneError) -> list[str]:
    return [problem.split(":")[0] for problem in error.problems]


def _write(path: Path, scene: dict) -> Path:
    path.write_text(dump_yaml(scene), encoding="utf-8")
    return path


def _fresh(code: str) -> dict:
    """``code`` in a fresh interpreter, which prints one JSON line last."""
    done = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
        cwd=ROOT,
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    ("command", "change", "named"),
    [
        ("run", {"simulation_box": 3}, "simulation_box: unknown key"),
        ("run", {"time": {"t_end": -10}}, "time.t_end: -10 must be > 0"),
        ("validate", {"grid": {"shape": [128, 64], "method": "spectra"}}, "grid.method"),
        ("steady", {"simulation_box": 3}, "simulation_box: unknown key"),
    ],
)
def test_a_refused_scene_imports_neither_pde_nor_numba(tmp_path, command, change, named):
    path = _write(tmp_path / "bad.yaml", {**VALID, **change})
    found = _fresh(
        "import contextlib, io, json, sys\n"
        "from sandbox.cli import main\n"
        "err = io.StringIO()\n"
        "with contextlib.redirect_stderr(err):\n"
        f"    status = main([{command!r}, {str(path)!r}])\n"
        f"heavy = [m for m in {HEAVY!r} if m in sys.modules]\n"
        "print(json.dumps({'status': status, 'err': err.getvalue(), 'heavy': heavy}))"
    )
    assert found["status"] == 2
    assert named in found["err"] and "1 problem(s)" in found["err"], found["err"]
    assert "Traceback" not in found["err"]
    assert found["heavy"] == []


def test_a_valid_scene_gets_round_2_which_builds_with_py_pde(tmp_path):
    path = _write(tmp_path / "ok.yaml", VALID)
    found = _fresh(
        "import json, sys\n"
        "from sandbox.config import load_scene\n"
        f"scene = load_scene({str(path)!r})\n"
        "print(json.dumps({'checked': scene.checked is not None, 'pde': 'pde' in sys.modules,\n"
        "                  'shape': list(scene.checked.shape)}))"
    )
    assert found == {"checked": True, "pde": True, "shape": [128, 64]}


def test_every_round_1_problem_comes_in_one_message_and_round_2_waits(tmp_path):
    with pytest.raises(SceneError) as round_1:
        load_scene(_write(tmp_path / "both.yaml", {**ROUND_2, **ROUND_1}))
    assert _keys(round_1.value) == ROUND_1_KEYS  # the section order; nothing of round 2
    message = str(round_1.value)
    assert "6 problem(s)" in message and str(tmp_path / "both.yaml") in message
    assert "did you mean 'sphere'?" in message
    # the same problems from round 1 alone (no py-pde, nothing built)
    with pytest.raises(SceneError) as alone:
        check_sections({**ROUND_2, **ROUND_1}, "s.yaml")
    assert alone.value.problems == round_1.value.problems
    # round 1 passed: round 2's problems, all at once
    with pytest.raises(SceneError) as round_2:
        validate(ROUND_2, "s.yaml")
    assert sorted(_keys(round_2.value)) == ROUND_2_KEYS, round_2.value.problems
    assert check_sections(ROUND_2, "s.yaml")["solver"]["name"] == "etdrk9"  # round 1: fine


def test_round_1_leaves_what_another_section_decides_to_round_2():
    """A protocol decides t_end, a steady state has none, a resolved configuration keeps
    points_per_wavelength beside its shape: none of them is refused by round 1."""
    ramp = {"key": "model.coefficients.a", "from": 0.0151, "to": 0.02, "duration": 10}
    config = check_sections({**VALID, "time": {}, "protocol": {"ramp": ramp}})
    assert config["time"]["t_end"] is None
    assert validate({**VALID, "time": {}, "protocol": {"ramp": ramp}}).time.t_end == 10
    check_sections({**VALID, "time": {}}, steady=True)
    with pytest.raises(SceneError, match=r"time\.t_end: required"):
        check_sections({**VALID, "time": {}})
    grid = {"shape": [128, 64], "points_per_wavelength": 8}
    assert check_sections({**VALID, "grid": grid}, resolved=True)["grid"]["shape"] == [128, 64]
    with pytest.raises(SceneError, match=r"only used with grid\.shape: auto"):
        check_sections({**VALID, "grid": grid})


def test_geometry_kinds_and_solver_options_are_known_without_py_pde():
    """Plugin discovery names every kind (entry points too: ellipsoid is one) without
    importing a surface; the solvers register once a name of sandbox.solvers is used."""
    found = _fresh(
        "import json, sys\n"
        "from geometries.kinds import KINDS\n"
        "import sandbox.solvers.options\n"
        "names, hint = sorted(KINDS.targets()), KINDS.unknown('sphree')\n"
        f"heavy = [m for m in {HEAVY!r} if m in sys.modules]\n"
        "from pde.solvers import registered_solvers\n"
        "before = 'etdrk4' in registered_solvers()\n"
        "from sandbox.solvers import registered\n"
        "after = 'etdrk4' in registered_solvers()\n"
        "import geometries\n"
        "built = geometries.get('ellipsoid', a=3.0, b=3.0, c=2.0).kind\n"
        "print(json.dumps({'names': names, 'hint': hint, 'heavy': heavy, 'known': \n"
        "    KINDS.unknown('ellipsoid'), 'before': before, 'after': after, 'built': built}))"
    )
    assert found["heavy"] == []
    assert {"plane", "sphere", "torus", "surface_of_revolution", "ellipsoid"} <= set(found["names"])
    assert found["hint"].startswith("unknown geometry kind 'sphree'")
    assert found["hint"].endswith("did you mean 'sphere'?") and found["known"] is None
    assert (found["before"], found["after"], found["built"]) == (False, True, "ellipsoid")


def test_importing_the_solvers_after_py_pde_registers_them():
    found = _fresh(
        "import json\n"
        "import pde\n"
        "import sandbox.solvers  # noqa\n"
        "from pde.solvers import registered_solvers\n"
        "print(json.dumps(sorted(n for n in ('etd1', 'etdrk2', 'etdrk4', 'sbdf2', 'stabilized')\n"
        "                        if n in registered_solvers())))"
    )
    assert found == ["etd1", "etdrk2", "etdrk4", "sbdf2", "stabilized"]
