"""Protocols: a control parameter stepped through values (continuation) or ramped in time.

A scene's ``protocol`` section (README.md, "Protocols") names one numeric key that the
model reads (``model.material.*``: a Table I input such as Σe, whose coefficients follow
through :func:`sandbox.theory.table1`; or ``model.coefficients.*``) and what to do with it::

    protocol:
      continuation: {key: model.material.sigma_e, values: [0.3, 0.6, 0.9], until: steady,
                     t_max: 5000}      # tol: [trackers.steady_state.tol, else 1e-7],
                                       # rtol: [trackers.steady_state.rtol, else none]
      # or several keys stepped together: values: {model.material.sigma_e: [...], ...}
      # optional: kick: {amplitude: 1.0e-3, seed: 0}   (off unless given)
      # or: ramp: {key: model.material.sigma_e, from: 0.2, to: 2.0, duration: 5000}

- ``continuation``: stage k runs the model of the k-th value (rebuilt through the scene's
  model-building path) from the final state of stage k − 1, until the area-RMS of ∂t u
  falls below ``tol`` or below ``rtol`` × the area-RMS of u (``until: steady``, at most
  ``t_max``; :class:`~sandbox.trackers.SteadyStateStop`) or for ``t_max``
  (``until: time``). The result file gets a ``stage`` dimension
  (:mod:`sandbox.trackers.netcdf`). With ``kick: {amplitude: A, seed: s}`` every stage
  k ≥ 1 starts from the final state of stage k − 1 plus A × standard normal noise at each
  grid point, drawn from ``numpy.random.default_rng([s, k])`` (:class:`Kick`): reproducible
  bit for bit, the same on a resumed run, and recorded in the saved configuration. A
  continuation without kicks takes a state that has decayed (a pattern beyond its lower
  edge falls to u ~ 1e-59) into the next stage as it is, from which no instability grows
  in a stage's time: the kicks let the flat state return where it is unstable. Off by
  default (no ``kick`` key: the run is exactly the continuation without it).
- ``ramp``: p(t) = from + (to − from) t / duration, then p = to up to ``time.t_end``
  (default: the duration); the model is :class:`sandbox.models.ramp.RampedPDE`, whose L is
  that of the ramp's start and whose N(u, t) carries the deviation, so the exponential
  schemes stay exact on L and keep their orders.

:func:`complete` fills in the section's defaults and :func:`check` validates it (called
by :func:`sandbox.plan.check_scene`, every problem naming the key, the value and what is
valid); :func:`protocol_of` reads a validated scene's protocol as a :class:`Continuation`
or a :class:`Ramp`.
"""

from __future__ import annotations

import copy
import math
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from geometries.validation import merged_with_defaults, unknown_key

from .values import is_number, is_range, value_list

if TYPE_CHECKING:
    import numpy as np

KINDS = ("continuation", "ramp")
UNTIL = ("steady", "time")
KEYS: dict[str, dict[str, Any]] = {
    "continuation": {
        "key": None,
        "values": None,
        "until": "steady",
        "t_max": None,
        "tol": None,
        "rtol": None,
    },
    "ramp": {"key": None, "from": None, "to": None, "duration": None},
}
"""The keys of each protocol and their defaults (None: required; ``tol`` defaults to
``trackers.steady_state.tol``, else :data:`DEFAULT_TOL`, ``rtol`` to
``trackers.steady_state.rtol``, else none; ``key`` is left out where
``values`` maps several keys)."""
KICK_KEYS: dict[str, Any] = {"amplitude": None, "seed": 0}
"""The keys of ``protocol.continuation.kick`` and their defaults (None: required)."""
KICK_MAX = 0.1
"""The largest kick amplitude (in units of h): a kick is a small perturbation, well below
a pattern's U ~ 1 h."""
DEFAULT_TOL = 1e-7
"""tol of ``until: steady`` where neither the protocol nor trackers.steady_state gives one."""
SECTIONS = ("model.material", "model.coefficients")
"""Where a controlled key lives: the inputs the model is built from."""
RESERVED = {
    "stage",
    "time",
    "u",
    "energy",
    "amplitude",
    "rate_l2",
    "pattern",
    "checksum",
    "spectral_tail",
    "H",
    "K",
    "theta1",
    "theta2",
    "x",
    "y",
    "frame_stage",
    "pattern_strlen",
}
"""Names a stage coordinate may not take (dimensions and variables of the result file)."""


