"""py-pde grids for parametrised surfaces, and their operators in py-pde's registry.

:class:`SurfaceGrid` is a :class:`pde.grids.base.GridBase` on the parameter rectangle
of a :class:`~geometries.base.Geometry`, with cell-centred points, cell volumes so that
``field.integral`` is ∫ dω, and an operator family (spectral or finite volume) that does
the calculus. Registered py-pde operators (numpy and numba backends):

==================================  ===========================================  ======
name                                 meaning                                      rank
==================================  ===========================================  ======
``laplace``                          Laplace–Beltrami Δu (Eq. 10)                 0 → 0
``bilaplace``                        Δ²u                                          0 → 0
``gradient``                         ∇u, orthonormal frame                        0 → 1
``gradient_squared``                 (∇u)²                                        0 → 0
``divergence``                       ∇·V, orthonormal frame                       1 → 0
``curvature_gradient``               b^{αβ} ∂_β u                                 0 → 1
``curvature_gradient_squared``       b^{αβ} ∂_α u ∂_β u                           0 → 0
``curvature_laplace``                ∇_β(b^{αβ} ∇_α u)                            0 → 0
``third_form_gradient``              c^{αβ} ∂_β u                                 0 → 1
``third_form_gradient_squared``      c^{αβ} ∂_α u ∂_β u                           0 → 0
``third_form_laplace``               ∇_β(c^{αβ} ∇_α u)                            0 → 0
==================================  ===========================================  ======

Weighted forms such as ∇·(f∇u) need two fields and live on the family:
``grid.operators.divergence_form(u, tensor, weight=f)``.

Sphere and torus are closed: the operators handle periodicity and poles themselves and
ignore ghost cells, so ``bc=None`` and py-pde's ``"auto_periodic_neumann"`` agree.

py-pde compares grids, and caches compiled operators, by class, shape, bounds and
periodicity only; here equality and the cache key also include the geometry's
parameters and the operator method, so spheres of different radii never share
operators.
"""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any

import numba as nb
import numpy as np
from pde.backends.numba.backend import NumbaBackend
from pde.backends.numpy.backend import NumpyBackend
from pde.grids.base import GridBase
from pde.grids.coordinates.base import CoordinatesBase

from .operators.base import OperatorFamily

if TYPE_CHECKING:
    from collections.abc import Callable

    from .base import Geometry

METHODS = ("spectral", "fd")


class SurfaceCoordinates(CoordinatesBase):
    """The intrinsic coordinates (θ1, θ2) of a surface; Cartesian points lie in R³."""

    dim = 2

    def __init__(self, geometry: Geometry):
        self.geometry = geometry
        self.axes = list(geometry.axes)
        self.coordinate_limits = list(geometry.axes_bounds)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, SurfaceCoordinates) and self.geometry == other.geometry

    def __hash__(self) -> int:
        return hash(self.geometry)

    def _pos_to_cart(self, points: np.ndarray) -> np.ndarray:
        return np.moveaxis(self.geometry.embedding(points[..., 0], points[..., 1]), 0, -1)

    def _scale_factors(self, points: np.ndarray) -> np.ndarray:
        metric = self.geometry.metric(points[..., 0], points[..., 1])
        return np.sqrt(np.array([metric[0, 0], metric[1, 1]]))

    def _volume_factor(self, points: np.ndarray) -> np.ndarray:
        return self.geometry.sqrt_det_metric(points[..., 0], points[..., 1])


