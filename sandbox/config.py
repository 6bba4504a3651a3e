"""Scene files: the YAML schema, defaults, and validation with errors that say what to fix.

A scene is a YAML mapping with these sections (README.md, "Scene files")::

    geometry: {kind: sphere, radius: 80}
    grid:     {shape: [256, 128], method: spectral}
    model:    {equation: eq43, coefficients: {...}}   # or material: {...} (Table I)
    initial:  {kind: random, amplitude: 0.01, seed: 1}
    solver:   {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
    time:     {t_end: 2000, save_every: 50}
    trackers: {progress: true, steady_state: {tol: 1.0e-7}}
    output:   {path: out/scene.nc}
    protocol: {continuation: {key: model.material.sigma_e, values: [...], t_max: ...}}
              # optional; or {ramp: {key, from, to, duration}} (sandbox.protocol)

:func:`load_scene` reads a file, applies ``--set key.sub=value`` overrides, fills in
defaults and checks everything before any work starts. All problems are reported
together in one :class:`SceneError`, each naming the key, the value, what would be
valid, and the file. Lengths are in units of the film thickness h.
"""

from __future__ import annotations

import copy
import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from geometries.validation import checked_number, merged_with_defaults, unknown_key

from .branch_spec import DEFAULTS as BRANCH_DEFAULTS
from .resources import MAX_FRAMES, MAX_POINTS_PER_AXIS, MAX_STAGES, MAX_STEPS
from .solvers.options import ACCURACY_KEYS, SolverOptions
from .yamlio import MAX_BYTES, YAMLError, dump_yaml, read_yaml

METHODS = ("spectral", "fd")
INITIAL_KINDS = ("random", "expression", "file", "hexagons", "stripes")

# section -> {key: default}; None marks a required key, dicts are open sub-mappings
SCHEMA: dict[str, dict[str, Any]] = {
    "geometry": {"kind": None},  # further keys: the geometry's parameters
    "grid": {
        "shape": None,
        "method": "spectral",
        "nodes": "uniform",
        "resolution_check": True,
        "points_per_wavelength": None,
    },
    "model": {"equation": "eq43", "coefficients": None, "material": None},
    "initial": {
        "kind": "random",
        "amplitude": 0.01,
        "seed": 0,
        "noise": 0.01,
        "expression": None,
        "path": None,
    },
    "solver": SolverOptions.defaults(),  # one field of SolverOptions per key
    "time": {"t_end": None, "save_every": None},
    "trackers": {
        "progress": True,
        "steady_state": None,
        "pattern": True,
        "resolution": True,
        "defects": False,
    },
    "output": {"path": None},
    "protocol": {"continuation": None, "ramp": None},  # sandbox.protocol: KEYS
    "continuation": dict(BRANCH_DEFAULTS),  # a branch of steady states: sandbox.branch_spec
}
TRACKER_KEYS = {
    "steady_state": {"tol": 1e-7, "rtol": None},
    "resolution": {"tol": 5e-2, "patience": 3},
}
"""Defaults of the trackers that take a mapping (resolution: true means these)."""


class SceneError(ValueError):
    """All problems found in a scene file, one line each."""

    def __init__(self, problems: list[str], source: str):
        self.problems = problems
        self.source = source
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s):\n{lines}")


@dataclass(frozen=True)
class Checked:
    """What checking a scene built on the way, kept for its plan (:mod:`sandbox.plan`)
    so that nothing is built twice: the geometry, the grid shape, the model's class and
    coefficients (of the first stage, or of a ramp's start), the protocol and the solver
    options."""

    geometry: Any
    shape: tuple[int, int]
    model_class: type
    coefficients: Any
    protocol: Any  # sandbox.protocol.Continuation | Ramp | None
    solver: SolverOptions
    branch: Any = None  # sandbox.branch_spec.BranchSpec of a continuation section, or None
    noise: Any = None  # sandbox.solvers.noise.Noise of model.noise, or None


