"""A scene's sections as typed records, their defaults and the checks of their own keys.

A scene is a YAML mapping of sections (README.md, "Scene files")::

    geometry: {kind: sphere, radius: 80}             # GeometrySection
    grid:     {shape: [256, 128], method: spectral}   # GridSection
    model:    {equation: eq43, coefficients: {...}}   # ModelSection (or material: Table I)
    initial:  {kind: random, amplitude: 0.01, seed: 1}  # InitialSection
    solver:   {name: etdrk2, dt: 1.0}                 # sandbox.solvers.options.SolverOptions
    time:     {t_end: 2000, save_every: 50}           # TimeSection
    trackers: {progress: true, steady_state: {tol: 1.0e-7}}  # TrackerSection
    output:   {path: out/scene.nc}                    # OutputSection
    protocol: {continuation: {...}}  # or {ramp: {...}}: sandbox.protocol (Continuation, Ramp)
    continuation: {key: ..., start: ..., stop: ...}   # sandbox.branch_spec.BranchSpec

Each section is a frozen dataclass with one field per key, as
:class:`~sandbox.solvers.options.SolverOptions` is: the field's default is the scene's
default (:data:`SCHEMA` is made from the fields), its ``check`` (field metadata) names
what is wrong with a value of that key alone, and its docstring says what the key means.
A new option of a section is one field here (and its line in the README's scene table).

The checks that need more than one key of one section (the grid against the geometry,
the initial state against the model, the time against the solver, memory and
resolution) are the plan's (:mod:`sandbox.plan`): building it is the validation.
A scene is checked in two rounds, each reporting all its problems at once: round 1
(:func:`check_sections`) checks each section alone here, without py-pde, so that a
refused scene's message comes at once; round 2, the plan's, runs only where it passes.
:class:`Scene` is the resolved configuration (the text stored in every result file) and
its sections as records: ``scene.time.t_end``, ``scene.grid.shape``.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar

from geometries.kinds import KINDS
from geometries.validation import checked_number, merged_with_defaults, unknown_key

from .branch_spec import DEFAULTS as BRANCH_DEFAULTS
from .solvers.options import (  # _flag, _positive: the same checks of a flag, a number > 0
    ACCURACY_KEYS,
    SolverOptions,
    _flag,
    _positive,
)
from .yamlio import dump_yaml

METHODS = ("spectral", "fd")
INITIAL_KINDS = ("random", "expression", "file", "hexagons", "stripes")
PATTERN_KINDS = ("random", "hexagons", "stripes")
"""Initial kinds drawn from a seeded generator (amplitude and seed apply)."""


class SceneError(ValueError):
    """All problems found in a scene file, one line each."""

    def __init__(self, problems: list[str], source: str):
        self.problems = problems
        self.source = source
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s):\n{lines}")


# --- checks of one key: (key, value, problems) -> the value, or None with the problem -----------
Check = Callable[[str, Any, list[str]], Any]


def required(key: str, value: Any, problems: list[str]) -> bool:
    """Whether ``value`` is given (else the problem ``key: required, but missing``)."""
    if value is None:
        problems.append(f"{key}: required, but missing")
        return False
    return True


def _optional_positive(key: str, value: Any, problems: list[str]) -> float | None:
    return None if value is None else _positive(key, value, problems)


def _required_positive(key: str, value: Any, problems: list[str]) -> float | None:
    return _positive(key, value, problems) if required(key, value, problems) else None


def _non_negative(key: str, value: Any, problems: list[str]) -> float | None:
    return checked_number(problems, key, value, minimum=0.0)


def _choice(valid: tuple[str, ...]) -> Check:
    def check(key: str, value: Any, problems: list[str]) -> str | None:
        if not isinstance(value, str) or value not in valid:
            problems.append(f"{key}: {value!r} is not valid; choose one of {list(valid)}")
            return None
        return value

    return check


def _seed(key: str, value: Any, problems: list[str]) -> int | None:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**63:
        problems.append(f"{key}: {value!r} must be an integer >= 0 (and < 2**63)")
        return None
    return value


def _share(key: str, value: Any, problems: list[str]) -> float | None:
    tol = _positive(key, value, problems)
    if tol is not None and tol >= 1:
        problems.append(f"{key}: {tol!r} must be < 1 (a share)")
        return None
    return tol


def _patience(key: str, value: Any, problems: list[str]) -> int | None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        problems.append(f"{key}: {value!r} must be an integer >= 0 (0: warn only)")
        return None
    return value


def _existing_file(key: str, value: Any, problems: list[str]) -> str | None:
    if not isinstance(value, str) or not value or not Path(value).is_file():
        problems.append(f"{key}: {value!r} is not an existing result file")
        return None
    return value


def _output_path(key: str, value: Any, problems: list[str]) -> str | None:
    if value is not None and (not isinstance(value, str) or not value.strip()):
        problems.append(f"{key}: {value!r} is not a path")
        return None
    return value


def key(check: Check | None = None, **metadata: Any) -> dict[str, Any]:
    """The metadata of a section field: the ``check`` of its key alone (None: checked by
    the plan, against other sections), ``read`` (how a checked value becomes the
    field's), ``schema`` (False: no default in the scene's schema)."""
    return {"check": check, **metadata}


class Section:
    """What every section record has: its name in the scene, its defaults, the checks
    of its keys and how it is read from a checked section (:meth:`of`)."""

    NAME: ClassVar[str]

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        """The scene defaults of the section, in the fields' order (the stored order)."""
        return {f.name: f.default for f in fields(cls) if f.metadata.get("schema", True)}

    @classmethod
    def check_key(cls, name: str, section: Mapping[str, Any], problems: list[str]) -> Any:
        """The check of key ``name`` of ``section`` (the value, or None with the problem
        naming ``NAME.name``)."""
        check = next(f for f in fields(cls) if f.name == name).metadata["check"]
        return check(f"{cls.NAME}.{name}", section[name], problems)

    @classmethod
    def check(cls, section: Mapping[str, Any], problems: list[str]) -> Any:
        """Every key's own check, in the fields' order (a key without one is the plan's
        to check, against other sections)."""
        for f in fields(cls):
            if f.metadata.get("check") is not None:
                cls.check_key(f.name, section, problems)

    @classmethod
    def of(cls, section: Mapping[str, Any]) -> Any:
        """The record of a checked ``section`` (a resolved configuration's)."""
        values = {}
        for f in fields(cls):
            read = f.metadata.get("read")
            value = section.get(f.name, f.default)
            values[f.name] = read(value) if read is not None else value
        return cls(**values)


