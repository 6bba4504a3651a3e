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

py-pde's generic field and grid calls, as they behave on a surface grid
(tests/test_pde_contract.py checks each):

- ``grid.get_random_point`` is uniform over the surface *area* (rejection sampling by
  the area element √a), in "grid" (θ1, θ2), "cell" or "cartesian" (Θ ∈ R³) coordinates;
- ``grid.contains_point``: (θ1, θ2) within the domain (periodic axes always, θ2 within
  its bounds, poles included); Cartesian points within ``rtol`` × the surface's size
  (the diagonal of its bounding box) of the surface;
- ``grid.transform(points, "cartesian", ...)`` takes points in R³ and projects them on
  the nearest point of the surface (the foot point);
- ``grid.get_line_data``: a cut along one axis at the middle cell of the other, or the
  area-weighted average over one axis; by default the average over θ1 as a function of
  θ2 (the azimuthal average on surfaces of revolution);
- the fields of :mod:`geometries.fields` (:class:`~geometries.fields.SurfaceScalarField`
  and the vector and tensor ones, which :meth:`SurfaceGrid.field_from_expression` and the
  sandbox make) smooth with the surface heat kernel exp(σ²Δ/2) in the grid's basis
  (:meth:`SurfaceGrid.smooth_field`), interpolate and ``insert`` at the point's
  :meth:`SurfaceGrid.uniform_equivalent`, and parse ``from_expression`` with
  :mod:`geometries.expressions`. py-pde's own classes are left as they are: on a surface
  grid ``pde.ScalarField(grid, u).smooth()`` is py-pde's Gaussian filter in index space
  (θ1, θ2) and ``pde.ScalarField.from_expression`` evaluates its text with sympy.

Layers: this module needs only the geometry object (duck-typed,
:class:`~geometries.operators.base.SurfaceGeometry`) and the operator families below it;
it imports neither :mod:`geometries.base` nor the registry. :meth:`SurfaceGrid.from_state`
rebuilds the geometry through the factory that :mod:`geometries.registry` installs with
:func:`set_geometry_factory` when it is imported.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, Literal

import numba as nb
import numpy as np
from pde.backends.numba.backend import NumbaBackend
from pde.backends.numpy.backend import NumpyBackend
from pde.grids.base import GridBase
from pde.grids.coordinates.base import CoordinatesBase, DimensionError
from pde.tools.plotting import plot_on_axes

from .fields import SurfaceScalarField
from .operators.base import OperatorFamily, SurfaceGeometry

if TYPE_CHECKING:
    from pde.fields.datafield_base import DataFieldBase

METHODS = ("spectral", "fd")
NODES = ("uniform", "gauss_legendre")
"""θ2 points of a grid: cell centres, or the Gauss–Legendre rings of spectral spheres."""
COORDS = ("cartesian", "cell", "grid")

_geometry_factory: list[Callable[..., SurfaceGeometry]] = []


def set_geometry_factory(factory: Callable[..., SurfaceGeometry]) -> None:
    """Install ``factory(kind, **parameters)``, through which grids rebuild their geometry.

    :mod:`geometries.registry` installs :func:`geometries.get` when it is imported (which
    the first use of a name of ``geometries`` does), so :meth:`SurfaceGrid.from_state`
    can find plugin geometries without this module importing the registry above it."""
    _geometry_factory[:] = [factory]