@dataclass(frozen=True)
class Kick:
    """A small seeded perturbation at the start of every continuation stage k ≥ 1:
    ``amplitude`` × standard normal noise at each grid point, drawn from
    ``numpy.random.default_rng([seed, k])`` (the same noise as ``initial.noise``, one
    independent draw per stage, so a resumed run kicks exactly as an unbroken one)."""

    amplitude: float
    seed: int

    def noise(self, stage: int, shape: tuple[int, ...]) -> np.ndarray:
        """The kick of ``stage`` on a grid of ``shape``."""
        import numpy as np  # here: a scene's section checks (this module) wait for no numpy

        rng = np.random.default_rng([self.seed, stage])
        return self.amplitude * rng.standard_normal(shape)

    def applied(self, stage: int, data: np.ndarray) -> np.ndarray:
        """``data`` (the final state of stage − 1) with the kick of ``stage`` added (a new
        array)."""
        import numpy as np

        return np.asarray(data, dtype=float) + self.noise(stage, np.shape(data))


@dataclass(frozen=True)
class Continuation:
    """Stages of fixed control values, each from the final state of the one before.

    ``controls`` maps each dotted key to its value per stage; ``names`` gives each key's
    coordinate name in the result file (its last part, e.g. ``sigma_e``)."""

    controls: dict[str, tuple[float, ...]]
    until: str
    t_max: float
    tol: float
    names: dict[str, str]
    rtol: float | None = None
    kick: Kick | None = None
    """The perturbation at the start of each stage k ≥ 1 (None: none)."""

    @property
    def stages(self) -> int:
        return len(next(iter(self.controls.values())))

    def values_at(self, stage: int) -> dict[str, float]:
        """The control values of ``stage``."""
        return {key: values[stage] for key, values in self.controls.items()}

    def stage_start(self, stage: int, data: np.ndarray) -> np.ndarray:
        """The state ``stage`` starts from, given the final state ``data`` of the stage
        before: ``data`` itself (the same array) without a kick or at stage 0, else
        with the stage's kick added (:class:`Kick`)."""
        if self.kick is None or stage == 0:
            return data
        return self.kick.applied(stage, data)


@dataclass(frozen=True)
class Ramp:
    """A control value linear in time: ``start`` at t = 0 to ``end`` at ``duration``."""

    key: str
    start: float
    end: float
    duration: float
    name: str


Protocol = Continuation | Ramp


# --- reading a validated scene -------------------------------------------------------------------
def protocol_of(config: Mapping[str, Any]) -> Protocol | None:
    """The protocol of a validated (resolved) scene configuration, or None."""
    section = config.get("protocol") or {}
    if section.get("continuation") is not None:
        c = section["continuation"]
        controls = _controls(c)
        kick = c.get("kick")
        return Continuation(
            {k: tuple(float(v) for v in vs) for k, vs in controls.items()},
            c["until"],
            float(c["t_max"]),
            float(c["tol"]),
            coordinate_names(list(controls)),
            None if c.get("rtol") is None else float(c["rtol"]),
            None if kick is None else Kick(float(kick["amplitude"]), int(kick["seed"])),
        )
    if section.get("ramp") is not None:
        r = section["ramp"]
        name = coordinate_names([r["key"]])[r["key"]]
        return Ramp(r["key"], float(r["from"]), float(r["to"]), float(r["duration"]), name)
    return None