@dataclass(frozen=True)
class GeometrySection(Section):
    """``geometry``: the plugin's ``kind`` and its parameters (checked against the
    plugin's class by the plan: they are the plugin's to declare)."""

    NAME: ClassVar[str] = "geometry"
    kind: str = field(default=None, metadata=key())
    """The registered geometry (:func:`geometries.available`); required."""
    parameters: dict[str, Any] = field(default_factory=dict, metadata={"schema": False})
    """Every other key: the geometry class's keyword arguments (radius, R1, R2, ...)."""

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        return {"kind": None}

    @classmethod
    def of(cls, section: Mapping[str, Any]) -> GeometrySection:
        parameters = {k: v for k, v in section.items() if k != "kind"}
        return cls(section.get("kind"), copy.deepcopy(parameters))


def _shape(key: str, value: Any, problems: list[str]) -> Any:
    from .resources import MAX_POINTS_PER_AXIS

    if value == "auto":
        return value
    if (
        not isinstance(value, list | tuple)
        or len(value) != 2
        or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 4 for n in value)
    ):
        problems.append(f"{key}: {value!r} must be two integers >= 4, [n_theta1, n_theta2]")
        return None
    if max(value) > MAX_POINTS_PER_AXIS:
        problems.append(
            f"{key}: {list(value)} has more than {MAX_POINTS_PER_AXIS} points along an axis"
        )
        return None
    return tuple(value)


def _read_shape(value: Any) -> Any:
    return tuple(value) if isinstance(value, list | tuple) else value