@dataclass
class Scene:
    """A validated scene: the resolved configuration with every default filled in, and
    what its checks built (``checked``; None for a configuration not checked in this
    process, e.g. one a sweep worker received: its plan checks it)."""

    config: dict[str, Any]
    source: str = "<scene>"
    checked: Checked | None = field(default=None, compare=False, repr=False)

    def __getitem__(self, key: str) -> Any:
        return self.config[key]

    def to_yaml(self) -> str:
        """The resolved scene as YAML text (saved in every result file)."""
        return dump_yaml(self.config)


# --- reading ------------------------------------------------------------------------------------
def parse_override(text: str) -> tuple[list[str], Any]:
    """``key.sub=value`` → (["key", "sub"], value read as YAML 1.2)."""
    key, sep, value = str(text).partition("=")
    keys = key.strip().split(".")
    if not sep or not all(k.strip() and k.strip().isidentifier() for k in keys):
        msg = f"--set {text!r}: expected key.sub=value, e.g. --set solver.dt=0.5"
        raise SceneError([msg], "--set")
    try:
        return [k.strip() for k in keys], read_yaml(value)
    except YAMLError as err:
        raise SceneError([f"--set {text!r}: the value is {err}"], "--set") from None


def read_scene_file(path: str | Path) -> Any:
    """The YAML data of a scene (or sweep) file; SceneError if it cannot be read."""
    source = str(path)
    try:
        with open(path, "rb") as file:
            data = file.read(MAX_BYTES + 1)
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise SceneError([f"cannot read the file: {reason}"], source) from None
    try:
        return read_yaml(data)
    except YAMLError as err:
        raise SceneError([str(err)], source) from None


def apply_overrides(raw: dict[str, Any], overrides: list[str] | tuple[str, ...], source: str):
    """Set each ``key.sub=value`` of ``overrides`` in ``raw`` (in place)."""
    for override in overrides:
        keys, value = parse_override(override)
        target = raw
        for key in keys[:-1]:
            target = target.setdefault(key, {})
            if not isinstance(target, dict):
                raise SceneError([f"--set {override!r}: {key!r} is not a section"], source)
        target[keys[-1]] = value


def load_scene(
    path: str | Path, overrides: list[str] | tuple[str, ...] = (), *, steady: bool = False
) -> Scene:
    """Read, override, complete and validate a scene file (raises :class:`SceneError`);
    ``steady``: for ``sandbox steady`` / ``continue`` (see :func:`validate`)."""
    source = str(path)
    raw = read_scene_file(path)
    if not isinstance(raw, dict):
        raise SceneError(["the scene must be a mapping of sections"], source)
    apply_overrides(raw, overrides, source)
    return validate(raw, source, steady=steady)


def validate(
    raw: dict[str, Any], source: str = "<scene>", *, resolved: bool = False, steady: bool = False
) -> Scene:
    """Complete ``raw`` with defaults and check it; raises :class:`SceneError`.

    Every problem is reported, unknown keys and the problems of the known ones alike.
    ``resolved``: ``raw`` is the configuration of a validated scene (a sweep's point sent
    to a worker), whose ``grid.shape: auto`` was replaced by the shape it chose; its
    ``grid.points_per_wavelength`` then stands beside a shape. ``steady``: the scene is
    for steady states (``sandbox steady`` / ``continue``), which have no time:
    ``time.t_end`` is not required there, and a ``continuation`` section is only
    accepted there."""
    problems: list[str] = []
    if not isinstance(raw, dict):
        raise SceneError(["the scene must be a mapping of sections"], source)
    config, broken = _with_defaults(copy.deepcopy(raw), problems)
    checked = _check(config, broken, problems, resolved, steady)
    if problems:
        raise SceneError(problems, source)
    return Scene(config, source, checked)


