"""Streaming netCDF writer for runs, and a reader of the last saved frame (for resume).

:class:`NetCDFWriter` is a py-pde tracker that writes the result file below while
the run goes on, one record per saved frame, and flushes it after every frame, so that a
run killed at any moment (even by SIGKILL) leaves a readable file holding every frame
saved so far. ``xarray.open_dataset(path)`` opens the file without help.

Layout (``theta1``, ``theta2`` are ``x``, ``y`` on the plane: the names of ``grid.axes``)::

    dimensions   time (unlimited), theta1, theta2, nv (2: cell bounds)
    coordinates  time(time)          time t in units of tau_h (dimensionless time of
                                     Eq. 45), axis "T"
                 theta1(theta1)      units "radian" (plane: x in units of h), axis "X",
                                     bounds theta1_bnds(theta1, nv)
                 theta2(theta2)      units "radian" (plane: y in units of h), axis "Y",
                                     bounds theta2_bnds(theta2, nv)
                 latitude(theta2), longitude(theta1)   spheres only: 90° − θ2
                                     (degrees_north) and θ1 (degrees_east), standard
                                     names latitude / longitude, with bounds; named in
                                     the ``coordinates`` of u, H, K (a map:
                                     ``ds.u.plot(x="longitude", y="latitude")``)
    variables    u(time, theta1, theta2)   normal displacement in units of h
                 energy(time)              E of the model (Eq. 37 / 33b)
                 amplitude(time)           max u − min u in units of h
                 rate_l2(time)             sqrt(∫(∂t u)² dω / ∫dω) in units of h/tau_h
                 spectral_tail(time)       share of ∫u² dω in the top third of the
                                           resolved modes; frames above its attribute
                                           ``warning_above`` are suspect (under-resolved)
                 pattern(time)             "flat" | "hexagons" | "labyrinths" | "mixed"
                                           ("none" where not classified), as text
                 pattern_flag(time)        the same as a CF flag code (flag_values 0–4,
                                           flag_meanings "flat hexagons labyrinths
                                           mixed none")
                 pattern_<region>(time)    the same per named region (if regions given),
                                           with pattern_<region>_flag
                 H, K(theta1, theta2)      mean and Gaussian curvature in units of 1/h,
                                           1/h² (not on the plane)
                 checksum(time)            CRC-32 of the frame's time, u, energy,
                                           amplitude and rate_l2 (little-endian bytes of
                                           their stored values); the last variable of a
                                           record, so a cut-off record never verifies
    units        CF-1.8 / UDUNITS: lengths, times and curvatures are dimensionless
                 numbers in the scales h (the film thickness) and tau_h: ``units`` "1",
                 the scale in the ``long_name`` ("…, in units of the film thickness h")
                 and in ``sandbox_units`` ("h", "1/h", "1/h^2", "tau_h", "h / tau_h";
                 UDUNITS would read "h" as hours). Files written before kept the scale
                 in ``units``; :func:`sandbox_units` reads either.
    with stages (a protocol's continuation, :class:`StageAxis`):
    dimensions   stage (fixed: one per stage)
    coordinates  stage(stage)              stage number 0, 1, …
                 <name>(stage)             the controlled value of each stage, named
                                           after the key's last part (``sigma_e``),
                                           attribute ``key`` (the dotted key); listed in
                                           the ``coordinates`` of the variables below
    variables    u_stage(stage, theta1, theta2)   the stage's final state
                 t_stage, energy_stage, amplitude_stage, rate_l2_stage (stage)
                 pattern_stage(stage)             its class
                 steady_stage(stage)              1: ended at the steady state,
                                                  0: at t_max, −1: not (yet) run
                 checksum_stage(stage)            CRC-32 as for frames, written last:
                                                  a stage is finished once it verifies
                 frame_stage(time)                the stage each frame belongs to
                 (unfinished stages hold NaN, "none", −1)
    with controls (a protocol's ramp): <name>(time), the control value at each frame,
                 attribute ``key``
    attributes   config (the scene as YAML text), sandbox_version, created (ISO 8601,
                 UTC), geometry, grid and model (JSON: equation, class, coefficients),
                 header_checksum (CRC-32 of config, geometry, grid and model; the names
                 in header_checksum_covers: :mod:`sandbox.received`),
                 history (appends), the
                 versions of what computed the file (``<package>_version`` for py-pde,
                 numba, numpy, scipy, ducc0, netCDF4, the netCDF library, Python) and
                 ``platform``

Reading (:func:`check_result_file`, :func:`read_last_frame`) is strict: a file that is
not netCDF, not a sandbox result, holds no frame, or whose frames do not verify against
their checksums (a truncated or damaged file) raises :class:`ResultFileError` naming
what is wrong; nothing is ever read as u ≡ 0. A frame that cannot be written (a full
disk) raises :class:`ResultWriteError`; the frames before it stay readable.

``pattern`` is stored as text (a netCDF character array with ``_Encoding = "utf-8"``):
xarray decodes it to Python strings, ``ds.pattern.values == array(['flat', ...])``;
``pattern_flag`` holds the same classes as CF flags (``ds.pattern_flag.cf == "hexagons"``
with cf-xarray). Files written before ``pattern_flag`` existed have ``flag_meanings`` on
``pattern`` itself and no codes.

File format: the netCDF "64-bit offset" format (``NETCDF3_64BIT_OFFSET``) by default,
written with the netCDF4 library. Its record count lives in the header and advances
only when the file is synced, after a complete frame; the HDF5-based ``NETCDF4`` format
(``format="NETCDF4"``, also supported) can be left unreadable by a kill during a write
(the kill loops that decided it are in docs/guide/results.md).
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from pde.trackers.base import InfoDict, TrackerBase
from pde.trackers.interrupts import InterruptData

from ..patterns import FLAT_AMPLITUDE, PATTERNS, classify
from ..received import (
    HEADER_CHECKSUM,
    HEADER_COVERS,
    RUN_HEADER,
    ResultFileError,
    check_grid_matches,
    check_grid_state,
    parse_json,
    read_config,
    stamp_header,
    verify_header,
)
from .defects import capacity_for, create_defect_variables, write_defect_frame
from .interrupts import called_early, scheduled
from .resolution import TAIL_TOLERANCE
from .statistics import FrameStatistics, spectral_tail

__all__ = [
    "DEFAULT_FORMAT",
    "PATTERN_NONE",
    "UNIT_PHRASES",
    "NetCDFWriter",
    "ResultFileError",
    "ResultWriteError",
    "StageAxis",
    "auxiliary_coordinates",
    "check_result_file",
    "create_axes",
    "create_time_and_axes",
    "finished_stages",
    "pattern_variables",
    "read_last_frame",
    "read_stage",
    "sandbox_units",
    "set_attributes",
    "unit_attributes",
    "versions",
    "write_header",
    "write_pattern",
]

DEFAULT_FORMAT = "NETCDF3_64BIT_OFFSET"
"""Crash-safe netCDF format (the record count advances only at a sync)."""

PATTERN_NONE = "none"
"""Value of ``pattern`` for frames that were not classified (switched off, not finite)."""

_PATTERN_LENGTH = 16  # characters per pattern name


VERSIONED = ("py-pde", "numba", "numpy", "scipy", "ducc0", "netCDF4", "xarray")
"""Packages whose versions every result file records (read from their metadata: nothing
is imported for it)."""


@dataclass(frozen=True)
class StageAxis:
    """The stages of a continuation: ``coordinates`` maps each coordinate name to its
    dotted scene key and its value per stage (all of one length)."""

    coordinates: Mapping[str, tuple[str, Sequence[float]]]

    @property
    def size(self) -> int:
        return len(next(iter(self.coordinates.values()))[1])


STAGE_VARIABLES = (
    ("t_stage", "tau_h", "time at which the stage ended"),
    ("energy_stage", "1", "energy E of the stage's final state (its model)"),
    ("amplitude_stage", "h", "max u - min u of the stage's final state"),
    ("rate_l2_stage", "h / tau_h", "area-RMS of du/dt at the stage's end"),
)


class ResultWriteError(OSError):
    """A frame could not be written (a full disk, a file size limit); earlier frames stay."""


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def versions() -> dict[str, str]:
    """Versions of the sandbox, the packages of :data:`VERSIONED`, the netCDF library,
    Python and the platform, as the result files' ``*_version`` and ``platform``."""
    import sandbox

    found = {"sandbox": str(getattr(sandbox, "__version__", "unknown"))}
    for package in VERSIONED:
        try:
            found[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            found[package] = "not installed"
    import netCDF4

    found["netcdf_library"] = str(netCDF4.__netcdf4libversion__)
    found["python"] = platform.python_version()
    found["platform"] = platform.platform()
    return found


def _checksum(t: float, u: np.ndarray, statistics: tuple[float, float, float]) -> float:
    """CRC-32 of a frame's stored values (little-endian bytes), as an exact float."""
    scalars = np.array([t, *statistics], dtype="<f8")
    value = zlib.crc32(np.ascontiguousarray(u).astype(u.dtype.newbyteorder("<")).tobytes())
    return float(zlib.crc32(scalars.tobytes(), value))


def write_header(ds, title: str, config_text: str, geometry: Any, grid: Any, model: Any) -> None:
    """The global attributes every file of the sandbox carries (run, steady state and
    branch files): CF conventions, ``title``, the scene as YAML (``config``), the versions
    (:func:`versions`), ``created``, the geometry, grid and model as JSON, and last the
    checksum over those the readers use (:func:`sandbox.received.stamp_header`)."""
    ds.Conventions = "CF-1.8"
    ds.title = title
    ds.config = config_text
    for name, version in versions().items():
        ds.setncattr(name if name == "platform" else f"{name.replace('-', '_')}_version", version)
    ds.created = _now()
    ds.geometry = json.dumps(getattr(geometry, "description", {"repr": repr(geometry)}))
    state = getattr(grid, "state", None)
    ds.grid = json.dumps(state if isinstance(state, dict) else {"shape": list(grid.shape)})
    description = getattr(model, "description", None)
    ds.model = json.dumps(description) if description else repr(model or "")
    stamp_header(ds)  # last of the header attributes the readers use


UNIT_PHRASES = {
    "h": "in units of the film thickness h",
    "1/h": "in units of 1/h (h: the film thickness)",
    "1/h^2": "in units of 1/h^2 (h: the film thickness)",
    "tau_h": "in units of tau_h (the dimensionless time of Eq. 45)",
    "h / tau_h": "in units of h/tau_h",
}
"""The sandbox's scales and how a ``long_name`` says them. Quantities in these scales
are dimensionless numbers: their ``units`` attribute is ``"1"`` (UDUNITS reads ``h`` as
hours), the ``long_name`` says the scale and ``sandbox_units`` names it (files written
before CF-1.8 cleanliness stored the scale in ``units``: :func:`sandbox_units` reads
both)."""


def unit_attributes(units: str, long_name: str) -> dict[str, str]:
    """The CF attributes of a quantity measured in ``units``: a scale of
    :data:`UNIT_PHRASES` becomes units "1", the phrase in the ``long_name`` and the scale
    in ``sandbox_units``; any other unit (UDUNITS-valid: "1", "radian") is kept."""
    phrase = UNIT_PHRASES.get(units)
    if phrase is None:
        return {"units": units, "long_name": long_name}
    return {"units": "1", "long_name": f"{long_name}, {phrase}", "sandbox_units": units}


def set_attributes(var, attributes: Mapping[str, Any]) -> None:
    """Set netCDF attributes of a variable (a netCDF4 Variable)."""
    for key, value in attributes.items():
        var.setncattr(key, value)


def sandbox_units(attrs: Mapping[str, Any]) -> str | None:
    """The sandbox scale of a variable from its attributes (an xarray ``attrs`` or a
    netCDF4 variable's ``__dict__``): ``sandbox_units``, else ``units`` (older files)."""
    return attrs.get("sandbox_units", attrs.get("units"))


BOUNDS_DIMENSION = "nv"
"""The dimension of cell bounds (CF: two vertices per cell of an axis)."""


def cell_edges(grid, axis: int) -> np.ndarray:
    """The edges of the cells along ``axis``: the axis' bounds at the ends, the midpoints
    of neighbouring nodes between (the cell centres of a uniform axis are midway; the
    rings of a Gauss–Legendre axis are cells of py-pde's piecewise-linear coordinate)."""
    coords = np.asarray(grid.axes_coords[axis], dtype=float)
    lo, hi = (float(v) for v in grid.axes_bounds[axis])
    return np.concatenate([[lo], (coords[:-1] + coords[1:]) / 2, [hi]])


def has_latitude(geometry) -> bool:
    """Whether result files of ``geometry`` carry latitude and longitude (spheres)."""
    return getattr(geometry, "kind", None) == "sphere"


def auxiliary_coordinates(grid) -> str:
    """The ``coordinates`` attribute of the fields on ``grid`` ("" where none)."""
    if is_mesh(grid):
        return " ".join(MESH_NODE_COORDINATES)
    return "latitude longitude" if has_latitude(getattr(grid, "geometry", None)) else ""


MESH_NODE_COORDINATES = ("mesh_node_x", "mesh_node_y", "mesh_node_z")
"""The vertices' coordinates in R³ of a mesh's result file (CF-UGRID node coordinates)."""
MESH_FACE_NODES = "mesh_face_nodes"
"""The triangles' vertices (face, corner) of a mesh's result file."""


def is_mesh(grid) -> bool:
    """Whether ``grid`` is a mesh's vertices (:class:`geometries.mesh_grid.MeshGrid`)."""
    return hasattr(grid, "triangles") and len(getattr(grid, "shape", ())) == 1


def create_mesh_topology(ds, grid) -> None:
    """A mesh's vertices and triangles, CF-UGRID-like (UGRID 1.0): the dimensions
    ``node`` (vertices), ``face`` (triangles) and ``corner`` (3); the topology variable
    ``mesh`` (cf_role mesh_topology, topology_dimension 2); the node coordinates
    ``mesh_node_x``, ``mesh_node_y``, ``mesh_node_z`` (h); ``mesh_face_nodes`` (face,
    corner), the triangles' vertices counter-clockwise seen from outside (start_index 0);
    and ``node_area`` (h²), the lumped mass of each vertex (∫ f dω = Σ node_area f).
    Fields on the nodes carry ``mesh: mesh``, ``location: node``."""
    points, triangles = np.asarray(grid.points, float), np.asarray(grid.triangles)
    ds.createDimension("node", len(points))
    ds.createDimension("face", len(triangles))
    ds.createDimension("corner", 3)
    topology = ds.createVariable("mesh", "i4", ())
    set_attributes(
        topology,
        {
            "cf_role": "mesh_topology",
            "long_name": "triangulated surface (the mesh geometry's file)",
            "topology_dimension": 2,
            "node_coordinates": " ".join(MESH_NODE_COORDINATES),
            "face_node_connectivity": MESH_FACE_NODES,
            "face_dimension": "face",
        },
    )
    for axis, name in enumerate(MESH_NODE_COORDINATES):
        var = ds.createVariable(name, "f8", ("node",))
        var[:] = points[:, axis]
        set_attributes(var, unit_attributes("h", f"{'xyz'[axis]} of the mesh's vertices"))
    faces = ds.createVariable(MESH_FACE_NODES, "i4", ("face", "corner"))
    faces[:] = triangles.astype(np.int32)
    faces.cf_role = "face_node_connectivity"
    faces.start_index = 0
    faces.long_name = "vertices of each triangle, counter-clockwise seen from outside"
    area = ds.createVariable("node_area", "f8", ("node",))
    area[:] = np.asarray(grid.cell_volumes, float)
    set_attributes(area, unit_attributes("h^2", "lumped (Voronoi) area of each vertex"))
    area.mesh, area.location = "mesh", "node"


def create_time_and_axes(ds, grid, frames: int | None) -> None:
    """The ``time`` dimension (``frames`` long; None: unlimited) and variable, and the grid's
    axes (:func:`create_axes`; a mesh's topology: :func:`create_mesh_topology`): the layout
    that run files and steady-state files share."""
    ds.createDimension("time", frames)
    time = ds.createVariable("time", "f8", ("time",))
    set_attributes(time, unit_attributes("tau_h", "time t"))
    time.axis = "T"
    if is_mesh(grid):
        create_mesh_topology(ds, grid)
    else:
        create_axes(ds, grid)


def create_axes(ds, grid) -> None:
    """The grid's axes as dimensions and coordinate variables with their CF attributes
    (``units``, ``long_name``, ``axis``: θ1 / x is X, θ2 / y is Y; ``bounds``: the cells'
    edges in ``<axis>_bnds``), and on spheres the auxiliary coordinates ``latitude``
    (90° − θ2, degrees_north) and ``longitude`` (θ1, degrees_east) with their bounds, so
    that ``ds.u.plot(x="longitude", y="latitude")`` draws the map north-up. Fields on the
    grid name them in their ``coordinates`` (:func:`auxiliary_coordinates`)."""
    for axis, n in zip(grid.axes, grid.shape, strict=True):
        ds.createDimension(axis, n)
    ds.createDimension(BOUNDS_DIMENSION, 2)
    geometry = getattr(grid, "geometry", None)
    for index, (axis, coords) in enumerate(zip(grid.axes, grid.axes_coords, strict=True)):
        var = ds.createVariable(axis, "f8", (axis,))
        var[:] = np.asarray(coords, dtype=float)
        set_attributes(var, _axis_attributes(geometry, axis))
        var.axis = "XY"[index]
        var.bounds = f"{axis}_bnds"
        edges = cell_edges(grid, index)
        bounds = ds.createVariable(f"{axis}_bnds", "f8", (axis, BOUNDS_DIMENSION))
        bounds[:] = np.stack([edges[:-1], edges[1:]], axis=-1)
    if has_latitude(geometry):
        ax1, ax2 = grid.axes
        for name, axis, values, edges, attributes in (
            (
                "latitude",
                ax2,
                90.0 - np.degrees(grid.axes_coords[1]),
                90.0 - np.degrees(cell_edges(grid, 1)),
                {"units": "degrees_north", "standard_name": "latitude"},
            ),
            (
                "longitude",
                ax1,
                np.degrees(grid.axes_coords[0]),
                np.degrees(cell_edges(grid, 0)),
                {"units": "degrees_east", "standard_name": "longitude"},
            ),
        ):
            var = ds.createVariable(name, "f8", (axis,))
            var[:] = values
            set_attributes(var, attributes)
            var.long_name = f"{name} (from {axis})"
            var.bounds = f"{name}_bnds"
            bounds = ds.createVariable(f"{name}_bnds", "f8", (axis, BOUNDS_DIMENSION))
            bounds[:] = np.stack([edges[:-1], edges[1:]], axis=-1)


def _axis_attributes(geometry, axis: str) -> dict[str, str]:
    flat = bool(getattr(geometry, "flat", False)) and axis in ("x", "y")
    if flat:
        return unit_attributes("h", f"coordinate {axis} on the plane")
    names = {
        ("sphere", "theta1"): "azimuthal angle (longitude)",
        ("sphere", "theta2"): "polar angle from the north pole (colatitude)",
        ("torus", "theta1"): "toroidal angle",
        ("torus", "theta2"): "poloidal angle",
    }
    kind = getattr(geometry, "kind", "")
    return {"units": "radian", "long_name": names.get((kind, axis), f"surface coordinate {axis}")}


PATTERN_FLAG_SUFFIX = "_flag"
"""A text pattern variable ``<name>`` has its CF flag variable ``<name>_flag``."""


def pattern_variables(ds, name: str, long_name: str, dimension: str = "time"):
    """The text variable ``name`` (a class per ``dimension``: "flat", "hexagons", …) and
    its CF flag variable ``name_flag`` (byte codes with ``flag_values`` and
    ``flag_meanings``: ``ds.pattern_flag.cf == "hexagons"`` with cf-xarray); returns the
    text variable."""
    if "pattern_strlen" not in ds.dimensions:
        ds.createDimension("pattern_strlen", _PATTERN_LENGTH)
    meanings = [*PATTERNS, PATTERN_NONE]
    var = ds.createVariable(name, "S1", (dimension, "pattern_strlen"))
    var._Encoding = "utf-8"
    var.long_name = long_name
    var.comment = f"one of: {' '.join(meanings)} (as codes in {name}{PATTERN_FLAG_SUFFIX})"
    flag = ds.createVariable(name + PATTERN_FLAG_SUFFIX, "i1", (dimension,))
    flag.long_name = f"{long_name}, as a code"
    flag.flag_values = np.arange(len(meanings), dtype="i1")
    flag.flag_meanings = " ".join(meanings)
    return var


def write_pattern(ds, name: str, index: int, pattern: str) -> None:
    """Store a class in the text variable ``name`` and, where the file has it (files
    written before it did not), its code in ``name_flag``."""
    ds[name][index] = pattern
    flag = name + PATTERN_FLAG_SUFFIX
    if flag in ds.variables:
        meanings = [*PATTERNS, PATTERN_NONE]
        ds[flag][index] = meanings.index(pattern) if pattern in meanings else len(PATTERNS)


class NetCDFWriter(TrackerBase):
    """Writes the run to a netCDF file, one record per frame, synced after every frame.

    Args:
        path: the file.
        model: the PDE, for ``energy`` and ``rate_l2`` (None: both NaN).
        config_text: the resolved scene as YAML text (global attribute ``config``).
        interrupts: when to save a frame: a number is an interval on the exact schedule
            of :class:`~sandbox.trackers.interrupts.ScheduledInterrupts` (frames at
            t0 + k·interval, never early); other py-pde interrupt data as py-pde reads it.
        mode: ``"w"`` creates (or overwrites) the file at :meth:`initialize`;
            ``"append"`` continues the time dimension of an existing file (for resume;
            creates the file if it does not exist). In append mode frames at or before
            the last saved time are skipped, so a resumed run that starts at that time
            does not save it twice.
        format: netCDF format, default :data:`DEFAULT_FORMAT` (see the module doc).
        pattern: classify each frame (``pattern`` variable; else it holds "none").
        regions: named masks (identifiers as names) classified into ``pattern_<name>``.
        flat_amplitude: amplitude below which a surface is "flat" (classifier).
        dtype: floating-point type of ``u`` on disk ("f8" or "f4").
        tail_tolerance: the spectral tail above which a frame is suspect (stored as the
            ``warning_above`` attribute of ``spectral_tail``).
        stages: the stage dimension of a continuation (:class:`StageAxis`); frames then
            record :attr:`stage`, and :meth:`write_stage` stores each stage's end.
        controls: per-frame control values of a ramp: name -> (dotted key, p(t)).
        time_error: the run's :class:`~sandbox.solvers.accuracy.TimeErrorEstimate`
            (the solver updates it): each frame stores its ``current`` value in the
            variable ``time_error``, and :meth:`close` its ``largest`` in the global
            attribute ``time_error_estimate`` (the larger of it and a resumed file's).
        defects: analyse every frame's dimple lattice (``trackers.defects``): the
            counts, flag and defect tables of :mod:`.defects` (``n_dimples``,
            ``n_disclinations``, ``n_dislocations``, ``n_scars``, ``defect_charge``,
            ``excess_defects``, ``lattice``, ``defect_*``, ``chain_*``).
        krylov: the implicit solves run by CG (:mod:`sandbox.solvers.krylov`: finite
            volumes of general metrics, meshes): each frame stores in
            ``krylov_iterations_per_step`` the mean CG iterations per step since the
            frame before (shadow steps of the time-error estimate included; read from the
            solver's info, NaN where no step was taken).

    Attributes:
        frames_written: frames written by this writer.
        path: the file's path.
        stage: the stage the frames written now belong to (with ``stages``).

    The file is opened at :meth:`initialize` and closed at :meth:`finalize`, unless
    :meth:`open` opened it before: it then stays open across several runs (the stages
    of a continuation, each a py-pde run with this writer) until :meth:`close`.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        model=None,
        config_text: str = "",
        interrupts: InterruptData = 1,
        *,
        mode: str = "w",
        format: str = DEFAULT_FORMAT,
        pattern: bool = True,
        regions: Mapping[str, np.ndarray] | None = None,
        flat_amplitude: float = FLAT_AMPLITUDE,
        dtype: str = "f8",
        tail_tolerance: float = TAIL_TOLERANCE,
        stages: StageAxis | None = None,
        controls: Mapping[str, tuple[str, Callable[[float], float]]] | None = None,
        time_error=None,
        defects: bool = False,
        krylov: bool = False,
    ):
        if mode not in ("w", "append"):
            msg = f"NetCDFWriter: mode={mode!r} must be 'w' or 'append'"
            raise ValueError(msg)
        super().__init__(interrupts=scheduled(interrupts))
        self.path = Path(path)
        self.model = model
        self.config_text = str(config_text or "")
        self.mode = mode
        self.format = format
        self.pattern = bool(pattern)
        self.regions = {str(k): np.asarray(v, dtype=bool) for k, v in (regions or {}).items()}
        for name in self.regions:
            if not name.isidentifier():
                msg = f"NetCDFWriter: region name {name!r} must be an identifier"
                raise ValueError(msg)
        self.flat_amplitude = float(flat_amplitude)
        self.dtype = dtype
        self.tail_tolerance = float(tail_tolerance)
        self.stages = stages
        self.controls = dict(controls or {})
        self.time_error = time_error
        self.defects = bool(defects)
        self.krylov = bool(krylov)
        self._solver_info: dict | None = None  # the running solver's (live) info
        self._krylov_last = (0, 0)  # (CG iterations, steps) at the frame before
        self._whole = None  # the last frame's classification over the whole surface
        self.stage = 0
        self.frames_written = 0
        self._ds = None
        self._t_last = -math.inf
        self._close_at_finalize = True

    # --- file handling -------------------------------------------------------------------------
    def initialize(self, field, info: InfoDict = None) -> float:
        if self._ds is None:
            self._open(field.grid)
            self._close_at_finalize = True
        self._solver_info = (info or {}).get("solver")  # each stage: a new solver
        self._krylov_last = (0, 0)
        return super().initialize(field, info)

    def _krylov_per_step(self) -> float:
        """Mean CG iterations per step since the frame before (NaN: no step)."""
        info = self._solver_info or {}
        now = (int(info.get("krylov_iterations", 0)), int(info.get("steps", 0)))
        (its, steps), self._krylov_last = self._krylov_last, now
        return (now[0] - its) / (now[1] - steps) if now[1] > steps else math.nan

    def open(self, grid) -> None:
        """Open the file now (create it, or append in mode "append"); it then stays open
        through the runs this writer tracks, until :meth:`close`."""
        if self._ds is None:
            self._open(grid)
        self._close_at_finalize = False

    def _open(self, grid) -> None:
        import netCDF4

        if self.mode == "append" and self.path.exists():
            ds = netCDF4.Dataset(self.path, "a")
            self._check_layout(ds, grid)
            n = len(ds.dimensions["time"])
            self._t_last = float(ds["time"][n - 1]) if n else -math.inf
            history = getattr(ds, "history", "")
            ds.history = (history + "\n" if history else "") + f"{_now()} appended (resume)"
            for name in self.regions:
                if f"pattern_{name}" not in ds.variables:
                    self._pattern_variable(ds, f"pattern_{name}", f"pattern in region {name}")
            if self.time_error is not None and "time_error" not in ds.variables:
                self._time_error_variable(ds)
            if self.defects:
                create_defect_variables(ds, grid, capacity_for(grid))
            ds.sync()
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            ds = netCDF4.Dataset(self.path, "w", format=self.format)
            self._create(ds, grid)
            self._t_last = -math.inf
        self._ds = ds

    def _check_layout(self, ds, grid) -> None:
        axes = list(grid.axes)
        found = list(ds["u"].dimensions[1:]) if "u" in ds.variables else []
        shape = tuple(len(ds.dimensions[a]) for a in found)
        problem = None
        if found != axes or shape != tuple(grid.shape):
            problem = f"u{tuple(found)} of shape {shape}"
        elif self.stages is not None and (
            "stage" not in ds.dimensions or len(ds.dimensions["stage"]) != self.stages.size
        ):
            problem = "a file without the same stage dimension"
        if problem:
            ds.close()
            msg = (
                f"{self.path}: cannot append frames on axes {axes} of shape "
                f"{tuple(grid.shape)} to {problem}"
            )
            raise ValueError(msg)
        if hasattr(grid, "geometry"):
            try:  # coordinates and curvature: the frames there are of this surface
                check_grid_matches(ds, grid, str(self.path))
            except ResultFileError:
                ds.close()
                raise

    @staticmethod
    def _pattern_variable(ds, name: str, long_name: str, dimension: str = "time"):
        return pattern_variables(ds, name, long_name, dimension)

    def _create(self, ds, grid) -> None:
        geometry = grid.geometry
        ds.set_fill_off()
        axes = tuple(grid.axes)  # (theta1, theta2), (x, y), or a mesh's (node,)
        create_time_and_axes(ds, grid, frames=None)
        coordinates = auxiliary_coordinates(grid)
        u = ds.createVariable("u", self.dtype, ("time", *axes))
        set_attributes(u, unit_attributes("h", "normal displacement u of the film"))
        if coordinates:
            u.coordinates = coordinates
        for name, units, long_name in (
            ("energy", "1", "energy E of the model (Eq. 37 / 33b)"),
            ("amplitude", "h", "peak-to-peak amplitude max u - min u"),
            ("rate_l2", "h / tau_h", "area-RMS of du/dt: sqrt(int (du/dt)^2 dw / int dw)"),
        ):
            var = ds.createVariable(name, "f8", ("time",))
            set_attributes(var, unit_attributes(units, long_name))
        tail = ds.createVariable("spectral_tail", "f8", ("time",))
        tail.units = "1"
        tail.long_name = "share of int u^2 dw in the top third of the resolved modes"
        tail.warning_above = self.tail_tolerance
        self._pattern_variable(ds, "pattern", "pattern class (sandbox.patterns.classify)")
        for name in self.regions:
            self._pattern_variable(ds, f"pattern_{name}", f"pattern in region {name}")
        if self.time_error is not None:
            self._time_error_variable(ds)
        if self.krylov:
            var = ds.createVariable("krylov_iterations_per_step", "f8", ("time",))
            var.units = "1"
            var.long_name = "mean CG iterations per step since the frame before"
        if self.defects:
            create_defect_variables(ds, grid, capacity_for(grid))
        for name, (key, _) in self.controls.items():
            var = ds.createVariable(name, "f8", ("time",))
            var.key = key
            var.long_name = f"{key} at the frame's time (protocol.ramp)"
        if self.stages is not None:
            self._create_stages(ds, grid)
        checksum = ds.createVariable("checksum", "f8", ("time",))
        checksum.long_name = "CRC-32 of the frame's time, u, energy, amplitude, rate_l2"
        checksum.comment = "the last variable of a record: a cut-off record never verifies"
        if not getattr(geometry, "flat", False) and hasattr(geometry, "curvature_fields"):
            fields = geometry.curvature_fields(grid)
            for name, units, long_name in (
                ("H", "1/h", "mean curvature H (outward normal)"),
                ("K", "1/h^2", "Gaussian curvature K"),
            ):
                var = ds.createVariable(name, "f8", axes)
                var[:] = np.asarray(fields[name].data, dtype=float)
                set_attributes(var, unit_attributes(units, long_name))
                if coordinates:
                    var.coordinates = coordinates
        write_header(ds, "wrinkling sandbox run", self.config_text, geometry, grid, self.model)
        ds.history = f"{_now()} created"
        ds.sync()

    @staticmethod
    def _time_error_variable(ds) -> None:
        var = ds.createVariable("time_error", "f8", ("time",))
        var.units = "1"
        var.long_name = (
            "estimated time-discretisation error of u so far, relative RMS "
            "(sandbox.solvers.accuracy; NaN before the first measured window)"
        )

    def _create_stages(self, ds, grid) -> None:
        """The stage dimension, its coordinates and the per-stage variables, filled with
        NaN / "none" / −1 (unfinished), and ``frame_stage(time)``."""
        n = self.stages.size
        ds.createDimension("stage", n)
        stage = ds.createVariable("stage", "i4", ("stage",))
        stage[:] = np.arange(n)
        stage.long_name = "stage of protocol.continuation"
        names = list(self.stages.coordinates)
        for name, (key, values) in self.stages.coordinates.items():
            var = ds.createVariable(name, "f8", ("stage",))
            var[:] = np.asarray(values, dtype=float)
            var.key = key
            var.long_name = f"{key} of each stage (protocol.continuation)"
        coordinates = " ".join(names)
        u = ds.createVariable("u_stage", self.dtype, ("stage", *grid.axes))
        u[:] = np.full((n, *grid.shape), np.nan)
        set_attributes(u, unit_attributes("h", "final state u of each stage"))
        for name, units, long_name in STAGE_VARIABLES:
            var = ds.createVariable(name, "f8", ("stage",))
            var[:] = np.nan
            set_attributes(var, unit_attributes(units, long_name))
        self._pattern_variable(
            ds, "pattern_stage", "pattern class of each stage's final state", "stage"
        )
        for k in range(n):
            write_pattern(ds, "pattern_stage", k, PATTERN_NONE)
        steady = ds.createVariable("steady_stage", "i1", ("stage",))
        steady[:] = -1
        steady.long_name = "1: the stage ended at the steady state, 0: at t_max, -1: not run"
        checksum = ds.createVariable("checksum_stage", "f8", ("stage",))
        checksum[:] = np.nan
        checksum.long_name = "CRC-32 of the stage's t, u, energy, amplitude, rate_l2"
        checksum.comment = "written last: a stage is finished once it verifies"
        for name in (*(v[0] for v in STAGE_VARIABLES), "pattern_stage", "pattern_stage_flag"):
            ds[name].coordinates = coordinates
        ds["steady_stage"].coordinates = coordinates
        ds["u_stage"].coordinates = " ".join([coordinates, auxiliary_coordinates(grid)]).strip()
        frame_stage = ds.createVariable("frame_stage", "i4", ("time",))
        frame_stage.long_name = "the stage of protocol.continuation a frame belongs to"

    def write_stage(self, stage: int, field, t: float, steady: bool) -> None:
        """Store the final state of ``stage`` (at time t; ``steady``: it ended at the
        steady state) with its statistics under :attr:`model`; the checksum last, then
        the file is synced."""
        ds = self._ds
        if ds is None or self.stages is None:
            raise RuntimeError("NetCDFWriter.write_stage needs an open file with stages")
        stats = FrameStatistics.compute(self.model, field, t, with_energy=True, with_rate=True)
        u = np.asarray(field.data, dtype=self.dtype)
        summary = (stats.energy, stats.amplitude, stats.rate_l2)
        try:
            ds["u_stage"][stage, ...] = u
            ds["t_stage"][stage] = float(t)
            ds["energy_stage"][stage], ds["amplitude_stage"][stage] = summary[:2]
            ds["rate_l2_stage"][stage] = summary[2]
            write_pattern(ds, "pattern_stage", stage, self._classified(field, None))
            ds["steady_stage"][stage] = 1 if steady else 0
            ds["checksum_stage"][stage] = _checksum(float(t), u, summary)
            ds.sync()
        except (OSError, RuntimeError) as err:
            self._abandon()
            msg = (
                f"{self.path}: cannot write the end of stage {stage} (t={t:g}): {err}; "
                "sandbox run --resume repeats that stage"
            )
            raise ResultWriteError(msg) from None

    # --- frames ------------------------------------------------------------------------------
    def _classified(self, field, mask) -> str:
        if not self.pattern:
            return PATTERN_NONE
        try:
            report = classify(field.data, field.grid, mask, flat_amplitude=self.flat_amplitude)
        except ValueError:
            return PATTERN_NONE
        if mask is None:
            self._whole = report
        return report.pattern

    def _defects(self, field):
        """The frame's :class:`~sandbox.patterns.defects.DefectAnalysis` (from the
        classification just made, where the pattern tracker made one); None where it
        cannot be analysed (not finite)."""
        from ..patterns.defects import analyse_defects

        try:
            report = self._whole if self.pattern else None
            if report is None:
                report = classify(field.data, field.grid, flat_amplitude=self.flat_amplitude)
            return analyse_defects(field.data, field.grid, report=report)
        except ValueError:
            return None

    def handle(self, field, t: float) -> None:
        if called_early(self, t):
            return  # for another tracker: the frame comes at its own time
        self.write_frame(field, t)

    def write_frame(self, field, t: float) -> None:
        """Append the frame (field, t) now, off the schedule too (the last finite state of
        a blow-up, the state at an interruption). Frames at or before the last saved time
        are skipped."""
        ds = self._ds
        if ds is None:
            raise RuntimeError("NetCDFWriter.write_frame called before initialize")
        t = float(t)
        if t <= self._t_last + 1e-9 * max(1.0, abs(t)):
            return  # already saved (a resumed run repeats its start time)
        stats = FrameStatistics.compute(
            self.model,
            field,
            t,
            with_energy=self.model is not None,
            with_rate=self.model is not None,
        )
        n = len(ds.dimensions["time"])
        u = np.asarray(field.data, dtype=self.dtype)
        summary = (stats.energy, stats.amplitude, stats.rate_l2)
        try:
            ds["u"][n, ...] = u
            ds["energy"][n], ds["amplitude"][n], ds["rate_l2"][n] = summary
            if "spectral_tail" in ds.variables:
                ds["spectral_tail"][n] = spectral_tail(field)
            self._whole = None
            write_pattern(ds, "pattern", n, self._classified(field, None))
            if self.defects:
                write_defect_frame(ds, n, self._defects(field))
            for name, mask in self.regions.items():
                write_pattern(ds, f"pattern_{name}", n, self._classified(field, mask))
            for name, (_, value_at) in self.controls.items():
                ds[name][n] = value_at(t)
            if self.time_error is not None:
                ds["time_error"][n] = self.time_error.current
            if "krylov_iterations_per_step" in ds.variables:
                ds["krylov_iterations_per_step"][n] = self._krylov_per_step()
            if self.stages is not None:
                ds["frame_stage"][n] = self.stage
            if "checksum" in ds.variables:
                ds["checksum"][n] = _checksum(t, u, summary)
            ds["time"][n] = t  # last: a frame is complete once its time is there
            ds.sync()
        except (OSError, RuntimeError) as err:
            self._abandon()
            msg = (
                f"{self.path}: cannot write frame {n} (t={t:g}): {err}; the file keeps the "
                f"{n} frame(s) saved before (sandbox run --resume continues from the last)"
            )
            raise ResultWriteError(msg) from None
        self._t_last = t
        self.frames_written += 1

    def _abandon(self) -> None:
        """Let go of a file that can no longer be written, without closing it here.

        netCDF4-python's ``close`` raises when the final flush fails, leaves the handle
        marked open, and its destructor then closes the freed handle again — a segfault.
        Dropping the last reference instead closes it once, unchecked; the header on
        disk still counts only the frames synced before."""
        self._ds = None

    def finalize(self, info: InfoDict = None) -> None:
        super().finalize(info)
        if self._close_at_finalize:
            self.close()

    def close(self) -> None:
        """Close the file (also done by :meth:`finalize`); safe to call twice."""
        if self._ds is not None:
            try:
                self._store_time_error()
                self._ds.close()
            finally:
                self._ds = None

    def _store_time_error(self) -> None:
        """The run's largest estimated time error as the attribute
        ``time_error_estimate`` (NaN: not measured), the larger of it and a resumed
        file's."""
        if self.time_error is None:
            return
        error = self.time_error.largest
        before = getattr(self._ds, "time_error_estimate", math.nan)
        if not math.isnan(before) and not error >= before:
            error = before
        self._ds.time_error_estimate = float(error)

    def __del__(self):  # a run ended by an exception never calls finalize
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass


