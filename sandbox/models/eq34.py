r"""Eq. (34) of the seed: the generalized Swift–Hohenberg equation on any surface.

In units of the film thickness (h = 1),

    ∂t u = γ0Δu − γ2Δ²u − au − bu² − cu³
           + ½{(ν−1)[b^{αβ}∇_αu∇_βu + 2u∇_β(b^{αβ}∇_αu)] + 2ν[H(∇u)² − 2∇·(Hu∇u)]}
           + ½[(1−ν)u∇_β(u c^{αβ}∇_αu) − νRu(∇u)² + ν∇·(Ru²∇u)]            (34)

is the gradient flow ∂t u = −δĒ/δu of the energy (33b),

    Ē = ∫dω [γ0/2 (∇u)² + γ2/2 (Δu)² + a/2 u² + b/3 u³ + c/4 u⁴
             − ½((1−ν) b^{αβ}∇_αu∇_βu + 2νH(∇u)²) u + ¼((1−ν) c^{αβ}∇_αu∇_βu + νR(∇u)²) u²],

with the curvature fields b^{αβ}, c^{αβ}, H and R = 4H² − 2K of the geometry. On a
sphere (b^{αβ} = −a^{αβ}/R, c^{αβ} = a^{αβ}/R², H = −1/R) it reduces to Eq. (43) with
Γ1 = (1+ν)/(2R) and Γ2 = (1+ν)/(2R²).

The coefficients γ0, a, b, c are either constants (as in the seed's torus runs, which
neglect the O(κ²) curvature corrections of Eq. 33c) or the local curvature fields of
Eq. (33c) (:meth:`SurfaceWrinklingPDE.with_local_coefficients`). For local γ0 the term
γ0Δu becomes ∇·(γ0∇u), which keeps the equation the gradient flow of (33b).

What a scene does not need is not built: ν = 0 drops the H and R terms, a flat surface
all curvature terms, and no curvature field is computed for an inactive term.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numba as nb
import numpy as np
import pde

from geometries.operators.base import along_theta2
from geometries.validation import real_number
from sandbox import theory

from .base import WrinklingPDE
from .coefficients import Coefficients, TableI, coefficient
from .eq43 import ILL_POSED, in_memory_order

Array = np.ndarray

MATERIAL_PARAMETERS = ("gamma_bar", "a_tilde", "a2_tilde", "sigma_e", "c_tilde", "Es_over_Ef")
"""Inputs of the local coefficients of Eq. (33c) besides ν and the curvature."""


@nb.njit(cache=True, inline="always")
def _form(t11, t12, t22, d1, d2):  # pragma: no cover - compiled
    """T^{αβ} ∂_αu ∂_βu of a symmetric tensor."""
    return t11 * d1 * d1 + 2.0 * t12 * d1 * d2 + t22 * d2 * d2


@nb.njit(cache=True, parallel=True)
def _pointwise_terms(
    u,
    d1,
    d2,
    metric,
    curvature,
    third,
    H,
    R,
    a_variation,
    b,
    c,
    gamma0_variation,
    out,
    weights,
    flux,
    nu,
    tensor_terms,
    mean_terms,
    fluxes,
):  # pragma: no cover - compiled
    """Eq. (34) without its divergences, the weights of those and, with ``fluxes``, their
    flux (:meth:`SurfaceWrinklingPDE._pointwise`), rows in parallel, in one pass:

        out = −u[(a − ā) + u(b + cu)] + t ½(1−ν)(q_b − u q_c) + m ν q_a (H − ½Ru),
        w_metric = (γ0 − γ̄0) + m νu(½Ru − 2H),  w_curvature = (ν−1)u,  w_third = ½(1−ν)u²,
        flux^α = Σ_T w_T T^{αβ} ∂_βu   (T: metric, then the curvature tensor, the third form),

    with q_T = T^{αβ}∂_αu∂_βu, t, m the switches of the curvature-tensor and the mean-
    curvature terms (the weights of switched-off terms are not written). The tensors come
    as their components (T^{11}, T^{12}, T^{22}), the weights as rows of ``weights``."""
    n1, n2 = u.shape
    half_stiff = 0.5 * (1.0 - nu)
    a11, a12, a22 = metric
    b11, b12, b22 = curvature
    c11, c12, c22 = third
    for i in nb.prange(n1):
        for j in range(n2):
            x, g1, g2 = u[i, j], d1[i, j], d2[i, j]
            value = -x * (a_variation[i, j] + x * (b[i, j] + c[i, j] * x))
            w_metric = gamma0_variation[i, j]
            w_curvature = 0.0
            w_third = 0.0
            if tensor_terms:
                q_b = _form(b11[i, j], b12[i, j], b22[i, j], g1, g2)
                q_c = _form(c11[i, j], c12[i, j], c22[i, j], g1, g2)
                value += half_stiff * (q_b - x * q_c)
                w_curvature = (nu - 1.0) * x
                w_third = half_stiff * x * x
                weights[1, i, j] = w_curvature
                weights[2, i, j] = w_third
            if mean_terms:
                h, r = H[i, j], R[i, j]
                value += nu * _form(a11[i, j], a12[i, j], a22[i, j], g1, g2) * (h - 0.5 * r * x)
                w_metric += nu * x * (0.5 * r * x - 2.0 * h)
            out[i, j] = value
            weights[0, i, j] = w_metric
            if fluxes:
                f1 = w_metric * (a11[i, j] * g1 + a12[i, j] * g2)
                f2 = w_metric * (a12[i, j] * g1 + a22[i, j] * g2)
                if tensor_terms:
                    f1 += w_curvature * (b11[i, j] * g1 + b12[i, j] * g2)
                    f2 += w_curvature * (b12[i, j] * g1 + b22[i, j] * g2)
                    f1 += w_third * (c11[i, j] * g1 + c12[i, j] * g2)
                    f2 += w_third * (c12[i, j] * g1 + c22[i, j] * g2)
                flux[0, i, j] = f1
                flux[1, i, j] = f2


@dataclass(frozen=True, kw_only=True)
class Eq34Coefficients(Coefficients):
    """Constant coefficients of Eq. (34) (lengths in h, times in τ_h); the curvature
    couplings come from the geometry, weighted by the film's Poisson ratio ν."""

    gamma0: float = coefficient(doc="γ0, coefficient of Δu (negative: wrinkling)")
    gamma2: float = coefficient(1 / 12, "γ2, coefficient of −Δ²u", greater_than=0.0, why=ILL_POSED)
    a: float = coefficient(doc="coefficient of −u")
    b: float = coefficient(0.0, "coefficient of −u²", units="1/h")
    c: float = coefficient(0.0, "coefficient of −u³", units="1/h²")
    nu: float = coefficient(
        0.5, "Poisson ratio ν of the film", greater_than=-1.0, at_most=0.5, why="a Poisson ratio"
    )