# --- defaults and unknown keys -------------------------------------------------------------------
def with_defaults(raw: dict[str, Any]) -> dict[str, Any]:
    """``raw`` completed with the schema's defaults, unchecked (for comparing a stored
    scene of an older version, which lacks keys added since, with a current one)."""
    return _with_defaults(copy.deepcopy(raw), [])[0]


def _with_defaults(raw: dict[str, Any], problems: list[str]) -> tuple[dict[str, Any], set[str]]:
    """The sections with their defaults, and the names of sections too broken to check."""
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


# --- checks -------------------------------------------------------------------------------------
def _required(problems: list[str], key: str, value: Any) -> bool:
    if value is None:
        problems.append(f"{key}: required, but missing")
        return False
    return True


def _check(
    config: dict[str, Any],
    broken: set[str],
    problems: list[str],
    resolved: bool = False,
    steady: bool = False,
) -> Checked | None:
    """Check every section that is a mapping; sections depend on each other only where
    a check needs another's value (the resolution: geometry, grid and model). Returns
    what the checks built where there was no problem."""
    from . import branch_spec
    from . import protocol as protocols

    geometry = shape = model = protocol = solver = branch = None
    if "geometry" not in broken:
        geometry = _check_geometry(config["geometry"], problems)
    if "grid" not in broken:
        shape = _check_grid(config["grid"], geometry, problems, resolved)
    if not {"protocol", "model", "time", "trackers", "solver"} & broken:
        # before the model and time: the protocol sets the controlled keys and t_end
        protocol = protocols.check(config, problems)
        stages = getattr(protocol, "stages", 0)
        if stages > MAX_STAGES:  # before a model is built for each
            problems.append(
                f"protocol.continuation.values: {stages} stages are more than the "
                f"{MAX_STAGES} a run may have; step the values more coarsely, or split the "
                f"continuation into runs of at most {MAX_STAGES} stages"
            )
            protocol = None
    wants_branch = "continuation" in config and "continuation" not in broken
    if wants_branch and not steady:
        problems.append(
            "continuation: a branch of steady states is computed by `sandbox continue` "
            "(sandbox run integrates in time); remove the section to run the scene"
        )
    elif wants_branch and "model" not in broken:  # before the model: it sets the start
        branch = branch_spec.check(config, problems)
    noise = None
    if "model" not in broken:
        model = _check_model(config["model"], geometry, problems)
        if config["model"].get("noise") is not None:  # sandbox.solvers.noise
            from .solvers.noise import check_noise

            noise = check_noise(config["model"]["noise"], problems, steady=steady)
            if noise is not None:
                config["model"]["noise"] = noise.as_dict()
    if shape == "auto":
        shape = _auto_shape(config["grid"], geometry, model, problems)
    check = config["grid"]["resolution_check"]
    resolution = isinstance(check, bool) and check and geometry is not None
    if not isinstance(check, bool):
        problems.append(f"grid.resolution_check: {check!r} must be true or false")
    elif resolution and shape is not None and model is not None:
        _check_resolution(geometry, shape, config["grid"]["method"], model, problems)

    def model_at(section: dict[str, Any], where: str, found: list[str]):
        """The model of a stage or branch end: checked as the scene's (and its resolution)."""
        own: list[str] = []
        stage = _check_model(copy.deepcopy(section), geometry, own)
        if stage is not None and resolution and shape is not None:
            _check_resolution(geometry, shape, config["grid"]["method"], stage, own)
        found.extend(f"{where}: {p}" for p in own if p not in problems)  # not twice
        return stage

    if protocol is not None and model is not None:
        protocols.check_models(protocol, config, model_at, problems)
    if branch is not None and model is not None:
        section = protocols.model_section_at(config["model"], {branch.key: branch.stop})
        model_at(section, f"continuation at {branch.key}={branch.stop!r}", problems)
    if "initial" not in broken:
        _check_initial(config["initial"], geometry, model, problems)
    if "solver" not in broken:
        solver = SolverOptions.from_section(config["solver"], problems)
    # a protocol with problems (reported above) decides t_end: the time section waits
    protocol_failed = protocol is None and protocols.given(config["protocol"])
    timeless = steady and config["time"]["t_end"] is None  # a steady state has no time
    if "time" not in broken and not protocol_failed and not timeless:
        _check_time(config["time"], config["solver"], problems)
    if "trackers" not in broken:
        _check_trackers(config["trackers"], problems)
    path = config["output"]["path"]
    if path is not None and (not isinstance(path, str) or not path.strip()):
        problems.append(f"output.path: {path!r} is not a path")
    if shape is not None and "solver" not in broken and not problems:
        _check_memory(geometry, shape, config["grid"]["method"], problems)
    if problems:
        return None
    return Checked(geometry, tuple(shape), *model, protocol, solver, branch, noise)


