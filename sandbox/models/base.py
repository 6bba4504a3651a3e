"""What every wrinkling model shares: the gradient-flow structure and the L + N split.

All models of the sandbox are gradient flows ∂t u = −δE/δu of an energy E (Eqs. 37,
33b, and the normal form), written as

    ∂t u = L u + N(u),    L = γ0 Δ − γ2 Δ² − a  with constant γ0, γ2, a,

where L is the stiff linear part a stiff solver treats exactly or implicitly, and N the
rest (nonlinear terms, and any spatial variation of γ0 and a). L comes in the form each
grid allows: eigenvalues in a diagonal basis (spectral sphere and plane,
:meth:`WrinklingPDE.linear_symbol`), blocks per θ1 mode (spectral torus,
:meth:`WrinklingPDE.linear_blocks`), or a sparse matrix (finite volumes,
:meth:`WrinklingPDE.linear_matrix`). A subclass provides
:attr:`linear_coefficients`, :meth:`nonlinear_rate` and :meth:`energy`; this class turns
them into a py-pde PDE (numpy and numba backends) and gives L in the grid's basis.

A model is also a plugin (entry-point group ``sandbox.models``, :mod:`.registry`): it
declares the name scenes give it (:attr:`WrinklingPDE.equation`), its coefficients (a
:class:`~sandbox.models.coefficients.Coefficients` dataclass) and how it is built from
them and a geometry (:meth:`WrinklingPDE.build`); scene validation,
``sandbox info``, the runner and the result files all read that one declaration.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np
import pde
from pde.pdes.base import PDEBase

from geometries.fields import SurfaceScalarField, is_surface_grid, surface_field
from geometries.grid import compiled_shell
from sandbox import theory

from .coefficients import Coefficients, TableI
from .spectral_basis import spectral_basis

Array = np.ndarray


class WrinklingPDE(PDEBase):
    """A gradient flow ∂t u = L u + N(u) of a scalar field u on a surface grid."""

    explicit_time_dependence = False
    complex_valued = False

    # --- the plugin declaration -------------------------------------------------------------
    equation: ClassVar[str] = ""
    """The name of the model in scenes (``model.equation``) and in ``sandbox info``."""
    Coefficients: ClassVar[type[Coefficients]]
    """The declaration of the coefficients a scene gives in ``model.coefficients``."""
    takes_table1: ClassVar[bool] = False
    """Whether ``model.material`` (Table I: κ, η, ν, c1, Σe) may replace the coefficients."""
    runs_on_meshes: ClassVar[bool] = False
    """Whether the model needs only what a mesh's operators give (Δ, Δ², (∇u)², pointwise
    terms: :mod:`geometries.mesh_grid`), not coordinate components of tensors."""

    @classmethod
    @abstractmethod
    def build(cls, coefficients: Coefficients, geometry: Any) -> WrinklingPDE:
        """The model with these coefficients on ``geometry``."""

    @classmethod
    def coefficients_from_table1(cls, table: TableI) -> dict[str, float]:
        """The model's coefficients from Table I (those of the seven it declares)."""
        values = table.coefficients()
        return {name: values[name] for name in cls.Coefficients.names() if name in values}

    @classmethod
    def pattern_wavelength(cls, coefficients: Coefficients) -> float | None:
        """λc = 2π/k_c, k_c² = −γ0/(2γ2) (Eq. 47), in the model's length unit; None where
        there is no preferred wavelength (γ0 ≥ 0) — grids are checked against it."""
        gamma0 = getattr(coefficients, "gamma0", None)
        gamma2 = getattr(coefficients, "gamma2", None)
        if gamma0 is None or gamma2 is None or gamma0 >= 0 or gamma2 <= 0:
            return None
        return 2 * math.pi / math.sqrt(-gamma0 / (2 * gamma2))

    @classmethod
    def nonlinearity(cls, coefficients: Coefficients, geometry: Any) -> float:
        """|B| of the normal form (Eq. 66) of the model's Eq. (43) coefficients: how
        strongly the quadratic couplings shape the pattern (the resolution a grid needs
        grows with it, :mod:`sandbox.resolution`); 0 where the normal form is undefined
        (γ0 ≥ 0, or no cubic saturation)."""
        values = coefficients.as_dict()
        eq43 = {k: values.get(k, 0.0) for k in ("gamma0", "gamma2", "b", "c", "Gamma1", "Gamma2")}
        try:
            return abs(float(theory.normal_form_B(**eq43)))
        except (ArithmeticError, ValueError):
            return 0.0

    @classmethod
    def scene_coefficients(
        cls, section: Mapping[str, Any], geometry: Any, problems: list[str]
    ) -> Coefficients | None:
        """The coefficients of a scene's ``model`` section (``coefficients``, or Table I's
        ``material`` where the model takes it), or None with the problems appended.

        On a sphere ``material.kappa`` defaults to h/R and, when given, must equal it."""
        coefficients, material = section.get("coefficients"), section.get("material")
        if (coefficients is None) == (material is None):
            problems.append("model: give exactly one of 'coefficients' or 'material' (Table I)")
            return None
        if coefficients is not None:
            return cls.Coefficients.from_mapping(coefficients, "model.coefficients", problems)
        if not cls.takes_table1:
            problems.append(
                f"model.material: {cls.equation!r} takes model.coefficients "
                f"{list(cls.Coefficients.names())}, not Table I"
            )
            return None
        table = cls.table1_inputs(material, geometry, problems)
        if table is None:
            return None
        try:
            values = cls.coefficients_from_table1(table)
        except ValueError as err:
            problems.append(f"model.material: {err}")
            return None
        return cls.Coefficients.from_mapping(values, "model.material (Table I)", problems)

    @staticmethod
    def table1_inputs(material: Any, geometry: Any, problems: list[str]) -> TableI | None:
        """The Table I inputs of ``model.material``, completed: on a sphere κ defaults to
        h/R and, when given, must equal it (None with the problems appended)."""
        if isinstance(material, Mapping) and getattr(geometry, "kind", None) == "sphere":
            curvature = 1.0 / geometry.radius
            kappa = material.get("kappa", curvature)
            if isinstance(kappa, int | float) and not math.isclose(kappa, curvature, rel_tol=1e-3):
                problems.append(
                    f"model.material.kappa: {kappa!r} is not h/R = {curvature:.6g} of the "
                    "sphere (geometry.radius); leave it out to use h/R"
                )
                return None
            material = {**material, "kappa": kappa}
        return TableI.from_mapping(material, "model.material", problems)

    @classmethod
    def from_scene(cls, section: Mapping[str, Any], geometry: Any) -> WrinklingPDE:
        """The model of a validated scene's ``model`` section on ``geometry``."""
        problems: list[str] = []
        coefficients = cls.scene_coefficients(section, geometry, problems)
        if coefficients is None:
            raise ValueError("; ".join(problems))
        return cls.build(coefficients, geometry)

    @property
    def description(self) -> dict[str, Any]:
        """What the result files record: the equation, the class and the coefficients."""
        cls = type(self)
        return {
            "equation": cls.equation,
            "class": f"{cls.__module__}:{cls.__qualname__}",
            "coefficients": self.coefficients.as_dict(),
        }

    @property
    @abstractmethod
    def coefficients(self) -> Coefficients:
        """The model's coefficients (an instance of :attr:`Coefficients`)."""

    # --- what a model provides ----------------------------------------------------------------
    @property
    @abstractmethod
    def linear_coefficients(self) -> tuple[float, float, float]:
        """(γ0, γ2, a) of the linear part L = γ0Δ − γ2Δ² − a (constants)."""

    @abstractmethod
    def nonlinear_rate(
        self, state_array: Array, grid, laplace_u: Array | None = None, du: Array | None = None
    ) -> Array:
        """N(u) = ∂t u − L u on grid values.

        ``laplace_u`` and ``du`` (the covariant gradient ∂_α u) pass values the caller
        has already, e.g. a spectral solver that gets them from its coefficients. A model
        with ``explicit_time_dependence`` (:class:`~sandbox.models.ramp.RampedPDE`) also
        takes the keyword ``t``: the solvers then pass each stage's time, N(u, t)."""

    @abstractmethod
    def energy(self, state: pde.ScalarField) -> float:
        """The energy whose gradient flow the model is."""

    def nonlinear_jvp(self, state_array: Array, direction: Array, grid) -> Array:
        """N'(u)v: the derivative of :meth:`nonlinear_rate` at u applied to v, exact.

        The linearisation of the formulas of N (not a difference quotient), on grid
        values and without the grid's projection, so that the Jacobian of the discrete
        rate is J v = P(L v + N'(u)v) (:mod:`sandbox.steady`). A model that does not
        provide it cannot be used for steady states and stability.

        Raises:
            NotImplementedError: the model has no exact linearisation.
        """
        msg = f"{type(self).__name__} has no exact linearisation (nonlinear_jvp) of N"
        raise NotImplementedError(msg)

    def nonlinear_stiffness(
        self, state_array: Array, grid, laplace_u: Array | None = None, du: Array | None = None
    ) -> tuple[float, float]:
        """How stiff N is at u: (σ0, σ1) = (max(0, −min C), max(0, max D)).

        For the linearisation N'(u)v = D(u)Δv + B(u)·∇v + C(u)v (D: the coefficient of the
        principal part relative to Δ), the solvers shift their split by S = s0 − s1Δ with
        s0 = σ0, s1 = σ1 where these exceed 1/dt (:mod:`sandbox.solvers.base`). A model
        that does not override this is never shifted."""
        return 0.0, 0.0

    def unbounded_growth(self) -> str | None:
        """Why solutions of the model itself can grow without bound, or None.

        The energies here are bounded below by their quartic term c u⁴/4; with c ≤ 0
        nothing bounds them, and a blow-up is the equation's, not the time stepping's
        (solvers say so in their remedy). Models without a coefficient ``c`` are bounded."""
        c = getattr(self, "parameters", {}).get("c")
        if c is not None and c <= 0:
            return f"c = {c:g} <= 0: no quartic term bounds the energy from below"
        return None

    def nonlinear_uses_laplace(self) -> bool:
        """Whether :meth:`nonlinear_rate` uses Δu (callers may then pass it in)."""
        return False

    def nonlinear_uses_gradient(self) -> bool:
        """Whether :meth:`nonlinear_rate` uses ∂_α u (callers may then pass it in)."""
        return True

    # --- the linear part ------------------------------------------------------------------------
    def linear_rate(self, state_array: Array, grid, laplace_u: Array | None = None) -> Array:
        """L u = γ0Δu − γ2Δ²u − a u on grid values."""
        gamma0, gamma2, a = self.linear_coefficients
        operators = grid.operators
        u = np.asarray(state_array, dtype=float)
        rate = -gamma2 * operators.bilaplace(u)
        if gamma0 != 0:
            rate += gamma0 * (operators.laplace(u) if laplace_u is None else laplace_u)
        if a != 0:
            rate -= a * u
        return rate

    def linear_symbol(self, grid) -> Array:
        """Eigenvalues of L per coefficient of the grid's diagonal basis.

        Sphere (per a_lm, ducc0 ordering): σ_l = γ0(−l(l+1)/R²) − γ2(l(l+1)/R²)² − a.
        Plane (per ``rfft2`` coefficient): σ_k = −γ0k² − γ2k⁴ − a.

        Raises:
            ValueError: the grid has no basis in which Δ is diagonal (torus, finite
                volumes); see :func:`~sandbox.models.spectral_basis.spectral_basis`.
        """
        gamma0, gamma2, a = self.linear_coefficients
        eigenvalues = spectral_basis(grid).laplacian_eigenvalues
        return gamma0 * eigenvalues - gamma2 * eigenvalues**2 - a

    def linear_blocks(self, grid) -> tuple[Any, Array]:
        """L per θ1 Fourier mode on grids whose Δ is block diagonal (the spectral torus).

        Returns the grid's :class:`~geometries.operators.base.BlockDiagonalBasis` and the
        blocks L_k = γ0 Δ_k − γ2 Δ_k² − a, shape ``(n1//2 + 1, n2, n2)``; apply them with
        ``basis.apply(u, blocks)``.
        """
        gamma0, gamma2, a = self.linear_coefficients
        basis = grid.operators.laplace_blocks()
        laplace = basis.blocks
        identity = np.eye(laplace.shape[-1])
        return basis, gamma0 * laplace - gamma2 * (laplace @ laplace) - a * identity

    def linear_matrix(self, grid) -> Any:
        """L = γ0 M − γ2 M² − a as a sparse matrix on ``u.ravel()`` (finite-volume grids)."""
        import scipy.sparse

        gamma0, gamma2, a = self.linear_coefficients
        laplace = grid.operators.laplace_matrix()
        identity = scipy.sparse.identity(laplace.shape[0], format="csr")
        return (gamma0 * laplace - gamma2 * (laplace @ laplace) - a * identity).tocsr()

    # --- the right-hand side ------------------------------------------------------------------
    def _rate_array(self, u: Array, grid) -> Array:
        """∂t u = L u + N(u) on grid values, with Δu computed at most once."""
        u = np.asarray(u, dtype=float)
        gamma0 = self.linear_coefficients[0]
        needs_laplace = gamma0 != 0 or self.nonlinear_uses_laplace()
        laplace_u = grid.operators.laplace(u) if needs_laplace else None
        rate = self.linear_rate(u, grid, laplace_u) + self.nonlinear_rate(u, grid, laplace_u)
        # the discrete equation lives in the grid's basis: products of resolved fields
        # have unresolved parts (beyond lmax on the sphere), which it drops
        return grid.operators.project(rate)

    def evolution_rate(self, state: pde.ScalarField, t: float = 0) -> pde.ScalarField:
        """∂t u as a :class:`~geometries.fields.SurfaceScalarField` on the grid of ``state``."""
        if not isinstance(state, pde.ScalarField):
            msg = f"{type(self).__name__} evolves a ScalarField, not {type(state).__name__}"
            raise TypeError(msg)
        require_surface_grid(state.grid, type(self).__name__)
        return SurfaceScalarField(
            state.grid, self._rate_array(state.data, state.grid), label="evolution rate"
        )

    def solve(self, state: pde.ScalarField, *args: Any, **kwargs: Any) -> Any:
        """py-pde's ``solve``, from ``state`` as a
        :class:`~geometries.fields.SurfaceScalarField` on surface grids (a py-pde
        ScalarField is converted), so that the states it returns are of that class."""
        require_surface_grid(getattr(state, "grid", None), type(self).__name__)
        return super().solve(surface_field(state), *args, **kwargs)

    def make_evolution_rate(self, state: pde.ScalarField, backend: Any) -> Callable:
        """``rhs(state_data, t)`` for py-pde's numpy or numba backend.

        The operators are Python (FFTs, ducc0), so the numba variant is a compiled shell
        that calls them in ``numba.objmode``: it lets py-pde's compiled steppers run, but
        it is not faster than the numpy backend.
        """
        name = getattr(backend, "name", backend)
        grid = state.grid
        require_surface_grid(grid, type(self).__name__)
        rate_array = self._rate_array

        def rate_py(state_data: Array, out: Array) -> None:
            out[...] = rate_array(state_data, grid)

        if name == "numpy":

            def rhs(state_data: Array, t: float = 0) -> Array:
                out = np.empty(state_data.shape)
                rate_py(state_data, out)
                return out

            return rhs
        if name == "numba":
            import numba as nb

            rate_compiled = compiled_shell(rate_py)

            @nb.njit
            def rhs_numba(state_data, t=0.0):  # pragma: no cover - compiled
                out = np.empty(state_data.shape)
                rate_compiled(state_data, out)
                return out

            return rhs_numba
        msg = (
            f"{type(self).__name__} has no evolution rate for the {name!r} backend; "
            "use backend='numpy' or 'numba'"
        )
        raise NotImplementedError(msg)  # py-pde's signal to try another backend

    # --- helpers ------------------------------------------------------------------------------
    @staticmethod
    def gradient_product(components: Array, du: Array, dv: Array) -> Array:
        """T^{αβ} ∂_αu ∂_βv of a symmetric tensor given as its components (T^{11}, T^{12},
        T^{22}): the bilinear form whose diagonal is the quadratic form q_T(u) of N, the
        piece its linearisation needs (q_T'(u)v = 2 T^{αβ}∂_αu∂_βv)."""
        t11, t12, t22 = components
        return t11 * du[0] * dv[0] + t12 * (du[0] * dv[1] + du[1] * dv[0]) + t22 * du[1] * dv[1]

    @staticmethod
    def integrate(grid, density: Array) -> float:
        """∫ density dω with the grid's cell volumes."""
        return float(np.sum(grid.cell_volumes * density))


