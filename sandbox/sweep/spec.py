"""Sweep files: reading, validation and expansion into points (keys: :mod:`sandbox.sweep`).

:func:`load` reads a sweep (a YAML file or a mapping), checks every key, expands ``vary``,
``zip`` and ``repeat`` into points, and validates each point's scene with
:func:`sandbox.config.validate`, all before anything runs. Every problem found is reported
in one :class:`~sandbox.config.SceneError` whose source is the sweep file.
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import itertools
import json
import os
import re
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from geometries.validation import unknown_key

from ..config import SCHEMA, Scene, SceneError, read_scene_file, validate
from ..resources import LIMIT_RUNS, MAX_RUNS
from ..values import value_list
from ..yamlio import dump_yaml
from .measures import REGION_PREFIX, VARIABLES

KEYS = ("base", "set", "vary", "zip", "repeat", "study", "output")
"""Top-level keys of a sweep file."""
OWNED = ("output", "trackers.progress", "solver.threads")
"""Scene keys the sweep sets for every run (the run's file; progress is the sweep's; one
thread, since the workers run in parallel)."""
SEED_KEY, SEED_DIM = "initial.seed", "seed"
MAX_NAME = 200
"""Longest run file stem; longer names are cut and made unique by a hash."""


@dataclass(frozen=True)
class Coordinate:
    """A coordinate of the combined dataset: a varied scene key (or the seed) along ``dim``."""

    name: str
    dim: str
    key: str
    values: tuple[Any, ...]


@dataclass(frozen=True, eq=False)
class Point:
    """One run of the sweep: its place in the dimensions, its values, file and scene."""

    index: tuple[int, ...]
    """Position along each dimension of :attr:`Sweep.dims`."""
    coords: dict[str, Any]
    """Coordinate name -> value (every varied key, and ``seed`` with repeat)."""
    values: dict[str, Any]
    """Dotted scene key -> value, as set in the scene."""
    name: str
    """File stem of the run, e.g. ``sigma_e=0.2_radius=40_seed=0``."""
    path: Path
    """The run's result file (in the run folder, as given: relative to the cwd)."""
    scene: Scene
    """The validated scene: base + set + values (+ seed) + the run's output.path."""

    @property
    def label(self) -> str:
        """The point in words, e.g. ``{sigma_e: 0.2, radius: 40, seed: 0}``."""
        return _label(self.coords)


@dataclass(eq=False)
class Sweep:
    """A validated sweep: the points to run and the shape of the combined dataset."""

    source: str
    """The sweep file (``<sweep>`` for a mapping)."""
    text: str
    """The sweep file's text (stored in the combined file and the run folder)."""
    base: dict[str, Any]
    """The base scene with ``set`` applied, as data (before defaults)."""
    dims: dict[str, int]
    """Dimension name -> size, in order (varied keys as listed, then ``seed``)."""
    coords: dict[str, Coordinate]
    """Coordinate name -> coordinate (each dimension's, and the zipped keys')."""
    points: list[Point]
    """Every point, in C order of :attr:`dims`."""
    output: Path
    """The combined file (``output.path``)."""
    run_folder: Path
    """Where the runs go: ``output.path`` without ``.nc``."""
    identity: str
    """What makes two sweep files the same sweep (canonical JSON; see :func:`identity`)."""
    study: str | None = None
    """The study of :mod:`sandbox.studies` the sweep is for (its ``study`` key)."""

    def scenes(self) -> list[Scene]:
        """The scenes of the points, in the order of :attr:`points`."""
        return [point.scene for point in self.points]


# --- reading ------------------------------------------------------------------------------------
def is_sweep(raw: Any) -> bool:
    """Whether the data of a file (:func:`sandbox.config.read_scene_file`) is a sweep: a
    mapping with a top-level key of a sweep that no scene has (``base``, ``vary``, ...)."""
    return isinstance(raw, dict) and any(key in KEYS and key not in SCHEMA for key in raw)