def describe_protocol(protocol: Continuation | Ramp | None) -> str:
    """A scene's protocol (:func:`protocol_of`) in words ("" where there is none)."""
    if isinstance(protocol, Ramp):
        return (
            f"ramp of {protocol.key} from {protocol.start:g} to {protocol.end:g} over "
            f"{protocol.duration:g}"
        )
    if isinstance(protocol, Continuation):
        keys = ", ".join(protocol.controls)
        until = "time"
        if protocol.until == "steady":
            relative = f", rtol {protocol.rtol:g}" if protocol.rtol is not None else ""
            until = f"steady (tol {protocol.tol:g}{relative})"
        kick = protocol.kick
        kicked = f", kicks {kick.amplitude:g} (seed {kick.seed})" if kick is not None else ""
        return (
            f"continuation of {keys} over {protocol.stages} stages, until {until}, "
            f"t_max {protocol.t_max:g} each{kicked}"
        )
    return ""


def model_section_at(model: Mapping[str, Any], values: Mapping[str, float]) -> dict[str, Any]:
    """A copy of a scene's ``model`` section with the controlled keys set to ``values``."""
    section = copy.deepcopy(dict(model))
    for key, value in values.items():
        _, part, name = key.split(".")
        section[part] = {**section[part], name: value}
    return section


def coordinate_names(keys: list[str]) -> dict[str, str]:
    """Each key's coordinate name: its last part (``sigma_e``), or the whole key with
    underscores (``model_material_nu``) where that part is shared or reserved."""
    counts = Counter(_last(key) for key in keys)

    def free(name: str) -> bool:
        return counts[name] == 1 and name not in RESERVED and not name.endswith("_stage")

    return {key: _last(key) if free(_last(key)) else key.replace(".", "_") for key in keys}


def _last(key: str) -> str:
    return key.rsplit(".", 1)[-1]


def _controls(section: Mapping[str, Any]) -> dict[str, list[Any]]:
    """key -> values of a continuation (``key`` + ``values``, or ``values`` as a mapping)."""
    values = section["values"]
    if section.get("key") is None and isinstance(values, dict) and not is_range(values):
        return dict(values)
    return {section["key"]: values}


# --- defaults and checks -------------------------------------------------------------------------
def complete(section: dict[str, Any], problems: list[str]) -> None:
    """Fill in the defaults of the protocol given in ``section`` (in place); unknown keys
    get a did-you-mean."""
    for kind, defaults in KEYS.items():
        given = section.get(kind)
        if isinstance(given, dict):
            # kick: no default, so a scene without it resolves (and is stored) as before
            kick = given.get("kick") if kind == "continuation" else None
            rest = {k: v for k, v in given.items() if not (kind == "continuation" and k == "kick")}
            section[kind] = merged_with_defaults(rest, defaults, f"protocol.{kind}.", problems)
            if kick is not None:
                section[kind]["kick"] = kick


def given(section: Any) -> bool:
    """Whether a ``protocol`` section (with defaults) asks for a protocol."""
    return isinstance(section, dict) and any(section.get(kind) is not None for kind in KINDS)


def check(config: dict[str, Any], problems: list[str]) -> Protocol | None:
    """Check ``config["protocol"]`` and resolve it in place, with the keys it decides
    elsewhere (time.t_end, time.save_every, the controlled keys in the model section);
    run it before the model and time sections are checked, and :func:`check_models`
    after. Returns the protocol, or None (no protocol, or one with problems)."""
    section = config["protocol"]
    kinds = [kind for kind in KINDS if section.get(kind) is not None]
    if not kinds:
        return None
    if len(kinds) > 1:
        problems.append(
            f"protocol: give one of {list(KINDS)}, not both (a continuation steps values, "
            "a ramp changes one in time)"
        )
        return None
    kind = kinds[0]
    body = section[kind]
    if not isinstance(body, dict):
        problems.append(f"protocol.{kind}: {body!r} must be a mapping (keys: {list(KEYS[kind])})")
        return None
    found = len(problems)
    if kind == "continuation":
        controls = _check_controls(body, problems)
        points = _check_continuation(body, config, problems)
    else:
        controls = _check_ramp(body, problems)
        points = None
    if controls is None or not check_model_keys(kind, body, controls, config, problems):
        return None
    first = {key: values[0] for key, values in controls.items()}
    if not _set_model_keys(kind, first, config["model"], problems) or len(problems) > found:
        return None
    if kind == "ramp":
        _check_ramp_time(body, config, problems)
        _check_ramp_solver(config["solver"], problems)
    else:
        _check_continuation_time(body, points, config, problems)
    if len(problems) > found:
        return None
    return protocol_of(config)