@dataclass(frozen=True)
class GridSection(Section):
    """``grid``: the points the surface is discretised on."""

    NAME: ClassVar[str] = "grid"
    shape: Any = field(default=None, metadata=key(_shape, read=_read_shape))
    """(n_theta1, n_theta2), or ``auto`` (replaced by the shape chosen for the model's
    wavelength in the resolved scene); required."""
    method: str = field(default="spectral", metadata=key(_choice(METHODS)))
    """``spectral`` (the surface's basis) or ``fd`` (finite volumes)."""
    nodes: str = field(default="uniform", metadata=key())
    """The θ2 points: ``uniform``, or a rule of the grid's spectral family
    (``gauss_legendre`` on the sphere); checked against the geometry by the plan."""
    resolution_check: bool = field(default=True, metadata=key(_flag))
    """Refuse a grid with fewer points per λc than :mod:`sandbox.resolution` asks for."""
    points_per_wavelength: float | None = field(default=None, metadata=key(_optional_positive))
    """Points per λc of ``shape: auto`` (None: the calibrated rule with its margin)."""

    @classmethod
    def check(cls, section: Mapping[str, Any], problems: list[str], resolved: bool = False) -> Any:
        """The section's own keys (``nodes`` aside: the geometry's to allow); the shape
        (a tuple, or ``auto``), or None where it or the method is wrong. ``resolved``:
        a resolved configuration's ``points_per_wavelength`` stands beside a shape."""
        method = cls.check_key("method", section, problems)
        cls.check_key("resolution_check", section, problems)
        shape = section["shape"]
        if not required("grid.shape", shape, problems):
            return None
        points = section["points_per_wavelength"]
        if points is not None:
            if shape != "auto" and not resolved:
                problems.append(
                    f"grid.points_per_wavelength: {points!r} is only used with grid.shape: auto"
                )
            cls.check_key("points_per_wavelength", section, problems)
        shape = cls.check_key("shape", section, problems)
        return shape if method is not None else None


def _read_dict(value: Any) -> Any:
    return copy.deepcopy(value) if isinstance(value, dict) else value


@dataclass(frozen=True)
class ModelSection(Section):
    """``model``: the equation and its coefficients (checked through the registered
    model class, :mod:`sandbox.models.registry`: the inputs are the plugin's to declare)."""

    NAME: ClassVar[str] = "model"
    equation: str = field(default="eq43", metadata=key())
    """The registered model (eq43, eq34, normal-form, or a plugin's)."""
    coefficients: dict[str, float] | None = field(default=None, metadata=key(read=_read_dict))
    """The coefficients themselves; exactly one of this and ``material``."""
    material: dict[str, float] | None = field(default=None, metadata=key(read=_read_dict))
    """Table I inputs (kappa, eta, nu, c1, sigma_e), from which the coefficients follow."""
    noise: dict[str, Any] | None = field(default=None, metadata=key(read=_read_dict, schema=False))
    """``{strength, seed}``: additive noise (:mod:`sandbox.solvers.noise`); no default
    (a scene without it resolves, and is stored, without the key)."""

    def as_dict(self) -> dict[str, Any]:
        """The section as the model classes read it (``scene_coefficients``)."""
        section = {"equation": self.equation, "coefficients": self.coefficients}
        section["material"] = self.material
        if self.noise is not None:
            section["noise"] = self.noise
        return copy.deepcopy(section)


@dataclass(frozen=True)
class InitialSection(Section):
    """``initial``: the state at t = 0 (:func:`sandbox.plan.initial_state`)."""

    NAME: ClassVar[str] = "initial"
    kind: str = field(default="random", metadata=key(_choice(INITIAL_KINDS)))
    """random | expression | file | hexagons | stripes."""
    amplitude: float = field(default=0.01, metadata=key(_non_negative))
    """Of random noise, or of a known pattern (hexagons, stripes)."""
    seed: int = field(default=0, metadata=key(_seed))
    """Of the random generator (random noise, a pattern's noise)."""
    noise: float = field(default=0.01, metadata=key(_non_negative))
    """Standard deviation of the noise added to a known pattern."""
    expression: str | None = field(default=None, metadata=key())
    """u(θ1, θ2) (whitelisted expression; parsed against the geometry's axes by the plan)."""
    path: str | None = field(default=None, metadata=key(_existing_file))
    """A result file whose last frame is the start (kind: file)."""

    @classmethod
    def check(cls, section: Mapping[str, Any], problems: list[str]) -> str | None:
        """The checks of the keys the section's ``kind`` uses; its kind, or None where
        the kind is not valid."""
        kind = cls.check_key("kind", section, problems)
        if kind is None:
            return None
        if kind in PATTERN_KINDS:
            cls.check_key("amplitude", section, problems)
            cls.check_key("seed", section, problems)
        if kind in ("hexagons", "stripes"):
            cls.check_key("noise", section, problems)
        elif kind == "file":
            cls.check_key("path", section, problems)
        return kind