def _record_bytes(ds) -> int:
    """Bytes per record of a classic-format file (each variable padded to 4 bytes)."""
    total = 0
    for var in ds.variables.values():
        if var.dimensions and var.dimensions[0] == "time":
            size = int(np.prod([len(ds.dimensions[d]) for d in var.dimensions[1:]]))
            total += -(-size * var.dtype.itemsize // 4) * 4
    return total


def check_result_file(
    path: str | os.PathLike, frames: str = "last", *, allow_empty: bool = False
) -> dict[str, Any]:
    """Verify a result file before anything is read from it.

    Checks that it is netCDF, that it is a sandbox result (``u(time, ·, ·)``, ``time``,
    a ``config``), that it holds at least one frame (``allow_empty``: or none, as a run
    killed before its first frame leaves it), that it is not shorter than its
    records, and that the ``frames`` ("last" or "all") match their checksums (files
    written before checksums existed are checked by their size only), that the header
    attributes match their checksum (:func:`sandbox.received.verify_header`; files
    written before it existed are "legacy"), and that the ``grid`` attribute is JSON
    within limits, of the right types and of the shape of ``u``, and the ``config``
    YAML too (:func:`sandbox.received.read_config`). Returns the number of frames, the
    times, the axes, the shape, the config text, the grid description (JSON-decoded, or
    None), the ``scene`` (the config's data) and ``header`` ("verified" or "legacy").

    Raises:
        ResultFileError: what is wrong with the file.
    """
    import netCDF4

    path = Path(path)
    if not path.exists():
        raise ResultFileError(f"{path}: no such result file")
    if not path.is_file():
        raise ResultFileError(f"{path}: not a regular file")
    try:
        ds = netCDF4.Dataset(path, "r")
    except (OSError, RuntimeError) as err:
        raise ResultFileError(f"{path}: not a readable netCDF file ({err})") from None
    with ds:
        ds.set_auto_mask(False)
        if "u" not in ds.variables or "time" not in ds.variables:
            raise ResultFileError(f"{path}: not a sandbox result file (no variables u, time)")
        u = ds["u"]
        on_mesh = u.dimensions[1:] == ("node",) and "mesh" in ds.variables
        if (u.ndim != 3 and not on_mesh) or u.dimensions[0] != "time":
            msg = f"{path}: u{u.dimensions} is not u(time, theta1, theta2) nor u(time, node)"
            raise ResultFileError(msg)
        attributes = ds.ncattrs()
        if "config" not in attributes:
            raise ResultFileError(f"{path}: not a sandbox result file (no config attribute)")
        header = {name: ds.getncattr(name) for name in RUN_HEADER if name in attributes}
        if HEADER_CHECKSUM in attributes:
            header.update({name: ds.getncattr(name) for name in (HEADER_CHECKSUM, HEADER_COVERS)})
            header.update(
                {name: ds.getncattr(name) for name in _covered(header) if name in attributes}
            )
        verified = verify_header(header, RUN_HEADER, str(path))
        scene = read_config(header["config"], str(path))  # within limits, type-checked
        n = len(ds.dimensions["time"])
        if n == 0 and not allow_empty:
            raise ResultFileError(f"{path}: the file holds no saved frame")
        if ds.data_model.startswith("NETCDF3") and path.stat().st_size < n * _record_bytes(ds):
            msg = f"{path}: the file is shorter than its {n} frames: it was cut off"
            raise ResultFileError(msg)
        times = np.asarray(ds["time"][:], dtype=float)
        if "checksum" in ds.variables:
            stored = np.asarray(ds["checksum"][:], dtype=float)
            for k in range(n) if frames == "all" else range(max(n - 1, 0), n):
                summary = tuple(float(ds[v][k]) for v in ("energy", "amplitude", "rate_l2"))
                frame = np.asarray(u[k, ...])
                if _checksum(float(times[k]), frame, summary) != stored[k]:
                    msg = (
                        f"{path}: frame {k} (of {n}) does not match its checksum: the "
                        "file is damaged or was cut off"
                    )
                    raise ResultFileError(msg)
        if not np.all(np.isfinite(times)):
            raise ResultFileError(f"{path}: the saved times are not all finite")
        grid = None
        shape = tuple(int(s) for s in u.shape[1:])
        if "grid" in header:
            grid = check_grid_state(parse_json(header["grid"], "grid", str(path)), str(path))
            if "shape" in grid and tuple(grid["shape"]) != shape:
                msg = (
                    f"{path}: its grid attribute has shape {list(grid['shape'])}, the data u "
                    f"{list(shape)}; the header does not describe these data"
                )
                raise ResultFileError(msg)
        return {
            "frames": n,
            "times": times,
            "axes": list(u.dimensions[1:]),
            "shape": shape,
            "config": header["config"],
            "grid": grid,
            "scene": scene,
            "header": "verified" if verified else "legacy",
        }


def _covered(header: Mapping[str, Any]) -> list[str]:
    covers = header.get(HEADER_COVERS)
    return covers.split() if isinstance(covers, str) else []


def read_last_frame(path: str | os.PathLike) -> tuple[float, np.ndarray, str]:
    """The last frame of a verified result file: ``(t, u, config_text)``.

    Raises:
        ResultFileError: the file is missing, not a sandbox result, holds no frame, or
            its last frame does not verify (see :func:`check_result_file`).
    """
    import netCDF4

    info = check_result_file(path, frames="last")
    with netCDF4.Dataset(path, "r") as ds:
        ds.set_auto_mask(False)
        last = info["frames"] - 1
        u = np.array(ds["u"][last, ...], dtype=float)
    if not np.all(np.isfinite(u)):
        raise ResultFileError(f"{path}: the last frame holds values that are not finite")
    return float(info["times"][last]), u, info["config"]


def finished_stages(path: str | os.PathLike) -> int:
    """How many stages of a continuation's result file are finished: the stages from the
    first on whose ``checksum_stage`` verifies (0 for a file without stages).

    Raises:
        ResultFileError: the file cannot be read as a sandbox result.
    """
    import netCDF4

    check_result_file(path, allow_empty=True)
    with netCDF4.Dataset(path, "r") as ds:
        ds.set_auto_mask(False)
        if "checksum_stage" not in ds.variables:
            return 0
        for k in range(len(ds.dimensions["stage"])):
            if not _stage_verifies(ds, k):
                return k
        return len(ds.dimensions["stage"])


def _stage_verifies(ds, k: int) -> bool:
    stored = float(ds["checksum_stage"][k])
    if not math.isfinite(stored):
        return False
    t = float(ds["t_stage"][k])
    summary = tuple(float(ds[f"{v}_stage"][k]) for v in ("energy", "amplitude", "rate_l2"))
    return _checksum(t, np.asarray(ds["u_stage"][k, :, :]), summary) == stored


def read_stage(path: str | os.PathLike, stage: int) -> tuple[float, np.ndarray]:
    """``(t, u)`` of a finished stage of a continuation's result file (verified).

    Raises:
        ResultFileError: no such stage, or it is not finished (does not verify).
    """
    import netCDF4

    check_result_file(path, allow_empty=True)
    with netCDF4.Dataset(path, "r") as ds:
        ds.set_auto_mask(False)
        if "u_stage" not in ds.variables or not 0 <= stage < len(ds.dimensions["stage"]):
            raise ResultFileError(f"{path}: holds no stage {stage}")
        if not _stage_verifies(ds, stage):
            raise ResultFileError(f"{path}: stage {stage} is not finished (or damaged)")
        return float(ds["t_stage"][stage]), np.array(ds["u_stage"][stage, :, :], dtype=float)
