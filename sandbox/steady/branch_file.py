"""``sandbox continue``: a scene's branch of steady states, streamed into a netCDF file.

The scene is built as for a run (:func:`sandbox.plan.make_plan`); its initial state is
Newton's guess at ``continuation.start``; :func:`~.continuation.trace` follows the branch
and every point is written (and the file synced) as soon as it is found, so a killed
continuation loses nothing and ``--resume`` goes on from the last two points. Layout::

    dimensions   point (unlimited), theta1, theta2 (plane: x, y), eigenvalue (k; none
                 where continuation.eigenvalues is 0, nor the eigenvalue variables)
    coordinates  point(point) = 0, 1, ...; the grid's axes as in run files
    variables    parameter(point)                 the continuation key's value
                 u_point(point, theta1, theta2)   the steady states, units "h"
                 amplitude_point, energy_point, residual_point, arclength_point,
                 step_point, newton_iterations_point, krylov_max_point,
                 krylov_total_point (GMRES iterations of the correction: the most
                 of one Newton step, all), unstable_modes_point,
                 stable_point (1 stable, 0 unstable, -1 not computed)   (point)
                 eigenvalues_real_point, eigenvalues_imag_point (point, eigenvalue)
                 special_point(point)             0 regular, 1 fold, 2 branch, 3 hopf
                                                  (CF flag_values / flag_meanings)
                 multiplicity_point, critical_real_point, critical_imag_point (point):
                                                  at special points, the eigenvalues
                                                  crossing and the critical one
    attributes   config (the scene as YAML), geometry, grid, model (at start; JSON),
                 header_checksum, versions as in run files, continuation_key, created,
                 ended (why the branch ended), seconds
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.trackers.netcdf import (
    DEFAULT_FORMAT,
    auxiliary_coordinates,
    create_axes,
    set_attributes,
    unit_attributes,
    write_header,
)

from .continuation import KINDS, Branch, BranchPoint, Family, SpecialPoint, trace
from .stability import stability

POINT_VARIABLES = {
    "amplitude_point": ("f8", "max |u| of each steady state", "h"),
    "energy_point": ("f8", "energy E(u) of each steady state (Eq. 37)", ""),
    "residual_point": ("f8", "||F(u)|| / ||u|| of each steady state", ""),
    "arclength_point": ("f8", "pseudo-arclength s along the branch", ""),
    "step_point": ("f8", "arclength step ds that reached the point", ""),
    "newton_iterations_point": ("i4", "Newton steps of the point's correction", ""),
    "unstable_modes_point": ("i4", "unstable modes (symmetry modes apart); -1: not computed", ""),
    "stable_point": ("i1", "1: stable, 0: unstable, -1: stability not computed", ""),
}
KRYLOV_VARIABLES = {
    "krylov_max_point": ("i4", "most GMRES iterations of one Newton step of the correction"),
    "krylov_total_point": ("i4", "GMRES iterations of all Newton steps of the correction"),
}
"""Krylov counts per point (not in files written before them; a resume reads none)."""
SPECIAL_KINDS = ("regular", *KINDS)
"""The codes of ``special_point`` (its flag_values are their indices): one unlimited
dimension only in the crash-safe netCDF-3 format, so special points are flags on points."""
SPECIAL_VARIABLES = {
    "multiplicity_point": ("i4", "special points: eigenvalues crossing zero there (else 0)"),
    "multiplicity_exact_point": ("i1", "special points: 0 where the count is a lower bound"),
    "critical_real_point": ("f8", "special points: Re of the critical eigenvalue (else NaN)"),
    "critical_imag_point": ("f8", "special points: Im of the critical eigenvalue (else NaN)"),
}


def default_output(source: str) -> Path:
    """``<scene>_branch.nc`` in the current folder: the file where neither ``-o`` nor the
    scene's ``output.path`` names one (a branch scene cannot be run, so its output.path
    is the branch's)."""
    return Path(Path(source).stem + "_branch.nc")


def is_branch_file(ds: Any) -> bool:
    """Whether an open netCDF dataset holds a branch (a ``point`` dimension)."""
    return "point" in ds.dimensions and "parameter" in ds.variables


def family_of(plan: Any, key: str) -> Family:
    """The models of ``key``'s values, built through the scene's model path."""
    from sandbox.plan import make_model
    from sandbox.protocol import model_section_at

    section = plan.scene.model.as_dict()

    def model_at(value: float):
        return make_model(model_section_at(section, {key: value}), plan.geometry)

    return Family(model_at, plan.grid, name=key.rsplit(".", 1)[-1])