def load(
    sweep: str | os.PathLike | Mapping[str, Any] | Sweep, *, max_runs: int | None = MAX_RUNS
) -> Sweep:
    """Read and validate a sweep file (or an inline mapping; relative ``base`` paths are
    then relative to the current directory) and expand it into its points.

    ``max_runs``: the most runs accepted (None: up to :data:`LIMIT_RUNS`); the count is
    checked before any point is expanded or validated.

    Raises:
        SceneError: every problem of the sweep and of its points' scenes, at once.
    """
    if isinstance(sweep, Sweep):
        return sweep
    if isinstance(sweep, Mapping):
        raw: Any = copy.deepcopy(dict(sweep))
        source, folder = "<sweep>", Path.cwd()
        text = dump_yaml(raw)
    else:
        source, folder = str(sweep), Path(sweep).parent
        raw = read_scene_file(sweep)
        text = Path(sweep).read_text(encoding="utf-8")
    if not isinstance(raw, dict):
        raise SceneError([f"a sweep is a mapping of the keys {list(KEYS)}, not {raw!r}"], source)

    problems: list[str] = []
    for key in raw:
        if key not in KEYS:
            problems.append(unknown_key(key, "", KEYS))
    base = _base(raw.get("base"), folder, problems)
    overrides = _overrides(raw.get("set"), problems)
    axes = _axes(raw.get("vary"), problems)
    groups = _zip_groups(raw.get("zip"), axes, problems)
    if axes is not None:
        _check_repeats(axes, groups, problems)
    repeat = _repeat(raw.get("repeat"), problems)
    if axes is not None:
        _check_count(axes, groups, repeat, max_runs, problems)
    study = _study(raw.get("study"), problems)
    # output.path is checked apart: the points are validated even when only it is wrong
    output_problems: list[str] = []
    output = _output(raw.get("output"), output_problems)
    # only where neither is given: a vary key or a repeat that is refused has its problem
    if axes is not None and not axes and not raw.get("vary") and raw.get("repeat") is None:
        problems.append("vary: no varied key; give vary (or repeat for an ensemble)")

    reference = None
    if base is not None and overrides is not None:
        for parts, value in overrides:
            if error := _assign(base, parts, value):
                problems.append(f"set.{'.'.join(parts)}: {error}")
        reference = _reference_scene(base, bool(overrides), problems)
    if reference is not None and axes:
        for key in axes:
            _check_key(key, axes[key][0], base, reference, problems)
    if reference is not None and repeat is not None:
        _check_repeat(reference, axes or {}, problems)
    if problems or base is None or axes is None or reference is None:
        raise SceneError(problems + output_problems, source)

    coords, dims = _coordinates(axes, groups, repeat, problems)
    run_folder = (output or Path("output")).with_suffix("")
    points = _points(source, base, coords, dims, run_folder, problems)
    if problems or output_problems or output is None:
        raise SceneError(problems + output_problems, source)
    return Sweep(
        source=source,
        text=text,
        base=base,
        dims=dims,
        coords=coords,
        points=points,
        output=output,
        run_folder=run_folder,
        identity=identity(base, axes, groups, repeat),
        study=study,
    )


def _base(value: Any, folder: Path, problems: list[str]) -> dict[str, Any] | None:
    """The base scene as data: a scene file (relative to the sweep file) or a mapping."""
    if value is None:
        problems.append("base: required: a scene file (relative to the sweep file) or a scene")
        return None
    if isinstance(value, dict):
        return copy.deepcopy(value)
    if not isinstance(value, str) or not value.strip():
        problems.append(f"base: {value!r} must be a scene file path or an inline scene mapping")
        return None
    path = Path(value) if Path(value).is_absolute() else folder / value
    try:
        scene = read_scene_file(path)
    except SceneError as err:
        problems.extend(f"base: {path}: {problem}" for problem in err.problems)
        return None
    if not isinstance(scene, dict):
        problems.append(f"base: {path}: a scene is a mapping of sections, not {scene!r}")
        return None
    return scene