class SurfaceWrinklingPDE(WrinklingPDE):
    """Eq. (34) with the curvature fields of ``geometry``.

    Args:
        geometry: the surface (a :class:`geometries.Geometry`); grids passed to the
            model must belong to it.
        gamma0, gamma2, a, c, b: constant coefficients (γ2 > 0).
        nu: the film's Poisson ratio ν, which weighs the curvature couplings.
    """

    equation: ClassVar[str] = "eq34"
    Coefficients: ClassVar[type[Coefficients]] = Eq34Coefficients
    takes_table1: ClassVar[bool] = True
    runs_on_meshes: ClassVar[bool] = True
    """A mesh's operators give the tensors in an orthonormal frame per vertex
    (:mod:`geometries.mesh_grid`); local coefficients (Eq. 33c) need a parametrisation."""

    def __init__(
        self,
        geometry: Any,
        gamma0: float,
        gamma2: float,
        a: float,
        c: float,
        nu: float,
        b: float = 0.0,
    ):
        super().__init__()
        self._coefficients = Eq34Coefficients(gamma0=gamma0, gamma2=gamma2, a=a, b=b, c=c, nu=nu)
        values = self._coefficients.as_dict()
        self.geometry = geometry
        self._parameters = values
        self.material: dict[str, float] | None = None
        self.nu = values["nu"]
        self._grid_data: dict[int, dict[str, Array]] = {}
        self._last_grid: Any = None
        self._last_fields: dict[str, Array] = {}

    @classmethod
    def with_local_coefficients(
        cls, geometry: Any, nu: float, **material: float
    ) -> SurfaceWrinklingPDE:
        """Eq. (34) with γ0, a, b, c the local curvature fields of Eq. (33c).

        Args:
            geometry: the surface.
            nu: Poisson ratio ν.
            **material: ``gamma_bar`` (γ̄), ``a_tilde``, ``a2_tilde``, ``sigma_e`` (Σe),
                ``c_tilde``, ``Es_over_Ef`` (see :func:`sandbox.theory.local_coefficients`).
        """
        missing = sorted(set(MATERIAL_PARAMETERS) - set(material))
        unknown = sorted(set(material) - set(MATERIAL_PARAMETERS))
        if missing or unknown:
            msg = (
                f"{cls.__name__}.with_local_coefficients: missing {missing}, unknown "
                f"{unknown}; expected {list(MATERIAL_PARAMETERS)}"
            )
            raise ValueError(msg)
        if getattr(geometry, "own_grid", False):  # a mesh: no (θ1, θ2) to average over
            msg = (
                f"{cls.__name__}.with_local_coefficients: {geometry!r} has no parametrisation "
                "(θ1, θ2) for the local coefficients of Eq. (33c); use constant coefficients"
            )
            raise ValueError(msg)
        values = {k: real_number(cls.__name__, k, v) for k, v in material.items()}
        means = cls._area_means(geometry, nu, values)
        model = cls(
            geometry, means["gamma0"], theory.GAMMA2, means["a"], means["c"], nu, b=means["b"]
        )
        model.material = values
        return model

    @staticmethod
    def _local_coefficients(
        geometry: Any,
        theta1: Array,
        theta2: Array,
        nu: float,
        material: dict[str, float],
        laplace_R: Array | float = 0.0,
    ) -> dict:
        invariants = geometry.curvature_invariants(theta1, theta2)
        return theory.local_coefficients(
            invariants["H"],
            invariants["K"],
            nu=nu,
            laplace_R=laplace_R,
            R=invariants["R"],
            S=invariants["S"],
            T=invariants["T"],
            **material,
        )

    @classmethod
    def _area_means(cls, geometry: Any, nu: float, material: dict[str, float]) -> dict:
        """Area means of the local coefficients: the constants of the linear part L."""
        grid = geometry.make_grid((64, 64), method="fd")
        local = cls._local_coefficients(geometry, *grid.coordinate_arrays, nu, material)
        volumes = grid.cell_volumes
        return {
            k: float(np.sum(volumes * np.broadcast_to(local[k], grid.shape)) / grid.volume)
            for k in ("gamma0", "a", "b", "c")
        }

    @classmethod
    def build(cls, coefficients: Coefficients, geometry: Any) -> SurfaceWrinklingPDE:
        """Eq. (34) with constant coefficients and the curvature fields of ``geometry``."""
        values = coefficients.as_dict()
        return cls(geometry, **values)

    @classmethod
    def nonlinearity(cls, coefficients: Coefficients, geometry: Any) -> float:
        """|B| of Eq. (66) with the couplings of the surface's largest principal curvature
        κ in the roles of Eq. (43)'s: Γ1 = (1+ν)κ/2, Γ2 = (1+ν)κ²/2 (what Eq. 34 reduces
        to on a sphere of that curvature)."""
        if getattr(geometry, "own_grid", False):  # a mesh: at its vertices
            invariants = geometry.curvature_invariants()
        else:
            (lo1, hi1), (lo2, hi2) = geometry.axes_bounds
            t1, t2 = np.meshgrid(np.linspace(lo1, hi1, 33), np.linspace(lo2, hi2, 129)[1:-1])
            invariants = geometry.curvature_invariants(t1, t2)
        H, K = np.asarray(invariants["H"]), np.asarray(invariants["K"])
        kappa = float(np.max(np.abs(H) + np.sqrt(np.maximum(H * H - K, 0.0))))
        values = coefficients.as_dict()
        eq43 = {
            **{k: values[k] for k in ("gamma0", "gamma2", "b", "c")},
            "Gamma1": (1 + values["nu"]) * kappa / 2,
            "Gamma2": (1 + values["nu"]) * kappa**2 / 2,
        }
        try:
            return abs(float(theory.normal_form_B(**eq43)))
        except (ArithmeticError, ValueError):
            return 0.0

    @classmethod
    def coefficients_from_table1(cls, table: TableI) -> dict[str, float]:
        """γ0, γ2, a, c of Table I and its ν; b and the Γ couplings are not taken: Eq. (34)
        gets its curvature couplings from the geometry, not from Table I's κ."""
        values = table.coefficients()
        return {**{k: values[k] for k in ("gamma0", "gamma2", "a", "c")}, "nu": table.nu}

    # --- description ------------------------------------------------------------------------
    @property
    def coefficients(self) -> Eq34Coefficients:
        """The constant coefficients (for local ones, Eq. 33c, their area means)."""
        return self._coefficients

    @property
    def description(self) -> dict[str, Any]:
        description = super().description
        if self.material is not None:
            description["local_coefficients"] = dict(self.material)
        return description

    @property
    def parameters(self) -> dict[str, Any]:
        """Geometry, constants and (for local coefficients) the material parameters."""
        params: dict[str, Any] = {"geometry": self.geometry.description, **self._parameters}
        if self.material is not None:
            params["material"] = dict(self.material)
        return params

    @property
    def curvature_terms(self) -> tuple[str, ...]:
        """The curvature couplings that are evaluated (empty on a flat surface)."""
        if self.geometry.flat:
            return ()
        terms = ["curvature_tensor", "third_form"]  # weighted by 1 − ν > 0
        if self.nu != 0:
            terms += ["mean_curvature", "R"]
        return tuple(terms)

    @property
    def active_terms(self) -> tuple[str, ...]:
        """Names of the evaluated terms, in the order of Eq. (34)."""
        p = self._parameters
        terms = [
            name
            for name, key in (
                ("laplace", "gamma0"),
                ("bilaplace", "gamma2"),
                ("linear", "a"),
                ("quadratic", "b"),
                ("cubic", "c"),
            )
            if p[key] != 0 or (self.material is not None and key != "gamma2")
        ]
        return tuple(terms) + self.curvature_terms

    @property
    def expression(self) -> str:
        """The right-hand side with only the active terms (human-readable, Eq. 34)."""
        pieces = {
            "laplace": "∇·(γ0∇u)" if self.material else f"{self._parameters['gamma0']!r}*Δu",
            "bilaplace": f"-{self._parameters['gamma2']!r}*Δ²u",
            "linear": "-a(x)*u" if self.material else f"-{self._parameters['a']!r}*u",
            "quadratic": "-b(x)*u²" if self.material else f"-{self._parameters['b']!r}*u²",
            "cubic": "-c(x)*u³" if self.material else f"-{self._parameters['c']!r}*u³",
            "curvature_tensor": f"{(self.nu - 1) / 2!r}*[b^ab ∂a u ∂b u + 2u ∇b(b^ab ∇a u)]",
            "third_form": f"{(1 - self.nu) / 2!r}*u ∇b(u c^ab ∇a u)",
            "mean_curvature": f"{self.nu!r}*[H(∇u)² - 2∇·(Hu∇u)]",
            "R": f"{self.nu / 2!r}*[∇·(Ru²∇u) - Ru(∇u)²]",
        }
        return " + ".join(pieces[t] for t in self.active_terms)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.parameters.items())
        return f"{type(self).__name__}({args})"

    # --- fields on a grid, built once per grid ----------------------------------------------
    def _fields(self, grid) -> dict[str, Array]:
        if grid is self._last_grid:  # the hot path: the same grid at every step
            return self._last_fields
        if grid.geometry != self.geometry:
            msg = f"{type(self).__name__} is for {self.geometry!r}, not {grid.geometry!r}"
            raise ValueError(msg)
        key = grid._cache_hash()
        if key not in self._grid_data:
            coordinates = grid.coordinate_arrays  # (θ1, θ2); a mesh: its vertex indices
            data: dict[str, Array] = {}
            if "mean_curvature" in self.curvature_terms or self.material is not None:
                invariants = self.geometry.curvature_invariants(*coordinates)
                for name in ("H", "R"):
                    field = np.broadcast_to(invariants[name], grid.shape)
                    # one θ1 column where that is all (a mesh's (n,) values as they are)
                    data[name] = along_theta2(field) if field.ndim == 2 else field
            if self.material is not None:
                laplace_R = grid.operators.laplace(np.array(data["R"]))
                local = self._local_coefficients(
                    self.geometry, *coordinates, self.nu, self.material, laplace_R=laplace_R
                )
                for name in ("gamma0", "a", "b", "c"):
                    data[name] = np.broadcast_to(local[name], grid.shape)
                gamma0, _, a = self.linear_coefficients
                data["gamma0_variation"] = data["gamma0"] - gamma0
                data["a_variation"] = data["a"] - a
            self._grid_data[key] = data
        self._last_grid, self._last_fields = grid, self._grid_data[key]
        return self._last_fields

    def nonlinear_uses_gradient(self) -> bool:
        return bool(self.curvature_terms) or self.material is not None

    # --- the L + N split ----------------------------------------------------------------------
    @property
    def linear_coefficients(self) -> tuple[float, float, float]:
        """(γ0, γ2, a) of L; for local coefficients their area means."""
        p = self._parameters
        return p["gamma0"], p["gamma2"], p["a"]

    def nonlinear_rate(
        self, state_array: Array, grid, laplace_u: Array | None = None, du: Array | None = None
    ) -> Array:
        """N(u) = ∂t u − L u: the polynomial, curvature and coefficient-variation terms."""
        u = np.asarray(state_array, dtype=float)
        if du is None and self.nonlinear_uses_gradient():
            du = grid.operators.covariant_gradient(u)
        operators = grid.operators
        centred = operators.fluxes_at_centres
        out, weights, flux = self._pointwise(u, grid, du, flux=centred)
        if weights:
            if centred:  # the kernel formed Σ_T w_T T∇u: one divergence of it
                out += operators.divergence_contravariant(flux)
            else:
                out += operators.divergence_form_sum(u, weights, du=du)
        return out

    def _pointwise(
        self, u: Array, grid, du: Array | None, flux: bool = False
    ) -> tuple[Array, dict[str, Array], Array | None]:
        """N without its divergences, the weights w_T of Σ_T ∇·(w_T T∇u) into which N
        collects them and, with ``flux``, the flux Σ_T w_T T∇u of those, in one pass over
        the grid (:func:`_pointwise_terms`). The weights follow from u∇·X = ∇·(uX) − X·∇u
        for the terms with a factor u outside:

            ½(ν−1)[q_b + 2u∇·(b∇u)] + ½(1−ν)u∇·(uc∇u)
                = ½(1−ν)(q_b − u q_c) + ∇·([(ν−1)u b + ½(1−ν)u² c]∇u),
            ν[H(∇u)² − 2∇·(Hu∇u)] + ½ν[∇·(Ru²∇u) − Ru(∇u)²]
                = ν(∇u)²(H − ½Ru) + ∇·(νu(½Ru − 2H)∇u),

        and for local coefficients γ0(θ) − γ0 on the metric (the variation about L's γ0);
        only the tensors of active terms get a weight."""
        fields, p = self._fields(grid), self._parameters
        tensor_terms = "curvature_tensor" in self.curvature_terms
        mean_terms = "mean_curvature" in self.curvature_terms
        local = self.material is not None

        def field(value: Any) -> Array:
            return np.broadcast_to(np.asarray(value, dtype=float), u.shape)

        zero = field(0.0)
        d1, d2 = (zero, zero) if du is None else (du[0], du[1])
        metric = self._components(grid, "metric", mean_terms or local)
        curvature = self._components(grid, "curvature", tensor_terms)
        third = self._components(grid, "third_form", tensor_terms)
        H, R = (field(fields["H"]), field(fields["R"])) if mean_terms else (zero, zero)
        if local:  # the spatial variation about the constants of L
            polynomial = [field(fields[k]) for k in ("a_variation", "b", "c", "gamma0_variation")]
        else:
            polynomial = [zero, field(p["b"]), field(p["c"]), zero]
        out = np.empty_like(u)
        weight_rows = np.empty((3, *u.shape))
        flux_rows = np.empty((2, *u.shape)) if flux else np.empty((2, 1, 1))  # unused
        arrays = in_memory_order(
            u, d1, d2, metric, curvature, third, H, R, *polynomial, out, weight_rows, flux_rows
        )
        _pointwise_terms(*arrays, self.nu, tensor_terms, mean_terms, flux)
        weights: dict[str, Array] = {}
        if local or mean_terms:
            weights["metric"] = weight_rows[0]
        if tensor_terms:
            weights["curvature"], weights["third_form"] = weight_rows[1], weight_rows[2]
        return out, weights, flux_rows if flux else None

    def _components(self, grid, name: str, needed: bool) -> Array:
        """(T^{11}, T^{12}, T^{22}) of tensor ``name`` on the grid, ``(3, n1, n2)``: one θ1
        column seen along all of them where the tensor does not vary along θ1; zeros where
        not ``needed`` (nothing is built). Cached with the grid's fields."""
        if not needed:
            return np.broadcast_to(0.0, (3, *grid.shape))
        fields = self._fields(grid)
        key = f"components_{name}"
        if key not in fields:
            tensor = grid.operators.tensor(name)
            parts = (tensor[0, 0], tensor[0, 1], tensor[1, 1])
            if all(part.strides[0] == 0 for part in parts):  # along θ2 only
                column = np.stack([part[:1] for part in parts])
                fields[key] = np.broadcast_to(column, (3, *grid.shape))
            else:
                fields[key] = np.stack(parts)
        return fields[key]

    def nonlinear_jvp(self, state_array: Array, direction: Array, grid) -> Array:
        """N'(u)v, exact, of N in the form of :meth:`_pointwise`,

            N = −u[(a − ā) + u(b + cu)] + t ½(1−ν)(q_b − u q_c) + m ν q_a (H − ½Ru)
                + Σ_T ∇·(w_T(u) T∇u),

        with q_T(u, v) = T^{αβ}∂_αu∂_βv (q_T = q_T(u, u)):

            N'(u)v = −v[(a − ā) + 2bu + 3cu²]
                     + t ½(1−ν)[2q_b(u, v) − v q_c − 2u q_c(u, v)]
                     + m ν[2q_a(u, v)(H − ½Ru) − ½R v q_a]
                     + Σ_T ∇·(w_T(u) T∇v) + Σ_T ∇·(w_T'(u) v T∇u),

        w_metric' = mν(Ru − 2H), w_curvature' = ν − 1, w_third' = (1−ν)u. The divergences
        are the grid's (:meth:`divergence_form_sum`, linear in u and in the weights), so
        this is the derivative of the discrete N of :meth:`nonlinear_rate`."""
        operators = grid.operators
        fields, p, nu = self._fields(grid), self._parameters, self.nu
        u = np.asarray(state_array, dtype=float)
        v = np.asarray(direction, dtype=float)
        if self.material is not None:
            a_variation, b, c = fields["a_variation"], fields["b"], fields["c"]
        else:
            a_variation, b, c = 0.0, p["b"], p["c"]
        jvp = -v * (a_variation + u * (2.0 * b + 3.0 * c * u))
        if not self.nonlinear_uses_gradient():
            return jvp
        terms = self.curvature_terms
        du, dv = operators.covariant_gradient(u), operators.covariant_gradient(v)
        _, weights, _ = self._pointwise(u, grid, du)
        derivatives: dict[str, Array] = {}  # w_T'(u) v
        if "curvature_tensor" in terms:
            curvature = self._components(grid, "curvature", True)
            third = self._components(grid, "third_form", True)
            jvp += (
                0.5
                * (1.0 - nu)
                * (
                    2.0 * self.gradient_product(curvature, du, dv)
                    - v * self.gradient_product(third, du, du)
                    - 2.0 * u * self.gradient_product(third, du, dv)
                )
            )
            derivatives["curvature"] = (nu - 1.0) * v
            derivatives["third_form"] = (1.0 - nu) * u * v
        if "mean_curvature" in terms:
            H, R = fields["H"], fields["R"]
            metric = self._components(grid, "metric", True)
            jvp += nu * (
                2.0 * self.gradient_product(metric, du, dv) * (H - 0.5 * R * u)
                - 0.5 * R * v * self.gradient_product(metric, du, du)
            )
            derivatives["metric"] = nu * (R * u - 2.0 * H) * v
        if weights:
            jvp += operators.divergence_form_sum(v, weights, du=dv)
        if derivatives:
            jvp += operators.divergence_form_sum(u, derivatives, du=du)
        return jvp

    def nonlinear_stiffness(
        self, state_array: Array, grid, laplace_u: Array | None = None, du: Array | None = None
    ) -> tuple[float, float]:
        """(max(0, −min C), max(0, max D)) of N'(u)v = D·(principal part) + B·∇v + Cv.

        With the fluxes of :meth:`nonlinear_rate`, Σ_T ∇·(w_T(u) T∇u), the principal part
        of N' is Σ_T w_T T^{αβ}∂_α∂_β v; D is its largest eigenvalue relative to the metric
        (per point: the eigenvalues of the mixed tensor Σ_T w_T T^α_β). The zeroth-order
        coefficient is C = N'(u)·1: the derivative of the polynomial, −½(1−ν)c^{αβ}∇_αu∇_βu
        − ½νR(∇u)², and Σ_T ∇·(w_T'(u) T∇u)."""
        operators = grid.operators
        fields = self._fields(grid)
        u = np.asarray(state_array, dtype=float)
        nu = self.nu
        if self.material is not None:
            zeroth = -fields["a_variation"] - u * (2 * fields["b"] + 3 * fields["c"] * u)
        else:
            zeroth = -u * (2 * self._parameters["b"] + 3 * self._parameters["c"] * u)
        terms = self.curvature_terms
        if du is None and self.nonlinear_uses_gradient():
            du = operators.covariant_gradient(u)
        _, weights, _ = self._pointwise(u, grid, du)
        derivatives: dict[str, Array] = {}  # w_T'(u)
        if "curvature_tensor" in terms:
            zeroth = zeroth - 0.5 * (1 - nu) * operators.quadratic_form(u, "third_form", du=du)
            derivatives["curvature"] = np.full(u.shape, nu - 1.0)
            derivatives["third_form"] = (1 - nu) * u
        if "mean_curvature" in terms:
            H, R = fields["H"], fields["R"]
            zeroth = zeroth - 0.5 * nu * R * operators.gradient_squared(u, du=du)
            derivatives["metric"] = nu * (R * u - 2 * H)
        if derivatives:
            zeroth = zeroth + operators.divergence_form_sum(u, derivatives, du=du)
        principal = self._largest_relative_eigenvalue(grid, weights) if weights else 0.0
        return max(0.0, -float(np.min(zeroth))), max(0.0, principal)

    def _largest_relative_eigenvalue(self, grid, weights: dict[str, Array]) -> float:
        """max over the grid of the largest eigenvalue of Σ_T w_T T^α_β (mixed tensors)."""
        mixed = np.zeros((2, 2, *grid.shape))
        for name, weight in weights.items():
            mixed += self._mixed_tensor(grid, name) * weight
        half_trace = 0.5 * (mixed[0, 0] + mixed[1, 1])
        # (trace/2)² − det without its cancellation: exactly 0 for isotropic tensors (the
        # sphere), where the square root would turn rounding into a relative 1e-8
        discriminant = 0.25 * (mixed[0, 0] - mixed[1, 1]) ** 2 + mixed[0, 1] * mixed[1, 0]
        return float(np.max(half_trace + np.sqrt(np.maximum(discriminant, 0.0))))

    def _mixed_tensor(self, grid, name: str) -> Array:
        """T^α_β = T^{αγ} a_{γβ} at the cell centres (cached with the grid's fields)."""
        fields = self._fields(grid)
        key = f"mixed_{name}"
        if key not in fields:
            if getattr(grid.operators, "orthonormal_frame", False):  # a mesh: a_{αβ} = δ
                lower = np.eye(2).reshape(2, 2, *(1,) * len(grid.shape))
            else:
                lower = self.geometry.metric(*grid.coordinate_arrays)
            lower = lower * np.ones((2, 2, *grid.shape))
            fields[key] = np.einsum("ag...,gb...->ab...", grid.operators.tensor(name), lower)
        return fields[key]

    # --- the energy ---------------------------------------------------------------------------
    def energy(self, state: pde.ScalarField) -> float:
        """Ē of Eq. (33b) as a surface integral with the grid's cell volumes.

        For constant γ0 the term is evaluated as −(γ0/2)∫uΔu dω (equal on closed and
        periodic surfaces), consistent with the discrete Δ of the rate.
        """
        grid = state.grid
        operators = grid.operators
        fields = self._fields(grid)
        u = np.asarray(state.data, dtype=float)
        p, nu = self._parameters, self.nu
        laplace_u = operators.laplace(u)
        density = 0.5 * p["gamma2"] * laplace_u**2
        coefficients = fields if self.material is not None else p
        need_gradient = self.material is not None or "mean_curvature" in self.curvature_terms
        gradient_squared = operators.gradient_squared(u) if need_gradient else None
        if self.material is not None:
            density += 0.5 * coefficients["gamma0"] * gradient_squared
        else:
            density -= 0.5 * p["gamma0"] * u * laplace_u
        u2 = u * u  # products, not powers: numpy's u**3 is ~100x slower than u*u*u
        density += u2 * (
            0.5 * coefficients["a"] + u * (coefficients["b"] / 3 + 0.25 * coefficients["c"] * u)
        )
        terms = self.curvature_terms
        if "curvature_tensor" in terms:
            density -= 0.5 * (1 - nu) * operators.quadratic_form(u, "curvature") * u
            density += 0.25 * (1 - nu) * operators.quadratic_form(u, "third_form") * u2
        if "mean_curvature" in terms:
            H, R = fields["H"], fields["R"]
            density -= nu * H * gradient_squared * u
            density += 0.25 * nu * R * gradient_squared * u**2
        return self.integrate(grid, density)
