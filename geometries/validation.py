"""Checks of geometry parameters that name the parameter, its value and what is valid."""

from __future__ import annotations

import copy
import difflib
import math
import numbers
from collections.abc import Iterable, Mapping
from typing import Any


def real_number(owner: str, name: str, value: Any, expected: str = "a finite number") -> float:
    """``value`` as a finite float, or a ValueError saying why not. Numbers only: a string
    or a boolean is not read as one (``true`` is not a length, ``"5"`` is text)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        msg = f"{owner}: {name}={value!r} is not a number; expected {expected}"
        raise ValueError(msg)
    number = float(value)
    if not math.isfinite(number):
        msg = f"{owner}: {name}={value!r} is invalid; expected {expected}"
        raise ValueError(msg)
    return number


def checked_number(
    problems: list[str],
    key: str,
    value: Any,
    *,
    positive: bool = False,
    minimum: float | None = None,
    allow_inf: bool = False,
) -> float | None:
    """``value`` as a float, or None with the problem (naming ``key``, the value and what
    is valid) appended to ``problems``: the check of a number in a scene section."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        problems.append(f"{key}: {value!r} is not a number")
        return None
    number = float(value)
    if math.isnan(number) or (math.isinf(number) and not allow_inf):
        problems.append(f"{key}: {value!r} is not a finite number")
        return None
    if positive and number <= 0:
        problems.append(f"{key}: {value!r} must be > 0")
        return None
    if minimum is not None and number < minimum:
        problems.append(f"{key}: {value!r} must be >= {minimum}")
        return None
    return number


LENGTHS = (1e-6, 1e12)
"""The lengths a geometry may have, in units of the film thickness h: beyond them the
metric (R², R⁴), the Laplacian's eigenvalues l(l+1)/R² and the areas over- or underflow
float64 (a sphere of radius 1e160 h fails in the resolution check with an OverflowError;
the seed's surfaces are 10 to 10³ h)."""


def positive_length(owner: str, name: str, value: Any) -> float:
    """``value`` as a float within :data:`LENGTHS`, or a ValueError saying why not."""
    low, high = LENGTHS
    expected = f"a length from {low:g} to {high:g} (in units of the film thickness h)"
    number = real_number(owner, name, value, "a finite length > 0")
    if number <= 0:
        raise ValueError(f"{owner}: {name}={value!r} is invalid; expected a finite length > 0")
    if not low <= number <= high:
        raise ValueError(f"{owner}: {name}={value!r} is invalid; expected {expected}")
    return number


REGULAR = 1e-6
"""The smallest |a1 × a2| a parametrisation may have away from its poles, relative to its
largest (on pole surfaces both divided by sin θ2, which vanishes at the poles by design):
below it the metric is singular for the operators."""


def check_regular_metric(owner: str, key: str, value: Any, geometry: Any, valid: str) -> None:
    """A ValueError naming ``key=value`` where ``geometry``'s parametrisation is singular
    away from its poles, else nothing: the metric-singularity check of every plugin.

    Singular means |a1 × a2| (= √det a_{αβ}, Eq. 4) nowhere above :data:`REGULAR` of its
    largest value, or the normal a1 × a2 turning over between neighbouring samples (the
    surface folds through a singular line between them). Samples: the centres of a 96 × 96
    grid on the parameter rectangle (pole surfaces: √a / sin θ2, which stays finite at
    regular poles). ``valid`` says, in words, which values are valid.
    """
    import numpy as np

    n = 96
    t1, t2 = geometry.parameter_samples(n)
    a = geometry.tangents(t1, t2)
    cross = np.cross(a[0], a[1], axis=0)
    size = np.linalg.norm(cross, axis=0)
    if geometry.theta2_ends == "poles":
        size = size / np.sin(t2)
    unit = cross / np.where(size > 0, np.linalg.norm(cross, axis=0), 1.0)
    turned = np.zeros(t1.shape, dtype=bool)
    for axis, wrap in ((0, geometry.periodic[0]), (1, geometry.periodic[1])):
        dot = np.sum(unit * np.roll(unit, -1, axis=axis + 1), axis=0)
        if not wrap:
            dot = dot[:, :-1] if axis == 1 else dot[:-1]
            pad = np.ones((1, n)) if axis == 0 else np.ones((n, 1))
            dot = np.concatenate([dot, pad], axis=axis)
        turned |= dot < 0
    low = size <= REGULAR * np.max(size)
    bad = ~np.isfinite(size) | low | turned
    if not np.any(bad):
        return
    k = np.unravel_index(int(np.argmax(bad)), bad.shape)
    where = f"(theta1, theta2) = ({t1[k]:.4g}, {t2[k]:.4g})"
    problem = (
        "the normal a1 x a2 turns over there (the surface folds through a singular line)"
        if turned[k] and not low[k]
        else f"|a1 x a2| = {float(size[k]):.3g} there (up to {float(np.max(size)):.3g} elsewhere)"
    )
    msg = (
        f"{owner}: {key}={value!r} makes the parametrisation singular away from the poles, "
        f"near {where}: {problem}; the metric a_{{alpha beta}} is not invertible there; "
        f"expected {valid}"
    )
    raise ValueError(msg)


def did_you_mean(name: Any, valid: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest valid name, or "" (every unknown-name
    message of the geometries and the sandbox ends this way)."""
    close = difflib.get_close_matches(str(name), list(valid), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def unknown_key(key: Any, where: str, valid: Iterable[str]) -> str:
    """The message for an unknown key ``where + key``: the valid keys and a did-you-mean."""
    valid = list(valid)
    return f"{where}{key}: unknown key; valid keys are {sorted(valid)}{did_you_mean(key, valid)}"


def merged_with_defaults(
    given: Mapping[str, Any], defaults: Mapping[str, Any], where: str, problems: list[str]
) -> dict[str, Any]:
    """``defaults`` (copied) updated with the known keys of ``given``; an unknown key adds
    its :func:`unknown_key` message (prefix ``where``) to ``problems``."""
    for key in given:
        if key not in defaults:
            problems.append(unknown_key(key, where, list(defaults)))
    merged = copy.deepcopy(dict(defaults))
    merged.update({k: v for k, v in given.items() if k in defaults})
    return merged
