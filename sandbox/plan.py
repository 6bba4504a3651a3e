"""From a scene to everything its run needs, built once and checked on the way: :class:`Plan`.

read → plan → run: :func:`sandbox.config.load_scene` reads a scene (schema, defaults,
YAML, ``--set``: :mod:`sandbox.scene`); :func:`check_scene` is the first part of its
plan, in two rounds: round 1 checks each section alone (:func:`sandbox.scene.check_sections`,
no py-pde: a refused scene's message comes at once), and only where it finds nothing
round 2 checks every section against the others while building the pieces that cost
little (the geometry, the grid shape, the model's class and coefficients, the protocol,
:class:`~sandbox.solvers.options.SolverOptions`, a branch, the noise), compares the
grid with the pattern wavelength (:mod:`sandbox.resolution`) and the machine
(:mod:`sandbox.resources`), and reports every problem at once in one
:class:`~sandbox.scene.SceneError`; what it built is kept (:class:`Checked`).
:func:`make_plan` adds the grid, the model and the initial state (a bad initial file is
found there), so that building the plan is the validation (``sandbox validate`` builds
it too) and nothing is built twice; :func:`sandbox.experiment.run` executes a plan.
"""

from __future__ import annotations

import copy
import inspect
import json
import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pde

from geometries.expressions import ExpressionError
from geometries.expressions import parse as parse_expression
from geometries.fields import SurfaceScalarField, expression_variables
from geometries.validation import unknown_key

from . import protocol as protocols
from .patterns.synthetic import KNOWN_PATTERNS, known_pattern
from .protocol import Continuation, Ramp, model_section_at
from .resources import (
    MAX_FRAMES,
    MAX_POINTS_PER_AXIS,
    MAX_STAGES,
    MAX_STEPS,
    file_estimate,
    gib,
    machine_memory,
    memory_estimate,
)
from .scene import (
    GridSection,
    InitialSection,
    OutputSection,
    Scene,
    SceneError,
    TimeSection,
    TrackerSection,
    check_sections,
    required,
)
from .solvers.options import SolverOptions
from .trackers.netcdf import ResultFileError, check_result_file, read_last_frame


@dataclass(frozen=True)
class Checked:
    """What checking a scene built on the way, kept for its plan so that nothing is
    built twice: the geometry, the grid shape, the model's class and coefficients (of
    the first stage, or of a ramp's start), the protocol and the solver options."""

    geometry: Any
    shape: tuple[int, int]
    model_class: type
    coefficients: Any
    protocol: Continuation | Ramp | None
    solver: SolverOptions
    branch: Any = None  # sandbox.branch_spec.BranchSpec of a continuation section, or None
    noise: Any = None  # sandbox.solvers.noise.Noise of model.noise, or None


def check_scene(
    raw: dict[str, Any], source: str = "<scene>", *, resolved: bool = False, steady: bool = False
) -> Scene:
    """Complete ``raw`` with defaults and check it: the first part of its plan; raises
    :class:`~sandbox.scene.SceneError` with every problem of the first round that finds any.

    A scene is checked in two rounds, each reporting all its problems at once. Round 1
    (:func:`~sandbox.scene.check_sections`) checks each section alone without py-pde;
    only where it finds nothing does round 2 check the sections against each other and
    build the pieces (the geometry with its parameters, the model's coefficients, the
    solver by name, the protocol, the resolution).

    ``resolved``: ``raw`` is the configuration of a validated scene (a sweep's point sent
    to a worker), whose ``grid.shape: auto`` was replaced by the shape it chose; its
    ``grid.points_per_wavelength`` then stands beside a shape. ``steady``: the scene is
    for steady states (``sandbox steady`` / ``continue``), which have no time:
    ``time.t_end`` is not required there, and a ``continuation`` section is only
    accepted there."""
    config = check_sections(raw, source, resolved=resolved, steady=steady)  # round 1
    _scene_relative_path(config["geometry"], source)
    problems: list[str] = []
    checked = _check(config, set(), problems, resolved, steady)  # round 2: every section a mapping
    if problems:
        raise SceneError(problems, source)
    return Scene(config, source, checked)


