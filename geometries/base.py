"""The geometry of a parametrised surface, following the seed's definitions (Eqs. 1–26).

A plugin describes a surface S = Θ(θ1, θ2) ⊂ R³ by its parametrisation and the first
and second derivatives of Θ. Everything else is derived here, once, for every surface:

- tangent vectors a_α = ∂_α Θ (Eq. 2), metric a_{αβ} = a_α · a_β (Eq. 1), its inverse
  a^{αβ} and the area element √|a| (Eq. 4);
- the unit normal n (Eq. 3), oriented outward (docs/seed_conventions.md): the side for which the
  enclosed volume (1/3)∮ Θ · n dω is positive, so a sphere has H = −1/R;
- the curvature tensor b_{αβ} = n · a_{α,β} (Eq. 5a) and the third fundamental form
  c_{αβ} = b_{αγ} a^{γδ} b_{δβ} (Eqs. 5b, 7b);
- the Christoffel symbols Γ^σ_{αβ} = a^{σγ} a_γ · a_{α,β} (equivalent to Eq. 6);
- H, K, R, S, T of Eq. (26), with the corrections of docs/seed_conventions.md:
  H = b^γ_γ / 2, K = det b / det a, R = 4H² − 2K, S = 2H(4H² − 3K), T = 16H²(H² − K) + 2K².

Plugins with closed forms (sphere, torus) override the derived quantities with the
printed formulas; the tests check that both routes agree. All methods take coordinate
arrays θ1, θ2 that broadcast against each other; tensor results carry their indices in
front: ``metric(t1, t2)[α, β]`` is a_{αβ}, ``christoffel(t1, t2)[σ, α, β]`` is Γ^σ_{αβ}.

Layers (imports run one way, tests/test_pde_contract.py): operator families ←
:mod:`geometries.grid` ← this module ← the surfaces ← :mod:`geometries.registry` ←
``geometries``. The grid takes a geometry duck-typed and never imports this module, so
:meth:`Geometry.make_grid` imports the grid class directly.
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from typing import Any, ClassVar, Literal

import numpy as np

from .fields import SurfaceScalarField, SurfaceTensor2Field
from .grid import SurfaceGrid

Array = np.ndarray
Theta2Ends = Literal["periodic", "poles"]


def _inverse_2x2(m: Array) -> Array:
    """Inverse of a field of 2×2 matrices with the matrix indices in front."""
    det = m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]
    return np.array([[m[1, 1], -m[0, 1]], [-m[1, 0], m[0, 0]]]) / det


def _raise_indices(inverse_metric: Array, tensor: Array) -> Array:
    """Contravariant components T^{αβ} = a^{αγ} T_{γδ} a^{δβ}."""
    return np.einsum("ag...,gd...,db...->ab...", inverse_metric, tensor, inverse_metric)


def _rebuild(cls: type[Geometry], parameters: dict[str, Any]) -> Geometry:
    return cls(**parameters)


def invariants_of(H: Array, K: Array) -> dict[str, Array]:
    """H, K and the combinations of Eq. (26): R = 4H² − 2K, S = 2H(4H² − 3K),
    T = 16H²(H² − K) + 2K² (one formula for every surface, parametrised or meshed)."""
    return {
        "H": H,
        "K": K,
        "R": 4 * H**2 - 2 * K,
        "S": 2 * H * (4 * H**2 - 3 * K),
        "T": 16 * H**2 * (H**2 - K) + 2 * K**2,
    }


class Geometry(ABC):
    """A parametrised surface Θ(θ1, θ2) with its fundamental forms and curvature.

    Subclasses set ``kind`` (the entry-point name), ``axes``, ``axes_bounds``,
    ``periodic`` and ``theta2_ends``, store their parameters, and implement
    :meth:`parameters`, :meth:`embedding`, :meth:`tangents` and
    :meth:`second_derivatives`.
    """

    kind: ClassVar[str]
    """Name under which the geometry is registered (entry-point group ``sandbox.geometries``)."""
    axes: ClassVar[tuple[str, str]] = ("theta1", "theta2")
    constant_curvature: ClassVar[bool] = False
    """True where H and K are constants, so models need no curvature fields."""
    flat: ClassVar[bool] = False
    """True where b_{αβ} = 0 everywhere, so curvature couplings vanish."""
    theta2_ends: ClassVar[Theta2Ends] = "periodic"
    """How the θ2 axis closes: 'periodic', or 'poles' where both ends lie on an axis
    of symmetry (sphere-like surfaces): the area element vanishes there and the
    neighbour across a pole is the point at θ1 + π."""
    # --- continuous symmetries (isometries that map the coordinate grid onto itself) -------
    axisymmetric: bool = False
    """True where θ1 ↦ θ1 + α is a rotation of the surface about an axis (an isometry:
    metric and curvature independent of θ1): its generator ∂_θ1 moves steady states
    (:mod:`sandbox.steady.symmetry`, the axisymmetric subspace)."""
    translations: ClassVar[tuple[int, ...]] = ()
    """The coordinate axes α along which θα ↦ θα + s is a translation of a flat surface
    (the plane's x and y): generators ∂_α."""
    round: bool = False
    """True where the surface is a round sphere about the origin with θ1, θ2 its azimuth
    and polar angle (Θ = R e(θ1, θ2)): every rotation is an isometry, generators
    L_x, L_y, L_z (L_z = ∂_θ1)."""

    axes_bounds: tuple[tuple[float, float], tuple[float, float]]
    periodic: tuple[bool, bool]

    # --- what a plugin provides -------------------------------------------------------
    @abstractmethod
    def parameters(self) -> dict[str, Any]:
        """The constructor arguments: ``type(self)(**self.parameters())`` is a copy."""

    @abstractmethod
    def embedding(self, theta1: Array, theta2: Array) -> Array:
        """Θ(θ1, θ2): points in R³, shape ``(3, ...)``."""

    @abstractmethod
    def tangents(self, theta1: Array, theta2: Array) -> Array:
        """a_α = ∂Θ/∂θα (Eq. 2), shape ``(2, 3, ...)``."""

    @abstractmethod
    def second_derivatives(self, theta1: Array, theta2: Array) -> Array:
        """a_{α,β} = ∂²Θ/∂θα∂θβ, shape ``(2, 2, 3, ...)``."""

    # --- identity ---------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Geometry):
            return NotImplemented
        return type(self) is type(other) and self.parameters() == other.parameters()

    def __hash__(self) -> int:
        return hash((type(self).__name__, tuple(sorted(self._hashable_parameters()))))

    def _hashable_parameters(self) -> list[tuple[str, Any]]:
        def freeze(value: Any) -> Any:
            if isinstance(value, dict):
                return tuple(sorted((k, freeze(v)) for k, v in value.items()))
            if isinstance(value, list | tuple):
                return tuple(freeze(v) for v in value)
            return value

        return [(k, freeze(v)) for k, v in self.parameters().items()]

    def __reduce__(self) -> tuple[Any, ...]:
        # rebuild from the parameters: derived callables (sympy lambdas) do not pickle
        return (_rebuild, (type(self), self.parameters()))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.parameters().items())
        return f"{type(self).__name__}({args})"

    @property
    def description(self) -> dict[str, Any]:
        """Serialisable description: ``geometries.get(**description)`` rebuilds it."""
        return {"kind": self.kind, **self.parameters()}

    # --- first fundamental form -------------------------------------------------------
    def metric(self, theta1: Array, theta2: Array) -> Array:
        """a_{αβ} = a_α · a_β (Eq. 1), shape ``(2, 2, ...)``."""
        a = self.tangents(theta1, theta2)
        return np.einsum("ai...,bi...->ab...", a, a)

    def inverse_metric(self, theta1: Array, theta2: Array) -> Array:
        """a^{αβ}, defined by a^{αγ} a_{βγ} = δ^α_β."""
        return _inverse_2x2(self.metric(theta1, theta2))

    def sqrt_det_metric(self, theta1: Array, theta2: Array) -> Array:
        """√|det a_{αβ}|, the area element of Eq. (4)."""
        m = self.metric(theta1, theta2)
        return np.sqrt(np.abs(m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0]))

    def christoffel(self, theta1: Array, theta2: Array) -> Array:
        """Γ^σ_{αβ} = a^{σγ} a_γ · a_{α,β} (Eq. 6), shape ``(2, 2, 2, ...)``."""
        a = self.tangents(theta1, theta2)
        d2 = self.second_derivatives(theta1, theta2)
        lower = np.einsum("gi...,abi...->gab...", a, d2)  # a_γ · a_{α,β}
        return np.einsum("sg...,gab...->sab...", self.inverse_metric(theta1, theta2), lower)

    def parameter_samples(self, n: int) -> tuple[Array, Array]:
        """(θ1, θ2) at the centres of an n × n grid on the parameter rectangle (``ij``
        order): where the checks of the surface itself sample it."""
        (lo1, hi1), (lo2, hi2) = self.axes_bounds
        t1 = lo1 + (np.arange(n) + 0.5) * (hi1 - lo1) / n
        t2 = lo2 + (np.arange(n) + 0.5) * (hi2 - lo2) / n
        return tuple(np.meshgrid(t1, t2, indexing="ij"))

    # --- normal and second fundamental form ------------------------------------------
    @functools.cached_property
    def orientation(self) -> float:
        """+1 where a1 × a2 points outward, −1 where it must be flipped.

        Outward is the side for which the enclosed volume (1/3)∮ Θ · (a1 × a2) dθ1 dθ2
        is positive; open surfaces (the plane) override this.
        """
        t1, t2 = self.parameter_samples(64)
        a = self.tangents(t1, t2)
        volume = np.sum(self.embedding(t1, t2) * np.cross(a[0], a[1], axis=0))
        return 1.0 if volume > 0 else -1.0

    def normal(self, theta1: Array, theta2: Array) -> Array:
        """Outward unit normal n = ±(a1 × a2)/|a1 × a2| (Eq. 3), shape ``(3, ...)``."""
        a = self.tangents(theta1, theta2)
        cross = np.cross(a[0], a[1], axis=0)
        return self.orientation * cross / np.linalg.norm(cross, axis=0)

    def curvature_tensor(self, theta1: Array, theta2: Array) -> Array:
        """b_{αβ} = n · a_{α,β} (Eq. 5a), shape ``(2, 2, ...)``."""
        n = self.normal(theta1, theta2)
        return np.einsum("i...,abi...->ab...", n, self.second_derivatives(theta1, theta2))

    def third_form(self, theta1: Array, theta2: Array) -> Array:
        """c_{αβ} = n_{,α} · n_{,β} = b_{αγ} a^{γδ} b_{δβ} (Eqs. 5b, 7b)."""
        b = self.curvature_tensor(theta1, theta2)
        inv = self.inverse_metric(theta1, theta2)
        return np.einsum("ag...,gd...,db...->ab...", b, inv, b)

    def curvature_upper(self, theta1: Array, theta2: Array) -> Array:
        """b^{αβ} = a^{αγ} b_{γδ} a^{δβ}, the contravariant curvature tensor."""
        return _raise_indices(
            self.inverse_metric(theta1, theta2), self.curvature_tensor(theta1, theta2)
        )

    def third_form_upper(self, theta1: Array, theta2: Array) -> Array:
        """c^{αβ} = a^{αγ} c_{γδ} a^{δβ}, the contravariant third fundamental form."""
        return _raise_indices(self.inverse_metric(theta1, theta2), self.third_form(theta1, theta2))

    # --- scalar curvatures of Eq. (26) -------------------------------------------------
    def mean_curvature(self, theta1: Array, theta2: Array) -> Array:
        """H = b^γ_γ / 2 = a^{αβ} b_{αβ} / 2 (Eq. 26a)."""
        inv = self.inverse_metric(theta1, theta2)
        return 0.5 * np.einsum("ab...,ab...->...", inv, self.curvature_tensor(theta1, theta2))

    def gaussian_curvature(self, theta1: Array, theta2: Array) -> Array:
        """K = det(b_{αβ}) / det(a_{αβ}) (Eq. 26b, corrected in docs/seed_conventions.md)."""
        b = self.curvature_tensor(theta1, theta2)
        m = self.metric(theta1, theta2)
        det_b = b[0, 0] * b[1, 1] - b[0, 1] * b[1, 0]
        return det_b / (m[0, 0] * m[1, 1] - m[0, 1] * m[1, 0])

    def curvature_invariants(self, theta1: Array, theta2: Array) -> dict[str, Array]:
        """H, K and R = 4H² − 2K, S = 2H(4H² − 3K), T = 16H²(H² − K) + 2K² (Eq. 26)."""
        shape = np.broadcast(theta1, theta2).shape
        H = np.broadcast_to(self.mean_curvature(theta1, theta2), shape)
        K = np.broadcast_to(self.gaussian_curvature(theta1, theta2), H.shape)
        return invariants_of(H, K)

    # --- grids and fields ---------------------------------------------------------------
    def spectral_family(self) -> type | None:
        """Operator family with a spectral basis for this surface, or None.

        Doubly periodic surfaces get Fourier in both angles; plugins override this
        (the sphere returns spherical harmonics).
        """
        if all(self.periodic):
            from .operators.fourier import FourierOperators

            return FourierOperators
        return None

    def make_grid(
        self, shape: tuple[int, int], method: str = "spectral", nodes: str = "uniform"
    ) -> SurfaceGrid:
        """py-pde grid of ``shape = (n_theta1, n_theta2)`` cell-centred points.

        Args:
            shape: number of cells along θ1 and θ2.
            method: 'spectral' (the surface's spectral basis) or 'fd' (finite volume).
            nodes: 'uniform', or a θ2 rule of the spectral family ('gauss_legendre' on
                spheres; :class:`~geometries.grid.SurfaceGrid`).
        """
        return SurfaceGrid(self, shape, method=method, nodes=nodes)

    def curvature_fields(self, grid: SurfaceGrid) -> dict[str, Any]:
        """The curvature of the surface on ``grid`` as py-pde fields (of
        :mod:`geometries.fields`).

        Returns scalar fields "H", "K", "R", "S", "T" (Eq. 26) and contravariant tensor
        fields "b_upper" (b^{αβ}) and "c_upper" (c^{αβ}) in the coordinate basis.
        """
        t1, t2 = grid.coordinate_arrays

        def on_grid(value: Array, rank: int) -> Array:
            return np.array(np.broadcast_to(value, (2,) * rank + grid.shape), dtype=float)

        fields: dict[str, Any] = {
            name: SurfaceScalarField(grid, on_grid(value, 0), label=name)
            for name, value in self.curvature_invariants(t1, t2).items()
        }
        for name, tensor in [
            ("b_upper", self.curvature_upper(t1, t2)),
            ("c_upper", self.third_form_upper(t1, t2)),
        ]:
            fields[name] = SurfaceTensor2Field(grid, on_grid(tensor, 2), label=name)
        return fields