def _key_parts(key: Any) -> list[str] | None:
    """``"model.material.sigma_e"`` -> its parts; None if it is not a dotted key."""
    if not isinstance(key, str):
        return None
    parts = key.split(".")
    return parts if all(part.isidentifier() for part in parts) else None


def _assign(raw: dict[str, Any], parts: list[str], value: Any) -> str | None:
    """Set the dotted key ``parts`` in ``raw`` (in place) as ``--set`` does; the problem if
    a part on the way is not a section."""
    target = raw
    for depth, part in enumerate(parts[:-1]):
        child = target.get(part)
        if child is None:
            child = target[part] = {}
        if not isinstance(child, dict):
            return f"{'.'.join(parts[: depth + 1])} is {child!r}, not a section"
        target = child
    target[parts[-1]] = copy.deepcopy(value)
    return None


def _overrides(value: Any, problems: list[str]) -> list[tuple[list[str], Any]] | None:
    if value is None:
        return []
    if not isinstance(value, dict):
        problems.append(f"set: {value!r} must be a mapping of dotted scene keys to values")
        return None
    overrides = []
    for key, item in value.items():
        parts = _key_parts(key)
        if parts is None:
            problems.append(f"set: {key!r} is not a dotted scene key such as time.t_end")
            return None
        overrides.append((parts, item))
    return overrides


def _axes(vary: Any, problems: list[str]) -> dict[str, list[Any]] | None:
    """``vary`` as dotted key -> list of values."""
    if vary is None:
        return {}
    if not isinstance(vary, dict):
        problems.append(f"vary: {vary!r} must be a mapping of dotted scene keys to values")
        return None
    axes: dict[str, list[Any]] = {}
    for key, spec in vary.items():
        if _key_parts(key) is None:
            problems.append(f"vary: {key!r} is not a dotted scene key such as geometry.radius")
            continue
        if key == "output" or key.startswith("output.") or key in OWNED:
            problems.append(f"vary.{key}: set by the sweep for every run; it cannot be varied")
            continue
        values = _values(f"vary.{key}", spec, problems)
        if values is not None:
            axes[key] = values
    return axes


def _values(where: str, spec: Any, problems: list[str]) -> list[Any] | None:
    """The values of one varied key (:func:`sandbox.values.value_list`)."""
    return value_list(where, spec, problems)


def run_count(
    axes: Mapping[str, list[Any]], groups: list[list[str]], repeat: int | None
) -> tuple[int, str]:
    """The number of runs of the product of ``axes`` (a zip group one dimension) times the
    seeds, and its shape in words (``sigma_e 3 × radius 2 × seed 4``)."""
    along = {key for group in groups for key in group[1:]}
    sizes = [(key.rsplit(".", 1)[-1], len(values)) for key, values in axes.items()]
    sizes = [size for size, key in zip(sizes, axes, strict=True) if key not in along]
    if repeat is not None:
        sizes.append((SEED_DIM, repeat))
    count = 1
    for _, n in sizes:
        count *= n
    return count, " × ".join(f"{name} {n}" for name, n in sizes)


def _check_count(
    axes: dict[str, list[Any]],
    groups: list[list[str]],
    repeat: int | None,
    max_runs: int | None,
    problems: list[str],
) -> None:
    """Refuse more runs than ``max_runs`` (the user may confirm them) or than
    :data:`LIMIT_RUNS` (never), before the points are expanded."""
    count, shape = run_count(axes, groups, repeat)
    if count > LIMIT_RUNS:
        problems.append(
            f"vary/repeat: {count} runs ({shape}) are more than the {LIMIT_RUNS} a sweep may "
            "have; give fewer values (or seeds), or split the study into several sweeps"
        )
    elif max_runs is not None and count > max_runs:
        problems.append(
            f"vary/repeat: {count} runs ({shape}) are more than the {max_runs} a sweep runs "
            f"without confirmation; give fewer values (or seeds), or confirm with --yes "
            f"(or --max-runs {count}) to run them all"
        )