@dataclass(frozen=True)
class TimeSection(Section):
    """``time``: how long a run integrates and how often it saves."""

    NAME: ClassVar[str] = "time"
    t_end: float | None = field(default=None, metadata=key(_required_positive))
    """The end time (required for a run; a steady state has none)."""
    save_every: float | None = field(default=None, metadata=key(_optional_positive))
    """The time between saved frames (None: t_end / 20)."""

    @classmethod
    def check(cls, section: Mapping[str, Any], problems: list[str]) -> tuple[Any, Any]:
        """(t_end, save_every) checked (each None where wrong), save_every <= t_end."""
        t_end = cls.check_key("t_end", section, problems)
        save_every = cls.check_key("save_every", section, problems)
        if t_end is not None and save_every is not None and save_every > t_end:
            problems.append(f"time.save_every: {save_every!r} is longer than time.t_end={t_end!r}")
        return t_end, save_every

    @property
    def interval(self) -> float:
        """The time between saved frames: save_every, else t_end / 20."""
        return self.save_every or float(self.t_end) / 20


@dataclass(frozen=True)
class SteadyState(Section):
    """``trackers.steady_state``: stop where the area-RMS of ∂t u falls below ``tol``
    (or below ``rtol`` × the area-RMS of u)."""

    NAME: ClassVar[str] = "trackers.steady_state"
    tol: float = field(default=1e-7, metadata=key(_positive))
    rtol: float | None = field(default=None, metadata=key(_optional_positive))


@dataclass(frozen=True)
class ResolutionWatch(Section):
    """``trackers.resolution``: warn (and after ``patience`` frames stop) where the
    spectral tail exceeds the share ``tol``
    (:class:`~sandbox.trackers.resolution.ResolutionGuard`)."""

    NAME: ClassVar[str] = "trackers.resolution"
    tol: float = field(default=5e-2, metadata=key(_share))
    patience: int = field(default=3, metadata=key(_patience))


def _read_steady(value: Any) -> SteadyState | None:
    return None if value is None else SteadyState.of(value)


def _read_resolution(value: Any) -> ResolutionWatch | None:
    if value is False:
        return None
    return ResolutionWatch() if value is True else ResolutionWatch.of(value)


@dataclass(frozen=True)
class TrackerSection(Section):
    """``trackers``: what watches a run besides its writer."""

    NAME: ClassVar[str] = "trackers"
    progress: bool = field(default=True, metadata=key(_flag))
    """A progress line on stderr."""
    steady_state: SteadyState | None = field(default=None, metadata=key(read=_read_steady))
    """Stop at a steady state (a mapping {tol, rtol}; None: run to t_end)."""
    pattern: bool = field(default=True, metadata=key(_flag))
    """Classify the pattern of every frame."""
    resolution: ResolutionWatch | None = field(default=True, metadata=key(read=_read_resolution))
    """Watch the spectral tail (true: the defaults, a mapping, or false: off → None)."""
    defects: bool = field(default=False, metadata=key(_flag))
    """Count the pattern's defects per frame (:mod:`sandbox.patterns.defects`)."""

    @classmethod
    def check(cls, section: Mapping[str, Any], problems: list[str]) -> None:
        """Every key of a ``trackers`` section completed with its defaults: the flags,
        then the trackers that take a mapping."""
        super().check(section, problems)
        steady = section["steady_state"]
        if steady is not None:
            if not isinstance(steady, dict):
                problems.append(f"trackers.steady_state: {steady!r} must be a mapping {{tol: ...}}")
            else:
                SteadyState.check(steady, problems)
        resolution = section["resolution"]
        if resolution is not False:
            if not isinstance(resolution, dict):
                problems.append(
                    f"trackers.resolution: {resolution!r} must be true, false or a mapping "
                    "{tol: ..., patience: ...}"
                )
            else:
                ResolutionWatch.check(resolution, problems)