# --- checks -------------------------------------------------------------------------------------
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

    geometry = shape = model = protocol = solver = branch = None
    if "geometry" not in broken:
        geometry = _check_geometry(config["geometry"], problems)
    own_grid = bool(getattr(geometry, "own_grid", False))  # a mesh: its vertices
    method = "fem" if own_grid else config["grid"].get("method")
    if own_grid:
        shape = _own_grid(config["grid"], geometry, problems)
    elif "grid" not in broken:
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
    wants_branch = "continuation" in config and "continuation" not in broken  # steady: round 1
    if wants_branch and "model" not in broken:  # before the model: it sets the start
        branch = branch_spec.check(config, problems, geometry)
    noise = None
    if "model" not in broken:
        model = _check_model(config["model"], geometry, problems)
        if own_grid and model is not None and not model[0].runs_on_meshes:
            from sandbox.models.registry import MODELS

            able = sorted(n for n in MODELS.targets() if MODELS.load(n).runs_on_meshes)
            problems.append(
                f"model.equation: {config['model']['equation']!r} needs its curvature tensors "
                f"in (θ1, θ2) coordinates, which the mesh {geometry.path} does not have; "
                f"models that run on meshes: {able}"
            )
            model = None
        if config["model"].get("noise") is not None:  # sandbox.solvers.noise
            from .solvers.noise import check_noise

            noise = check_noise(config["model"]["noise"], problems, steady=steady)
            if noise is not None:
                config["model"]["noise"] = noise.as_dict()
    if shape == "auto":
        shape = _auto_shape(config["grid"], geometry, model, problems)
    check = GridSection.check_key("resolution_check", config["grid"], problems)
    resolution = bool(check) and geometry is not None
    if resolution and shape is not None and model is not None:
        _check_resolution(geometry, shape, method, model, problems)

    def model_at(section: dict[str, Any], where: str, found: list[str]):
        """The model of a stage or branch end: checked as the scene's (and its resolution)."""
        own: list[str] = []
        stage = _check_model(copy.deepcopy(section), geometry, own)
        if stage is not None and resolution and shape is not None:
            _check_resolution(geometry, shape, method, stage, own)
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
    if solver is not None:
        _check_preconditioner(solver.preconditioner, geometry, own_grid, problems)
    # a protocol with problems (reported above) decides t_end: the time section waits
    protocol_failed = protocol is None and protocols.given(config["protocol"])
    timeless = steady and config["time"]["t_end"] is None  # a steady state has no time
    if "time" not in broken and not protocol_failed and not timeless:
        _check_time(config["time"], config["solver"], problems)
    if "trackers" not in broken:
        TrackerSection.check(config["trackers"], problems)
    OutputSection.check(config["output"], problems)
    if shape is not None and "solver" not in broken and not problems and not own_grid:
        _check_memory(geometry, shape, method, problems)
    if problems:
        return None
    return Checked(geometry, tuple(shape), *model, protocol, solver, branch, noise)


def _check_preconditioner(name: str, geometry, own_grid: bool, problems: list[str]) -> None:
    """``solver.preconditioner``: 'axisymmetric' needs θ1 rings (not a mesh), 'amg' pyamg."""
    import importlib.util

    if name == "axisymmetric" and own_grid:
        problems.append(
            f"solver.preconditioner: 'axisymmetric' needs a grid of θ1 rings; the mesh "
            f"{geometry.path} has none: use auto, factorised or amg"
        )
    elif name == "amg" and importlib.util.find_spec("pyamg") is None:
        problems.append(
            "solver.preconditioner: 'amg' needs pyamg: pip install 'wrinkling-sandbox[amg]' "
            "(or use auto)"
        )


def _scene_relative_path(section: dict[str, Any], source: str) -> None:
    """``geometry.path`` (a mesh file) is relative to the scene file's folder: made
    absolute here, so that the resolved scene (stored in result files, sent to sweep
    workers) names the file wherever it is read."""
    path = section.get("path")
    if isinstance(path, str) and path and not os.path.isabs(path) and os.path.isfile(source):
        section["path"] = os.path.abspath(os.path.join(os.path.dirname(source), path))


