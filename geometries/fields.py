"""py-pde fields for surface grids: scalar, vector and tensor fields that ask the grid.

py-pde's :class:`~pde.ScalarField`, :class:`~pde.VectorField` and
:class:`~pde.Tensor2Field` know flat grids: ``smooth`` filters each index axis (a Gaussian
in (θ1, θ2), wrong wherever the metric is not the identity), ``interpolate`` and
``insert`` find cells from a uniform spacing, and ``from_expression`` evaluates its text
with sympy (which runs Python). The subclasses here do these on a surface grid through
the grid, and are py-pde's own on every other grid:

- ``smooth(sigma)``: the surface heat kernel exp(σ²Δ/2), ``grid.smooth_field``;
- ``interpolate(point)``, ``insert(point, amount)``: the point is first mapped to
  ``grid.uniform_equivalent(point)`` (the same point on uniform grids), the point of
  py-pde's uniform cells with the same cell coordinates;
- ``from_expression(grid, text)``: the text (one per component for vectors and tensors,
  in the orthonormal frame of the grid's axes) is parsed by the whitelist of
  :mod:`geometries.expressions`, never evaluated; ``consts`` are its constants.
  ``user_funcs`` (Python callables) are refused on surface grids;
- every field a field makes stays of these classes: ``copy``, arithmetic and numpy
  ufuncs (py-pde builds those from the field's class), operators (``laplace``,
  ``gradient``, ..., through :meth:`get_class_by_rank`), components, ``dot``,
  ``outer_product``, ``to_scalar`` and ``trace``.

Fields written to files record their class, so ``pde.FieldBase.from_file`` reads them
back as these classes (py-pde finds subclasses by name once this module is imported,
which ``import geometries`` does).

py-pde's own classes are not changed: ``pde.ScalarField(surface_grid).smooth()`` is
py-pde's filter in index space. Use :func:`surface_field` (or these classes) for fields
on surface grids.

Layers: a surface grid is what this module duck-types (:class:`SurfaceGridLike`: the
grid has ``smooth_field`` and ``uniform_equivalent``); it imports neither the grid module
nor anything above it, and :mod:`geometries.grid` makes its fields with these classes.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from pde.fields import ScalarField, Tensor2Field, VectorField
from pde.fields.datafield_base import DataFieldBase

from .expressions import parse as parse_expression

__all__ = [
    "SurfaceGridLike",
    "SurfaceScalarField",
    "SurfaceTensor2Field",
    "SurfaceVectorField",
    "expression_variables",
    "is_surface_grid",
    "surface_field",
    "surface_field_class",
]


@runtime_checkable
class SurfaceGridLike(Protocol):
    """What the fields ask of a surface grid (:class:`geometries.grid.SurfaceGrid` has it)."""

    def smooth_field(
        self, field: Any, sigma: float = 1, *, out: Any = None, label: str | None = None
    ) -> Any: ...

    def uniform_equivalent(self, points: np.ndarray) -> np.ndarray: ...


def is_surface_grid(grid: object) -> bool:
    """Whether ``grid`` is a surface grid (has ``smooth_field`` and ``uniform_equivalent``)."""
    return isinstance(grid, SurfaceGridLike)


def expression_variables(grid: Any) -> dict[str, np.ndarray]:
    """The names an expression on ``grid`` may use and their values at the grid's points:
    the axes and their coordinates, or what the grid declares instead
    (``grid.expression_variables()``: a mesh's vertex coordinates x, y, z)."""
    declared = getattr(grid, "expression_variables", None)
    if callable(declared):
        return dict(declared())
    return dict(zip(grid.axes, grid.coordinate_arrays, strict=True))


def _as_surface(field: Any) -> Any:
    """A py-pde field that py-pde just made from one of ours, as ours (the same object).

    py-pde names its own classes in a few calls (components, ``dot``, ``to_scalar``, ...);
    the result's class is set to the surface class of its rank, which adds methods only
    (no state), so views of the data stay views."""
    if isinstance(field, DataFieldBase) and not isinstance(field, _SurfaceField):
        field.__class__ = surface_field_class(field.rank)
    return field


class _SurfaceField:
    """The methods the three surface field classes share (a mixin before py-pde's class)."""

    def smooth(self, sigma: float = 1, *, out=None, label: str | None = None):
        """Gaussian smoothing of width ``sigma``: on a surface grid the heat kernel
        exp(σ²Δ/2) (:meth:`geometries.grid.SurfaceGrid.smooth_field`), else py-pde's."""
        if is_surface_grid(self.grid):
            return self.grid.smooth_field(self, sigma, out=out, label=label)
        return super().smooth(sigma, out=out, label=label)

    def interpolate(self, point, *, bc=None, fill=None):
        """py-pde's multilinear interpolation at points in grid coordinates (θ1, θ2);
        on a surface grid at the point's ``grid.uniform_equivalent``."""
        if is_surface_grid(self.grid):
            point = self.grid.uniform_equivalent(point)
        return super().interpolate(point, bc=bc, fill=fill)

    def insert(self, point, amount) -> None:
        """py-pde's ``insert`` of an integrated amount at a point in grid coordinates;
        on a surface grid at the point's ``grid.uniform_equivalent``."""
        if is_surface_grid(self.grid):
            point = self.grid.uniform_equivalent(point)
        super().insert(point, amount)

    @classmethod
    def get_class_by_rank(cls, rank: int) -> type[DataFieldBase]:
        """The surface field class of ``rank`` (what operators of these fields return)."""
        return surface_field_class(rank)

    @classmethod
    def from_expression(
        cls,
        grid,
        expressions,
        *,
        user_funcs=None,
        consts: dict[str, float] | None = None,
        label: str | None = None,
        dtype=None,
    ):
        """A vector or tensor field from one expression per component (the orthonormal
        frame of the axes: dim of them for a vector, a dim × dim nested list for a
        tensor); on a surface grid parsed by :mod:`geometries.expressions` (``consts`` are
        its constants), else py-pde's."""
        if not is_surface_grid(grid):
            return super().from_expression(
                grid, expressions, user_funcs=user_funcs, consts=consts, label=label, dtype=dtype
            )
        return cls._parsed(grid, expressions, consts, user_funcs, label, dtype)

    @classmethod
    def _parsed(cls, grid, texts, consts, user_funcs, label, dtype):
        """The field of the component texts ``texts`` (shape dim × … × dim, one dim per
        rank) on a surface grid, each parsed by the whitelist."""
        components = np.array(texts, dtype=object)
        shape = (grid.dim,) * cls.rank
        if components.shape != shape:
            msg = (
                f"{cls.__name__}.from_expression needs {' x '.join(map(str, shape))} "
                f"expressions, one per component, not shape {components.shape}"
            )
            raise ValueError(msg)
        values = [cls._values(grid, text, consts, user_funcs) for text in components.flat]
        data = np.reshape(values, shape + tuple(grid.shape))
        return cls(grid, data, label=label, dtype=dtype)

    @classmethod
    def _values(cls, grid, expression, consts, user_funcs) -> np.ndarray:
        """The values on ``grid`` of one component's text, parsed by the whitelist."""
        if user_funcs:
            msg = (
                f"{cls.__name__}.from_expression: user_funcs are Python callables, which "
                "the expressions of surface grids do not call (geometries.expressions "
                f"has a fixed set of functions); got {sorted(user_funcs)}"
            )
            raise ValueError(msg)
        variables = expression_variables(grid)
        parsed = parse_expression(expression, tuple(variables), consts)
        return np.broadcast_to(parsed(**variables), grid.shape)


class SurfaceScalarField(_SurfaceField, ScalarField):
    """A :class:`pde.ScalarField` that smooths, interpolates and parses through its grid."""

    @classmethod
    def from_expression(
        cls,
        grid,
        expression: str | float,
        *,
        user_funcs=None,
        consts: dict[str, float] | None = None,
        label: str | None = None,
        dtype=None,
    ) -> SurfaceScalarField:
        """A scalar field from an expression in the grid's axes: on a surface grid parsed
        by :mod:`geometries.expressions` (``consts`` are its constants), else py-pde's."""
        if not is_surface_grid(grid):
            return super().from_expression(
                grid, expression, user_funcs=user_funcs, consts=consts, label=label, dtype=dtype
            )
        return cls._parsed(grid, expression, consts, user_funcs, label, dtype)

    def slice(self, position, *, method="nearest", label: str | None = None) -> ScalarField:
        """py-pde's ``slice``: the values on a coordinate line, ``{"theta1": φ}`` (a
        meridian on the sphere, θ2 from pole to pole) or ``{"theta2": θ}`` (a circle of
        latitude), at the nearest cells, as a py-pde ScalarField on the 1-D
        ``CartesianGrid`` of the kept axis (:meth:`~geometries.grid.SurfaceGrid.slice`)."""
        sliced = ScalarField.slice(self, position, method=method, label=label)
        return ScalarField(sliced.grid, sliced.data, label=sliced.label)


class SurfaceVectorField(_SurfaceField, VectorField):
    """A :class:`pde.VectorField` (orthonormal frame on surface grids) that asks its grid."""

    def __getitem__(self, key):
        return _as_surface(super().__getitem__(key))

    def dot(self, other, out=None, *, conjugate: bool = True, label: str = "dot product"):
        return _as_surface(super().dot(other, out, conjugate=conjugate, label=label))

    __matmul__ = dot

    def outer_product(self, other, out=None, *, label: str | None = None):
        return _as_surface(super().outer_product(other, out, label=label))

    def to_scalar(self, scalar: str = "auto", *, label: str | None = "scalar `{scalar}`"):
        return _as_surface(super().to_scalar(scalar, label=label))


class SurfaceTensor2Field(_SurfaceField, Tensor2Field):
    """A :class:`pde.Tensor2Field` (orthonormal frame on surface grids) that asks its grid."""

    def __getitem__(self, key):
        return _as_surface(super().__getitem__(key))

    def dot(self, other, out=None, *, conjugate: bool = True, label: str = "dot product"):
        return _as_surface(super().dot(other, out, conjugate=conjugate, label=label))

    __matmul__ = dot

    def to_scalar(self, scalar: str = "auto", *, label: str | None = "scalar `{scalar}`"):
        return _as_surface(super().to_scalar(scalar, label=label))

    def trace(self, *, label: str | None = "trace"):
        return _as_surface(super().trace(label=label))


_CLASSES: dict[int, type[DataFieldBase]] = {
    0: SurfaceScalarField,
    1: SurfaceVectorField,
    2: SurfaceTensor2Field,
}


def surface_field_class(rank: int) -> type[DataFieldBase]:
    """The surface field class of a rank (0 scalar, 1 vector, 2 tensor)."""
    try:
        return _CLASSES[rank]
    except KeyError:
        msg = f"no surface field class of rank {rank!r}; there are ranks {sorted(_CLASSES)}"
        raise RuntimeError(msg) from None


def surface_field(field: DataFieldBase) -> DataFieldBase:
    """``field`` as a surface field of its rank: the field itself where it is one, else a
    new one with the same grid, data (copied) and label (e.g. a field that py-pde's own
    classes read back from an older file or a storage)."""
    if isinstance(field, _SurfaceField):
        return field
    cls = surface_field_class(field.rank)
    return cls(field.grid, field.data, label=field.label, dtype=field.dtype)