def require_surface_grid(grid: Any, who: str) -> None:
    """Refuse a grid that is not a sandbox surface grid (a py-pde CartesianGrid, say):
    the models' operators (Laplace–Beltrami, curvature) come from a geometry, which
    ``geometry.make_grid(shape)`` attaches. For a 2-D Cartesian grid the message names
    the plane grid of the same cells.

    Raises:
        TypeError: naming the grid and the grid to use instead.
    """
    if is_surface_grid(grid):
        return
    name = type(grid).__name__
    msg = (
        f"{who} needs a surface grid of the sandbox (geometry.make_grid(shape), e.g. "
        f"geometries.Sphere(40).make_grid((128, 64))), not a {name}: its operators "
        "(Laplace–Beltrami, curvature) come from the geometry"
    )
    bounds, shape = getattr(grid, "axes_bounds", None), getattr(grid, "shape", ())
    if isinstance(grid, pde.CartesianGrid) and len(shape) == 2:
        (x0, x1), (y0, y1) = bounds
        lengths = f"{x1 - x0:g}, {y1 - y0:g}"
        shifted = "" if x0 == y0 == 0 else f" (with x, y shifted by {-x0:g}, {-y0:g})"
        periodic = "" if all(grid.periodic) else "; the sandbox's plane is periodic"
        msg += (
            f". For the plane this {name} means, use geometries.Plane({lengths})"
            f".make_grid(({shape[0]}, {shape[1]})): the same cell centres{shifted}{periodic}; "
            "a field moves over as SurfaceScalarField(plane_grid, field.data)"
        )
    raise TypeError(msg)
