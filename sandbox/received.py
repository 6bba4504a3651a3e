"""Received files read as data: their headers verified, parsed within limits, type-checked.

A result file (or a sweep's combined file) may come from anyone: a colleague, a download,
a careless edit. Its frames carry CRC-32 checksums (:mod:`sandbox.trackers.netcdf`); this
module does the same for the header attributes the code reads, and reads them as data:

- **a header checksum**: the global attribute ``header_checksum`` is the CRC-32 of the
  attributes named in ``header_checksum_covers`` (run and steady-state files:
  :data:`RUN_HEADER`, ``config geometry grid model``; combined files:
  :data:`COMBINED_HEADER`, ``sweep study sweep_source sweep_identity run_folder``), each
  as its name, whether it is there, its length and its UTF-8 bytes. One changed byte of
  the radius in ``config`` no longer verifies. Files written before the checksum existed
  have no ``header_checksum``: they are read as *legacy* files, checked by the rules
  below only (:func:`verify_header` says which).
- **limits**: JSON attributes (``grid``, ``model``, ``geometry``) at most
  :data:`MAX_JSON_BYTES` and :data:`MAX_DEPTH` levels of nesting, measured on the text
  before it is parsed (so 10⁵ nested brackets are refused, not a RecursionError); YAML
  (``config``) within the limits of :mod:`sandbox.yamlio` and :data:`MAX_DEPTH` levels;
  no NaN or infinity in JSON.
- **types**: :func:`check_scene` (a stored scene's sections as the readers use them:
  the geometry's kind and numbers, the grid's shape and method, the model's numbers,
  the seed, t_end) and :func:`check_grid_state` (the ``grid`` attribute); a combined
  file's variables and coordinates (text where text is read, finite numbers where numbers
  are, degrees that are integers) by :func:`sandbox.sweep.combined.check_combined` with
  the limits here.
- **the data agree with the header**: :func:`check_grid_matches` rebuilds the grid and
  compares its axes, shape, coordinate values and, where the file stores them, the mean
  and Gaussian curvature ``H``, ``K``; a torus grid over sphere data, or a radius of 90
  over data computed at 10, is refused.

Every refusal is a :class:`~sandbox.trackers.netcdf.ResultFileError` whose message names
the file, the attribute or variable, the value and the remedy. The files a report
writes are guarded in :mod:`sandbox.studies.pages.files`.
"""

from __future__ import annotations

import json
import math
import zlib
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

__all__ = [
    "COMBINED_HEADER",
    "HEADER_CHECKSUM",
    "HEADER_COVERS",
    "MAX_DEPTH",
    "MAX_JSON_BYTES",
    "RUN_HEADER",
    "ResultFileError",
    "check_depth",
    "check_grid_matches",
    "check_grid_state",
    "check_scene",
    "file_error",
    "header_checksum",
    "parse_json",
    "read_config",
    "shown",
    "stamp_attributes",
    "stamp_header",
    "verify_header",
]

HEADER_CHECKSUM = "header_checksum"
HEADER_COVERS = "header_checksum_covers"
RUN_HEADER = ("config", "geometry", "grid", "model")
"""The header attributes of run and steady-state files that the code reads."""
COMBINED_HEADER = ("sweep", "study", "sweep_source", "sweep_identity", "run_folder")
"""The header attributes of a sweep's combined file that the code reads."""
MAX_JSON_BYTES = 1 << 16
"""Largest JSON attribute read (64 KiB; a grid or model description is under 1 KiB)."""
MAX_DEPTH = 32
"""Most levels of nesting in a JSON attribute or a stored scene (a scene has 4)."""
SECTIONS = ("geometry", "grid", "model", "initial", "solver", "time", "trackers", "output")
"""The sections of a stored scene that must be mappings where they are there."""
MAX_MAGNITUDE = 1e100
"""Largest magnitude of a number read from a header or a combined file's measures."""
NUMERIC_KEYS = frozenset(
    "geometry.radius geometry.R1 geometry.R2 geometry.Lx geometry.Ly initial.amplitude "
    "initial.noise initial.seed solver.dt solver.rtol".split()
)
"""Scene keys whose coordinates in a combined file must be numbers (besides those under
``model.material``, ``model.coefficients`` and ``time``)."""
NUMERIC_NAMES = frozenset("radius sigma_e kappa a t_end initial_amplitude seed R1 R2".split())
"""Coordinate names the studies read as numbers."""
MAX_DEGREE = 1 << 20
"""Largest spherical-harmonic degree a combined file may record."""


