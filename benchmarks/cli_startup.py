"""Start-up of the command line and of the package, as whole processes (issue 24, Performance).

    python benchmarks/cli_startup.py [--repeats 5] [--tree DIR ...]

Times, best of ``--repeats`` (default 5), the wall time of fresh processes:

- ``sandbox --help``;
- ``sandbox validate bad.yaml``: a refused scene (experiments/quickstart.yaml with an
  unknown key added), exit 2 and its message;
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


def refused_scene(folder: Path) -> Path:
    """The quickstart scene with a key no section has (``sandbox validate``: exit 2)."""
    text = (ROOT / "experiments" / "quickstart.yaml").read_text(encoding="utf-8")
    path = folder / "bad.yaml"
    path.write_text(text.rstrip("\n") + "\nsimulation_box: 3\n", encoding="utf-8")
    return path


def timed(argv: list[str], env: dict[str, str], expect: int) -> tuple[float, str, str]:
    """Wall seconds of one process, the sandbox package it imported and the heavy modules."""
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True, cwd=tempfile.gettempdir())
    wall = time.perf_counter() - start
    if done.returncode != expect:
        raise SystemExit(f"{argv}: exit {done.returncode}, expected {expect}:\n{done.stderr}")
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
        bad = refused_scene(Path(folder))
        cases = {
            "sandbox --help": ([python, "-c", CLI, "--help"], 0),
            "sandbox validate (refused scene)": ([python, "-c", CLI, "validate", str(bad)], 2),
            "import sandbox": ([python, "-c", REPORT + "import sandbox"], 0),
            "import pde": ([python, "-c", REPORT + "import pde"], 0),
            "python (nothing)": ([python, "-c", REPORT], 0),
        }
        rows = []
        for name, (argv, expect) in cases.items():
            load = os.getloadavg()[0]
            runs = [timed(argv, env, expect) for _ in range(repeats)]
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
                f"{label}: {name:34s} best {best:6.3f} s  imports {runs[-1][2]:16s} load {load:.1f}"
            )
    return rows


if __name__ == "__main__":
    main()