def _check_geometry(section: dict[str, Any], problems: list[str]):
    import geometries

    kind = section.get("kind")
    if not _required(problems, "geometry.kind", kind):
        return None
    cls = _plugin(geometries.geometry_class, kind, "geometry.kind", problems)
    if cls is None:
        return None
    parameters = {k: v for k, v in section.items() if k != "kind"}
    accepted = [p for p in inspect.signature(cls.__init__).parameters if p != "self"]
    unknown = [k for k in parameters if k not in accepted]
    for key in unknown:
        problems.append(unknown_key(key, "geometry.", ["kind", *accepted]))
    if unknown:
        return None
    try:
        return cls(**parameters)
    except TypeError as err:  # a missing parameter
        problems.append(f"geometry: {err}; parameters of {kind!r}: {accepted}")
    except ValueError as err:
        named = _parameter_named(err, accepted)
        problems.append(f"geometry.{named}{err}" if named else f"geometry: {err}")
    except Exception as err:  # plugins are code: whatever they raise names the geometry
        problems.append(f"geometry: {kind!r} cannot be built: {type(err).__name__}: {err}")
    return None


def _plugin(load: Callable[[str], type], name: Any, key: str, problems: list[str]) -> type | None:
    """The plugin class ``load(name)`` (a geometry, a model), or None with a problem naming
    ``key``: an unknown name gets the registry's did-you-mean, a plugin that cannot be
    imported says why (plugins are code: whatever they raise is reported, not raised)."""
    try:
        return load(name)
    except KeyError as err:
        problems.append(f"{key}: {err.args[0]}")
    except Exception as err:
        problems.append(f"{key}: the plugin {name!r} cannot be loaded: {type(err).__name__}: {err}")
    return None


def _parameter_named(err: Exception, names: list[str]) -> str:
    """The parameter an error message names, as ``name: `` (or nothing)."""
    text = str(err)
    found = [(text.find(f"{name}="), name) for name in names if f"{name}=" in text]
    return f"{min(found)[1]}: " if found else ""


def _check_grid(section: dict[str, Any], geometry, problems: list[str], resolved: bool = False):
    shape = section["shape"]
    method = section["method"]
    if not isinstance(method, str) or method not in METHODS:
        problems.append(f"grid.method: {method!r} is not valid; choose one of {list(METHODS)}")
        method = None
    if geometry is not None and method is not None:
        _check_nodes(section["nodes"], geometry, method, problems)
    if not _required(problems, "grid.shape", shape):
        return None
    points = section["points_per_wavelength"]
    if points is not None:
        if shape != "auto" and not resolved:
            problems.append(
                f"grid.points_per_wavelength: {points!r} is only used with grid.shape: auto"
            )
        checked_number(problems, "grid.points_per_wavelength", points, positive=True)
    if shape == "auto":
        return "auto" if method is not None else None
    if (
        not isinstance(shape, list | tuple)
        or len(shape) != 2
        or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 4 for n in shape)
    ):
        problems.append(f"grid.shape: {shape!r} must be two integers >= 4, [n_theta1, n_theta2]")
        return None
    if max(shape) > MAX_POINTS_PER_AXIS:
        problems.append(
            f"grid.shape: {list(shape)} has more than {MAX_POINTS_PER_AXIS} points along an axis"
        )
        return None
    if geometry is not None and method is not None:
        if method == "spectral" and geometry.spectral_family() is None:
            problems.append(
                f"grid.method: 'spectral' is not available for {geometry.kind!r}; use 'fd'"
            )
        if method == "fd" and geometry.theta2_ends == "poles" and shape[0] % 2:
            problems.append(
                f"grid.shape: n_theta1={shape[0]} must be even on {geometry.kind!r} "
                "(finite volumes reach across the poles)"
            )
    return tuple(shape) if method is not None else None