@dataclass(frozen=True)
class OutputSection(Section):
    """``output``: where the result file goes."""

    NAME: ClassVar[str] = "output"
    path: str | None = field(default=None, metadata=key(_output_path))
    """The result file (None: the scene's name with .nc in the current folder; ``-o``
    overrides it)."""


SECTIONS: dict[str, type[Section]] = {
    "geometry": GeometrySection,
    "grid": GridSection,
    "model": ModelSection,
    "initial": InitialSection,
    "time": TimeSection,
    "trackers": TrackerSection,
    "output": OutputSection,
}
"""The section records (the solver's is SolverOptions, the protocol's and continuation's
are built by :mod:`sandbox.protocol` and :mod:`sandbox.branch_spec`)."""

# section -> {key: default}; None marks a required key, dicts are open sub-mappings
SCHEMA: dict[str, dict[str, Any]] = {
    "geometry": GeometrySection.defaults(),  # further keys: the geometry's parameters
    "grid": GridSection.defaults(),
    "model": ModelSection.defaults(),
    "initial": InitialSection.defaults(),
    "solver": SolverOptions.defaults(),  # one field of SolverOptions per key
    "time": TimeSection.defaults(),
    "trackers": TrackerSection.defaults(),
    "output": OutputSection.defaults(),
    "protocol": {"continuation": None, "ramp": None},  # sandbox.protocol: KEYS
    "continuation": dict(BRANCH_DEFAULTS),  # a branch of steady states: sandbox.branch_spec
}
TRACKER_KEYS = {
    "steady_state": SteadyState.defaults(),
    "resolution": ResolutionWatch.defaults(),
}
"""Defaults of the trackers that take a mapping (resolution: true means these)."""


# --- defaults and unknown keys -------------------------------------------------------------------
def with_defaults(raw: dict[str, Any]) -> dict[str, Any]:
    """``raw`` completed with the schema's defaults, unchecked (for comparing a stored
    scene of an older version, which lacks keys added since, with a current one)."""
    return completed(copy.deepcopy(raw), [])[0]


def completed(raw: dict[str, Any], problems: list[str]) -> tuple[dict[str, Any], set[str]]:
    """The sections of ``raw`` with their defaults (unknown keys appended to
    ``problems``), and the names of sections too broken to check."""
    config: dict[str, Any] = {}
    broken: set[str] = set()
    for key in raw:
        if key not in SCHEMA:
            problems.append(unknown_key(key, "", list(SCHEMA)))
    for section, defaults in SCHEMA.items():
        given = raw.get(section, {})
        if given is None:
            given = {}
        if not isinstance(given, dict):
            problems.append(f"{section}: expected a mapping, got {given!r}")
            config[section] = copy.deepcopy(defaults)
            broken.add(section)
            continue
        if section == "geometry":  # the geometry's parameters are checked against its class
            config[section] = dict(given)
            continue
        if section == "continuation" and not given:
            continue  # a run's stored configuration has no branch section
        if section == "model" and "noise" in given:
            # model.noise has no default: a scene without it resolves (and is stored) as before
            given = dict(given)
            noise = given.pop("noise")
            config[section] = merged_with_defaults(given, defaults, f"{section}.", problems)
            if noise is not None:
                config[section]["noise"] = noise
            continue
        config[section] = merged_with_defaults(given, defaults, f"{section}.", problems)
    solver = config["solver"]
    if solver.get("accuracy", 0) is None:
        solver["accuracy"] = dict(ACCURACY_KEYS)
    elif isinstance(solver.get("accuracy"), dict):
        solver["accuracy"] = merged_with_defaults(
            solver["accuracy"], ACCURACY_KEYS, "solver.accuracy.", problems
        )
    trackers = config["trackers"]
    if trackers.get("resolution") is True:
        trackers["resolution"] = dict(TRACKER_KEYS["resolution"])
    for name, defaults in TRACKER_KEYS.items():
        given = trackers.get(name)
        if isinstance(given, dict):
            trackers[name] = merged_with_defaults(given, defaults, f"trackers.{name}.", problems)
    if "protocol" not in broken:
        from .protocol import complete

        complete(config["protocol"], problems)
    return config, broken


