"""From a checked scene to everything its run needs, built once: :class:`Plan`.

read → plan → run: :func:`sandbox.config.load_scene` reads a scene (schema, defaults,
YAML, ``--set``) and checks it, keeping what the checks built (geometry, grid shape,
model coefficients, protocol, :class:`~sandbox.solvers.options.SolverOptions`);
:func:`make_plan` adds the grid, the model and the initial state, so that building the
plan is the last part of the validation (a bad expression or initial file is found
here, with every other problem of the scene reported before); :func:`sandbox.experiment.run`
executes a plan. Nothing is built twice.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import pde

from geometries.expressions import ExpressionError
from geometries.expressions import parse as parse_expression
from geometries.fields import SurfaceScalarField

from .config import Scene, SceneError, validate
from .patterns.synthetic import KNOWN_PATTERNS, known_pattern
from .protocol import Continuation, Ramp, model_section_at
from .resources import file_estimate, gib, machine_memory, memory_estimate
from .solvers.options import SolverOptions
from .trackers.netcdf import ResultFileError, check_result_file, read_last_frame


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

    @property
    def frames(self) -> int:
        """Frames the run saves (the regular ones, the start and the end)."""
        return saved_frames(self.scene)

    def estimates(self) -> str:
        """Memory, frames and result-file size of the run, in words."""
        shape, method = self.grid.shape, self.scene["grid"]["method"]
        memory = memory_estimate(shape, method, self.geometry.kind)
        return (
            f"memory about {gib(memory)} (of {gib(machine_memory())}), "
            f"{self.frames} frames, result file about {gib(file_estimate(shape, self.frames))}"
        )

    def model_at(self, values: dict[str, float]) -> Any:
        """The model of the scene with the keys of ``values`` (a stage's, a ramp's
        point) set, built as the scene's (Table I follows them)."""
        return make_model(model_section_at(self.scene["model"], values), self.geometry)


def saved_frames(scene: Scene) -> int:
    """Frames a run of ``scene`` saves (the regular ones, the start and the end)."""
    t_end, save_every = scene["time"]["t_end"], scene["time"]["save_every"]
    return math.ceil(t_end / save_every) + 1 if save_every else 21


def make_plan(scene: Scene) -> Plan:
    """The plan of ``scene``: its checked pieces, the grid, the model and the initial
    state. A scene not checked in this process (``scene.checked`` None: a resolved
    configuration, e.g. a sweep's point in a worker) is checked first.

    Raises:
        SceneError: every problem of the scene, or what building the initial state found.
    """
    if scene.checked is None:
        scene = validate(scene.config, scene.source, resolved=True)
    checked = scene.checked
    geometry, grid_section = checked.geometry, scene["grid"]
    grid = geometry.make_grid(
        checked.shape, method=grid_section["method"], nodes=grid_section["nodes"]
    )
    # the model of t = 0: the scene's own, a continuation's first stage or a ramp's start
    start = checked.model_class.build(checked.coefficients, geometry)
    protocol = checked.protocol
    model = (
        ramped_model(scene["model"], geometry, protocol) if isinstance(protocol, Ramp) else start
    )
    wavelength = None
    if scene["initial"]["kind"] in KNOWN_PATTERNS:
        wavelength = type(start).pattern_wavelength(start.coefficients)
    state = initial_state(
        scene["initial"],
        grid,
        scene.source,
        max_amplitude=checked.solver.max_amplitude,
        wavelength=wavelength,
    )
    return Plan(scene, geometry, grid, model, state, protocol, checked.solver, checked.noise)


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
    initial: dict[str, Any],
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
    real, finite and within ``max_amplitude``.

    Raises:
        SceneError: naming the ``initial`` key and what is wrong.
    """
    kind = initial["kind"]
    if kind == "random":
        rng = np.random.default_rng(initial["seed"])
        data = initial["amplitude"] * rng.standard_normal(grid.shape)
    elif kind in KNOWN_PATTERNS:
        if wavelength is None:
            raise SceneError([f"initial.kind: {kind!r} needs the model's wavelength"], source)
        data = known_pattern(kind, grid, 2 * math.pi / wavelength, initial["amplitude"])
        rng = np.random.default_rng(initial["seed"])
        data = data + initial["noise"] * rng.standard_normal(grid.shape)
    elif kind == "expression":
        try:
            expression = parse_expression(
                initial["expression"], grid.axes, initial.get("constants") or {}
            )
        except ExpressionError as err:
            raise SceneError([f"initial.expression: {err}"], source) from None
        values = expression(**dict(zip(grid.axes, grid.coordinate_arrays, strict=True)))
        data = np.broadcast_to(values, grid.shape).astype(float)
    else:
        data = _initial_from_file(initial["path"], grid, source)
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