class BranchWriter:
    """Appends points and special points to a branch file, synced each time."""

    def __init__(self, path: Path):
        self.path = path

    @classmethod
    def create(cls, path: Path, plan: Any, eigenvalues: int) -> BranchWriter:
        """A new branch file of ``plan``'s scene (its header, no point yet)."""
        import netCDF4

        grid = plan.grid
        path.parent.mkdir(parents=True, exist_ok=True)
        with netCDF4.Dataset(path, "w", format=DEFAULT_FORMAT) as ds:
            ds.createDimension("point", None)
            if eigenvalues:  # none asked for: no eigenvalue variables (netCDF-3 reads a
                ds.createDimension("eigenvalue", eigenvalues)  # 0-size one as unlimited)
            create_axes(ds, grid)  # as in run files (CF attributes, bounds, latitude)
            ds.createVariable("point", "i4", ("point",)).long_name = "index along the branch"
            key = plan.branch.key
            parameter = ds.createVariable("parameter", "f8", ("point",))
            parameter.long_name = f"continuation parameter {key}"
            u = ds.createVariable("u_point", "f8", ("point", *grid.axes))
            set_attributes(u, unit_attributes("h", "steady states along the branch"))
            if auxiliary_coordinates(grid):
                u.coordinates = auxiliary_coordinates(grid)
            for name, (kind, long_name, units) in POINT_VARIABLES.items():
                var = ds.createVariable(name, kind, ("point",))
                var.long_name = long_name
                if units:
                    set_attributes(var, unit_attributes(units, long_name))
            for name, (kind, long_name) in KRYLOV_VARIABLES.items():
                ds.createVariable(name, kind, ("point",)).long_name = long_name
            for part in ("real", "imag") if eigenvalues else ():
                var = ds.createVariable(f"eigenvalues_{part}_point", "f8", ("point", "eigenvalue"))
                var.long_name = f"{part} parts of the leading eigenvalues of J (NaN: none)"
            special = ds.createVariable("special_point", "i1", ("point",))
            special.long_name = "kind of point along the branch"
            special.flag_values = np.arange(len(SPECIAL_KINDS), dtype="i1")
            special.flag_meanings = " ".join(SPECIAL_KINDS)
            for name, (kind, long_name) in SPECIAL_VARIABLES.items():
                ds.createVariable(name, kind, ("point",)).long_name = long_name
            title = "wrinkling sandbox branch of steady states"
            write_header(ds, title, plan.scene.to_yaml(), plan.geometry, grid, plan.model)
            ds.continuation_key = key
            ds.ended = ""
        return cls(path)

    def append(self, point: BranchPoint) -> None:
        import netCDF4

        with netCDF4.Dataset(self.path, "a") as ds:
            i = ds.dimensions["point"].size
            ds["point"][i] = i
            ds["parameter"][i] = point.parameter
            ds["u_point"][i] = point.u
            values = {
                "amplitude_point": point.amplitude,
                "energy_point": point.energy,
                "residual_point": point.residual,
                "arclength_point": point.arclength,
                "step_point": point.step,
                "newton_iterations_point": point.newton_iterations,
                "unstable_modes_point": point.unstable_modes,
                "stable_point": -1 if point.stable is None else int(point.stable),
            }
            for name, value in values.items():
                ds[name][i] = value
            if "krylov_max_point" in ds.variables:  # files written before them have none
                krylov = [int(k) for k in point.krylov_iterations] or [0]
                ds["krylov_max_point"][i] = max(krylov)
                ds["krylov_total_point"][i] = sum(krylov)
            if "eigenvalue" in ds.dimensions:
                found = np.full(ds.dimensions["eigenvalue"].size, np.nan, dtype=complex)
                if point.stability is not None:
                    eigenvalues = point.stability.eigenvalues[: len(found)]
                    found[: len(eigenvalues)] = eigenvalues
                ds["eigenvalues_real_point"][i] = found.real
                ds["eigenvalues_imag_point"][i] = found.imag
            ds["special_point"][i] = 0
            ds["multiplicity_point"][i] = 0
            ds["multiplicity_exact_point"][i] = 1
            ds["critical_real_point"][i] = ds["critical_imag_point"][i] = np.nan
            ds.sync()

    def special(self, special: SpecialPoint) -> None:
        import netCDF4

        with netCDF4.Dataset(self.path, "a") as ds:  # the point itself was appended first
            i = special.index
            ds["special_point"][i] = SPECIAL_KINDS.index(special.kind)
            ds["multiplicity_point"][i] = special.multiplicity
            ds["multiplicity_exact_point"][i] = int(special.exact)
            ds["critical_real_point"][i] = special.eigenvalue.real
            ds["critical_imag_point"][i] = special.eigenvalue.imag
            ds.sync()

    def finish(self, branch: Branch) -> None:
        import netCDF4

        with netCDF4.Dataset(self.path, "a") as ds:
            ds.ended = branch.ended
            ds.seconds = float(getattr(ds, "seconds", 0.0)) + branch.seconds


