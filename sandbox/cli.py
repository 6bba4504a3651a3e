"""The ``sandbox`` command line.

Commands so far: ``sandbox info`` (geometries, including plugins found through entry
points, operator families and the py-pde operators of surface grids). ``run``,
``validate``, ``plot``, ``sweep`` and ``bench`` arrive with the models, solvers and
experiments (see README). Exit status: 0 ok, 2 bad input, 1 anything else.
"""

from __future__ import annotations

import argparse
import sys

from . import __version__


def _info(args: argparse.Namespace) -> int:
    import geometries
    from geometries.grid import _OPERATORS, METHODS

    print(f"wrinkling sandbox {__version__}")
    print("\ngeometries (entry-point group 'sandbox.geometries'):")
    for name, target in geometries.available().items():
        try:
            cls = geometries.geometry_class(name)
            doc = (cls.__doc__ or "").strip().splitlines()[0]
        except Exception as err:  # a broken plugin must not hide the others
            doc = f"cannot be loaded: {err}"
        print(f"  {name:24s} {target:45s} {doc}")
    print(f"\noperator methods: {', '.join(METHODS)}")
    print("  spectral: plane/torus 2-D FFT, sphere spherical harmonics (ducc0)")
    print("  fd:       finite volumes (numba), every orthogonal surface, poles included")
    print(f"\npy-pde operators on surface grids: {', '.join(_OPERATORS)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="sandbox", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="list geometries, operator families and operators")
    info.set_defaults(handler=_info)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``sandbox`` console script."""
    args = build_parser().parse_args(argv)
    return int(args.handler(args))


if __name__ == "__main__":
    sys.exit(main())