class SurfaceGrid(GridBase):
    """Cell-centred (θ1, θ2) grid on a surface, shape ``(n_theta1, n_theta2)``.

    Args:
        geometry: the surface.
        shape: cells along θ1 and θ2.
        method: 'spectral' (the surface's spectral basis) or 'fd' (finite volume).
    """

    cell_volume_data = None

    def __init__(self, geometry: Geometry, shape: tuple[int, int], method: str = "spectral"):
        if method not in METHODS:
            msg = f"method={method!r} is not valid; choose one of {list(METHODS)}"
            raise ValueError(msg)
        try:
            shape = tuple(int(n) for n in shape)
        except TypeError:
            shape = ()
        if len(shape) != 2 or min(shape) < 2:
            msg = f"shape={shape!r} must be two cell counts >= 2 (n_theta1, n_theta2)"
            raise ValueError(msg)
        self.geometry = geometry
        self.method = method
        self.c = SurfaceCoordinates(geometry)
        self._shape = shape
        self._periodic = list(geometry.periodic)
        self._axes_bounds = tuple(tuple(float(v) for v in b) for b in geometry.axes_bounds)
        spacing = [(hi - lo) / n for (lo, hi), n in zip(self._axes_bounds, shape, strict=True)]
        self._discretization = np.array(spacing)
        self._axes_coords = tuple(
            lo + (np.arange(n) + 0.5) * d
            for (lo, _), n, d in zip(self._axes_bounds, shape, spacing, strict=True)
        )
        super().__init__()
        self._operators: OperatorFamily | None = None
        if method == "spectral":
            self._family = geometry.spectral_family()
            if self._family is None:
                msg = (
                    f"{geometry!r} has no spectral basis; use method='fd' "
                    "(finite volumes work on every surface)"
                )
                raise ValueError(msg)
        else:
            from .operators.finite_volume import FiniteVolumeOperators

            self._family = FiniteVolumeOperators

    # --- the operator family, made on first use -----------------------------------------
    @property
    def operators(self) -> OperatorFamily:
        """The discrete operators of this grid (built on first use)."""
        if self._operators is None:
            self._operators = self._family(self.geometry, self._axes_coords)
        return self._operators

    @property
    def cell_volumes(self) -> np.ndarray:  # type: ignore[override]
        """Area of each cell: the family's quadrature weights for ∫ dω."""
        return self.operators.cell_volumes()

    @property
    def volume(self) -> float:
        """Total surface area."""
        return float(self.cell_volumes.sum())

    # --- identity and serialisation -----------------------------------------------------
    @property
    def state(self) -> dict[str, Any]:
        return {
            "geometry": self.geometry.description,
            "shape": list(self.shape),
            "method": self.method,
        }

    @classmethod
    def from_state(cls, state: str | dict[str, Any]) -> SurfaceGrid:  # type: ignore[override]
        from .registry import get

        if isinstance(state, str):
            state = json.loads(state)
        state = dict(state)
        state.pop("class", None)
        return get(**state["geometry"]).make_grid(tuple(state["shape"]), method=state["method"])

    def copy(self) -> SurfaceGrid:
        return SurfaceGrid(self.geometry, self.shape, self.method)

    __copy__ = copy

    def __reduce__(self) -> tuple[Any, ...]:
        return (SurfaceGrid, (self.geometry, self.shape, self.method))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SurfaceGrid):
            return NotImplemented
        return (
            self.geometry == other.geometry
            and self.shape == other.shape
            and self.method == other.method
        )

    __hash__ = None  # type: ignore[assignment]  # mutable caches; use _cache_hash

    def _cache_hash(self) -> int:
        return hash((type(self).__name__, self.geometry, self.shape, self.method))

    def compatible_with(self, other: GridBase) -> bool:
        return (
            isinstance(other, SurfaceGrid)
            and self.geometry == other.geometry
            and self.shape == other.shape
        )

    # --- plotting -------------------------------------------------------------------------
    def get_image_data(self, data: np.ndarray) -> dict[str, Any]:
        """The data on the (θ1, θ2) rectangle, for py-pde's image plots."""
        if data.shape[-2:] != self.shape:
            msg = f"data of shape {data.shape} does not fit grid shape {self.shape}"
            raise ValueError(msg)
        return {
            "data": data,
            "x": self.axes_coords[0],
            "y": self.axes_coords[1],
            "extent": [*self.axes_bounds[0], *self.axes_bounds[1]],
            "label_x": self.axes[0],
            "label_y": self.axes[1],
        }


# --- registration with py-pde ---------------------------------------------------------------
def _valid(arr_full: np.ndarray) -> np.ndarray:
    """Cell values without py-pde's ghost layer (our operators never read ghosts)."""
    return arr_full[..., 1:-1, 1:-1]


_OPERATORS: dict[str, tuple[int, int, Callable[[OperatorFamily, np.ndarray], np.ndarray]]] = {
    "laplace": (0, 0, lambda ops, u: ops.laplace(u)),
    "bilaplace": (0, 0, lambda ops, u: ops.bilaplace(u)),
    "gradient": (0, 1, lambda ops, u: ops.gradient(u)),
    "gradient_squared": (0, 0, lambda ops, u: ops.gradient_squared(u)),
    "divergence": (1, 0, lambda ops, v: ops.divergence(v)),
    "curvature_gradient": (0, 1, lambda ops, u: ops.contracted_gradient(u, "curvature")),
    "curvature_gradient_squared": (0, 0, lambda ops, u: ops.quadratic_form(u, "curvature")),
    "curvature_laplace": (0, 0, lambda ops, u: ops.divergence_form(u, "curvature")),
    "third_form_gradient": (0, 1, lambda ops, u: ops.contracted_gradient(u, "third_form")),
    "third_form_gradient_squared": (0, 0, lambda ops, u: ops.quadratic_form(u, "third_form")),
    "third_form_laplace": (0, 0, lambda ops, u: ops.divergence_form(u, "third_form")),
}


def _numpy_factory(apply: Callable) -> Callable:
    def factory(grid: SurfaceGrid, **kwargs: Any) -> Callable:
        operators = grid.operators

        def operator(arr_full: np.ndarray, out: np.ndarray) -> None:
            out[...] = apply(operators, _valid(arr_full))

        return operator

    return factory


def compiled_shell(function: Callable[[np.ndarray, np.ndarray], None]) -> Callable:
    """A numba-compiled ``(data, out) -> None`` that calls the Python ``function``.

    The families call FFTs and ducc0 from Python; numba-compiled py-pde code (operators,
    steppers) reaches them through ``numba.objmode``, at about 10 µs per call.
    """

    @nb.njit
    def shell(data: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
        with nb.objmode():
            function(data, out)

    return shell


def _numba_factory(apply: Callable) -> Callable:
    numpy_factory = _numpy_factory(apply)

    def factory(grid: SurfaceGrid, **kwargs: Any) -> Callable:
        return compiled_shell(numpy_factory(grid, **kwargs))

    return factory


for _name, (_rank_in, _rank_out, _apply) in _OPERATORS.items():
    NumpyBackend.register_operator(
        SurfaceGrid, _name, _numpy_factory(_apply), rank_in=_rank_in, rank_out=_rank_out
    )
    NumbaBackend.register_operator(
        SurfaceGrid, _name, _numba_factory(_apply), rank_in=_rank_in, rank_out=_rank_out
    )