def read_points(path: Path) -> tuple[list[BranchPoint], list[SpecialPoint]]:
    """The points of a branch file (without their stability) and its special points."""
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        if not is_branch_file(ds):
            raise ValueError(f"{str(path)!r} is not a branch file (no 'point' dimension)")
        n = ds.dimensions["point"].size
        parameter = np.asarray(ds["parameter"][:], dtype=float)
        u = np.asarray(ds["u_point"][:], dtype=float)
        columns = {name: np.asarray(ds[name][:]) for name in POINT_VARIABLES}
        points = [
            BranchPoint(
                parameter=float(parameter[i]),
                u=u[i],
                tangent=(np.zeros(u.shape[1:]), 0.0),
                arclength=float(columns["arclength_point"][i]),
                step=float(columns["step_point"][i]),
                residual=float(columns["residual_point"][i]),
                newton_iterations=int(columns["newton_iterations_point"][i]),
                krylov_iterations=[],
                amplitude=float(columns["amplitude_point"][i]),
                energy=float(columns["energy_point"][i]),
            )
            for i in range(n)
        ]
        specials = special_points(ds)
    for special in specials:
        points[special.index].kind = special.kind
        points[special.index].multiplicity = special.multiplicity
    return points, specials


def special_points(ds: Any) -> list[SpecialPoint]:
    """The special points of an open branch file (netCDF4 or xarray dataset), in order."""
    codes = np.asarray(ds["special_point"][:], dtype=int)
    parameter = np.asarray(ds["parameter"][:], dtype=float)
    multiplicity = np.asarray(ds["multiplicity_point"][:], dtype=int)
    exact = np.asarray(ds["multiplicity_exact_point"][:], dtype=int)
    critical = np.asarray(ds["critical_real_point"][:], dtype=float) + 1j * np.asarray(
        ds["critical_imag_point"][:], dtype=float
    )
    return [
        SpecialPoint(
            SPECIAL_KINDS[code],
            float(parameter[i]),
            i,
            int(multiplicity[i]),
            complex(critical[i]),
            bool(exact[i]),
        )
        for i, code in enumerate(codes)
        if 0 < code < len(SPECIAL_KINDS)
    ]


def continue_scene(
    scene: Any, output: str | Path | None = None, *, resume: bool = False, overwrite: bool = False
) -> dict[str, Any]:
    """Follow the scene's branch into its file (see the module docstring).

    Returns:
        ``path``, ``branch`` (:class:`~.continuation.Branch`: the points of this call, the
        earlier ones included on resume), ``complete`` (False where Newton failed before
        the branch reached its end: the message is ``branch.ended``).

    Raises:
        SceneError: bad input (no continuation section, an output that exists without
            ``resume``/``overwrite``, a resume file of another branch).
        ContinuationError: Newton found no steady state at the start.
    """
    from sandbox.config import SceneError
    from sandbox.experiment import check_output
    from sandbox.locking import ResultLock
    from sandbox.plan import make_plan

    spec = scene.checked.branch if scene.checked is not None else None
    if spec is None:
        raise SceneError(["continuation: the scene has no continuation section"], scene.source)
    path = Path(output or scene.output.path or default_output(scene.source))
    check_output(path, scene, resume=resume, overwrite=overwrite)
    plan = make_plan(scene)
    family = family_of(plan, spec.key)
    earlier: list[BranchPoint] = []
    specials: list[SpecialPoint] = []
    with ResultLock(path):
        if resume and os.path.exists(path):
            earlier, specials = _resumable(path, scene)
            if earlier and spec.eigenvalues:  # the next special point is found against it
                last = earlier[-1]
                last.stability = stability(
                    family.model(last.parameter),
                    _field(plan.grid, last.u),
                    spec.eigenvalues,
                    system=family.system(last.parameter),
                )
            writer = BranchWriter(path)
        else:
            writer = BranchWriter.create(path, plan, spec.eigenvalues)
        branch = trace(
            family,
            plan.state.data,
            spec.start,
            spec.stop,
            spec.step,
            max_points=spec.max_points,
            direction=spec.direction,
            max_step=spec.max_step,
            eigenvalues=spec.eigenvalues,
            tol=spec.tol,
            resume=earlier or None,
            on_point=writer.append,
            on_special=writer.special,
        )
        branch.special = specials + branch.special
        writer.finish(branch)
    complete = not branch.ended.startswith("Newton failed")
    return {"path": path, "branch": branch, "complete": complete, "resumed": len(earlier)}


def _field(grid, data):
    from geometries.fields import SurfaceScalarField

    return SurfaceScalarField(grid, data, label="u")


def _resumable(path: Path, scene: Any) -> tuple[list[BranchPoint], list[SpecialPoint]]:
    """The points of a branch file written for the same scene (its config compared)."""
    import netCDF4

    from sandbox.config import SceneError

    with netCDF4.Dataset(path) as ds:
        stored = getattr(ds, "config", None)
        if not is_branch_file(ds) or stored != scene.to_yaml():
            msg = (
                f"--resume: {str(path)!r} is not a branch of this scene (another configuration "
                "or not a branch file); use --overwrite to replace it, or -o another file"
            )
            raise SceneError([msg], scene.source)
    return read_points(path)