# --- round 1: each section alone ----------------------------------------------------------------
def check_sections(
    raw: Any, source: str = "<scene>", *, resolved: bool = False, steady: bool = False
) -> dict[str, Any]:
    """Round 1 of a scene's checks: ``raw`` completed with its defaults (a copy) and each
    section checked alone, with nothing built and neither py-pde nor numba imported:
    unknown keys, types, ranges, choices, the rules of one section (the grid's points
    per wavelength, the initial kind's keys, save_every <= t_end), the geometry's
    ``kind`` among the registered names (:data:`geometries.kinds.KINDS`), model.noise,
    the solver's options but its name, a ``continuation`` section only for steady
    states. Raises :class:`SceneError` with every problem of this round; round 2
    (:func:`sandbox.plan.check_scene`: the checks across sections, the plugins' own
    parameters, what they build) runs only where this round finds none. ``resolved``
    and ``steady`` as there. A scene without a ``grid`` section is left to round 2: a
    geometry that is its own grid (``own_grid``: a mesh, whose vertices are the
    points) needs none, every other one asks for it."""
    from .protocol import given

    if not isinstance(raw, dict):
        raise SceneError(["the scene must be a mapping of sections"], source)
    problems: list[str] = []
    config, broken = completed(copy.deepcopy(raw), problems)
    if "geometry" not in broken:
        kind = config["geometry"].get("kind")
        unknown = KINDS.unknown(kind) if required("geometry.kind", kind, problems) else None
        if unknown:
            problems.append(f"geometry.kind: {unknown}")
    if "grid" not in broken and raw.get("grid"):  # none: round 2 asks the geometry
        GridSection.check(config["grid"], problems, resolved)
    if "model" not in broken and config["model"].get("noise") is not None:
        from .solvers.noise import check_noise

        check_noise(config["model"]["noise"], problems, steady=steady)
    if "initial" not in broken:
        InitialSection.check(config["initial"], problems)
    if "solver" not in broken:
        SolverOptions.check_keys(config["solver"], problems)
    # a protocol decides t_end (round 2); a steady state has no time
    timeless = steady and config["time"]["t_end"] is None
    if not {"time", "protocol"} & broken and not given(config["protocol"]) and not timeless:
        TimeSection.check(config["time"], problems)
    if "trackers" not in broken:
        TrackerSection.check(config["trackers"], problems)
    OutputSection.check(config["output"], problems)
    if "continuation" in config and "continuation" not in broken and not steady:
        problems.append(
            "continuation: a branch of steady states is computed by `sandbox continue` "
            "(sandbox run integrates in time); remove the section to run the scene"
        )
    if problems:
        raise SceneError(problems, source)
    return config


# --- the scene ----------------------------------------------------------------------------------
class _SectionRecord:
    """``scene.<section>``: the section's record (:data:`SECTIONS`), read from the scene's
    configuration on first use and kept."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, scene: Any, owner: type | None = None) -> Any:
        if scene is None:
            return self
        record = SECTIONS[self.name].of(scene.config[self.name])
        scene.__dict__[self.name] = record  # kept: found before this descriptor next time
        return record


@dataclass
class Scene:
    """A validated scene: the resolved configuration with every default filled in (the
    text every result file stores), its sections as records (``scene.time``,
    ``scene.grid``, ...), and what its checks built (``checked``:
    :class:`sandbox.plan.Checked`; None for a configuration not checked in this process,
    e.g. one a sweep worker received: its plan checks it)."""

    config: dict[str, Any]
    source: str = "<scene>"
    checked: Any = field(default=None, compare=False, repr=False)

    def __getitem__(self, key: str) -> Any:
        return self.config[key]

    def to_yaml(self) -> str:
        """The resolved scene as YAML text (saved in every result file)."""
        return dump_yaml(self.config)

    geometry = _SectionRecord()
    grid = _SectionRecord()
    model = _SectionRecord()
    initial = _SectionRecord()
    time = _SectionRecord()
    trackers = _SectionRecord()
    output = _SectionRecord()

    @cached_property
    def solver(self) -> SolverOptions:
        """The solver options: the checked ones, or those of a resolved configuration."""
        if self.checked is not None:
            return self.checked.solver
        return SolverOptions(**self.config["solver"])
