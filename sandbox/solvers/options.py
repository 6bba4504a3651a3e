"""The ``solver`` section of a scene as one typed record: :class:`SolverOptions`.

Every option is one field: its default is the scene's default (``sandbox.config.SCHEMA``
is made from the fields), its ``check`` (field metadata) turns a scene value into the
option or names what is wrong, and its ``solver`` metadata says whether it is passed to
the stiff solver (:meth:`SolverOptions.solver_kwargs`) or used by the runner (the
scheme's name, the first dt, the threads, what a large time error does). A new solver
option is one field here and its meaning in docs/_data/scene_keys.yaml (the
scene-key table of docs/guide/scenes.md; the docs build fails without it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

from geometries.operators.threads import resolve
from geometries.validation import checked_number, did_you_mean

from .shift import parse_stabilization

ACCURACY_KEYS = {"tol": 1e-3, "action": "warn"}
"""Defaults of ``solver.accuracy``: the tolerance on the run's estimated relative time
error (:mod:`sandbox.solvers.accuracy`) and what exceeding it does."""
ACCURACY_ACTIONS = ("warn", "error", "off")


def _positive(key: str, value: Any, problems: list[str]) -> float | None:
    return checked_number(problems, key, value, positive=True)


def _positive_or_inf(key: str, value: Any, problems: list[str]) -> float | None:
    return checked_number(problems, key, value, positive=True, allow_inf=True)


ADAPTIVE_FLOOR = 100.0
"""The first adaptive step, and the largest (dt_max), must be at least this many times the
solvers' dt_min: from dt = 1e-17 (or with dt_max = 1e-17) a run stays at its first frame
(and never polls SIGTERM), and from dt = dt_min it ends a frame short of t_end."""


def adaptive_dt_min() -> float:
    """The smallest adaptive step: the stiff solvers' ``dt_min``
    (:class:`sandbox.solvers.base.StiffSolver`)."""
    import inspect

    from .base import StiffSolver

    return float(inspect.signature(StiffSolver.__init__).parameters["dt_min"].default)


AMPLITUDE_LIMIT = 1e50
"""The largest solver.max_amplitude: the models' cubic terms (u³, u |∇u|²) and the energy's
quartic ones (c u⁴/4, u² |∇u|², over areas up to (10¹² h)² and wavenumbers up to
2¹⁶ points per 10⁻⁶ h: below 1e250) of a state within it stay finite in float64. 1e300
overflows to inf in the first step; at 1e100 u⁴ does (a run from 1e99 ended with exit 0
and an energy of inf in every frame)."""


def _amplitude(key: str, value: Any, problems: list[str]) -> float | None:
    number = checked_number(problems, key, value, positive=True)
    if number is not None and number > AMPLITUDE_LIMIT:
        problems.append(
            f"{key}: {value!r} is above {AMPLITUDE_LIMIT:g}, where the cubic terms of the "
            f"models and the energy overflow float64; give at most {AMPLITUDE_LIMIT:g} "
            "(default 1e6)"
        )
        return None
    return number


def _flag(key: str, value: Any, problems: list[str]) -> bool | None:
    if not isinstance(value, bool):
        problems.append(f"{key}: {value!r} must be true or false")
        return None
    return value


def _one_of(key: str, value: Any, choices, what: str, problems: list[str]) -> str | None:
    """``value`` if it is one of ``choices``, else None and the problem (with the choices
    and the nearest name)."""
    if not isinstance(value, str) or value not in choices:
        problems.append(
            f"{key}: {value!r} is not {what}; choose one of {list(choices)}"
            f"{did_you_mean(value, choices)}"
        )
        return None
    return value


def _name(key: str, value: Any, problems: list[str]) -> str | None:
    from . import registered

    return _one_of(key, value, sorted(registered()), "a solver", problems)


def _accepted_by(parse: Any) -> Any:
    """The check of an option whose parser raises ValueError with the reason."""

    def check(key: str, value: Any, problems: list[str]) -> Any:
        try:
            parse(value)
        except ValueError as error:
            problems.append(f"{key}: {error}")
            return None
        return value

    return check


# 'auto', 'off', or [s0, s1] with s0, s1 ≥ 0 (the shift S = s0 − s1Δ of the split)
_stabilization = _accepted_by(parse_stabilization)
# a positive integer, or 'auto' (every core of the machine the run runs on)
_threads = _accepted_by(resolve)


PRECONDITIONER_CHOICES = ("auto", "axisymmetric", "factorised", "amg")
"""``solver.preconditioner``: 'auto' and :data:`sandbox.solvers.krylov.PRECONDITIONERS`
(named here so that round 1 of the checks imports no scipy; a test keeps them equal)."""


def _preconditioner(key: str, value: Any, problems: list[str]) -> str | None:
    return _one_of(key, value, PRECONDITIONER_CHOICES, "valid", problems)


def _accuracy(key: str, value: Any, problems: list[str]) -> dict[str, Any] | None:
    """{tol: > 0, action: warn | error | off} (defaults filled in before)."""
    if not isinstance(value, dict):
        problems.append(
            f"{key}: {value!r} must be a mapping {{tol: 1e-3, action: warn}} "
            f"(action one of {list(ACCURACY_ACTIONS)})"
        )
        return None
    found = len(problems)
    _positive(f"{key}.tol", value["tol"], problems)
    if value["action"] not in ACCURACY_ACTIONS:
        problems.append(
            f"{key}.action: {value['action']!r} is not valid; choose one of "
            f"{list(ACCURACY_ACTIONS)}{did_you_mean(value['action'], ACCURACY_ACTIONS)}"
        )
    return dict(value) if len(problems) == found else None


def _checked(check: Any, *, solver: bool) -> dict[str, Any]:
    """The metadata of a :class:`SolverOptions` field: its ``check(key, value, problems)``
    (the value, or None with the problems appended) and whether the solver takes it as
    a keyword argument."""
    return {"check": check, "solver": solver}


@dataclass(frozen=True)
class SolverOptions:
    """The checked ``solver`` section of a scene (docs/guide/scenes.md).

    Fields passed to the solver (``solver=True``) are its keyword arguments
    (:class:`~sandbox.solvers.base.StiffSolver`); the others the runner uses."""

    name: str = field(default="etdrk2", metadata=_checked(_name, solver=False))
    """The scheme, by its registered name (:func:`sandbox.solvers.registered`)."""
    dt: float = field(default=1.0, metadata=_checked(_positive, solver=False))
    """The time step (the first one where ``adaptive``)."""
    adaptive: bool = field(default=False, metadata=_checked(_flag, solver=True))
    """dt from the scheme's embedded error estimate."""
    rtol: float = field(default=1e-4, metadata=_checked(_positive, solver=True))
    atol: float = field(default=1e-8, metadata=_checked(_positive, solver=True))
    dt_max: float = field(default=math.inf, metadata=_checked(_positive_or_inf, solver=True))
    max_amplitude: float = field(default=1e6, metadata=_checked(_amplitude, solver=True))
    """max |u| beyond which a run counts as blown up."""
    stabilization: Any = field(default="auto", metadata=_checked(_stabilization, solver=True))
    threads: Any = field(default="auto", metadata=_checked(_threads, solver=False))
    accuracy: Any = field(default=None, metadata=_checked(_accuracy, solver=False))
    """{tol, action}: what a time error above tol does (None: ACCURACY_KEYS)."""
    preconditioner: str = field(default="auto", metadata=_checked(_preconditioner, solver=True))
    """CG's preconditioner where the implicit solves run by CG (sandbox.solvers.krylov):
    auto (axisymmetric on (θ1, θ2) grids, factorised on meshes), axisymmetric,
    factorised or amg (the amg extra)."""

    @classmethod
    def defaults(cls) -> dict[str, Any]:
        """The scene defaults of the ``solver`` section, in the fields' order."""
        return {option.name: option.default for option in fields(cls)}

    @classmethod
    def check_keys(cls, section: dict[str, Any], problems: list[str]) -> None:
        """Round 1 of the section's checks (:func:`sandbox.scene.check_sections`): every
        option's own check but the name's, which loads the registered solvers (py-pde);
        :meth:`from_section` (round 2) checks the name and the adaptive steps too."""
        for option in fields(cls):
            if option.name != "name":
                option.metadata["check"](f"solver.{option.name}", section[option.name], problems)

    @classmethod
    def from_section(cls, section: dict[str, Any], problems: list[str]) -> SolverOptions | None:
        """The options of a ``solver`` section completed with its defaults, or None with
        every problem appended to ``problems`` (each naming its ``solver.`` key)."""
        values, found = {}, []
        for option in fields(cls):
            check = option.metadata["check"]
            value = check(f"solver.{option.name}", section[option.name], found)
            if value is not None:
                values[option.name] = value
        if values.get("name") and values.get("adaptive") is True:
            adaptive = cls._adaptive_problem(values["name"])
            if adaptive:
                found.append(adaptive)
        if values.get("adaptive") is True and values.get("dt") is not None:
            floor = ADAPTIVE_FLOOR * adaptive_dt_min()
            if values["dt"] < floor:
                found.append(
                    f"solver.dt: {section['dt']!r} is below {floor:g}, the smallest first "
                    f"adaptive step ({ADAPTIVE_FLOOR:g} × the solvers' dt_min "
                    f"{adaptive_dt_min():g}, room for the controller to halve it); give dt >= "
                    f"{floor:g}: the steps adapt from there"
                )
        if values.get("adaptive") is True and values.get("dt_max") is not None:
            floor = ADAPTIVE_FLOOR * adaptive_dt_min()
            if values["dt_max"] < floor:  # it caps every step, the first one included
                found.append(
                    f"solver.dt_max: {section['dt_max']!r} is below {floor:g}, the smallest "
                    f"adaptive step ({ADAPTIVE_FLOOR:g} × the solvers' dt_min "
                    f"{adaptive_dt_min():g}); give dt_max >= {floor:g}, or leave it out (no "
                    "upper bound)"
                )
        problems.extend(found)
        return None if found else cls(**values)

    @staticmethod
    def _adaptive_problem(name: str) -> str | None:
        from . import registered

        solvers = registered()
        if solvers[name].supports_adaptive:
            return None
        adaptive = sorted(n for n, c in solvers.items() if c.supports_adaptive)
        return f"solver.adaptive: {name!r} has no error estimate; adaptive solvers: {adaptive}"

    def solver_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of the solver (``adaptive`` only where it is on)."""
        kwargs = {o.name: getattr(self, o.name) for o in fields(self) if o.metadata["solver"]}
        if not kwargs["adaptive"]:
            del kwargs["adaptive"]
        return kwargs