class ResultFileError(ValueError):
    """A file that cannot be read as a sandbox result; the message says what is wrong.

    Defined here, below the writers and readers that raise it
    (:mod:`sandbox.trackers.netcdf` re-exports it)."""


def file_error(message: str) -> ResultFileError:
    """The refusal of a received file: ``message`` names the file, what and the remedy."""
    return ResultFileError(message)


def open_dataset(path: Any) -> Any:
    """``xarray.open_dataset(path)``; a file that is not readable netCDF is a
    :class:`ResultFileError` naming it (its header is for the caller to verify)."""
    import xarray as xr

    try:
        return xr.open_dataset(path)
    except (OSError, ValueError) as err:
        raise ResultFileError(f"{path}: not a readable netCDF file ({err})") from None


def shown(value: Any, most: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= most else f"{text[: most - 20]}…{text[-15:]}"


# --- the header checksum -----------------------------------------------------------------------
def _bytes_of(value: Any) -> bytes:
    if isinstance(value, str):
        return b"s" + value.encode("utf-8", "surrogatepass")
    array = np.asarray(value)  # a number or an array: a changed type never verifies
    return b"a" + array.dtype.str.encode() + array.tobytes()


def header_checksum(attributes: Mapping[str, Any], names: Iterable[str]) -> float:
    """CRC-32 of the attributes ``names`` of ``attributes`` (each: its name, whether it is
    there, its length and bytes), as an exact float."""
    value = 0
    for name in names:
        value = zlib.crc32(name.encode() + b"\0", value)
        if name in attributes:
            data = _bytes_of(attributes[name])
            value = zlib.crc32(b"1" + len(data).to_bytes(8, "little") + data, value)
        else:
            value = zlib.crc32(b"0", value)
    return float(value)


def stamp_attributes(attributes: dict[str, Any], names: Sequence[str]) -> dict[str, Any]:
    """``attributes`` with the header checksum of ``names`` added (for an xarray
    Dataset's ``attrs``); returns the same dict."""
    attributes[HEADER_COVERS] = " ".join(names)
    attributes[HEADER_CHECKSUM] = header_checksum(attributes, names)
    return attributes


def stamp_header(ds: Any, names: Sequence[str] = RUN_HEADER) -> None:
    """Store the header checksum of ``names`` in the open netCDF4 Dataset ``ds`` (after
    those attributes are written)."""
    attributes = {name: ds.getncattr(name) for name in names if name in ds.ncattrs()}
    ds.setncattr(HEADER_COVERS, " ".join(names))
    ds.setncattr(HEADER_CHECKSUM, header_checksum(attributes, names))


def verify_header(attributes: Mapping[str, Any], names: Sequence[str], where: str) -> bool:
    """Whether the header attributes ``names`` verify against the stored checksum: True;
    False for a legacy file (no checksum: written before it existed).

    Raises:
        ResultFileError: the checksum does not cover ``names``, or does not match.
    """
    if HEADER_CHECKSUM not in attributes:
        return False
    covers = attributes.get(HEADER_COVERS)
    stored = attributes[HEADER_CHECKSUM]
    covered = covers.split() if isinstance(covers, str) else []
    missing = [name for name in names if name not in covered]
    remedy = (
        "the file was changed or damaged after it was written; use the original file, "
        "or compute it again"
    )
    if missing:
        msg = (
            f"{where}: its header checksum does not cover the attribute(s) "
            f"{', '.join(missing)} ({HEADER_COVERS}={shown(covers)}): {remedy}"
        )
        raise file_error(msg)
    try:
        matches = float(stored) == header_checksum(attributes, covered)
    except (TypeError, ValueError):
        matches = False
    if not matches:
        msg = (
            f"{where}: its header attributes ({', '.join(covered)}) do not match their "
            f"checksum: {remedy}"
        )
        raise file_error(msg)
    return True


# --- parsing within limits ---------------------------------------------------------------------
def _text_of(value: Any, what: str, where: str, most: int) -> str:
    if isinstance(value, bytes):
        try:
            value = value.decode("utf-8")
        except UnicodeDecodeError:
            raise file_error(f"{where}: the {what} attribute is not UTF-8 text") from None
    if not isinstance(value, str):
        kind = type(value).__name__
        msg = f"{where}: the {what} attribute is a {kind} ({shown(value)}), not text"
        raise file_error(msg)
    if len(value) > most:
        msg = f"{where}: the {what} attribute has {len(value)} characters; at most {most} are read"
        raise file_error(msg)
    return value


def _text_depth(text: str) -> int:
    """The deepest nesting of [ and { in JSON ``text`` (outside strings), in one pass."""
    depth = deepest = 0
    inside = escaped = False
    for char in text:
        if inside:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                inside = False
        elif char == '"':
            inside = True
        elif char in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif char in "]}":
            depth -= 1
    return deepest


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def parse_json(
    value: Any,
    what: str,
    where: str,
    *,
    max_bytes: int = MAX_JSON_BYTES,
    max_depth: int = MAX_DEPTH,
) -> Any:
    """The data of the JSON attribute ``what`` (text within ``max_bytes`` and
    ``max_depth`` levels; no NaN or infinity).

    Raises:
        ResultFileError: not text, too long, nested too deeply, or not JSON.
    """
    text = _text_of(value, what, where, max_bytes)
    depth = _text_depth(text)
    if depth > max_depth:
        msg = (
            f"{where}: the {what} attribute is nested {depth} levels deep; at most "
            f"{max_depth} are read (not a sandbox file, or a damaged one)"
        )
        raise file_error(msg)
    try:
        return json.loads(text, parse_constant=_refuse_constant)
    except (ValueError, RecursionError) as err:
        raise file_error(f"{where}: the {what} attribute is not JSON ({err})") from None


def check_depth(data: Any, what: str, where: str, max_depth: int = MAX_DEPTH) -> None:
    """Refuse ``data`` nested more than ``max_depth`` levels (walked without recursion)."""
    stack = [(data, 0)]
    while stack:
        value, depth = stack.pop()
        if isinstance(value, dict | list):
            if depth >= max_depth:
                msg = f"{where}: the {what} is nested more than {max_depth} levels deep"
                raise file_error(msg)
            children = value.values() if isinstance(value, dict) else value
            stack.extend((child, depth + 1) for child in children)


def read_config(value: Any, where: str) -> dict[str, Any]:
    """The stored scene of a result file's ``config`` attribute: YAML 1.2 within the
    limits of :mod:`sandbox.yamlio` and :data:`MAX_DEPTH`, type-checked
    (:func:`check_scene`).

    Raises:
        ResultFileError: what is wrong, naming the key and the value.
    """
    from .yamlio import MAX_BYTES, YAMLError, read_yaml

    text = _text_of(value, "config", where, MAX_BYTES)
    try:
        scene = read_yaml(text)
    except (YAMLError, RecursionError) as err:
        raise file_error(f"{where}: the config attribute is not readable YAML ({err})") from None
    if not isinstance(scene, dict):
        msg = f"{where}: the config attribute is a {type(scene).__name__}, not a scene mapping"
        raise file_error(msg)
    check_depth(scene, "config attribute", where)
    check_scene(scene, where)
    return scene


# --- types -------------------------------------------------------------------------------------
def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number_problem(value: Any, *, integer: bool = False) -> str | None:
    if integer:
        if isinstance(value, bool) or not isinstance(value, int):
            return "must be an integer"
        return None
    if not _is_number(value):
        return "must be a number"
    if not math.isfinite(value) or abs(value) > MAX_MAGNITUDE:
        return f"must be a finite number of magnitude at most {MAX_MAGNITUDE:g}"
    return None


def _checked(problems: list[str], key: str, value: Any, **kind: bool) -> None:
    problem = _number_problem(value, **kind)
    if problem:
        problems.append(f"{key}: {shown(value)} {problem}")


def _annotations(kind: Any) -> dict[str, str]:
    """The parameters of the geometry ``kind`` and their annotations as text (empty for
    a geometry that is not installed: its parameters are left to it)."""
    import inspect

    import geometries

    try:
        cls = geometries.geometry_class(kind)
        parameters = inspect.signature(cls.__init__).parameters
    except Exception:  # a geometry not installed here, or a plugin that fails to load
        return {}
    return {name: str(p.annotation) for name, p in parameters.items() if name != "self"}


def _check_geometry(geometry: Any, key: str, problems: list[str]) -> None:
    """The geometry's kind is text and each parameter of the type its class declares:
    numbers finite, text where it takes text (a profile's expressions), mappings and
    lists of numbers, booleans."""
    if not isinstance(geometry, dict):
        problems.append(f"{key}: {shown(geometry)} is not a mapping")
        return
    kind = geometry.get("kind")
    if not isinstance(kind, str) or not kind:
        problems.append(f"{key}.kind: {shown(kind)} is not a geometry name")
        return
    declared = _annotations(kind)
    for name, value in geometry.items():
        annotation = declared.get(name, "")
        if name == "kind" or value is None or not annotation:
            continue
        where = f"{key}.{name}"
        if annotation.startswith("str"):
            if not isinstance(value, str):
                problems.append(f"{where}: {shown(value)} is not text")
        elif annotation == "bool":
            if not isinstance(value, bool):
                problems.append(f"{where}: {shown(value)} is not true or false")
        elif annotation.startswith("dict"):
            if not isinstance(value, dict):
                problems.append(f"{where}: {shown(value)} is not a mapping")
            else:
                for constant, number in value.items():
                    _checked(problems, f"{where}.{constant}", number)
        elif annotation.startswith(("tuple", "list")):
            if not isinstance(value, list | tuple):
                problems.append(f"{where}: {shown(value)} is not a list of numbers")
            else:
                for k, number in enumerate(value):
                    _checked(problems, f"{where}[{k}]", number)
        elif annotation in ("float", "int"):
            _checked(problems, where, value)


def _check_shape(shape: Any, key: str, problems: list[str]) -> None:
    from .resources import MAX_POINTS_PER_AXIS

    if isinstance(shape, list | tuple) and len(shape) == 1:  # a mesh's vertices
        largest = MAX_POINTS_PER_AXIS**2
        number = shape[0]
        if not isinstance(number, int) or isinstance(number, bool) or not 1 <= number <= largest:
            problems.append(f"{key}: {shown(shape)} is not one integer from 1 to {largest}")
        return
    if (
        not isinstance(shape, list | tuple)
        or len(shape) != 2
        or not all(isinstance(n, int) and not isinstance(n, bool) for n in shape)
        or not all(1 <= n <= MAX_POINTS_PER_AXIS for n in shape)
    ):
        problems.append(
            f"{key}: {shown(shape)} is not two integers from 1 to {MAX_POINTS_PER_AXIS}"
        )


def _check_text(section: dict[str, Any], name: str, key: str, problems: list[str]) -> None:
    value = section.get(name)
    if value is not None and not isinstance(value, str):
        problems.append(f"{key}: {shown(value)} is not text")


def check_scene(scene: Mapping[str, Any], where: str) -> None:
    """Type-check the sections of a stored scene that the readers use: ``geometry``
    (kind, numbers), ``grid`` (shape, method, nodes), ``model`` (equation, the numbers of
    coefficients and material), ``initial`` (kind, seed, amplitude), ``time`` (t_end,
    save_every) and that each section of :data:`SECTIONS` is a mapping. Sections and
    keys that are missing are left to the reader that needs them (files of older
    versions lack newer keys); other top-level keys are not looked at.

    Raises:
        ResultFileError: every problem found, each naming its key and value.
    """
    problems: list[str] = []
    for name in SECTIONS:
        section = scene.get(name)
        if section is not None and not isinstance(section, dict):
            problems.append(f"config {name}: {shown(section)} is not a mapping")
    sections = {k: v for k, v in scene.items() if k in SECTIONS and isinstance(v, dict)}
    if "geometry" in sections:
        _check_geometry(sections["geometry"], "config geometry", problems)
    grid = sections.get("grid", {})
    if "shape" in grid and grid["shape"] not in ("auto", None):  # None: a mesh scene
        _check_shape(grid["shape"], "config grid.shape", problems)
    for name in ("method", "nodes"):
        _check_text(grid, name, f"config grid.{name}", problems)
    model = sections.get("model", {})
    _check_text(model, "equation", "config model.equation", problems)
    for part in ("coefficients", "material"):
        numbers = model.get(part)
        if numbers is None:
            continue
        if not isinstance(numbers, dict):
            problems.append(f"config model.{part}: {shown(numbers)} is not a mapping")
            continue
        for name, value in numbers.items():
            if value is not None:
                _checked(problems, f"config model.{part}.{name}", value)
    initial = sections.get("initial", {})
    _check_text(initial, "kind", "config initial.kind", problems)
    if initial.get("seed") is not None:
        _checked(problems, "config initial.seed", initial["seed"], integer=True)
    for name in ("amplitude", "noise"):
        if initial.get(name) is not None:
            _checked(problems, f"config initial.{name}", initial[name])
    time = sections.get("time", {})
    for name in ("t_end", "save_every"):
        if time.get(name) is not None:
            _checked(problems, f"config time.{name}", time[name])
    if problems:
        raise file_error(f"{where}: {'; '.join(problems)} (not a scene the sandbox wrote)")


def check_grid_state(state: Any, where: str) -> dict[str, Any]:
    """Type-check the decoded ``grid`` attribute (geometry, shape, method, nodes, where
    they are there: a reader that needs one says so) and return it.

    Raises:
        ResultFileError: naming the entry and its value.
    """
    if not isinstance(state, dict):
        raise file_error(f"{where}: the grid attribute is a {type(state).__name__}, not a mapping")
    problems: list[str] = []
    if "geometry" in state:
        _check_geometry(state["geometry"], "grid geometry", problems)
    if "shape" in state:
        _check_shape(state["shape"], "grid shape", problems)
    for name in ("method", "nodes", "class"):
        _check_text(state, name, f"grid {name}", problems)
    if problems:
        raise file_error(f"{where}: {'; '.join(problems)} (not a grid the sandbox wrote)")
    return state


# --- the data agree with the header ------------------------------------------------------------
def _variable(ds: Any, name: str) -> np.ndarray | None:
    """The values of variable ``name`` of a netCDF4 or xarray Dataset (None: absent)."""
    variables = getattr(ds, "variables", {})
    if name not in variables:
        return None
    return np.asarray(ds[name][:] if hasattr(ds, "ncattrs") else ds[name].values, dtype=float)


def _dimensions(ds: Any, name: str) -> tuple[str, ...]:
    return tuple(ds[name].dimensions if hasattr(ds, "ncattrs") else ds[name].dims)


def check_grid_matches(ds: Any, grid: Any, where: str) -> None:
    """Refuse a grid that contradicts the file's data: the axes and shape of ``u``, the
    coordinate values of the axes, and the curvature ``H``, ``K`` where the file stores
    them (``ds``: a netCDF4 or xarray Dataset).

    Raises:
        ResultFileError: what disagrees, and by how much.
    """
    described = f"{grid.geometry.kind} {list(grid.shape)} {grid.method}"
    if "u" in getattr(ds, "variables", {}):
        dims = _dimensions(ds, "u")[1:]
        shape = tuple(int(n) for n in ds["u"].shape[1:])
        if dims != tuple(grid.axes) or shape != tuple(grid.shape):
            msg = (
                f"{where}: its grid attribute ({described}, axes {list(grid.axes)}) "
                f"contradicts the data u{list(dims)} of shape {list(shape)}; the header does "
                "not describe these data"
            )
            raise file_error(msg)
    for axis, coords in zip(grid.axes, grid.axes_coords, strict=True):
        stored = _variable(ds, axis)
        if stored is None:
            continue
        expected = np.asarray(coords, dtype=float)
        scale = max(1.0, float(np.max(np.abs(expected), initial=0.0)))
        if stored.shape != expected.shape or not np.allclose(
            stored, expected, rtol=1e-9, atol=1e-9 * scale
        ):
            msg = (
                f"{where}: the coordinates of {axis} are not those of its grid attribute "
                f"({described}); the header does not describe these data"
            )
            raise file_error(msg)
    present = [name for name in ("H", "K") if _variable(ds, name) is not None]
    if not present:
        return
    if getattr(grid.geometry, "flat", False):
        raise file_error(f"{where}: the file stores curvature {present}, but its grid is flat")
    invariants = grid.geometry.curvature_invariants(*grid.coordinate_arrays)
    for name in present:
        stored = _variable(ds, name)
        expected = np.broadcast_to(np.asarray(invariants[name], dtype=float), grid.shape)
        scale = float(np.max(np.abs(expected), initial=0.0))
        if stored.shape != expected.shape or not np.allclose(
            stored, expected, rtol=1e-6, atol=1e-9 * scale + 1e-300
        ):
            worst = (
                float(np.nanmax(np.abs(stored - expected)))
                if stored.shape == expected.shape
                else math.nan
            )
            msg = (
                f"{where}: the stored curvature {name} differs from that of its grid "
                f"attribute's geometry ({grid.geometry!r}) by up to {worst:.3g}; the header "
                "does not describe the surface these data were computed on"
            )
            raise file_error(msg)