def _own_grid(section: dict[str, Any], geometry, problems: list[str]):
    """The shape (n,) of a geometry that is its own grid (a mesh: its n vertices); a
    ``grid`` section beside it is refused (it would be ignored)."""
    if any(section.get(k) != v for k, v in GridSection.defaults().items()):
        problems.append(
            f"grid: geometry {geometry.kind!r} is its own grid (the {geometry.grid_size} "
            f"vertices of {geometry.path}); remove the grid section"
        )
        return None
    return (geometry.grid_size,)


def _check_geometry(section: dict[str, Any], problems: list[str]):
    import geometries

    kind = section.get("kind")
    if not required("geometry.kind", kind, problems):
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
    """The grid section's own keys (:meth:`~sandbox.scene.GridSection.check`, round 1's)
    and what the geometry allows: its nodes, the spectral method, an even n_theta1
    across poles."""
    shape = GridSection.check(section, problems, resolved)
    if shape is None or geometry is None:
        return shape
    method = section["method"]
    _check_nodes(section["nodes"], geometry, method, problems)
    if shape != "auto":
        if method == "spectral" and geometry.spectral_family() is None:
            problems.append(
                f"grid.method: 'spectral' is not available for {geometry.kind!r}; use 'fd'"
            )
        if method == "fd" and geometry.theta2_ends == "poles" and shape[0] % 2:
            problems.append(
                f"grid.shape: n_theta1={shape[0]} must be even on {geometry.kind!r} "
                "(finite volumes reach across the poles)"
            )
    return shape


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
    if points < needed and getattr(geometry, "own_grid", False):
        problems.append(
            f"geometry.path: {geometry.path}: the mesh is too coarse for the pattern: its mean "
            f"edge length {spacing:.3g} h gives {points:.1f} points per pattern wavelength "
            f"λc = {wavelength:.3g} h; the pattern (normal-form B = {nonlinearity:.2f}) needs "
            f"at least {needed:.1f} (README, 'Resolution'): refine it to a mean edge length "
            f"<= {wavelength / needed:.3g} h"
        )
    elif points < needed:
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
    """The initial section's own keys (:class:`~sandbox.scene.InitialSection`), an
    expression against the geometry's axes, a known pattern against the model."""
    kind = InitialSection.check(section, problems)
    if getattr(geometry, "own_grid", False) and kind in ("hexagons", "stripes"):
        problems.append(
            f"initial.kind: {kind!r} needs the coordinates θ1, θ2, which a mesh ({geometry.path}) "
            "does not have; start from random, a file or an expression in x, y, z"
        )
    elif kind in ("hexagons", "stripes"):
        _check_known_pattern(kind, geometry, model, problems)
    elif kind == "expression":
        axes = ("theta1", "theta2", "x", "y")
        if geometry is not None:  # a mesh: its vertices' x, y, z
            axes = getattr(geometry, "expression_names", geometry.axes)
        try:
            parse_expression(section["expression"], axes)
        except ExpressionError as err:
            problems.append(f"initial.expression: {err}")


def _check_known_pattern(kind: str, geometry, model, problems) -> None:
    """hexagons / stripes: a pattern wavelength, and hexagons a surface that can carry
    them (:func:`sandbox.patterns.synthetic.hexagons_possible`)."""
    from .patterns.synthetic import hexagons_possible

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
    """The time section's own keys (:class:`~sandbox.scene.TimeSection`), the frames it
    saves and the steps the solver takes to t_end (:mod:`sandbox.resources`)."""
    t_end, save_every = TimeSection.check(section, problems)
    if t_end is None:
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


