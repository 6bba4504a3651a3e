"""Value lists in scene and sweep files: a YAML list, or ``{linspace: [a, b, n]}`` /
``{logspace: [a, b, n]}`` (numpy's, rounded to :data:`DIGITS` significant digits).

Shared by sweeps (``vary``, :mod:`sandbox.sweep.spec`) and protocols
(``protocol.continuation.values``, :mod:`sandbox.protocol`).
"""

from __future__ import annotations

import math
from typing import Any

RANGES = ("linspace", "logspace")
"""Generated value lists: ``{linspace: [a, b, n]}``, ``{logspace: [a, b, n]}`` (numpy)."""
DIGITS = 12
"""Significant digits kept of generated values: linspace gives 0.6, not 0.6000000000000001,
so that coordinates read well and file names stay the same when values are added."""
FORMS = "a list of values, or {linspace: [a, b, n]} / {logspace: [a, b, n]}"
"""What a value list may be, in words (for messages)."""
MAX_GENERATED = 1_000_000
"""Most values a generated range may have (n): more than any sweep or continuation may
use, and refused before numpy allocates them."""


def is_number(value: Any) -> bool:
    """A YAML number (int or float, not bool)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def is_range(spec: Any) -> bool:
    """Whether ``spec`` is a ``{linspace: ...}`` / ``{logspace: ...}`` form."""
    return isinstance(spec, dict) and len(spec) == 1 and next(iter(spec)) in RANGES


def _finite(value: Any) -> float | None:
    """``value`` as a finite float, or None (not a number, infinite, NaN, or an integer
    beyond the floats: numpy would take 2**64 as an object, not a number)."""
    if not is_number(value):
        return None
    try:
        number = float(value)
    except OverflowError:
        return None
    return number if math.isfinite(number) else None


def value_list(where: str, spec: Any, problems: list[str]) -> list[Any] | None:
    """The values of ``spec``: a non-empty list as given, or a generated range; None with
    a problem naming ``where``, the value and the valid forms."""
    if is_range(spec):
        form, args = next(iter(spec.items()))
        ends = [_finite(a) for a in args[:2]] if isinstance(args, list) else []
        if (
            not isinstance(args, list)
            or len(args) != 3
            or None in ends
            or isinstance(args[2], bool)
            or not isinstance(args[2], int)
            or not 1 <= args[2] <= MAX_GENERATED
        ):
            problems.append(
                f"{where}: {{{form}: {args!r}}} must be {{{form}: [a, b, n]}} with finite "
                f"numbers a, b and an integer n from 1 to {MAX_GENERATED}"
            )
            return None
        import numpy as np

        generate = np.linspace if form == "linspace" else np.logspace
        with np.errstate(over="ignore"):
            values = [float(f"{v:.{DIGITS}g}") for v in generate(*ends, args[2])]
        if not all(math.isfinite(v) for v in values):
            problems.append(
                f"{where}: {{{form}: {args!r}}} gives values beyond the largest float "
                "(10**308); give smaller exponents"
            )
            return None
        return values
    if not isinstance(spec, list):
        problems.append(f"{where}: {spec!r} is not valid; give {FORMS}")
        return None
    if not spec:
        problems.append(f"{where}: [] is empty; give at least one value")
        return None
    return list(spec)