class SurfaceCoordinates(CoordinatesBase):
    """The intrinsic coordinates (θ1, θ2) of a surface; Cartesian points lie in R³."""

    dim = 2

    def __init__(self, geometry: SurfaceGeometry):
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
        nodes: 'uniform' (cell centres along θ2) or a θ2 rule of the spectral family:
            'gauss_legendre' on spheres (ducc0's GL rings). Such a grid's cells are the
            rings of the rule, its cell volumes the rule's weights (so ``integral`` stays
            exact), and py-pde's cell coordinate along θ2 is piecewise linear through the
            rings (ring j at j + ½, the poles at 0 and n_theta2): ``interpolate`` and
            ``insert`` are linear between rings, ``transform`` maps through it.
    """

    cell_volume_data = None

    def __init__(
        self,
        geometry: SurfaceGeometry,
        shape: tuple[int, int],
        method: str = "spectral",
        nodes: str = "uniform",
    ):
        if method not in METHODS:
            msg = f"method={method!r} is not valid; choose one of {list(METHODS)}"
            raise ValueError(msg)
        if nodes not in NODES:
            msg = f"nodes={nodes!r} is not valid; choose one of {list(NODES)}"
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
        self.nodes = nodes
        self.c = SurfaceCoordinates(geometry)
        self._shape = shape
        self._periodic = list(geometry.periodic)
        self._axes_bounds = tuple(tuple(float(v) for v in b) for b in geometry.axes_bounds)
        # py-pde's discretization: the mean spacing (the cell coordinate maps the rest)
        spacing = [(hi - lo) / n for (lo, hi), n in zip(self._axes_bounds, shape, strict=True)]
        self._discretization = np.array(spacing)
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
        if nodes not in self._family.node_kinds:
            msg = (
                f"nodes={nodes!r} is not available with method={method!r} on {geometry!r}; "
                f"it has {list(self._family.node_kinds)}"
            )
            raise ValueError(msg)
        self._axes_coords = tuple(
            lo + (np.arange(n) + 0.5) * d
            for (lo, _), n, d in zip(self._axes_bounds, shape, spacing, strict=True)
        )
        if nodes != "uniform":
            self._axes_coords = (self._axes_coords[0], self._family.theta2_nodes(shape[1], nodes))
        super().__init__()
        self._operators: OperatorFamily | None = None
        self._fallback: OperatorFamily | None = None  # finite volumes, for heat kernels
        self._samples: dict[str, Any] | None = None  # of the surface, for points

    # --- the operator family, made on first use -----------------------------------------
    @property
    def operators(self) -> OperatorFamily:
        """The discrete operators of this grid (built on first use)."""
        if self._operators is None:
            # only families with rules of their own take ``nodes`` (checked in __init__)
            rule = {} if self.nodes == "uniform" else {"nodes": self.nodes}
            self._operators = self._family(self.geometry, self._axes_coords, **rule)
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
        """Geometry, shape, method, and ``nodes`` where they are not uniform (files written
        before the setting existed have uniform nodes)."""
        state = {
            "geometry": self.geometry.description,
            "shape": list(self.shape),
            "method": self.method,
        }
        if self.nodes != "uniform":
            state["nodes"] = self.nodes
        return state

    @classmethod
    def from_state(cls, state: str | dict[str, Any]) -> SurfaceGrid:  # type: ignore[override]
        """The grid of a :attr:`state`; the geometry is rebuilt by the registry's factory
        (:func:`set_geometry_factory`), so plugin geometries come back too."""
        if isinstance(state, str):
            state = json.loads(state)
        state = dict(state)
        state.pop("class", None)
        if not _geometry_factory:
            msg = (
                "no geometry factory is installed to rebuild the grid's geometry; "
                "use a name of geometries first, e.g. geometries.get (its registry "
                "installs it)"
            )
            raise RuntimeError(msg)
        geometry = _geometry_factory[0](**state["geometry"])
        nodes = state.get("nodes", "uniform")
        return SurfaceGrid(geometry, tuple(state["shape"]), state["method"], nodes)

    def copy(self) -> SurfaceGrid:
        return SurfaceGrid(self.geometry, self.shape, self.method, self.nodes)

    __copy__ = copy

    def __reduce__(self) -> tuple[Any, ...]:
        return (SurfaceGrid, (self.geometry, self.shape, self.method, self.nodes))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SurfaceGrid):
            return NotImplemented
        return (
            self.geometry == other.geometry
            and self.shape == other.shape
            and self.method == other.method
            and self.nodes == other.nodes
        )

    __hash__ = None  # type: ignore[assignment]  # mutable caches; use _cache_hash

    def _cache_hash(self) -> int:
        return hash((type(self).__name__, self.geometry, self.shape, self.method, self.nodes))

    def compatible_with(self, other: GridBase) -> bool:
        return (
            isinstance(other, SurfaceGrid)
            and self.geometry == other.geometry
            and self.shape == other.shape
            and self.nodes == other.nodes
        )

    # --- py-pde's cell coordinates --------------------------------------------------------
    @functools.cached_property
    def _theta2_knots(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(θ2, cell coordinate) through which the cell coordinate of a non-uniform θ2 axis
        is linear: the bounds at 0 and n_theta2, ring j at j + ½ (None: uniform)."""
        if self.nodes == "uniform":
            return None
        (lo, hi), n = self.axes_bounds[1], self.shape[1]
        theta = np.concatenate([[lo], self.axes_coords[1], [hi]])
        return theta, np.concatenate([[0.0], np.arange(n) + 0.5, [float(n)]])

    def cell_widths(self, axis: int) -> np.ndarray:
        """The width along ``axis`` (in its coordinate) of the cell of each index: the
        uniform spacing, or on a non-uniform θ2 axis the distance between the midpoints
        of the neighbouring rings (the bounds at the ends)."""
        n = self.shape[axis]
        if axis == 0 or self._theta2_knots is None:
            return np.full(n, self.discretization[axis])
        theta = self._theta2_knots[0]
        faces = np.concatenate([theta[:1], 0.5 * (theta[1:-2] + theta[2:-1]), theta[-1:]])
        return np.diff(faces)

    def cell_edges(self, axis: int) -> np.ndarray:
        """The ``n + 1`` faces of the cells along ``axis`` (in its coordinate): the axis'
        bounds at the ends, the midpoints of neighbouring nodes between (on a uniform axis
        the cell boundaries; on a non-uniform θ2 axis the faces of :meth:`cell_widths`)."""
        coords = np.asarray(self.axes_coords[axis], dtype=float)
        lo, hi = (float(v) for v in self.axes_bounds[axis])
        return np.concatenate([[lo], 0.5 * (coords[:-1] + coords[1:]), [hi]])

    def _cells(self, grid_coords: np.ndarray) -> np.ndarray:
        """py-pde's cell coordinates of points in grid coordinates (θ1, θ2)."""
        lower = np.array(self.axes_bounds)[:, 0]
        cells = (np.asarray(grid_coords, dtype=float) - lower) / self.discretization
        if self._theta2_knots is not None:
            theta, index = self._theta2_knots
            cells[..., 1] = np.interp(grid_coords[..., 1], theta, index)
        return cells

    def _from_cells(self, cells: np.ndarray) -> np.ndarray:
        """Grid coordinates (θ1, θ2) of points in py-pde's cell coordinates."""
        lower = np.array(self.axes_bounds)[:, 0]
        grid_coords = lower + np.asarray(cells, dtype=float) * self.discretization
        if self._theta2_knots is not None:
            theta, index = self._theta2_knots
            grid_coords[..., 1] = np.interp(cells[..., 1], index, theta)
        return grid_coords

    def uniform_equivalent(self, points: np.ndarray) -> np.ndarray:
        """Points in the grid coordinates of the uniform grid with the same cell coordinates:
        what py-pde's interpolation and ``insert`` (which assume uniform cells) must get on
        a non-uniform θ2 axis; unchanged on uniform grids."""
        points = np.asarray(points, dtype=float)
        if self._theta2_knots is None:
            return points
        lower = np.array(self.axes_bounds)[:, 0]
        return lower + self._cells(points) * self.discretization

    # --- plotting -------------------------------------------------------------------------
    @plot_on_axes()
    def plot(self, ax, **kwargs):
        r"""The grid's cells on the (θ1, θ2) parameter rectangle (as py-pde draws a
        CartesianGrid's): a line at every cell face, the axes labelled with their names
        and units, θ2 downwards on surfaces with poles (the north pole at the top).

        Args:
            {PLOT_ARGS}
            \**kwargs: passed on to matplotlib's ``axvline`` / ``axhline`` (e.g. color)
        """
        kwargs.setdefault("color", "k")
        kwargs.setdefault("linewidth", 0.5)
        for x in self.cell_edges(0):
            ax.axvline(x, **kwargs)
        for y in self.cell_edges(1):
            ax.axhline(y, **kwargs)
        (x0, x1), (y0, y1) = self.axes_bounds
        ax.set_xlim(x0, x1)
        poles = getattr(self.geometry, "theta2_ends", None) == "poles"
        ax.set_ylim((y1, y0) if poles else (y0, y1))
        flat = bool(getattr(self.geometry, "flat", False))
        unit = "h" if flat else "rad"
        ax.set_xlabel(f"{self.axes[0]} [{unit}]")
        ax.set_ylabel(f"{self.axes[1]} [{unit}]")
        if flat:
            ax.set_aspect(1)

    def slice(self, indices) -> GridBase:
        """The 1-D grid of the axes ``indices`` keeps (py-pde's ``field.slice`` along θ1
        or θ2: the values on a coordinate line): a py-pde ``CartesianGrid`` over that
        axis' coordinate, with its name, bounds, cells and periodicity.

        Raises:
            NotImplementedError: a non-uniform axis (Gauss–Legendre θ2 rings: py-pde's
                1-D grids are uniform; ``get_line_data`` gives the values with their
                coordinates), or not exactly one axis kept.
        """
        from pde import CartesianGrid

        indices = [int(i) for i in indices]
        if len(indices) != 1 or indices[0] not in (0, 1):
            msg = (
                f"a slice of a surface grid keeps one axis (0 or 1), not {indices}: give "
                "the position of the other, e.g. field.slice({'theta1': 0.0})"
            )
            raise NotImplementedError(msg)
        (axis,) = indices
        if axis == 1 and self.nodes != "uniform":
            msg = (
                f"the {self.nodes} θ2 rings are not uniform and py-pde's 1-D grids are; "
                f"use field.get_line_data('cut_{self.axes[1]}') for the values with their "
                "coordinates"
            )
            raise NotImplementedError(msg)
        grid = CartesianGrid(
            [self.axes_bounds[axis]], self.shape[axis], periodic=self.periodic[axis]
        )
        grid.axes = [self.axes[axis]]
        return grid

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

    # --- line cuts -------------------------------------------------------------------------
    def get_line_data(self, data: np.ndarray, extract: str = "auto") -> dict[str, Any]:
        """A 1-D representation of ``data`` for py-pde's line plots.

        Args:
            data: values at the cells, shape ``(..., n_theta1, n_theta2)``.
            extract: ``"cut_AXIS"``: the values along AXIS (a name, e.g. ``"theta2"``, or
                an index) in the middle cell of the other axis (py-pde's convention,
                index ``n // 2``); ``"project_AXIS"``: the area-weighted average over the
                other axis, Σ V u / Σ V with the cell volumes V, as a function of AXIS;
                ``"auto"``: ``"project_"`` + the second axis: the average over θ1 as a
                function of θ2 (on surfaces of revolution the azimuthal average: a
                function of the polar angle on the sphere, of the poloidal angle on the
                torus; on the plane the average over x as a function of y).

        Returns:
            dict with ``data_x`` (cell centres along AXIS), ``data_y`` (shape
            ``(..., n_AXIS)``), ``extent_x`` (the bounds of AXIS), ``label_x``, ``label_y``.
        """
        data = np.asarray(data)
        if data.shape[-2:] != self.shape:
            msg = f"data of shape {data.shape} does not fit grid shape {self.shape}"
            raise ValueError(msg)
        if extract == "auto":
            extract = f"project_{self.axes[1]}"
        kind, _, key = str(extract).partition("_")
        axis = self._axis_of(key, extract)
        other = 1 - axis
        if kind == "cut":
            index = self.shape[other] // 2
            data_y = np.take(data, index, axis=other - 2)
            at = self.axes_coords[other][index]
            label = f"Cut along {self.axes[axis]} at {self.axes[other]} = {at:.4g}"
        elif kind == "project":
            volumes = self.cell_volumes
            data_y = np.sum(data * volumes, axis=other - 2) / np.sum(volumes, axis=other)
            label = f"Average over {self.axes[other]}"
        else:
            msg = (
                f"extract={extract!r} is not valid; use 'auto', 'cut_AXIS' or "
                f"'project_AXIS' with AXIS in {self.axes} or 0, 1"
            )
            raise ValueError(msg)
        return {
            "data_x": self.axes_coords[axis],
            "data_y": data_y,
            "extent_x": self.axes_bounds[axis],
            "label_x": self.axes[axis],
            "label_y": label,
        }

    def _axis_of(self, key: str, extract: str) -> int:
        if key in self.axes:
            return self.axes.index(key)
        if key in ("0", "1"):
            return int(key)
        msg = f"extract={extract!r}: unknown axis {key!r}; the axes are {self.axes} (or 0, 1)"
        raise ValueError(msg)

    # --- points ------------------------------------------------------------------------------
    def _surface_samples(self) -> dict[str, Any]:
        """A sample of the surface (built on first use): a k-d tree of points Θ for
        nearest-point searches, a bound on the area element, and the surface's size."""
        if self._samples is not None:
            return self._samples
        from scipy.spatial import cKDTree

        geometry, bounds = self.geometry, self.axes_bounds
        # sample both axes about equally densely in length: 256 points along the longer
        coarse = np.meshgrid(*(np.linspace(lo, hi, 33) for lo, hi in bounds), indexing="ij")
        metric = np.broadcast_to(geometry.metric(*coarse), (2, 2, *coarse[0].shape))
        lengths = [
            float(np.sqrt(np.max(metric[a, a]))) * (hi - lo) for a, (lo, hi) in enumerate(bounds)
        ]
        spacing = max(lengths) / 256
        counts = [int(np.clip(np.ceil(length / spacing), 8, 512)) + 1 for length in lengths]
        t1, t2 = np.meshgrid(
            *(np.linspace(lo, hi, n) for (lo, hi), n in zip(bounds, counts, strict=True)),
            indexing="ij",
        )
        points = self._embed(t1.ravel(), t2.ravel())
        area = np.broadcast_to(geometry.sqrt_det_metric(t1, t2), t1.shape)
        self._samples = {
            "tree": cKDTree(points),
            "parameters": np.stack([t1.ravel(), t2.ravel()], axis=-1),
            # the largest area element, with a margin for the maximum between samples
            "area_bound": 1.01 * float(np.max(area)),
            "size": float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))),
        }
        return self._samples

    def _embed(self, theta1: np.ndarray, theta2: np.ndarray) -> np.ndarray:
        """Θ of N parameter points, shape ``(N, 3)``."""
        shape = np.broadcast(theta1, theta2).shape
        return np.moveaxis(
            np.broadcast_to(self.geometry.embedding(theta1, theta2), (3, *shape)), 0, -1
        )

    def _normalize_parameters(self, theta1: np.ndarray, theta2: np.ndarray) -> np.ndarray:
        """(θ1, θ2) in the domain: periodic axes wrapped, θ2 past a pole reflected
        (the point at θ1 + half a turn), other axes clipped; shape ``(..., 2)``."""
        (lo1, hi1), (lo2, hi2) = self.axes_bounds
        theta1, theta2 = np.broadcast_arrays(np.asarray(theta1, float), np.asarray(theta2, float))
        theta1, theta2 = theta1.copy(), theta2.copy()
        if self.periodic[1]:
            theta2 = lo2 + np.mod(theta2 - lo2, hi2 - lo2)
        else:
            if self.geometry.theta2_ends == "poles":
                half_turn = 0.5 * (hi1 - lo1)
                for end, beyond in ((lo2, theta2 < lo2), (hi2, theta2 > hi2)):
                    theta2 = np.where(beyond, 2 * end - theta2, theta2)
                    theta1 = np.where(beyond, theta1 + half_turn, theta1)
            theta2 = np.clip(theta2, lo2, hi2)
        if self.periodic[0]:
            theta1 = lo1 + np.mod(theta1 - lo1, hi1 - lo1)
        else:
            theta1 = np.clip(theta1, lo1, hi1)
        return np.stack([theta1, theta2], axis=-1)

    def _closest_points(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Foot points (θ1, θ2), shape ``(N, 2)``, of points ``(N, 3)`` in R³ on the surface,
        and their distances ``(N,)``.

        From the nearest sample, Newton steps on |Θ(θ) − p|² (Gauss–Newton where the
        Hessian is not positive definite), each halved until the distance decreases: the
        distance returned is that of a point on the surface, never more than the nearest
        sample's, and converges quadratically for points on or near the surface."""
        geometry = self.geometry
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        finite = np.all(np.isfinite(points), axis=-1)
        parameters = np.zeros((len(points), 2))
        distance = np.full(len(points), np.inf)
        if not np.any(finite):
            return parameters, distance
        samples = self._surface_samples()
        target = points[finite]
        t = samples["parameters"][samples["tree"].query(target)[1]].copy()
        d = np.linalg.norm(self._embed(t[:, 0], t[:, 1]) - target, axis=-1)
        active = np.ones(len(t), dtype=bool)
        for _ in range(60):
            index = np.flatnonzero(active)
            if not len(index):
                break
            t1, t2, goal = t[index, 0], t[index, 1], target[index]
            residual = self._embed(t1, t2) - goal
            n = len(index)
            a = np.broadcast_to(geometry.tangents(t1, t2), (2, 3, n))
            gradient = np.einsum("ain,ni->an", a, residual)
            gauss = np.einsum("ain,bin->abn", a, a)
            second = np.broadcast_to(geometry.second_derivatives(t1, t2), (2, 2, 3, n))
            hessian = gauss + np.einsum("abin,ni->abn", second, residual)
            trace = hessian[0, 0] + hessian[1, 1]
            det = hessian[0, 0] * hessian[1, 1] - hessian[0, 1] * hessian[1, 0]
            newton = (hessian[0, 0] > 0) & (det > 1e-12 * trace**2)
            m = np.where(newton, hessian, gauss)
            damping = 1e-12 * (m[0, 0] + m[1, 1]) + 1e-300  # the metric is singular at poles
            m00, m11, m01 = m[0, 0] + damping, m[1, 1] + damping, 0.5 * (m[0, 1] + m[1, 0])
            det = m00 * m11 - m01 * m01
            step0 = (m01 * gradient[1] - m11 * gradient[0]) / det
            step = np.stack([step0, (m01 * gradient[0] - m00 * gradient[1]) / det], axis=-1)
            length = np.ones(n)
            moved = np.zeros(n, dtype=bool)
            for _ in range(40):  # halve each step until the distance decreases
                pending = np.flatnonzero(~moved & (length > 1e-12))
                if not len(pending):
                    break
                trial = self._normalize_parameters(
                    t1[pending] + length[pending] * step[pending, 0],
                    t2[pending] + length[pending] * step[pending, 1],
                )
                trial_d = np.linalg.norm(
                    self._embed(trial[:, 0], trial[:, 1]) - goal[pending], axis=-1
                )
                better = trial_d < d[index[pending]]
                t[index[pending[better]]] = trial[better]
                d[index[pending[better]]] = trial_d[better]
                moved[pending[better]] = True
                length[pending[~better]] *= 0.5
            taken = length * np.max(np.abs(step), axis=-1)
            active[index[~moved | (taken < 1e-13)]] = False
        parameters[finite] = t
        distance[finite] = d
        return parameters, distance

    def point_from_cartesian(self, points: np.ndarray) -> np.ndarray:
        """(θ1, θ2) of the point of the surface nearest to each point in R³ (the foot point).

        Args:
            points: shape ``(..., 3)``.

        Returns:
            shape ``(..., 2)``, wrapped into the domain.
        """
        points = np.asarray(points, dtype=float)
        if points.shape[-1:] != (3,):
            msg = f"Cartesian points on a surface have 3 coordinates, not shape {points.shape}"
            raise DimensionError(msg)
        parameters, _ = self._closest_points(points.reshape(-1, 3))
        return parameters.reshape((*points.shape[:-1], 2))

    def distance_to_surface(self, points: np.ndarray) -> np.ndarray:
        """Euclidean distance in R³ of points ``(..., 3)`` from the surface (its nearest point)."""
        points = np.asarray(points, dtype=float)
        if points.shape[-1:] != (3,):
            msg = f"Cartesian points on a surface have 3 coordinates, not shape {points.shape}"
            raise DimensionError(msg)
        return self._closest_points(points.reshape(-1, 3))[1].reshape(points.shape[:-1])

    def transform(self, coordinates: np.ndarray, source: str, target: str) -> np.ndarray:
        """py-pde's coordinate conversion; "cartesian" points are points in R³.

        "grid" = (θ1, θ2), "cell" = py-pde's cell coordinates (cell i spans [i, i + 1),
        its centre at i + ½: (θ − lower bound)/spacing on uniform axes, piecewise linear
        through the rings on a non-uniform θ2 axis), "cartesian" = Θ(θ1, θ2) ∈ R³. From
        "cartesian" a point is first projected on the surface (:meth:`point_from_cartesian`).
        """
        for kind, name in ((source, "source"), (target, "target")):
            if kind not in COORDS:
                msg = f"Unknown {name} coordinates `{kind}`"
                raise ValueError(msg)
        if source == target:
            return coordinates
        if source == "cartesian":
            grid_coords = self.point_from_cartesian(coordinates)
        else:
            points = np.atleast_1d(np.asarray(coordinates, dtype=float))
            if points.shape[-1] != self.num_axes:
                msg = f"Require {self.num_axes} {source} coordinates"
                raise DimensionError(msg)
            grid_coords = self._from_cells(points) if source == "cell" else points
        if target == "grid":
            return grid_coords
        if target == "cell":
            return self._cells(grid_coords)
        return self.point_to_cartesian(grid_coords)

    def contains_point(
        self,
        points: np.ndarray,
        *,
        coords: Literal["cartesian", "cell", "grid"] = "cartesian",
        rtol: float = 1e-6,
    ) -> np.ndarray:
        """Whether points lie in the grid's domain, i.e. on the surface.

        Args:
            points: shape ``(..., 2)`` in "grid" or "cell" coordinates, ``(..., 3)`` in
                "cartesian" ones.
            coords: the coordinates of ``points`` ("cartesian", "cell" or "grid").
            rtol: for Cartesian points: the largest distance from the surface, relative
                to the surface's size (the diagonal of its bounding box in R³).

        Returns:
            booleans of shape ``points.shape[:-1]``. "grid"/"cell": True where every
            coordinate is finite and each non-periodic axis within its closed bounds
            (the poles, θ2 = 0 and π on a sphere, are points of the surface); periodic
            axes take any value. "cartesian": True where the point lies within
            ``rtol`` × size of the surface (any point of the plane z = 0 belongs to the
            periodic plane).
        """
        if coords not in COORDS:
            msg = f"coords={coords!r} is not valid; choose one of {list(COORDS)}"
            raise ValueError(msg)
        points = np.asarray(points, dtype=float)
        if coords == "cartesian":
            tolerance = float(rtol) * self._surface_samples()["size"]
            return self.distance_to_surface(points) <= tolerance
        if points.shape[-1:] != (2,):
            msg = f"points in {coords!r} coordinates have 2 components, not shape {points.shape}"
            raise DimensionError(msg)
        grid_points = self.transform(points, coords, "grid")
        inside = np.all(np.isfinite(grid_points), axis=-1)
        for axis, (lo, hi) in enumerate(self.axes_bounds):
            if not self.periodic[axis]:
                inside &= (grid_points[..., axis] >= lo) & (grid_points[..., axis] <= hi)
        return inside

    def _random_parameters(self, count: int, rng: np.random.Generator) -> np.ndarray:
        """``count`` points (θ1, θ2), shape ``(count, 2)``, uniform over the surface area:
        uniform in the parameter rectangle, kept with probability √a / max √a."""
        (lo1, hi1), (lo2, hi2) = self.axes_bounds
        bound = self._surface_samples()["area_bound"]
        chosen: list[np.ndarray] = []
        found = 0
        while found < count:
            batch = max(2 * (count - found), 16)
            t1 = rng.uniform(lo1, hi1, batch)
            t2 = rng.uniform(lo2, hi2, batch)
            area = np.broadcast_to(self.geometry.sqrt_det_metric(t1, t2), t1.shape)
            keep = rng.uniform(0.0, bound, batch) < area
            chosen.append(np.stack([t1[keep], t2[keep]], axis=-1))
            found += int(np.count_nonzero(keep))
        return np.concatenate(chosen)[:count]

    def get_random_point(
        self,
        *,
        boundary_distance: float = 0,
        coords: Literal["cartesian", "cell", "grid"] = "cartesian",
        rng: np.random.Generator | None = None,
    ) -> np.ndarray:
        """A random point uniformly distributed over the surface area.

        Args:
            boundary_distance: the smallest distance from a boundary (py-pde's argument).
                Surface grids have no boundary (their axes are periodic or end at poles,
                which are points of the surface), so every value >= 0 holds for every
                point; negative values are an error.
            coords: "cartesian" (Θ ∈ R³, shape (3,)), "grid" ((θ1, θ2)) or "cell".
            rng: random number generator (default: ``np.random.default_rng()``).

        Returns:
            the point's coordinates. On the sphere cos θ2 is uniform in [−1, 1]; on the
            torus θ2 has the density (R1 + R2 cos θ2)/(2π R1).
        """
        boundary_distance = float(boundary_distance)
        if not (np.isfinite(boundary_distance) and boundary_distance >= 0):
            msg = f"boundary_distance={boundary_distance!r} must be a finite number >= 0"
            raise ValueError(msg)
        if coords not in COORDS:
            msg = f"coords={coords!r} is not valid; choose one of {list(COORDS)}"
            raise ValueError(msg)
        rng = np.random.default_rng() if rng is None else rng
        point = self._random_parameters(1, rng)[0]
        return self.transform(point, "grid", coords)

    # --- smoothing: the heat kernel ----------------------------------------------------------
    def heat_kernel(self, data: np.ndarray, time: float) -> np.ndarray:
        """exp(time Δ) applied to cell values ``data``, shape ``(..., n1, n2)``.

        Δ is the grid's Laplace–Beltrami operator in its own basis
        (:meth:`~geometries.operators.base.OperatorFamily.heat_kernel`): spherical
        harmonics on spectral spheres, the 2-D FFT on spectral planes, the eigenvectors
        of the θ1-mode blocks on spectral tori and on finite-volume grids of surfaces of
        revolution and planes, and ``expm_multiply`` of the sparse finite-volume
        Laplacian elsewhere (a spectral family without either form uses the
        finite-volume Laplacian of the same cells). ∫ u dω is kept (the constants are
        the kernel of Δ). ``time`` is in units of h², h the grid's length unit.
        """
        data = np.asarray(data)
        if data.shape[-2:] != self.shape:
            msg = f"data of shape {data.shape} does not fit grid shape {self.shape}"
            raise ValueError(msg)
        if np.iscomplexobj(data):
            return self.heat_kernel(data.real, time) + 1j * self.heat_kernel(data.imag, time)
        family = self.operators
        if (
            family.laplacian_eigenbasis() is None
            and type(family).laplace_matrix is OperatorFamily.laplace_matrix
        ):
            family = self._finite_volumes()
        result = np.empty(data.shape)
        for index in np.ndindex(*data.shape[:-2]):
            result[index] = family.heat_kernel(data[index], time)
        return result

    def _finite_volumes(self) -> OperatorFamily:
        if self.method == "fd":
            return self.operators
        if self._fallback is None:
            from .operators.finite_volume import FiniteVolumeOperators

            self._fallback = FiniteVolumeOperators(self.geometry, self._axes_coords)
        return self._fallback

    def smooth_field(
        self,
        field: DataFieldBase,
        sigma: float = 1,
        *,
        out: DataFieldBase | None = None,
        label: str | None = None,
    ) -> DataFieldBase:
        """Gaussian smoothing of width ``sigma`` on the surface: exp(σ²Δ/2) (the heat
        kernel at time σ²/2, :meth:`heat_kernel`); what ``field.smooth(sigma)`` calls.

        ``sigma`` is a length in units of h. On the sphere Y_l^m is multiplied by
        exp(−σ² l(l+1)/(2R²)), on the plane a Fourier mode by exp(−σ²k²/2).
        Vector and tensor fields are smoothed component by component only on flat
        surfaces (where the orthonormal frame is parallel); on curved ones their heat
        kernel needs the connection Laplacian, which the grids do not have.
        """
        sigma = float(sigma)
        if not (np.isfinite(sigma) and sigma >= 0):
            msg = f"smooth: sigma={sigma!r} must be a finite length >= 0 (in units of h)"
            raise ValueError(msg)
        if field.rank > 0 and not getattr(self.geometry, "flat", False):
            msg = (
                f"smooth: a rank-{field.rank} field on the curved {self.geometry!r} has no "
                "component-wise heat kernel (it needs the connection Laplacian); smooth "
                "scalar fields (e.g. a potential) and take their gradient instead"
            )
            raise ValueError(msg)
        data = self.heat_kernel(field.data, 0.5 * sigma**2)
        if out is None:
            out = field.copy()
        else:
            field.assert_field_compatible(out)
        out.data[...] = data
        if label:
            out.label = label
        return out

    # --- fields from expressions ---------------------------------------------------------------
    def field_from_expression(
        self,
        expression: str | float,
        constants: dict[str, float] | None = None,
        *,
        label: str | None = None,
    ) -> SurfaceScalarField:
        """A scalar field (:class:`~geometries.fields.SurfaceScalarField`) from an
        expression in the grid's axes, parsed by the whitelist of
        :mod:`geometries.expressions` (never evaluated as Python), e.g.
        ``grid.field_from_expression("0.1*cos(12*theta2)")``.

        Args:
            expression: text in the grammar of :mod:`geometries.expressions`, in the
                variables ``grid.axes`` (θ1, θ2 or x, y).
            constants: values of further names in the expression.
            label: the field's label.
        """
        return SurfaceScalarField.from_expression(self, expression, consts=constants, label=label)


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