def _check_controls(body: dict[str, Any], problems: list[str]) -> dict[str, list[float]] | None:
    """key -> stage values of a continuation; ``values`` expanded in place."""
    key, values = body["key"], body["values"]
    where = "protocol.continuation"
    if values is None:
        problems.append(f"{where}.values: required, but missing")
        return None
    if key is None and isinstance(values, dict) and not is_range(values):
        controls: dict[str, list[float]] = {}
        for name, spec in values.items():
            listed = _numbers(f"{where}.values.{name}", spec, problems)
            if listed is not None:
                controls[str(name)] = listed
        if len(controls) != len(values):
            return None
        lengths = {name: len(v) for name, v in controls.items()}
        if len(set(lengths.values())) > 1:
            problems.append(
                f"{where}.values: the keys' value lists differ in length {lengths}; keys "
                "stepped together need one value per stage each"
            )
            return None
        if not controls:
            problems.append(f"{where}.values: {{}} names no key")
            return None
        body["values"] = controls
        return controls
    if key is None:
        problems.append(
            f"{where}.key: required, but missing (or give values as a mapping of keys to "
            "value lists)"
        )
        return None
    listed = _numbers(f"{where}.values", values, problems)
    if listed is None:
        return None
    body["values"] = listed
    return {key: listed}


def _numbers(where: str, spec: Any, problems: list[str]) -> list[float] | None:
    values = value_list(where, spec, problems)
    if values is None:
        return None
    bad = [v for v in values if not (is_number(v) and math.isfinite(v))]
    if bad:
        problems.append(f"{where}: {bad[0]!r} is not a finite number (values: {values!r})")
        return None
    return [float(v) for v in values]


def _positive(where: str, value: Any, problems: list[str]) -> float | None:
    if value is None:
        problems.append(f"{where}: required, but missing")
        return None
    if not is_number(value) or not math.isfinite(value) or value <= 0:
        problems.append(f"{where}: {value!r} must be a number > 0")
        return None
    return float(value)


def _check_continuation(
    body: dict[str, Any], config: dict[str, Any], problems: list[str]
) -> float | None:
    """until, t_max, tol of a continuation (tol filled in); returns t_max."""
    where = "protocol.continuation"
    until = body["until"]
    if not isinstance(until, str) or until not in UNTIL:
        problems.append(
            f"{where}.until: {until!r} is not valid; choose 'steady' (stop each stage once "
            "rate_l2 < tol, at most t_max) or 'time' (run each stage t_max)"
        )
    t_max = _positive(f"{where}.t_max", body["t_max"], problems)
    steady = config["trackers"].get("steady_state")
    if until == "time" and steady is not None:
        problems.append(
            f"trackers.steady_state: {steady!r} would stop the stages of {where}.until: "
            "'time' early; leave it out, or use until: steady (with its tol)"
        )
    tol, rtol = body["tol"], body["rtol"]
    if tol is None:
        tol = steady["tol"] if isinstance(steady, dict) else DEFAULT_TOL
    elif _positive(f"{where}.tol", tol, problems) is None:
        return None
    if rtol is None:
        rtol = steady.get("rtol") if isinstance(steady, dict) else None
    elif _positive(f"{where}.rtol", rtol, problems) is None:
        return None
    body["tol"], body["rtol"] = tol, rtol
    if body.get("kick") is not None:
        body["kick"] = _check_kick(body["kick"], problems)
        if body["kick"] is None:
            body.pop("kick")
    return t_max


