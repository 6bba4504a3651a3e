"""Start-up of the command line and of the package, as whole processes (issue 24, Performance).

    python benchmarks/cli_startup.py [--repeats 5] [--tree DIR ...]

Times, best of ``--repeats`` (default 5), the wall time of fresh processes:

- ``sandbox --help``;
- ``sandbox run bad_key.yaml``, ``sandbox run bad_value.yaml`` and ``sandbox validate
  bad_key.yaml``: refused scenes (experiments/quickstart.yaml with an unknown key added,
  or with ``time.t_end: -10000``), exit 2 and the message naming that key;
- ``sandbox validate experiments/quickstart.yaml``: a valid scene, checked and its plan
  built;
- ``python -c "import sandbox"`` and ``python -c "import pde"`` (the yardstick:
  ``import sandbox`` should be no slower);
- ``python -c "pass"``: the interpreter's own start, the floor of every line above.

The command line is started as the console script starts it (``from sandbox.cli import
main``), by this interpreter: first the installed package (rows labelled ``installed``),
then each ``--tree DIR``, another checkout of the package put first on ``PYTHONPATH``
(e.g. ``git archive COMMIT sandbox geometries experiments | tar -x -C DIR`` for the times
before a change; rows labelled with DIR). Each row names the ``sandbox`` package it
imported, the modules of py-pde, numba and scipy the process imported, and the machine's
load average at its start (the machine is shared: compare rows of one run). Writes
``benchmarks/results/cli_startup.csv``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _results import write_rows

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("pde", "numba", "scipy")
# what a process imported, printed at its exit (stderr, after the command's own output)
REPORT = (
    "import atexit, sys\n"
    "atexit.register(lambda: print('@@', sys.modules['sandbox'].__file__ "
    "if 'sandbox' in sys.modules else '-', "
    f"','.join(m for m in {HEAVY!r} if m in sys.modules) or '-', file=sys.stderr))\n"
)
CLI = REPORT + "from sandbox.cli import main\nsys.exit(main())\n"


QUICKSTART = ROOT / "experiments" / "quickstart.yaml"


def refused_scenes(folder: Path) -> dict[str, tuple[Path, str]]:
    """The quickstart scene with a key no section has, and with a value out of range
    (exit 2): kind → (path, the key its message names)."""
    text = QUICKSTART.read_text(encoding="utf-8")
    bad_key, bad_value = folder / "bad_key.yaml", folder / "bad_value.yaml"
    bad_key.write_text(text.rstrip("\n") + "\nsimulation_box: 3\n", encoding="utf-8")
    assert "time: {t_end: 10000," in text
    bad_value.write_text(
        text.replace("time: {t_end: 10000,", "time: {t_end: -10000,"), encoding="utf-8"
    )
    return {"bad key": (bad_key, "simulation_box"), "bad value": (bad_value, "time.t_end")}


def timed(
    argv: list[str], env: dict[str, str], expect: int, named: str = ""
) -> tuple[float, str, str]:
    """Wall seconds of one process, the sandbox package it imported and the heavy modules;
    the process must exit ``expect`` and, where ``named`` is given, name it on stderr."""
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True, cwd=tempfile.gettempdir())
    wall = time.perf_counter() - start
    if done.returncode != expect or named not in done.stderr:
        raise SystemExit(
            f"{argv}: exit {done.returncode}, expected {expect} naming {named!r}:\n{done.stderr}"
        )
    marks = [line.split()[1:] for line in done.stderr.splitlines() if line.startswith("@@")]
    package, heavy = marks[-1] if marks else ("-", "-")
    return wall, package, heavy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--tree", type=Path, action="append", default=[], help="another checkout (repeatable)"
    )
    args = parser.parse_args()
    rows = []
    for tree in [None, *args.tree]:
        env = dict(os.environ)
        if tree is not None:
            env["PYTHONPATH"] = os.pathsep.join(
                [str(tree.resolve()), *filter(None, [env.get("PYTHONPATH")])]
            )
        rows += _time_all("installed" if tree is None else str(tree), env, args.repeats)
    write_rows(rows, "cli_startup.csv")


def _time_all(label: str, env: dict[str, str], repeats: int) -> list[dict]:
    """The rows of every command, timed with the package ``env`` finds."""
    python = sys.executable
    with tempfile.TemporaryDirectory() as folder:
        bad = refused_scenes(Path(folder))
        (key, key_named), (value, value_named) = bad["bad key"], bad["bad value"]
        cases = {
            "sandbox --help": ([python, "-c", CLI, "--help"], 0, ""),
            "sandbox run (refused: bad key)": ([python, "-c", CLI, "run", str(key)], 2, key_named),
            "sandbox run (refused: bad value)": (
                [python, "-c", CLI, "run", str(value)],
                2,
                value_named,
            ),
            "sandbox validate (refused: bad key)": (
                [python, "-c", CLI, "validate", str(key)],
                2,
                key_named,
            ),
            "sandbox validate (valid scene)": (
                [python, "-c", CLI, "validate", str(QUICKSTART)],
                0,
                "",
            ),
            "import sandbox": ([python, "-c", REPORT + "import sandbox"], 0, ""),
            "import pde": ([python, "-c", REPORT + "import pde"], 0, ""),
            "python (nothing)": ([python, "-c", REPORT], 0, ""),
        }
        rows = []
        for name, (argv, expect, named) in cases.items():
            load = os.getloadavg()[0]
            runs = [timed(argv, env, expect, named) for _ in range(repeats)]
            best = min(run[0] for run in runs)
            rows.append(
                {
                    "label": label,
                    "command": name,
                    "best_s": round(best, 3),
                    "median_s": round(sorted(run[0] for run in runs)[len(runs) // 2], 3),
                    "repeats": repeats,
                    "heavy_modules": runs[-1][2],
                    "sandbox_package": runs[-1][1],
                    "load_1min": round(load, 2),
                }
            )
            print(
                f"{label}: {name:36s} best {best:6.3f} s  imports {runs[-1][2]:16s} load {load:.1f}"
            )
    return rows


if __name__ == "__main__":
    main()
