"""Model coefficients declared once: names, defaults, units, valid ranges, documentation.

A model's coefficients are a frozen, keyword-only dataclass derived from
:class:`Coefficients`, each field made with :func:`coefficient`. That one declaration is
what the model's constructor checks, what scene validation reports against (every
problem of a ``model.coefficients`` mapping at once, each naming the key, the value and
what is valid), what ``sandbox info`` lists and what a result file records::

    @dataclass(frozen=True, kw_only=True)
    class MyCoefficients(Coefficients):
        gamma2: float = coefficient(1 / 12, "coefficient of −Δ²u", greater_than=0.0)

:class:`TableI` is the material route of the seed (Table I): κ, η, ν, c1, Σe give the
coefficients of Eqs. (43)/(64) through :func:`sandbox.theory.table1`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from geometries.validation import real_number, unknown_key
from sandbox import theory

REQUIRED = dataclasses.MISSING
"""Default of a coefficient that has none (a scene must give it)."""


def coefficient(
    default: Any = REQUIRED,
    doc: str = "",
    *,
    units: str = "1",
    greater_than: float | None = None,
    at_least: float | None = None,
    at_most: float | None = None,
    why: str = "",
) -> Any:
    """A dataclass field for a real coefficient with its documentation and valid range.

    Args:
        default: the value where a scene does not give one (:data:`REQUIRED`: none).
        doc: what the coefficient is (shown by ``sandbox info``).
        units: its units (lengths in h, times in τ_h).
        greater_than, at_least, at_most: the valid range (open below, closed below,
            closed above).
        why: why values outside the range are refused (part of the error message).
    """
    metadata = {
        "doc": doc,
        "units": units,
        "greater_than": greater_than,
        "at_least": at_least,
        "at_most": at_most,
        "why": why,
    }
    return dataclasses.field(default=default, metadata=metadata)


def _valid_range(meta: Mapping[str, Any]) -> str:
    parts = []
    if meta["greater_than"] is not None:
        parts.append(f"> {meta['greater_than']:g}")
    if meta["at_least"] is not None:
        parts.append(f">= {meta['at_least']:g}")
    if meta["at_most"] is not None:
        parts.append(f"<= {meta['at_most']:g}")
    return " and ".join(parts) if parts else "any finite number"


@dataclass(frozen=True, kw_only=True)
class Coefficients:
    """Base of the coefficient declarations: values checked at construction."""

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for field in dataclasses.fields(self):
            value = real_number(owner, field.name, getattr(self, field.name))
            problem = self._range_problem(field, value)
            if problem:
                raise ValueError(f"{owner}: {field.name}={value!r} is invalid; {problem}")
            object.__setattr__(self, field.name, value)

    @staticmethod
    def _range_problem(field: dataclasses.Field, value: float) -> str | None:
        meta = field.metadata
        ok = (
            (meta.get("greater_than") is None or value > meta["greater_than"])
            and (meta.get("at_least") is None or value >= meta["at_least"])
            and (meta.get("at_most") is None or value <= meta["at_most"])
        )
        if ok:
            return None
        why = f" ({meta['why']})" if meta.get("why") else ""
        return f"it must be {_valid_range(meta)}{why}"

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The coefficient names, in the canonical order of the declaration."""
        return tuple(field.name for field in dataclasses.fields(cls))

    @classmethod
    def describe(cls) -> list[str]:
        """One line per coefficient: name, default, units, valid range, meaning."""
        lines = []
        for field in dataclasses.fields(cls):
            meta = field.metadata
            default = "required" if field.default is REQUIRED else f"[{field.default:g}]"
            lines.append(
                f"{field.name} {default} ({meta.get('units', '1')}; {_valid_range(meta)}): "
                f"{meta.get('doc', '')}"
            )
        return lines

    @classmethod
    def from_mapping(cls, values: Any, key: str, problems: list[str]) -> Coefficients | None:
        """The coefficients of a scene mapping, or None with every problem appended to
        ``problems`` (unknown keys with a did-you-mean, missing and invalid values, each
        named ``key.name``)."""
        names = cls.names()
        if not isinstance(values, Mapping):
            problems.append(f"{key}: expected a mapping of {sorted(names)}, got {values!r}")
            return None
        found = len(problems)
        for name in values:
            if name not in names:
                problems.append(unknown_key(name, f"{key}.", names))
        given: dict[str, float] = {}
        for field in dataclasses.fields(cls):
            if field.name not in values:
                if field.default is REQUIRED:
                    problems.append(f"{key}.{field.name}: required, but missing")
                continue
            value = values[field.name]
            try:
                number = real_number(key, field.name, value)
            except ValueError:
                problems.append(f"{key}.{field.name}: {value!r} is not a finite number")
                continue
            problem = cls._range_problem(field, number)
            if problem:
                problems.append(f"{key}.{field.name}: {value!r} is invalid; {problem}")
                continue
            given[field.name] = number
        if len(problems) > found:
            return None
        try:
            return cls(**given)
        except ValueError as err:  # a check across coefficients (none today)
            problems.append(f"{key}: {err}")
            return None

    def as_dict(self) -> dict[str, float]:
        """The coefficients by name, in the canonical order."""
        return {name: getattr(self, name) for name in self.names()}


@dataclass(frozen=True, kw_only=True)
class TableI(Coefficients):
    """The material route of Table I: coefficients of Eqs. (43)/(64) from the film and
    the substrate (κ = h/R, η = 3Es/Ef; lengths in units of h)."""

    kappa: float = coefficient(doc="curvature h/R", greater_than=0.0)
    eta: float = coefficient(doc="stiffness ratio 3Es/Ef", greater_than=0.0)
    nu: float = coefficient(
        0.5, "Poisson ratio of the film", greater_than=-1.0, at_most=0.5, why="a Poisson ratio"
    )
    c1: float = coefficient(
        theory.C1, "fit constant c1 of the cubic term (Eq. 77)", greater_than=0.0
    )
    sigma_e: float = coefficient(doc="excess stress Σe")

    SEVEN: ClassVar[tuple[str, ...]] = ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")

    def coefficients(self) -> dict[str, float]:
        """γ0, γ2, a, b, c, Γ1, Γ2 of Table I (ValueError where they are not finite)."""
        try:
            table = theory.table1(self.kappa, self.eta, self.nu, self.c1, self.sigma_e)
        except (ArithmeticError, ValueError) as err:
            raise ValueError(f"Table I cannot be evaluated for {self.as_dict()}: {err}") from None
        values = {name: float(table[name]) for name in self.SEVEN}
        bad = sorted(name for name, value in values.items() if not math.isfinite(value))
        if bad:
            raise ValueError(f"Table I gives non-finite {bad} for {self.as_dict()}")
        return values
