"""Checks of model coefficients: real, finite numbers, with errors that name the parameter.

Every model constructor passes its coefficients through :func:`real_coefficient`, so a
scene file with ``gamma0: "abc"`` or ``c: .nan`` fails at construction with a message
that names the coefficient and its value, not later inside a solver.
"""

from __future__ import annotations

import math
import numbers
from typing import Any


def real_coefficient(owner: str, name: str, value: Any) -> float:
    """``value`` as a Python float, or a ValueError naming ``name`` and ``value``.

    Accepted are real numbers (int, float, numpy integer and floating scalars); bools,
    strings, complex numbers and None are rejected, and so are NaN and ±inf.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        msg = f"{owner}: {name}={value!r} is not a real number"
        raise ValueError(msg)
    number = float(value)
    if not math.isfinite(number):
        msg = f"{owner}: {name}={value!r} is not finite; expected a finite real number"
        raise ValueError(msg)
    return number


def require_positive_gamma2(owner: str, value: float) -> None:
    """γ2 ≤ 0 leaves short wavelengths undamped: the equation is ill-posed."""
    if value <= 0:
        msg = (
            f"{owner}: gamma2={value!r} is invalid; gamma2 must be > 0 (with gamma2 <= 0 "
            "the equation is ill-posed: nothing damps short wavelengths)"
        )
        raise ValueError(msg)
