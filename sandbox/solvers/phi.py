"""The φ-functions of exponential integrators, evaluated stably.

    φ0(z) = e^z,   φ_{k+1}(z) = (φ_k(z) − 1/k!) / z,   φ_k(0) = 1/k!.

The recurrence cancels catastrophically for small |z|. Following Kassam & Trefethen
(SIAM J. Sci. Comput. 26, 1214, 2005) φ_k is analytic, so for |z| < 1/2 it is the mean
of the closed forms over a circle of radius 1 about z (the contour integral by the
trapezoidal rule, exponentially accurate in the number of points); for |z| ≥ 1/2 the
closed form loses at most a few digits.
"""

from __future__ import annotations

import math

import numpy as np

Array = np.ndarray

CONTOUR_POINTS = 32
SMALL = 0.5


def _closed_form(z: Array, order: int) -> Array:
    """φ_order by the recurrence (accurate away from 0)."""
    value = np.exp(z)
    for k in range(order):
        value = (value - 1.0 / math.factorial(k)) / z
    return value


def phi(z: Array | float, order: int) -> Array:
    """φ_order(z) elementwise for real or complex z."""
    z = np.asarray(z)
    if order == 0:
        return np.exp(z)
    small = np.abs(z) < SMALL
    out = np.empty(z.shape, dtype=np.result_type(z, float))
    with np.errstate(over="ignore"):  # e^z for large positive z is inf, as it should be
        out[~small] = _closed_form(z[~small], order)
    if np.any(small):
        roots = np.exp(2j * np.pi * (np.arange(CONTOUR_POINTS) + 0.5) / CONTOUR_POINTS)
        mean = np.mean(_closed_form(z[small][..., None] + roots, order), axis=-1)
        out[small] = mean if np.iscomplexobj(out) else mean.real  # real z: imaginary parts cancel
    return out
