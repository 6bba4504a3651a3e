"""What :func:`~.classify.classify` returns: the class and every measure it rests on."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

__all__ = ["PATTERNS", "PatternReport"]

PATTERNS: tuple[str, str, str, str] = ("flat", "hexagons", "labyrinths", "mixed")
"""The classes :func:`~.classify.classify` returns."""


@dataclass
class PatternReport:
    """Class and measures of one pattern (see :mod:`sandbox.patterns` for the measures).

    Scalars are NaN where a measure is undefined (e.g. no dimples). Arrays (positions in
    R³, coordination numbers) cover the dimples in the region only.
    """

    pattern: str
    reason: str
    area: float
    amplitude: float
    mean: float
    std: float
    skewness: float
    spot_sign: int
    # the measures below default to "undefined" (a flat field has none of them)
    wavenumber: float = math.nan
    wavelength: float = math.nan
    euler_characteristic: float = 0
    n_components: int = 0
    euler_density: float = math.nan
    elongation: float = math.nan
    n_dimples: int = 0
    n_isolated: int = 0
    six_fold_fraction: float = math.nan
    six_fold_relative: float = math.nan
    required_charge: float = 0.0
    defect_charge: int = 0
    n_defects: int = 0
    spacing: float = math.nan
    hex_area_fraction: float = 0.0
    hex_area_relative: float = 0.0
    coordination_counts: dict[int, int] = field(default_factory=dict)
    dimple_positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    dimple_theta: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    """(θ1, θ2) of the dimples (NaN on a mesh, which has no coordinates)."""
    dimple_vertices: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    """The vertex of each dimple on a mesh (empty on grids)."""
    coordination: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)

    def as_dict(self) -> dict[str, Any]:
        """Scalar measures (and the coordination histogram) as a plain dict."""
        data = asdict(self)
        for key in ("dimple_positions", "dimple_theta", "dimple_vertices", "coordination"):
            data.pop(key)
        return data