def same_value(value: Any) -> Any:
    """``value`` normalised so that values YAML types differently but a scene reads alike
    compare equal: numbers as floats (``1`` and ``1.0``; a boolean stays a boolean),
    lists element by element, mappings key by key."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return (type(value).__name__, value)
    if isinstance(value, int | float):
        return ("number", float(value)) if abs(value) < 2**53 else ("number", value)
    if isinstance(value, list | tuple):
        return ("list", tuple(same_value(v) for v in value))
    if isinstance(value, dict):
        return ("map", tuple(sorted((str(k), same_value(v)) for k, v in value.items())))
    return ("other", repr(value))


def _check_repeats(axes: dict[str, list[Any]], groups: list[list[str]], problems: list[str]):
    """A value names a run, so it may appear once along its dimension: in every key that
    is a dimension (not zipped, or the first of its zip group). The other keys of a zip
    group are coordinates along the first's and may repeat (the radius of each Σe).
    Values are compared as the scene reads them (:func:`same_value`: ``1`` and ``1.0``
    are one value) and as file names (``_format``)."""
    along = {key for group in groups for key in group[1:]}
    for key, values in axes.items():
        if key in along:
            continue
        first: dict[Any, Any] = {}
        for value in values:
            for token in (same_value(value), ("name", _format(value))):
                if token in first:
                    other = first[token]
                    zipped = (
                        " (only the first key of a zip group must not repeat)" if groups else ""
                    )
                    if same_value(other) != same_value(value):  # two values, one file name
                        problems.append(
                            f"vary.{key}: the values {describe_value(other)} and "
                            f"{describe_value(value)} give the same run name {token[1]!r}; "
                            f"write one of them differently{zipped}"
                        )
                        break
                    alike = (
                        ""
                        if other == value and type(other) is type(value)
                        else (
                            f" ({describe_value(other)} and {describe_value(value)} are the same "
                            "value)"
                        )
                    )
                    problems.append(
                        f"vary.{key}: the value {describe_value(value)} appears more than once"
                        f"{alike}; give each value once{zipped}"
                    )
                    break
                first[token] = value
            else:
                continue
            break


def _zip_groups(value: Any, axes: dict[str, list[Any]] | None, problems: list[str]):
    """``zip`` as a list of groups of varied keys (each key in at most one group)."""
    if value is None:
        return []
    shape = "a list of groups of varied keys, e.g. [[geometry.radius, grid.shape]]"
    if not isinstance(value, list) or not all(isinstance(g, list) for g in value):
        problems.append(f"zip: {value!r} must be {shape}")
        return []
    groups, seen = [], set()
    for group in value:
        if len(group) < 2:
            problems.append(f"zip: {group!r} must list at least two keys of vary")
            continue
        bad = [key for key in group if axes is not None and key not in axes]
        for key in bad:
            problems.append(f"zip: {key!r} (in {group!r}) is not a key of vary")
        again = [key for key in group if key in seen]
        for key in again:
            problems.append(f"zip: {key!r} is in more than one group")
        seen.update(str(key) for key in group)
        if bad or again or axes is None:
            continue
        lengths = {key: len(axes[key]) for key in group}
        if len(set(lengths.values())) > 1:
            sizes = ", ".join(f"{key} has {n}" for key, n in lengths.items())
            problems.append(f"zip: {group!r} must have equal numbers of values; {sizes}")
            continue
        groups.append(list(group))
    return groups


def _repeat(value: Any, problems: list[str]) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        problems.append(
            f"repeat: {value!r} must be a positive integer (the number of seeds 0, 1, ...)"
        )
        return None
    if value > LIMIT_RUNS:
        problems.append(
            f"repeat: {value} seeds are more than the {LIMIT_RUNS} runs a sweep may have; "
            "give fewer seeds"
        )
        return None
    return value


def _study(value: Any, problems: list[str]) -> str | None:
    """The study whose report (``sandbox report``) the combined file is for, if any."""
    from ..studies import STUDIES

    if value is None:
        return None
    if not isinstance(value, str) or value not in STUDIES:
        problems.append(f"study: {value!r} is not valid; choose one of {sorted(STUDIES)}")
        return None
    return value


def _output(value: Any, problems: list[str]) -> Path | None:
    if not isinstance(value, dict):
        problems.append(
            f"output: {value!r} must be a mapping {{path: out/name.nc}} (the combined file)"
        )
        return None
    for key in value:
        if key != "path":
            problems.append(unknown_key(key, "output.", ["path"]))
    path = value.get("path")
    if path is None:
        problems.append("output.path: required, but missing (the combined file, e.g. out/x.nc)")
        return None
    if not isinstance(path, str) or not path.endswith(".nc") or Path(path).stem in ("", "."):
        problems.append(f"output.path: {path!r} must be the path of a .nc file, e.g. out/x.nc")
        return None
    return Path(path)


# --- the base scene and the varied keys ----------------------------------------------------------
def _run_scene_raw(raw: dict[str, Any], output: str | None) -> dict[str, Any]:
    """``raw`` as one run of the sweep sees it: its own output, no progress line, one
    thread (the workers run in parallel; :mod:`.executors`)."""
    raw = copy.deepcopy(raw)
    raw["output"] = {"path": output}
    trackers = raw.get("trackers")
    raw["trackers"] = {**(trackers if isinstance(trackers, dict) else {}), "progress": False}
    solver = raw.get("solver")
    raw["solver"] = {**(solver if isinstance(solver, dict) else {}), "threads": 1}
    return raw


def _reference_scene(base: dict[str, Any], with_set: bool, problems: list[str]) -> Scene | None:
    """The base scene (with ``set``) validated: it must be a valid scene by itself (give the
    varied keys a value there, as a template)."""
    where = "base + set" if with_set else "base"
    try:
        return validate(_run_scene_raw(base, None), where)
    except SceneError as err:
        problems.extend(f"{where}: {problem}" for problem in err.problems)
        return None


def _check_key(
    key: str, first: Any, base: dict[str, Any], reference: Scene, problems: list[str]
) -> None:
    """A varied key must be a key of the scene: present in the validated base scene, a
    parameter of its geometry, or a key with which the scene validates."""
    parts = key.split(".")
    node: Any = reference.config
    for part in parts:
        if not isinstance(node, dict) or part not in node:
            break
        node = node[part]
    else:
        return
    if parts[0] == "geometry" and len(parts) == 2 and parts[1] in _geometry_parameters(reference):
        return
    trial = copy.deepcopy(base)
    if error := _assign(trial, parts, first):
        problems.append(f"vary.{key}: {error}")
        return
    try:
        validate(_run_scene_raw(trial, None), "vary")
    except SceneError as err:
        prefixes = [".".join(parts[:n]) + ": unknown key" for n in range(1, len(parts) + 1)]
        for problem in err.problems:
            if any(problem.startswith(prefix) for prefix in prefixes):
                problems.append(f"vary: {key!r} is not a key of the scene ({problem})")
                return


def _geometry_parameters(scene: Scene) -> list[str]:
    import geometries

    try:
        cls = geometries.geometry_class(scene.geometry.kind)
    except Exception:  # a plugin that cannot be loaded was reported by the base's validation
        return []
    return [name for name in inspect.signature(cls.__init__).parameters if name != "self"]


def _check_repeat(reference: Scene, axes: dict[str, list[Any]], problems: list[str]) -> None:
    if SEED_KEY in axes:
        problems.append(f"repeat: sets {SEED_KEY} itself; remove {SEED_KEY} from vary")
    kind = reference["initial"]["kind"]
    if kind != "random":
        problems.append(
            f"repeat: initial.kind is {kind!r}; seeds change only random initial states "
            "(initial.kind: random)"
        )


# --- expansion ----------------------------------------------------------------------------------
def _coordinates(
    axes: dict[str, list[Any]], groups: list[list[str]], repeat: int | None, problems: list[str]
) -> tuple[dict[str, Coordinate], dict[str, int]]:
    """The coordinates and dimensions: one dimension per varied key, or per zip group (named
    after its first key; the others are coordinates along it), then ``seed``."""
    names = _names(list(axes), reserved={*VARIABLES, SEED_DIM, "time"}, problems=problems)
    group_of = {key: group for group in groups for key in group}
    coords: dict[str, Coordinate] = {}
    dims: dict[str, int] = {}
    for key in axes:
        group = group_of.get(key, [key])
        dim = names[group[0]]
        if dim in dims:
            continue  # a zip group: made at the first of its keys in vary
        dims[dim] = len(axes[key])
        for member in group:
            coords[names[member]] = Coordinate(names[member], dim, member, tuple(axes[member]))
    if repeat is not None:
        dims[SEED_DIM] = repeat
        coords[SEED_DIM] = Coordinate(SEED_DIM, SEED_DIM, SEED_KEY, tuple(range(repeat)))
    return coords, dims


def _names(keys: list[str], reserved: set[str], problems: list[str]) -> dict[str, str]:
    """Coordinate name of each key: its last part (``sigma_e``), or the whole key with
    underscores (``model_material_nu``) where the last part is shared or reserved."""
    last = {key: key.rsplit(".", 1)[-1] for key in keys}
    counts = Counter(last.values())
    names = {
        key: name
        if counts[name] == 1 and name not in reserved and not name.startswith(REGION_PREFIX)
        else key.replace(".", "_")
        for key, name in last.items()
    }
    for name, n in Counter(names.values()).items():
        if n > 1:
            keys_named = [key for key in keys if names[key] == name]
            problems.append(f"vary: the keys {keys_named} get the same coordinate name {name!r}")
    return names


def _points(
    source: str,
    base: dict[str, Any],
    coords: dict[str, Coordinate],
    dims: dict[str, int],
    run_folder: Path,
    problems: list[str],
) -> list[Point]:
    """Every point with its validated scene. A scene is validated once per combination of
    the varied keys (the seed cannot make a valid scene invalid); its problems are
    reported with the point."""
    by_dim: dict[str, list[Coordinate]] = {dim: [] for dim in dims}
    for coordinate in coords.values():
        by_dim[coordinate.dim].append(coordinate)
    points, validated, files = [], {}, {}
    for index in itertools.product(*(range(n) for n in dims.values())):
        at = dict(zip(dims, index, strict=True))
        point_coords = {c.name: c.values[at[c.dim]] for c in coords.values()}
        values = {c.key: c.values[at[c.dim]] for c in coords.values()}
        name = run_name(point_coords)
        if name in files:
            problems.append(
                f"vary: the points {_label(files[name])} and {_label(point_coords)} get the "
                f"same run file name {name!r}"
            )
            continue
        files[name] = point_coords
        path = run_folder / f"{name}.nc"
        varied = {k: v for k, v in values.items() if k != SEED_KEY}
        label = _label({n: v for n, v in point_coords.items() if n != SEED_DIM})
        signature = json.dumps([_format(v) for v in varied.values()])
        if signature not in validated:
            validated[signature] = _point_scene(source, base, varied, label, problems)
        config = validated[signature]
        if config is None:
            continue
        config = copy.deepcopy(config)
        config["output"]["path"] = os.path.abspath(path)  # workers elsewhere: no cwd of ours
        if SEED_KEY in values:
            config["initial"]["seed"] = values[SEED_KEY]
        scene = Scene(config, f"{source} point {_label(point_coords)}")
        points.append(Point(index, point_coords, values, name, path, scene))
    return points


def _point_scene(
    source: str, base: dict[str, Any], values: dict[str, Any], label: str, problems: list[str]
) -> dict[str, Any] | None:
    """The resolved scene of base + values, or None with its problems (naming the point)."""
    raw = copy.deepcopy(base)
    for key, value in values.items():
        if error := _assign(raw, key.split("."), value):
            problems.append(f"point {label}: {key}: {error}")
            return None
    try:
        return validate(_run_scene_raw(raw, "<run file>"), f"{source} point {label}").config
    except SceneError as err:
        problems.extend(f"point {label}: {problem}" for problem in err.problems)
        return None


def run_name(coords: Mapping[str, Any]) -> str:
    """File stem of a point: ``name=value`` joined by ``_``, e.g.
    ``sigma_e=0.2_radius=40_seed=0``; it depends only on the point's own values, so it is
    the same on every rerun and when values are added to the sweep."""
    name = "_".join(f"{key}={_format(value)}" for key, value in coords.items())
    if len(name) > MAX_NAME:  # file systems allow 255 bytes; keep it unique with a hash
        digest = hashlib.sha1(name.encode()).hexdigest()[:12]
        name = f"{name[: MAX_NAME - 13]}-{digest}"
    return name


def _format(value: Any) -> str:
    """A value as file-name text: numbers as Python writes them (repr: shortest exact),
    lists joined by ``x`` (``128x64``), anything else sanitised to ``[A-Za-z0-9.+-]``."""
    if isinstance(value, bool) or value is None:
        return json.dumps(value)
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, list | tuple):
        return "x".join(_format(v) for v in value)
    text = value if isinstance(value, str) else json.dumps(value, sort_keys=True)
    return re.sub(r"[^A-Za-z0-9.+-]+", "-", text).strip("-") or "-"


def describe_value(value: Any) -> str:
    """A value as the messages and labels write it (numbers as repr, data as JSON)."""
    if isinstance(value, str):
        return value
    if isinstance(value, float | int) and not isinstance(value, bool):
        return repr(value)
    return json.dumps(value, sort_keys=True, default=str)


def _label(coords: Mapping[str, Any]) -> str:
    return (
        "{" + ", ".join(f"{name}: {describe_value(value)}" for name, value in coords.items()) + "}"
    )


# --- identity -----------------------------------------------------------------------------------
def identity(
    base: dict[str, Any],
    axes: Mapping[str, list[Any]],
    groups: list[list[str]],
    repeat: int | None,
) -> str:
    """What two sweep files must share to be the same sweep (canonical JSON): the base
    scene with ``set`` (without the varied keys, the output, the progress switch and
    time.t_end, which may grow as for ``sandbox run --resume``), the varied keys, the
    zip groups and whether seeds are repeated. Values may be added or removed, and the
    number of seeds changed: the runs that exist stay valid."""
    scene = _run_scene_raw(base, None)
    removed = [*axes, "output", "trackers.progress", "solver.threads", "time.t_end"]
    if repeat is not None:
        removed.append(SEED_KEY)
    for key in removed:
        _delete(scene, key.split("."))
    data = {
        "base": scene,
        "vary": sorted(axes),
        "zip": sorted(sorted(group) for group in groups),
        "repeat": repeat is not None,
    }
    return json.dumps(data, sort_keys=True, default=str)


def _delete(raw: dict[str, Any], parts: list[str]) -> None:
    node: Any = raw
    for part in parts[:-1]:
        node = node.get(part) if isinstance(node, dict) else None
    if isinstance(node, dict):
        node.pop(parts[-1], None)


def difference(identity_a: str, identity_b: str) -> str:
    """The first thing in which two identities differ, in words (for error messages)."""
    try:
        a, b = json.loads(identity_a), json.loads(identity_b)
    except ValueError:
        return "the other sweep's identity is not readable"
    for part, words in (
        ("vary", "the varied keys differ"),
        ("zip", "the zip groups differ"),
        ("repeat", "repeat differs"),
    ):
        if a.get(part) != b.get(part):
            return f"{words}: {a.get(part)} here, {b.get(part)} there"
    path = _first_difference(a.get("base"), b.get("base"), "")
    return f"the base scene differs at {path or 'its top level'}"


_MISSING = object()


def _first_difference(a: Any, b: Any, prefix: str) -> str:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if a.get(key, _MISSING) != b.get(key, _MISSING):
                where = f"{prefix}.{key}" if prefix else key
                return _first_difference(a.get(key, _MISSING), b.get(key, _MISSING), where)
    here, there = ("not set" if v is _MISSING else describe_value(v) for v in (a, b))
    return f"{prefix} ({here} here, {there} there)"
