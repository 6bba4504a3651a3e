"""Checks of geometry parameters that name the parameter, its value and what is valid."""

from __future__ import annotations

import math
from typing import Any


def positive_length(owner: str, name: str, value: Any) -> float:
    """``value`` as a float that is finite and > 0, or a ValueError saying why not."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        msg = f"{owner}: {name}={value!r} is not a number; expected a length > 0"
        raise ValueError(msg) from None
    if not math.isfinite(number) or number <= 0:
        msg = f"{owner}: {name}={value!r} is invalid; expected a finite length > 0"
        raise ValueError(msg)
    return number
