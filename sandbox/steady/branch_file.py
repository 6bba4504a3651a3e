"""``sandbox continue``: a scene's branch of steady states, streamed into a netCDF file.

The scene is built as for a run (:func:`sandbox.plan.make_plan`); its initial state is
Newton's guess at ``continuation.start``; :func:`~.continuation.trace` follows the branch
and every point is written (and the file synced) as soon as it is found, so a killed
continuation loses nothing and ``--resume`` goes on from the last two points (with a
longer ``max_points``, another ``stop`` or step where asked: :data:`EXTENDABLE`). Layout::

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
                 eigenvectors_point(point, eigenvalue, theta1, theta2): a real basis
                                                  of the eigenvectors (float32): a
                                                  resume's warm start, branch switching
                 special_point(point)             0 regular, 1 fold, 2 branch, 3 hopf
                                                  (CF flag_values / flag_meanings)
                 multiplicity_point, critical_real_point, critical_imag_point (point):
                                                  at special points, the eigenvalues
                                                  crossing and the critical one
    attributes   config (the scene as YAML), geometry, grid, model (at start; JSON),
                 header_checksum, versions as in run files, continuation_key, created,
                 ended (why the branch ended), seconds, resumed (each resume's
                 EXTENDABLE values where they changed)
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
from .stability import Stability, stability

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
EIGENVECTORS_LONG_NAME = (
    "leading eigenvectors of J, a real basis (Re v; Im v in a Hopf pair's second slot), "
    "unit RMS, float32 (NaN: none)"
)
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


def family_of(plan: Any, key: str, subspace: str | None = None) -> Family:
    """The models of ``key``'s values, built through the scene's model path, in the
    ``subspace`` (``continuation.subspace``; None: the full space).

    Raises:
        SceneError: a subspace the grid does not have."""
    from sandbox.config import SceneError
    from sandbox.plan import make_model
    from sandbox.protocol import model_section_at

    from .subspace import SubspaceError

    section = plan.scene.model.as_dict()

    def model_at(value: float):
        return make_model(model_section_at(section, {key: value}), plan.geometry)

    try:
        return Family(model_at, plan.grid, name=key.rsplit(".", 1)[-1], subspace=subspace)
    except SubspaceError as err:
        raise SceneError([f"continuation.{err}"], plan.scene.source) from None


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
            if eigenvalues:
                var = ds.createVariable(
                    "eigenvectors_point", "f4", ("point", "eigenvalue", *grid.axes)
                )
                var.long_name = EIGENVECTORS_LONG_NAME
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
                if "eigenvectors_point" in ds.variables:  # files written before: none
                    basis = np.full(ds["eigenvectors_point"].shape[1:], np.nan, dtype="f4")
                    if point.stability is not None:
                        vectors = real_basis(point.stability)[: len(basis)]
                        basis[: len(vectors)] = vectors
                    ds["eigenvectors_point"][i] = basis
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


CLUSTER_RTOL = 1e-6
"""Eigenvalues within this × the linear scale of their neighbour share one real basis."""


def real_basis(found: Stability) -> np.ndarray:
    """A real basis of the leading eigenvectors, one per eigenvalue, unit RMS: for each
    cluster of eigenvalues equal to :data:`CLUSTER_RTOL` × scale (a multiplet, or a Hopf
    pair λ, λ̄), the leading left singular vectors of the real and imaginary parts of its
    eigenvectors, as many as the cluster has. They span the cluster's real invariant
    subspace ({Re v, Im v} for a Hopf pair): a complex eigenvector of a real eigenvalue is
    any complex multiple of a real one, and its real part alone may vanish (a multiplet's
    Ritz vectors from ``numpy.linalg.eig`` come as such multiples). For the gradient flows
    J is self-adjoint and these are eigenvectors."""
    vectors = np.asarray(found.eigenvectors)
    flat = vectors.reshape(len(vectors), -1)
    keys = np.stack([found.eigenvalues.real, np.abs(found.eigenvalues.imag)], 1)
    tol = CLUSTER_RTOL * found.scale
    basis = np.empty(flat.shape)
    start = 0
    for end in range(1, len(vectors) + 1):
        if end < len(vectors) and np.max(np.abs(keys[end] - keys[end - 1])) <= tol:
            continue
        parts = np.concatenate([flat[start:end].real, flat[start:end].imag]).T
        left = np.linalg.svd(parts, full_matrices=False)[0]
        basis[start:end] = left[:, : end - start].T
        start = end
    basis = basis.reshape(vectors.shape)
    size = np.sqrt(np.mean(basis**2, axis=tuple(range(1, basis.ndim)), keepdims=True))
    return basis / np.where(size > 0, size, 1.0)


def read_eigenvectors(path: Path, index: int = -1) -> np.ndarray | None:
    """The stored eigenvector basis of a branch file's point ``index`` (:func:`real_basis`;
    float32: a warm start for the eigensolver, a direction for branch switching), or None
    where the file has none (no eigenvalues asked for, or written before they were
    stored) or the point's stability was not computed."""
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        if "eigenvectors_point" not in ds.variables or not ds.dimensions["point"].size:
            return None
        basis = np.asarray(ds["eigenvectors_point"][index], dtype=float)
    basis = basis[np.all(np.isfinite(basis), axis=tuple(range(1, basis.ndim)))]
    return basis if len(basis) else None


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
    from geometries.operators import threads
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
    family = family_of(plan, spec.key, spec.subspace)
    earlier: list[BranchPoint] = []
    specials: list[SpecialPoint] = []
    with ResultLock(path), threads.using(plan.solver.threads):  # as in a run
        if resume and os.path.exists(path):
            earlier, specials = _resumable(path, scene)
            if earlier and spec.eigenvalues:  # the next special point is found against it
                last = earlier[-1]
                last.stability = stability(  # warm: from the eigenvectors stored with it
                    family.model(last.parameter),
                    _field(plan.grid, last.u),
                    spec.eigenvalues,
                    system=family.system(last.parameter),
                    start=read_eigenvectors(path),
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


EXTENDABLE = ("stop", "step", "max_step", "max_points", "direction")
"""Keys of the continuation section that a resume may change: how far and in what steps the
branch goes on, not which branch it is (the file's ``resumed`` attribute lists each
resume's values)."""


def _branch_identity(config: str) -> Any:
    """A scene's config without the continuation keys a resume may change and without its
    output section (where the branch is written is not which branch it is: ``-o`` and
    ``output.path`` name the same file)."""
    from sandbox.yamlio import read_yaml

    raw = read_yaml(config)
    if not isinstance(raw, dict):
        return raw
    raw.pop("output", None)
    section = raw.get("continuation")
    if isinstance(section, dict):
        raw["continuation"] = {k: v for k, v in section.items() if k not in EXTENDABLE}
    return _without_nulls(raw)


def _without_nulls(value: Any) -> Any:
    """Mappings without their null entries, recursively: a key added to the scene schema
    later (default null, e.g. ``continuation.subspace``) is the same setting as its absence
    in a file written before it."""
    if isinstance(value, dict):
        return {k: _without_nulls(v) for k, v in value.items() if v is not None}
    return value


def _resumable(path: Path, scene: Any) -> tuple[list[BranchPoint], list[SpecialPoint]]:
    """The points of a branch file written for the same scene: its config compared, except
    the :data:`EXTENDABLE` keys (a longer branch, a smaller step); a changed one is
    recorded in the file's ``resumed`` attribute (one line per resume)."""
    import netCDF4

    from sandbox.config import SceneError

    config = scene.to_yaml()
    with netCDF4.Dataset(path) as ds:  # read only: a refused file is left untouched
        stored = getattr(ds, "config", None)
        branch = is_branch_file(ds) and isinstance(stored, str)
    if not branch or _branch_identity(stored) != _branch_identity(config):
        msg = (
            f"--resume: {str(path)!r} is not a branch of this scene (another configuration "
            "or not a branch file; only continuation."
            f"{{{', '.join(EXTENDABLE)}}} may change on a resume); use --overwrite to "
            "replace it, or -o another file"
        )
        raise SceneError([msg], scene.source)
    if stored != config:
        section = scene.checked.branch
        values = ", ".join(f"{k}={getattr(section, k)!r}" for k in EXTENDABLE)
        with netCDF4.Dataset(path, "a") as ds:
            earlier = getattr(ds, "resumed", "")
            ds.resumed = (earlier + "\n" if earlier else "") + values
    return read_points(path)
