"""From a validated scene to a result file: build the pieces, run, stream the frames.

:func:`build` turns a :class:`~sandbox.config.Scene` into a geometry, a py-pde grid, a
model (Eq. 43, Eq. 34 or the normal form; coefficients given or from Table I) and the
initial state; :func:`run_scene` solves with the scene's solver and trackers and writes
the netCDF file of DESIGN.md frame by frame, so that nothing computed is lost: a killed
run leaves every saved frame readable, a numerical blow-up adds the last finite state
as a final frame before the error propagates, and ``resume=True`` continues from the
last saved frame of an earlier run of the same scene.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
import pde
import yaml

from .config import Scene, SceneError


@dataclass
class Built:
    """The objects a scene describes."""

    geometry: Any
    grid: Any
    model: Any
    state: pde.ScalarField


def make_model(model: dict[str, Any], geometry: Any):
    """The PDE of the ``model`` section on ``geometry``."""
    from sandbox import theory
    from sandbox.models import NormalFormPDE, SphereWrinklingPDE, SurfaceWrinklingPDE

    equation = model["equation"]
    if equation == "normal-form":
        return NormalFormPDE(**model["coefficients"])
    if model["material"] is not None:
        m = model["material"]
        coefficients = theory.table1(m["kappa"], m["eta"], m["nu"], m["c1"], m["sigma_e"])
        coefficients = {
            k: float(coefficients[k])
            for k in ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")
        }
        if equation == "eq43":
            return SphereWrinklingPDE(**coefficients)
        # Eq. (34) takes its curvature couplings from the geometry, not from Table I's κ
        return SurfaceWrinklingPDE(
            geometry,
            coefficients["gamma0"],
            coefficients["gamma2"],
            coefficients["a"],
            coefficients["c"],
            m["nu"],
        )
    c = model["coefficients"]
    if equation == "eq43":
        return SphereWrinklingPDE(**c)
    return SurfaceWrinklingPDE(
        geometry, c["gamma0"], c["gamma2"], c["a"], c["c"], c["nu"], b=c["b"]
    )


def initial_state(initial: dict[str, Any], grid, source: str = "<scene>") -> pde.ScalarField:
    """The initial field: seeded random noise, an expression, or a result file's last frame."""
    kind = initial["kind"]
    if kind == "random":
        rng = np.random.default_rng(initial["seed"])
        return pde.ScalarField(
            grid, initial["amplitude"] * rng.standard_normal(grid.shape), label="u"
        )
    if kind == "expression":
        try:
            return pde.ScalarField.from_expression(grid, str(initial["expression"]), label="u")
        except Exception as err:  # sympy/py-pde parse errors have many types
            msg = (
                f"initial.expression: {initial['expression']!r} is not an expression in "
                f"the axes {grid.axes}: {err}"
            )
            raise SceneError([msg], source) from None
    from .trackers.netcdf import read_last_frame

    _, u, _ = read_last_frame(initial["path"])
    if u.shape != grid.shape:
        msg = (
            f"initial.path: the last frame of {initial['path']!r} has shape {list(u.shape)}, "
            f"the grid {list(grid.shape)}"
        )
        raise SceneError([msg], source)
    return pde.ScalarField(grid, u, label="u")


def build(scene: Scene) -> Built:
    """Geometry, grid, model and initial state of a validated scene."""
    import geometries

    parameters = {k: v for k, v in scene["geometry"].items() if k != "kind"}
    geometry = geometries.get(scene["geometry"]["kind"], **parameters)
    grid = geometry.make_grid(tuple(scene["grid"]["shape"]), method=scene["grid"]["method"])
    model = make_model(scene["model"], geometry)
    return Built(geometry, grid, model, initial_state(scene["initial"], grid, scene.source))


def _comparable(config: dict[str, Any]) -> dict[str, Any]:
    """What must agree between a run and its resumption (the end time may grow)."""
    config = yaml.safe_load(yaml.safe_dump(config))
    config["time"].pop("t_end", None)
    config.pop("output", None)
    config["trackers"].pop("progress", None)
    return config


def run_scene(
    scene: Scene,
    output: str | Path | None = None,
    *,
    resume: bool = False,
    stream: IO[str] | None = None,
) -> dict[str, Any]:
    """Run a scene, writing its result file; returns a summary of the run.

    Raises:
        SceneError: bad input found while building (bad expression, resume mismatch).
        NumericalBlowupError: the solution blew up; the file keeps every saved frame and
            the last finite state.
    """
    import sandbox.solvers  # noqa: F401  (registers the solvers with py-pde)
    from sandbox.solvers import NumericalBlowupError

    from .trackers import NetCDFWriter, ProgressTracker, SteadyStateTracker
    from .trackers.netcdf import read_last_frame

    stream = sys.stderr if stream is None else stream
    path = Path(output or scene["output"]["path"] or Path(scene.source).with_suffix(".nc").name)
    path.parent.mkdir(parents=True, exist_ok=True)
    built = build(scene)
    t_start, t_end = 0.0, float(scene["time"]["t_end"])
    state, mode = built.state, "w"
    if resume:
        if not path.exists():
            raise SceneError([f"--resume: no result file {str(path)!r} to continue"], scene.source)
        t_start, u, stored = read_last_frame(path)
        if _comparable(yaml.safe_load(stored)) != _comparable(scene.config):
            raise SceneError(
                [
                    f"--resume: {str(path)!r} was computed from a different scene "
                    "(only time.t_end may change)"
                ],
                scene.source,
            )
        state = pde.ScalarField(built.grid, u, label="u")
        mode = "append"
        if t_start >= t_end:
            return {"path": str(path), "t": t_start, "stopped": "already complete"}

    save_every = scene["time"]["save_every"] or t_end / 20
    regions = {}
    if not built.geometry.constant_curvature:  # e.g. the torus: inner and outer surface
        K = built.geometry.gaussian_curvature(*built.grid.coordinate_arrays)
        regions = {"outer": K > 0, "inner": K < 0}
    writer = NetCDFWriter(
        str(path),
        built.model,
        config_text=scene.to_yaml(),
        interrupts=save_every,
        mode=mode,
        regions=regions,
        pattern=scene["trackers"]["pattern"],
    )
    trackers: list[Any] = [writer]
    if scene["trackers"]["progress"]:
        trackers.append(ProgressTracker(built.model, stream=stream))
    steady = None
    if scene["trackers"]["steady_state"] is not None:
        steady = SteadyStateTracker(
            built.model, tol=scene["trackers"]["steady_state"]["tol"], interrupts=save_every
        )
        trackers.append(steady)
    solver = scene["solver"]
    kwargs = {k: solver[k] for k in ("rtol", "atol", "dt_max", "max_amplitude", "stabilization")}
    if solver["adaptive"]:
        kwargs["adaptive"] = True
    try:
        final = built.model.solve(
            state,
            t_range=(t_start, t_end),
            dt=solver["dt"],
            solver=solver["name"],
            tracker=trackers,
            **kwargs,
        )
    except NumericalBlowupError as error:
        # keep the last finite state as the file's final frame, then report
        writer.handle(pde.ScalarField(built.grid, error.last_state), error.t)
        writer.close()
        raise
    writer.close()
    summary: dict[str, Any] = {
        "path": str(path),
        "t": read_last_frame(path)[0],
        "amplitude": float(np.ptp(final.data)),
    }
    if steady is not None and steady.t_stop is not None:
        summary["stopped"] = f"steady state at t={steady.t_stop:g}"
    return summary