# --- the plan ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Plan:
    """A scene's run, built: what :func:`sandbox.experiment.run` executes.

    ``model`` is the PDE the run starts with (a :class:`~sandbox.models.ramp.RampedPDE`
    for a ramp, the first stage's for a continuation), ``state`` the initial field."""

    scene: Scene
    geometry: Any
    grid: Any
    model: Any
    state: pde.ScalarField
    protocol: Continuation | Ramp | None
    solver: SolverOptions
    noise: Any = None
    """The :class:`~sandbox.solvers.noise.Noise` of ``model.noise`` (None: none)."""
    branch: Any = None
    """The :class:`~sandbox.branch_spec.BranchSpec` of a ``continuation`` section (None:
    none; ``sandbox continue``)."""

    time = property(lambda self: self.scene.time, doc="The scene's ``time`` section.")
    initial = property(lambda self: self.scene.initial, doc="The scene's ``initial`` section.")
    trackers = property(lambda self: self.scene.trackers, doc="The ``trackers`` section.")
    output = property(lambda self: self.scene.output, doc="The scene's ``output`` section.")

    @property
    def method(self) -> str:
        """The grid's method (``grid.method``: spectral | fd; a mesh's: fem)."""
        return getattr(self.grid, "method", self.scene.grid.method)

    @property
    def frames(self) -> int:
        """Frames the run saves (the regular ones, the start and the end)."""
        return saved_frames(self.scene)

    def estimates(self) -> str:
        """Memory, frames and result-file size of the run, in words."""
        shape, method = self.grid.shape, self.method
        memory = memory_estimate(shape, method, self.geometry.kind)
        return (
            f"memory about {gib(memory)} (of {gib(machine_memory())}), "
            f"{self.frames} frames, result file about {gib(file_estimate(shape, self.frames))}"
        )

    def model_at(self, values: dict[str, float]) -> Any:
        """The model of the scene with the keys of ``values`` (a stage's, a ramp's
        point) set, built as the scene's (Table I follows them)."""
        return make_model(model_section_at(self.scene.model.as_dict(), values), self.geometry)


def saved_frames(scene: Scene) -> int:
    """Frames a run of ``scene`` saves (the regular ones, the start and the end)."""
    t_end, save_every = scene.time.t_end, scene.time.save_every
    return math.ceil(t_end / save_every) + 1 if save_every else 21


def make_plan(scene: Scene) -> Plan:
    """The plan of ``scene``: its checked pieces, the grid, the model and the initial
    state. A scene not checked in this process (``scene.checked`` None: a resolved
    configuration, e.g. a sweep's point in a worker) is checked first.

    Raises:
        SceneError: every problem of the scene, or what building the initial state found.
    """
    if scene.checked is None:
        scene = check_scene(scene.config, scene.source, resolved=True)
    checked = scene.checked
    geometry, section = checked.geometry, scene.grid
    if getattr(geometry, "own_grid", False):  # a mesh: its vertices
        grid = geometry.make_grid()
    else:
        grid = geometry.make_grid(checked.shape, method=section.method, nodes=section.nodes)
    # the model of t = 0: the scene's own, a continuation's first stage or a ramp's start
    protocol = checked.protocol
    if isinstance(protocol, Ramp):  # it builds its start (and end) itself
        model = ramped_model(scene.model.as_dict(), geometry, protocol)
        start = model.reference
    else:
        model = start = checked.model_class.build(checked.coefficients, geometry)
    wavelength = None
    if scene.initial.kind in KNOWN_PATTERNS:
        wavelength = type(start).pattern_wavelength(start.coefficients)
    state = initial_state(
        scene.initial,
        grid,
        scene.source,
        max_amplitude=checked.solver.max_amplitude,
        wavelength=wavelength,
    )
    return Plan(
        scene,
        geometry,
        grid,
        model,
        state,
        protocol,
        checked.solver,
        checked.noise,
        checked.branch,
    )


def make_model(model: dict[str, Any], geometry: Any):
    """The PDE of a validated ``model`` section on ``geometry`` (its registered class)."""
    from sandbox.models.registry import model_class

    return model_class(model["equation"]).from_scene(model, geometry)


def ramped_model(model: dict[str, Any], geometry: Any, ramp: Ramp):
    """The :class:`~sandbox.models.ramp.RampedPDE` of a ramp: the model of p(t) is the
    scene's model section with the ramped key set to p(t), built as the scene's."""
    from sandbox.models.ramp import LinearRamp, RampedPDE

    def model_at(value: float):
        return make_model(model_section_at(model, {ramp.key: value}), geometry)

    return RampedPDE(model_at, LinearRamp(ramp.start, ramp.end, ramp.duration, name=ramp.key))