def _check_nodes(nodes: Any, geometry, method: str, problems: list[str]) -> None:
    """'uniform' everywhere; another θ2 rule where the grid's spectral family has it."""
    from geometries.grid import NODES

    if not isinstance(nodes, str) or nodes not in NODES:
        problems.append(f"grid.nodes: {nodes!r} is not valid; choose one of {list(NODES)}")
        return
    family = geometry.spectral_family() if method == "spectral" else None
    if nodes != "uniform" and (family is None or nodes not in family.node_kinds):
        problems.append(
            f"grid.nodes: {nodes!r} needs method 'spectral' on a surface whose spectral basis "
            f"has it (the sphere); {geometry.kind!r} with method {method!r} has 'uniform'"
        )


def _check_model(section: dict[str, Any], geometry, problems: list[str]):
    """Check the model section through the model's own declaration (its registered class
    and its coefficients); returns (class, coefficients), or None."""
    from sandbox.models.registry import model_class

    cls = _plugin(model_class, section["equation"], "model.equation", problems)
    if cls is None:
        return None
    coefficients = cls.scene_coefficients(section, geometry, problems)
    if coefficients is None:
        return None
    # the resolved scene stores what was used: every default filled in
    if section["material"] is not None:
        section["material"] = cls.table1_inputs(section["material"], geometry, []).as_dict()
    else:
        section["coefficients"] = coefficients.as_dict()
    return cls, coefficients


def _check_memory(geometry, shape: tuple[int, int], method: str, problems: list[str]) -> None:
    """Refuse a grid whose estimated memory exceeds the machine's."""
    from .resources import gib, machine_memory, memory_estimate

    kind = getattr(geometry, "kind", None)
    needed, available = memory_estimate(shape, method, kind), machine_memory()
    if needed > available:
        problems.append(
            f"grid.shape: {list(shape)} needs about {gib(needed)} of memory; this machine "
            f"has {gib(available)} (choose a smaller grid.shape)"
        )


def _auto_shape(section: dict[str, Any], geometry, model, problems: list[str]):
    """``grid.shape: auto``: the shape of :func:`sandbox.resolution.auto_shape` for the
    model's λc at ``points_per_wavelength`` (default: the calibrated rule × AUTO_MARGIN);
    it replaces ``auto`` in the resolved scene."""
    from .resolution import AUTO_MARGIN, auto_shape, points_needed

    if geometry is None or model is None:
        return None
    cls, coefficients = model
    wavelength = cls.pattern_wavelength(coefficients)
    if wavelength is None or not math.isfinite(wavelength):
        problems.append(
            "grid.shape: auto needs a pattern wavelength (γ0 < 0); give the shape instead"
        )
        return None
    points = section["points_per_wavelength"]
    if not isinstance(points, int | float) or isinstance(points, bool):
        points = AUTO_MARGIN * points_needed(
            section["method"], cls.nonlinearity(coefficients, geometry)
        )
    shape = auto_shape(geometry, wavelength, float(points))
    if max(shape) > MAX_POINTS_PER_AXIS:
        problems.append(f"grid.shape: auto needs {list(shape)}, over {MAX_POINTS_PER_AXIS} points")
        return None
    section["shape"] = list(shape)
    return shape