def _check_kick(kick: Any, problems: list[str]) -> dict[str, Any] | None:
    """``protocol.continuation.kick``: {amplitude: 0 < A ≤ KICK_MAX, seed: integer ≥ 0
    (default 0)}, completed with its default; None with the problems where invalid."""
    where = "protocol.continuation.kick"
    if not isinstance(kick, dict):
        problems.append(
            f"{where}: {kick!r} must be a mapping {{amplitude: A, seed: s}} with "
            f"0 < A <= {KICK_MAX:g} (in units of h) and s an integer >= 0"
        )
        return None
    found = len(problems)
    kick = merged_with_defaults(kick, KICK_KEYS, f"{where}.", problems)
    amplitude, seed = kick["amplitude"], kick["seed"]
    if amplitude is None:
        problems.append(f"{where}.amplitude: required, but missing (0 < amplitude <= {KICK_MAX:g})")
    elif not is_number(amplitude) or not math.isfinite(amplitude) or not 0 < amplitude <= KICK_MAX:
        problems.append(
            f"{where}.amplitude: {amplitude!r} is not valid; give a number in (0, {KICK_MAX:g}] "
            "(the standard deviation of the noise, in units of h; leave kick out for none)"
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        problems.append(f"{where}.seed: {seed!r} is not valid; give an integer >= 0")
    if len(problems) > found:
        return None
    return {"amplitude": float(amplitude), "seed": int(seed)}


def _check_ramp(body: dict[str, Any], problems: list[str]) -> dict[str, list[float]] | None:
    where = "protocol.ramp"
    key = body["key"]
    if key is None:
        problems.append(f"{where}.key: required, but missing")
    ends = []
    for name in ("from", "to"):
        value = body[name]
        if value is None:
            problems.append(f"{where}.{name}: required, but missing")
        elif not is_number(value) or not math.isfinite(value):
            problems.append(f"{where}.{name}: {value!r} is not a finite number")
        else:
            ends.append(float(value))
    _positive(f"{where}.duration", body["duration"], problems)
    if key is None or len(ends) != 2:
        return None
    return {key: ends}


def check_model_keys(
    kind: str,
    body: dict[str, Any],
    controls: dict[str, list[float]],
    config: dict[str, Any],
    problems: list[str],
    where: str | None = None,
) -> bool:
    """Each key names a number the model is built from (model.material.* where the scene
    gives the material, model.coefficients.* where it gives the coefficients); problems
    are named after ``where`` (default: the protocol's key or values). Also the check of
    the ``continuation`` section's key (:mod:`sandbox.branch_spec`)."""
    from sandbox.models.coefficients import TableI
    from sandbox.models.registry import model_class

    if where is None:
        where = f"protocol.{kind}.{'key' if body.get('key') is not None else 'values'}"
    model = config["model"]
    ok = True
    for key in controls:
        parts = key.split(".") if isinstance(key, str) else []
        valid = (
            "a number the model is built from: model.material.<name> (Table I: "
            f"{list(TableI.names())}) or model.coefficients.<name>"
        )
        if len(parts) != 3 or ".".join(parts[:2]) not in SECTIONS:
            problems.append(f"{where}: {key!r} is not valid; give {valid}")
            ok = False
            continue
        section = parts[1]
        if model.get(section) is None:
            other = "coefficients" if section == "material" else "material"
            problems.append(
                f"{where}: {key!r} controls model.{section}, but the scene's model gives "
                f"model.{other}; control model.{other}.<name> or give model.{section}"
            )
            ok = False
            continue
        if section == "material":
            names = TableI.names()
        else:
            try:
                names = model_class(model["equation"]).Coefficients.names()
            except Exception:  # an unknown model: model.equation reports it
                return False
        if parts[2] not in names:
            problems.append(unknown_key(parts[2], f"{where}: model.{section}.", list(names)))
            ok = False
    return ok


def _set_model_keys(
    kind: str, first: dict[str, float], model: dict[str, Any], problems: list[str]
) -> bool:
    """The model section takes the protocol's first value of each key (the state of the
    run's start); a different value given there is a conflict."""
    ok = True
    for key, value in first.items():
        _, section, name = key.split(".")
        given = model[section].get(name) if isinstance(model[section], dict) else None
        if given is not None and not (is_number(given) and float(given) == value):
            start = "the first value" if kind == "continuation" else "'from'"
            problems.append(
                f"{key}: {given!r} differs from {start} {value!r} of protocol.{kind}; leave "
                "it out (the protocol sets it)"
            )
            ok = False
        elif isinstance(model[section], dict):
            model[section] = {**model[section], name: value}
    return ok


def _check_continuation_time(
    body: dict[str, Any], t_max: float | None, config: dict[str, Any], problems: list[str]
) -> None:
    """time.t_end is the most a continuation can run (stages × t_max); save_every
    defaults to t_max / 20 (frames per stage)."""
    if t_max is None:
        return
    stages = len(next(iter(_controls(body).values())))
    time = config["time"]
    total = stages * t_max
    if time["t_end"] is not None and time["t_end"] != total:
        problems.append(
            f"time.t_end: {time['t_end']!r}; with protocol.continuation the run's length is "
            f"set by its stages ({stages} × t_max = {total:g} at most); leave it out"
        )
        return
    time["t_end"] = total
    if time["save_every"] is None:
        time["save_every"] = t_max / 20


def _check_ramp_time(body: dict[str, Any], config: dict[str, Any], problems: list[str]) -> None:
    """time.t_end defaults to the ramp's duration; longer holds the end value."""
    time, duration = config["time"], body["duration"]
    if time["t_end"] is None:
        time["t_end"] = duration
    elif is_number(time["t_end"]) and time["t_end"] < duration:
        problems.append(
            f"time.t_end: {time['t_end']!r} ends before protocol.ramp.duration={duration!r}; "
            "give t_end >= duration (after the ramp the value stays at 'to') or leave it out"
        )


def _check_ramp_solver(solver: dict[str, Any], problems: list[str]) -> None:
    from sandbox.solvers import registered

    solvers = registered()
    name = solver["name"]
    if name in solvers and not solvers[name].supports_time_dependence:
        able = sorted(n for n, cls in solvers.items() if cls.supports_time_dependence)
        problems.append(
            f"solver.name: {name!r} cannot step the time-dependent coefficients of "
            f"protocol.ramp; choose one of {able}"
        )


def check_models(
    protocol: Protocol,
    config: dict[str, Any],
    model_at: Callable[[dict[str, Any], str, list[str]], Any],
    problems: list[str],
) -> None:
    """The model of every stage value (a ramp: of both ends) must be valid; a ramp must
    keep γ2 (it multiplies Δ², which cannot go in N).

    Args:
        protocol: what :func:`check` returned.
        config: the scene, its model section checked.
        model_at: ``model_at(model_section, where, problems)`` checks a model section
            (the scene's, with the controlled keys set) and returns its model class and
            coefficients, or None with the problems appended under ``where``.
        problems: where the problems go.
    """
    if isinstance(protocol, Ramp):
        kind, controls = "ramp", {protocol.key: [protocol.start, protocol.end]}
    else:
        kind, controls = "continuation", {k: list(v) for k, v in protocol.controls.items()}
    stages = len(next(iter(controls.values())))
    built = []
    for stage in range(stages):
        values = {key: vs[stage] for key, vs in controls.items()}
        label = ", ".join(f"{key}={value!r}" for key, value in values.items())
        where = f"protocol.{kind} at {label}"
        built.append(model_at(model_section_at(config["model"], values), where, problems))
    if kind == "ramp" and all(m is not None for m in built):
        gamma2 = [getattr(coefficients, "gamma2", None) for _, coefficients in built]
        if gamma2[0] != gamma2[1]:
            key = next(iter(controls))
            problems.append(
                f"protocol.ramp.key: {key!r} changes γ2 from {gamma2[0]!r} to {gamma2[1]!r}; "
                "γ2 multiplies Δ² and must stay fixed along a ramp (ramp another key)"
            )
