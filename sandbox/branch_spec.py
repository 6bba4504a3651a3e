"""The scene's ``continuation`` section: a branch of steady states (``sandbox continue``).

::

    continuation:
      key: model.material.sigma_e   # a number the model is built from (as protocol keys)
      start: 0.02                   # the branch starts at the steady state nearest the
      stop: 0.2                     #   initial state at p = start; it ends where p leaves
      step: 0.005                   #   [start, stop]; step: the first arclength step ds
      max_points: 100               # most points (special points included)
      direction: null               # increasing | decreasing: the sign of dp/ds at the
                                    #   start (default: towards stop)
      max_step: null                # largest ds (default 4 × step)
      eigenvalues: 8                # leading eigenvalues per point (0: no stability)
      tol: 1.0e-10                  # Newton's ||F||/||u||
      subspace: null                # axisymmetric: the branch among the theta1-independent
                                    #   states of a sphere / torus / surface of revolution
                                    #   (sandbox.steady.subspace); its stability is still
                                    #   the full space's (null: no subspace)

The model section takes ``start`` as the key's value (a different value given there is a
conflict). The solver and time sections are not used (a branch has no time).
:func:`check` validates the section (every problem naming the key, the value and what is
valid) and returns a :class:`BranchSpec`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .values import is_number

DEFAULTS: dict[str, Any] = {
    "key": None,
    "start": None,
    "stop": None,
    "step": None,
    "max_points": 100,
    "direction": None,
    "max_step": None,
    "eigenvalues": 8,
    "tol": 1e-10,
    "subspace": None,
}
"""The keys of the section and their defaults (None: required for key/start/stop/step)."""
MAX_POINTS = 10_000
"""Most points a branch may ask for."""
MAX_EIGENVALUES = 200
"""Most eigenvalues per point."""
DIRECTIONS = ("increasing", "decreasing")


@dataclass(frozen=True)
class BranchSpec:
    """A checked ``continuation`` section (see the module docstring)."""

    key: str
    start: float
    stop: float
    step: float
    max_points: int
    direction: int  # +1: p increases at the start, −1: decreases
    max_step: float
    eigenvalues: int
    tol: float
    subspace: str | None = None

    @property
    def name(self) -> str:
        """The parameter's name in files: the key's last part (``sigma_e``)."""
        return self.key.rsplit(".", 1)[-1]


def check(config: dict[str, Any], problems: list[str], geometry: Any = None) -> BranchSpec | None:
    """Check the ``continuation`` section of ``config`` (completed with DEFAULTS) and set
    the key's value in the model section to ``start``; None where there are problems.
    ``geometry`` (the checked geometry; None where it is broken) must have the
    ``subspace``'s symmetry."""
    from .protocol import check_model_keys
    from .protocol import given as protocol_given
    from .steady.subspace import problem as subspace_problem

    body = config["continuation"]
    before = len(problems)
    if protocol_given(config["protocol"]):
        problems.append(
            "continuation: a branch of steady states has no protocol in time; remove the "
            "protocol section (or the continuation section to run the protocol)"
        )
    for name in ("key", "start", "stop", "step"):
        if body[name] is None:
            problems.append(f"continuation.{name}: required, but missing")
    numbers = {}
    for name in ("start", "stop", "step", "max_step", "tol"):
        value = body[name]
        if value is None:
            continue
        if not is_number(value) or not math.isfinite(float(value)):
            problems.append(f"continuation.{name}: {value!r} must be a finite number")
            continue
        numbers[name] = float(value)
    for name in ("step", "max_step", "tol"):
        if name in numbers and numbers[name] <= 0:
            problems.append(f"continuation.{name}: {body[name]!r} must be > 0")
    start, stop = numbers.get("start"), numbers.get("stop")
    if start is not None and stop is not None and start == stop:
        problems.append(f"continuation.stop: {body['stop']!r} equals start; give another end")
    step, max_step = numbers.get("step"), numbers.get("max_step")
    if step and max_step and max_step < step:
        problems.append(
            f"continuation.max_step: {body['max_step']!r} is smaller than step={body['step']!r}"
        )
    if "tol" in numbers and numbers["tol"] >= 1e-2:
        problems.append(f"continuation.tol: {body['tol']!r} must be < 0.01 (e.g. 1e-10)")
    counts = {}
    for name, low, high in (("max_points", 2, MAX_POINTS), ("eigenvalues", 0, MAX_EIGENVALUES)):
        value = body[name]
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            problems.append(
                f"continuation.{name}: {value!r} must be an integer from {low} to {high}"
            )
        else:
            counts[name] = value
    direction = body["direction"]
    sign = None
    if direction is not None and direction not in DIRECTIONS:
        problems.append(f"continuation.direction: {direction!r} must be one of {list(DIRECTIONS)}")
    elif start is not None and stop is not None and start != stop:
        towards = 1 if stop > start else -1
        sign = towards if direction is None else (1 if direction == "increasing" else -1)
        if sign != towards:
            problems.append(
                f"continuation.direction: {direction!r} leaves [start, stop] at once (stop "
                f"{stop:g} is {'above' if towards > 0 else 'below'} start {start:g}); leave "
                "it out or swap start and stop"
            )
    subspace = body["subspace"]
    why = subspace_problem(subspace, geometry)
    if why is not None:
        problems.append(f"continuation.subspace: {why}")
    key = body["key"]
    if key is not None:
        controls = {key: [start]} if start is not None else {key: []}
        if check_model_keys("continuation", body, controls, config, problems, "continuation.key"):
            _set_start(key, start, config["model"], problems)
    if len(problems) > before:
        return None
    return BranchSpec(
        key=key,
        start=start,
        stop=stop,
        step=step,
        max_points=counts["max_points"],
        direction=sign,
        max_step=max_step if max_step is not None else 4 * step,
        eigenvalues=counts["eigenvalues"],
        tol=numbers.get("tol", DEFAULTS["tol"]),
        subspace=subspace,
    )


def _set_start(key: str, start: float | None, model: dict[str, Any], problems: list[str]) -> None:
    """The model section takes ``start`` as the key's value."""
    _, section, name = key.split(".")
    if start is None or not isinstance(model.get(section), dict):
        return
    given_value = model[section].get(name)
    if given_value is not None and not (is_number(given_value) and float(given_value) == start):
        problems.append(
            f"{key}: {given_value!r} differs from continuation.start {start!r}; leave it out "
            "(the continuation sets it)"
        )
        return
    model[section] = {**model[section], name: start}