def _check_resolution(geometry, shape, method: str, model, problems: list[str]) -> None:
    """At least the points per λc that :mod:`sandbox.resolution`'s calibrated rule asks
    for at the model's nonlinearity B (on the coarsest grid spacing)."""
    from .resolution import coarsest_spacing, points_needed

    cls, coefficients = model
    wavelength = cls.pattern_wavelength(coefficients)
    if wavelength is None or not math.isfinite(wavelength):
        return  # no preferred wavelength: nothing to resolve
    try:
        spacing = coarsest_spacing(geometry, shape)
        nonlinearity = cls.nonlinearity(coefficients, geometry)
    except Exception as err:  # a plugin's metric or model: its failure names it
        problems.append(f"geometry: the resolution of {geometry.kind!r} cannot be checked: {err}")
        return
    points = wavelength / spacing
    needed = points_needed(method, nonlinearity)
    if points < needed:
        problems.append(
            f"grid.shape: {list(shape)} gives {points:.1f} points per pattern wavelength "
            f"λc = {wavelength:.3g} h (grid spacing up to {spacing:.3g} h); the pattern "
            f"(normal-form B = {nonlinearity:.2f}) needs at least {needed:.1f} with method "
            f"{method!r} (README, 'Resolution'), "
            f"{_shape_remedy(geometry, shape, method, points, needed)}"
        )


def _shape_remedy(geometry, shape, method: str, points: float, needed: float) -> str:
    """``e.g. shape: [n1, n2]`` that resolves the pattern, where such a grid is possible
    (at most MAX_POINTS_PER_AXIS along an axis, within this machine's memory); else why
    none is."""
    from .resolution import suggested_shape
    from .resources import gib, machine_memory, memory_estimate

    suggested = suggested_shape(shape, points, needed, geometry)
    kind = getattr(geometry, "kind", None)
    if max(suggested) <= MAX_POINTS_PER_AXIS:
        memory = memory_estimate(tuple(suggested), method, kind)
        if memory <= machine_memory():
            return f"e.g. shape: {suggested}"
        why = f"about {gib(memory)} of memory, this machine has {gib(machine_memory())}"
    else:
        why = f"more than the {MAX_POINTS_PER_AXIS} points along an axis a grid may have"
    return (
        f"which would take a grid of {suggested} ({why}): this surface is too large for "
        "its pattern wavelength; choose a smaller surface (geometry) or another model"
    )


def _check_initial(section: dict[str, Any], geometry, model, problems: list[str]) -> None:
    kind = section["kind"]
    if not isinstance(kind, str) or kind not in INITIAL_KINDS:
        problems.append(f"initial.kind: {kind!r} is not valid; choose one of {list(INITIAL_KINDS)}")
        return
    if kind in ("random", "hexagons", "stripes"):
        checked_number(problems, "initial.amplitude", section["amplitude"], minimum=0.0)
        seed = section["seed"]
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
            problems.append(f"initial.seed: {seed!r} must be an integer >= 0 (and < 2**63)")
    if kind in ("hexagons", "stripes"):
        _check_known_pattern(kind, section, geometry, model, problems)
    elif kind == "expression":
        from geometries.expressions import ExpressionError, parse

        axes = geometry.axes if geometry is not None else ("theta1", "theta2", "x", "y")
        try:
            parse(section["expression"], axes)
        except ExpressionError as err:
            problems.append(f"initial.expression: {err}")
    elif kind == "file":
        path = section["path"]
        if not isinstance(path, str) or not path or not Path(path).is_file():
            problems.append(f"initial.path: {path!r} is not an existing result file")