def initial_state(
    initial: InitialSection | Mapping[str, Any],
    grid,
    source: str = "<scene>",
    max_amplitude: float = math.inf,
    wavelength: float | None = None,
) -> pde.ScalarField:
    """The initial field: seeded random noise, an expression, a known pattern or a result
    file's last frame.

    Expressions are parsed by the whitelist of :mod:`geometries.expressions` (never
    evaluated as Python); a known pattern (hexagons, stripes) is laid out at the model's
    ``wavelength`` λc by :func:`sandbox.patterns.synthetic.known_pattern`, plus ``noise``
    × seeded standard normal (so that no symmetry of the start is kept exactly); a result
    file must verify and come from the same geometry and grid points. The state must be
    real, finite and within ``max_amplitude``. ``initial``: the section (a mapping is
    read as one, its missing keys at their defaults).

    Raises:
        SceneError: naming the ``initial`` key and what is wrong.
    """
    if not isinstance(initial, InitialSection):
        initial = InitialSection.of(initial)
    kind = initial.kind
    if kind == "random":
        rng = np.random.default_rng(initial.seed)
        data = initial.amplitude * rng.standard_normal(grid.shape)
    elif kind in KNOWN_PATTERNS:
        if wavelength is None:
            raise SceneError([f"initial.kind: {kind!r} needs the model's wavelength"], source)
        data = known_pattern(kind, grid, 2 * math.pi / wavelength, initial.amplitude)
        rng = np.random.default_rng(initial.seed)
        data = data + initial.noise * rng.standard_normal(grid.shape)
    elif kind == "expression":
        try:
            variables = expression_variables(grid)
            expression = parse_expression(initial.expression, tuple(variables))
        except ExpressionError as err:
            raise SceneError([f"initial.expression: {err}"], source) from None
        values = expression(**variables)
        data = np.broadcast_to(values, grid.shape).astype(float)
    else:
        data = _initial_from_file(initial.path, grid, source)
    problem = None
    if not np.all(np.isfinite(data)):
        problem = "is not finite everywhere (NaN or inf)"
    elif float(np.max(np.abs(data))) > max_amplitude:
        from .solvers.options import AMPLITUDE_LIMIT

        largest = float(np.max(np.abs(data)))
        # raising max_amplitude is a remedy only up to the largest it may be
        higher = (
            ") or raise solver.max_amplitude"
            if largest <= AMPLITUDE_LIMIT
            else f"; solver.max_amplitude can be at most {AMPLITUDE_LIMIT:g})"
        )
        problem = (
            f"has max |u| = {largest:.3g}, above solver.max_amplitude={max_amplitude:g}; "
            f"lower it (initial.amplitude{higher}"
        )
    if problem:
        raise SceneError([f"initial: the initial state ({kind}) {problem}"], source)
    return SurfaceScalarField(grid, data, label="u")


def _initial_from_file(path: str, grid, source: str) -> np.ndarray:
    """The last frame of a verified result file computed on the same grid points."""
    try:
        info = check_result_file(path)
        _, u, _ = read_last_frame(path)
    except ResultFileError as err:
        raise SceneError([f"initial.path: {err}"], source) from None
    stored = info["grid"] or {}
    expected = json.loads(json.dumps(grid.state))
    if stored.get("geometry") != expected["geometry"] or tuple(u.shape) != grid.shape:
        msg = (
            f"initial.path: {path!r} was computed on {stored.get('geometry')} with shape "
            f"{list(u.shape)}; this scene is {expected['geometry']} with shape "
            f"{list(grid.shape)}"
        )
        raise SceneError([msg], source)
    if stored.get("method") != grid.method and not _same_points(path, grid):
        msg = (
            f"initial.path: {path!r} holds values on the points of grid.method "
            f"{stored.get('method')!r}, which are not those of {grid.method!r}"
        )
        raise SceneError([msg], source)
    if stored.get("method") == grid.method:
        _data_match(path, grid, source)
    return u


def _data_match(path: str, grid, source: str) -> None:
    """Refuse a file whose coordinates or curvature are not those of ``grid`` (a header
    that does not describe its data: :func:`sandbox.received.check_grid_matches`)."""
    import netCDF4

    from .received import check_grid_matches

    with netCDF4.Dataset(path) as ds:
        ds.set_auto_mask(False)
        try:
            check_grid_matches(ds, grid, repr(path))
        except ResultFileError as err:
            raise SceneError([f"initial.path: {err}"], source) from None


def _same_points(path: str, grid) -> bool:
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        return all(
            axis in ds.variables and np.allclose(ds[axis][:], coords, rtol=0, atol=1e-12)
            for axis, coords in zip(grid.axes, grid.axes_coords, strict=True)
        )