def _check_known_pattern(kind: str, section: dict[str, Any], geometry, model, problems) -> None:
    """hexagons / stripes: noise ≥ 0, a pattern wavelength, and hexagons a surface that
    can carry them (:func:`sandbox.patterns.synthetic.hexagons_possible`)."""
    from .patterns.synthetic import hexagons_possible

    checked_number(problems, "initial.noise", section["noise"], minimum=0.0)
    if model is not None:
        cls, coefficients = model
        wavelength = cls.pattern_wavelength(coefficients)
        if wavelength is None or not math.isfinite(wavelength):
            problems.append(
                f"initial.kind: {kind!r} needs the model's pattern wavelength (γ0 < 0); "
                "start from random, an expression or a file"
            )
    if kind == "hexagons" and geometry is not None and not hexagons_possible(geometry):
        problems.append(
            f"initial.kind: 'hexagons' needs a sphere or a doubly periodic surface, not "
            f"{geometry.kind!r}; use stripes, random, an expression or a file"
        )


def _check_time(section: dict[str, Any], solver: dict[str, Any], problems: list[str]) -> None:
    t_end = section["t_end"]
    save_every = section["save_every"]
    if _required(problems, "time.t_end", t_end):
        t_end = checked_number(problems, "time.t_end", t_end, positive=True)
    if save_every is not None:
        save_every = checked_number(problems, "time.save_every", save_every, positive=True)
        if isinstance(t_end, float) and isinstance(save_every, float) and save_every > t_end:
            problems.append(f"time.save_every: {save_every!r} is longer than time.t_end={t_end!r}")
    if not isinstance(t_end, float):
        return
    frames = t_end / save_every if isinstance(save_every, float) else 20
    if frames > MAX_FRAMES:
        problems.append(
            f"time.save_every: {save_every!r} gives {frames:.3g} frames up to t_end={t_end:g}; "
            f"at most {MAX_FRAMES} are saved (raise time.save_every)"
        )
    dt = solver.get("dt")
    fixed = solver.get("adaptive") is not True
    if fixed and isinstance(dt, int | float) and not isinstance(dt, bool) and dt > 0:
        if t_end / dt > MAX_STEPS:
            problems.append(
                f"solver.dt: {dt!r} needs {t_end / dt:.3g} steps to t_end={t_end:g}; at most "
                f"{MAX_STEPS:.0e} (raise dt, or use adaptive steps)"
            )
    dt_max = solver.get("dt_max")
    if not fixed and isinstance(dt_max, int | float) and not isinstance(dt_max, bool):
        if 0 < dt_max < math.inf and t_end / dt_max > MAX_STEPS:  # adaptive steps <= dt_max
            problems.append(
                f"solver.dt_max: {dt_max!r} needs at least {t_end / dt_max:.3g} steps to "
                f"t_end={t_end:g}; at most {MAX_STEPS:.0e} (raise dt_max, or leave it out)"
            )


def _check_trackers(section: dict[str, Any], problems: list[str]) -> None:
    for key in ("progress", "pattern", "defects"):
        if not isinstance(section[key], bool):
            problems.append(f"trackers.{key}: {section[key]!r} must be true or false")
    steady = section["steady_state"]
    if steady is not None:
        if not isinstance(steady, dict):
            problems.append(f"trackers.steady_state: {steady!r} must be a mapping {{tol: ...}}")
        else:
            checked_number(problems, "trackers.steady_state.tol", steady["tol"], positive=True)
            if steady["rtol"] is not None:
                checked_number(
                    problems, "trackers.steady_state.rtol", steady["rtol"], positive=True
                )
    resolution = section["resolution"]
    if resolution is not False:
        if not isinstance(resolution, dict):
            problems.append(
                f"trackers.resolution: {resolution!r} must be true, false or a mapping "
                "{tol: ..., patience: ...}"
            )
        else:
            tol = checked_number(
                problems, "trackers.resolution.tol", resolution["tol"], positive=True
            )
            if tol is not None and tol >= 1:
                problems.append(f"trackers.resolution.tol: {tol!r} must be < 1 (a share)")
            patience = resolution["patience"]
            if isinstance(patience, bool) or not isinstance(patience, int) or patience < 0:
                problems.append(
                    f"trackers.resolution.patience: {patience!r} must be an integer >= 0 "
                    "(0: warn only)"
                )
