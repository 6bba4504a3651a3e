"""The interface every operator family implements, and the operators built from it.

A family discretises the surface calculus of the seed (Eqs. 8–11) on one grid. It works
on plain arrays of cell values, shape ``(n_theta1, n_theta2)``, and knows nothing of
py-pde; :mod:`geometries.grid` adapts it to py-pde's operator registry.

Two primitives define a family:

- :meth:`covariant_gradient`: ∂_α u, the covariant components of ∇u (Eq. 8);
- :meth:`divergence_contravariant`: ∇_α V^α = (1/√a) ∂_α(√a V^α) (Eq. 11a contracted).

Everything else follows, and a family overrides what its basis does better (the
Laplace–Beltrami operator is diagonal in spherical harmonics; finite volumes want a
compact stencil):

- Laplace–Beltrami Δu = ∇_α(a^{αβ} ∂_β u) (Eq. 10), and Δ²u;
- the divergence form ∇_β(w T^{αβ} ∇_α u) for T ∈ {a, b, c} and a weight field w, which
  covers ∇·(f∇u) and the curvature-contracted terms of Eq. (34);
- the contractions T^{αβ} ∂_α u ∂_β u and the vectors T^{αβ} ∂_β u.

Vectors handed to and returned from the py-pde layer use the frame of unit tangents
e_α = a_α/|a_α| (physical components, as py-pde's curvilinear grids do): orthonormal on an
orthogonal parametrisation (a_12 = 0). Families that handle general metrics
(``general_metrics``: finite volumes, with cross fluxes) take any regular parametrisation;
there e_α is a unit but oblique frame, V = V^α a_α has the components |a_α| V^α, and
:meth:`OperatorFamily.gradient` is |a_α| a^{αβ} ∂_β u. The other families (spectral bases)
need a_12 = 0, which :class:`OperatorFamily` checks.

The heat semigroup exp(tΔ) (:meth:`OperatorFamily.heat_kernel`, behind ``field.smooth``)
is applied in the family's own basis of Δ: the diagonal one where there is one (spherical
harmonics, the plane's FFT), else the eigenvectors of the θ1-mode blocks
(:meth:`BlockDiagonalBasis.eigenbasis`), else the action of the sparse matrix exponential.

This module is the bottom layer of :mod:`geometries`: it imports nothing of the package.
A family needs only what :class:`SurfaceGeometry` lists, so it takes any geometry object
(duck-typed) and never imports :mod:`geometries.base`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import numba as nb
import numpy as np
import scipy.fft

from . import threads

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix

Array = np.ndarray


class SurfaceGeometry(Protocol):
    """What operator families and grids use of a geometry (:class:`geometries.Geometry`).

    Stated here, in the bottom layer, so that families and :mod:`geometries.grid` take
    any such object without importing :mod:`geometries.base` (imports run one way)."""

    axes: tuple[str, str]
    axes_bounds: tuple[tuple[float, float], tuple[float, float]]
    periodic: tuple[bool, bool]
    theta2_ends: str
    flat: bool

    @property
    def description(self) -> dict[str, Any]: ...
    def spectral_family(self) -> type | None: ...
    def make_grid(self, shape: tuple[int, int], method: str = ..., nodes: str = ...) -> Any: ...
    def embedding(self, theta1: Array, theta2: Array) -> Array: ...
    def tangents(self, theta1: Array, theta2: Array) -> Array: ...
    def second_derivatives(self, theta1: Array, theta2: Array) -> Array: ...
    def metric(self, theta1: Array, theta2: Array) -> Array: ...
    def inverse_metric(self, theta1: Array, theta2: Array) -> Array: ...
    def sqrt_det_metric(self, theta1: Array, theta2: Array) -> Array: ...
    def curvature_upper(self, theta1: Array, theta2: Array) -> Array: ...
    def third_form_upper(self, theta1: Array, theta2: Array) -> Array: ...


TENSORS = ("metric", "curvature", "third_form")
"""Names of the contravariant tensors: a^{αβ}, b^{αβ}, c^{αβ}."""


@dataclass(frozen=True)
class DiagonalBasis:
    """A basis in which Δ is diagonal: what a stiff solver needs to treat L exactly.

    Attributes:
        kind: 'spherical_harmonics' or 'fourier'.
        forward: grid values ``(n1, n2)`` → coefficients.
        backward: coefficients → grid values ``(n1, n2)``.
        laplacian_eigenvalues: eigenvalue of Δ for each coefficient.
    """

    kind: str
    forward: Callable[[Array], Array]
    backward: Callable[[Array], Array]
    laplacian_eigenvalues: Array
    covariant_gradient: Callable[[Array], Array] | None = None
    """coefficients → ∂_α u on the grid, without a forward transform (if the basis can)."""

    def apply(self, symbol: Array, u: Array) -> Array:
        """The operator with eigenvalues ``symbol`` applied to grid values ``u``."""
        return self.backward(symbol * self.forward(u))

    def fields(self, coefficients: Array, laplace: bool, gradient: bool) -> tuple:
        """(u, Δu, ∂_α u) on the grid from the coefficients; Δu, ∂_α u only where asked
        (and ∂_α u where the basis offers it), else None."""
        u = self.backward(coefficients)
        laplace_u = self.backward(self.laplacian_eigenvalues * coefficients) if laplace else None
        du = None
        if gradient and self.covariant_gradient is not None:
            du = self.covariant_gradient(coefficients)
        return u, laplace_u, du


@dataclass(frozen=True)
class BlockDiagonalBasis:
    """A basis in which Δ is block diagonal: Fourier along θ1, grid values along θ2.

    Where the metric does not depend on θ1, Δ commutes with θ1 translations, so after a
    real FFT along θ1 it acts on each θ1 mode separately as an (n2 × n2) matrix on the θ2
    grid values; a stiff solver factors one small matrix per mode.

    Attributes:
        kind: 'fourier_theta1'.
        forward: grid values ``(n1, n2)`` → θ1 modes ``(n1//2 + 1, n2)`` (``rfft`` along θ1).
        backward: θ1 modes → grid values ``(n1, n2)`` (``irfft`` along θ1, ``n = n1``).
        blocks: ``(n1//2 + 1, n2, n2)`` complex; ``blocks[k]`` is Δ on θ1 mode k.
    """

    kind: str
    forward: Callable[[Array], Array]
    backward: Callable[[Array], Array]
    blocks: Array

    @classmethod
    def along_theta1(cls, n1: int, blocks: Array) -> BlockDiagonalBasis:
        """The basis of the real FFT along θ1 (n1 cells) with ``(n1//2 + 1, n2, n2)`` blocks."""
        return cls(
            "fourier_theta1",
            lambda u: scipy.fft.rfft(u, axis=0, workers=threads.count()),
            lambda modes: scipy.fft.irfft(modes, n1, axis=0, workers=threads.count()),
            blocks,
        )

    def apply(self, u: Array, blocks: Array | None = None) -> Array:
        """The block operator ``blocks`` (Δ if omitted) applied to grid values ``u``."""
        blocks = self.blocks if blocks is None else blocks
        return self.backward(np.einsum("kij,kj->ki", blocks, self.forward(u)))

    def eigenbasis(self, weights: Array, rtol: float = 1e-8) -> DiagonalBasis | None:
        """Δ diagonalised: the eigenvectors of every θ1-mode block, or None.

        Δ is self-adjoint for the quadrature weights w (the cell volumes of a ring), so
        each real block L_k becomes symmetric under S_k = W^{1/2} L_k W^{-1/2},
        W = diag(w along θ2), with real eigenvalues and orthogonal Q_k (S_k = Q_k M_k Q_kᵀ).
        Then forward = Qᵀ W^{1/2} rfft_θ1 and backward = irfft_θ1 W^{-1/2} Q, orthonormal for
        the weights: the constant (k = 0, μ = 0) stays separate from every other
        eigenvector. Where the blocks commute with the reflection θ2 → −θ2 (the torus: its
        metric is even in θ2) they split into even and odd halves, which halves the cost
        of each transform. Solvers (L exactly) and the heat kernel (``smooth``) share it.

        Args:
            weights: the (n2,) positive weights along θ2.
            rtol: largest relative imaginary or non-symmetric part of S_k accepted (else
                None: Δ is not self-adjoint for these weights).
        """
        weights = np.asarray(weights, dtype=float)
        n2 = self.blocks.shape[1]
        if weights.shape != (n2,) or not np.all(weights > 0):
            return None
        root = np.sqrt(weights)
        similar = root[None, :, None] * self.blocks / root[None, None, :]
        symmetric = 0.5 * (similar.real + np.swapaxes(similar.real, 1, 2))
        scale = float(np.max(np.abs(symmetric))) or 1.0
        if np.max(np.abs(similar - symmetric)) > rtol * scale:
            return None
        forward_modes, backward_modes = self.forward, self.backward
        half = n2 // 2
        reflected = symmetric[:, ::-1, ::-1]
        if n2 % 2 or np.max(np.abs(reflected - symmetric)) > 1e-12 * scale:
            eigenvalues, vectors = np.linalg.eigh(symmetric)
            vectors_t = np.ascontiguousarray(np.swapaxes(vectors, 1, 2))

            def forward(u: Array) -> Array:
                return _per_mode(vectors_t, forward_modes(u) * root)

            def backward(coefficients: Array) -> Array:
                return backward_modes(_per_mode(vectors, coefficients) / root)

            return DiagonalBasis(f"{self.kind}_eigenvectors", forward, backward, eigenvalues)

        # even/odd coordinates y± = (x_j ± x_{n2−1−j})/√2, j < n2/2, block-diagonalise S
        top, flip = symmetric[:, :half, :half], symmetric[:, :half, ::-1][:, :, :half]
        values_even, vectors_even = np.linalg.eigh(top + flip)
        values_odd, vectors_odd = np.linalg.eigh(top - flip)
        eigenvalues = np.concatenate([values_even, values_odd], axis=1)
        even_t = np.ascontiguousarray(np.swapaxes(vectors_even, 1, 2))
        odd_t = np.ascontiguousarray(np.swapaxes(vectors_odd, 1, 2))
        vectors_even, vectors_odd = (np.ascontiguousarray(v) for v in (vectors_even, vectors_odd))
        scaled_root = np.sqrt(0.5) * root  # the fold's 1/√2 and the weights' root at once
        scaled_inverse_root = np.sqrt(0.5) / root

        def forward(u: Array) -> Array:
            halves = np.empty((self.blocks.shape[0], n2), dtype=complex)
            _fold(forward_modes(u), scaled_root, halves)
            out = np.empty_like(halves)
            _per_mode_into(even_t, halves, 0, out)
            _per_mode_into(odd_t, halves, half, out)
            return out

        def backward(coefficients: Array) -> Array:
            halves = np.empty_like(coefficients)
            coefficients = np.ascontiguousarray(coefficients)
            _per_mode_into(vectors_even, coefficients, 0, halves)
            _per_mode_into(vectors_odd, coefficients, half, halves)
            x = np.empty_like(halves)
            _unfold(halves, scaled_inverse_root, x)
            return backward_modes(x)

        return DiagonalBasis(f"{self.kind}_eigenvectors", forward, backward, eigenvalues)


@nb.njit(cache=True, parallel=True, fastmath=True)
def _per_mode_into(matrices, x, start, out):  # pragma: no cover - compiled
    """out[k, start + i] = Σ_j matrices[k, i, j] x[k, start + j]: real matrices times
    complex vectors (a column range of contiguous arrays: unit strides, so that the sums
    vectorise), the θ1 modes in parallel (each product by one thread in a fixed order:
    the thread count changes no bit)."""
    modes, rows, columns = matrices.shape
    for k in nb.prange(modes):
        for i in range(rows):
            real = 0.0
            imag = 0.0
            for j in range(columns):
                entry = matrices[k, i, j]
                real += entry * x[k, start + j].real
                imag += entry * x[k, start + j].imag
            out[k, start + i] = complex(real, imag)


def _per_mode(matrices: Array, x: Array) -> Array:
    """Real matrices times complex vectors, batched over θ1 modes."""
    out = np.empty(matrices.shape[:2], dtype=complex)
    _per_mode_into(matrices, np.ascontiguousarray(x, dtype=complex), 0, out)
    return out


@nb.njit(cache=True, parallel=True)
def _fold(x, scaled_root, out):  # pragma: no cover - compiled
    """out = [y+ | y−], y± = (r x)_j ± (r x)_{n2−1−j}, j < n2/2, per mode (r: the root of
    the weights over √2)."""
    modes, n2 = x.shape
    half = n2 // 2
    for k in nb.prange(modes):
        for j in range(half):
            near = x[k, j] * scaled_root[j]
            far = x[k, n2 - 1 - j] * scaled_root[n2 - 1 - j]
            out[k, j] = near + far
            out[k, half + j] = near - far


@nb.njit(cache=True, parallel=True)
def _unfold(halves, scaled_inverse_root, out):  # pragma: no cover - compiled
    """The inverse of :func:`_fold`: x from [y+ | y−], with 1/(√2 root) of the weights."""
    modes, n2 = halves.shape
    half = n2 // 2
    for k in nb.prange(modes):
        for j in range(half):
            even, odd = halves[k, j], halves[k, half + j]
            out[k, j] = (even + odd) * scaled_inverse_root[j]
            out[k, n2 - 1 - j] = (even - odd) * scaled_inverse_root[n2 - 1 - j]


def along_theta2(values: Array) -> Array:
    """``values`` (..., n1, n2) as one θ1 column broadcast along θ1 where every column is the
    same (a read-only view: the pointwise kernels then read n2 values, not n1 n2), else
    as they are."""
    first = values[..., :1, :]
    if np.array_equal(np.broadcast_to(first, values.shape), values):
        return np.broadcast_to(first, values.shape)
    return values


@nb.njit(cache=True, parallel=True)
def _diagonal_quadratic(t11, t22, d1, d2, out):  # pragma: no cover - compiled
    """out = T^{11} (∂_1 u)² + T^{22} (∂_2 u)² (rows in parallel)."""
    n1, n2 = out.shape
    for i in nb.prange(n1):
        for j in range(n2):
            out[i, j] = t11[i, j] * d1[i, j] * d1[i, j] + t22[i, j] * d2[i, j] * d2[i, j]


@nb.njit(cache=True, parallel=True)
def _add_diagonal_flux(t11, t22, weight, d1, d2, out):  # pragma: no cover - compiled
    """out[α] += w T^{αα} ∂_α u (rows in parallel)."""
    n1, n2 = weight.shape
    for i in nb.prange(n1):
        for j in range(n2):
            out[0, i, j] += weight[i, j] * (t11[i, j] * d1[i, j])
            out[1, i, j] += weight[i, j] * (t22[i, j] * d2[i, j])


class OperatorFamily(ABC):
    """Discrete surface operators of one kind on one grid.

    Args:
        geometry: the surface.
        axes_coords: cell-centre coordinates along θ1 and θ2.
    """

    method: ClassVar[str]
    """The name under which grids ask for this family ('spectral' or 'fd')."""
    fluxes_at_centres: ClassVar[bool] = True
    """Whether :meth:`divergence_form_sum` is :meth:`divergence_contravariant` of the flux
    Σ_T w_T T^{αβ}∂_βu formed at the cell centres, so that a model may form that flux in a
    pass of its own (finite volumes form theirs on the faces)."""
    node_kinds: ClassVar[tuple[str, ...]] = ("uniform",)
    """The θ2 points the family works on: "uniform" (cell centres) and any of its own."""
    general_metrics: ClassVar[bool] = False
    """Whether the family handles a_12 ≠ 0 (else a non-orthogonal geometry is refused)."""

    def __init__(
        self, geometry: SurfaceGeometry, axes_coords: tuple[Array, Array], nodes: str = "uniform"
    ):
        if nodes not in self.node_kinds:
            msg = (
                f"{type(self).__name__}: nodes={nodes!r} is not valid; choose one of "
                f"{list(self.node_kinds)}"
            )
            raise ValueError(msg)
        self.geometry = geometry
        self.nodes = nodes
        self.axes_coords = axes_coords
        self.shape = (len(axes_coords[0]), len(axes_coords[1]))
        self.spacing = tuple(float(c[1] - c[0]) for c in axes_coords)
        t1, t2 = np.meshgrid(*axes_coords, indexing="ij")
        self.coordinates = (t1, t2)
        metric = np.broadcast_to(geometry.metric(t1, t2), (2, 2, *self.shape))
        scale = np.sqrt(np.abs(metric[0, 0] * metric[1, 1]))
        self.orthogonal = bool(np.max(np.abs(metric[0, 1])) <= 1e-12 * np.max(scale))
        """Whether a_12 = 0 (to round-off) at every cell centre."""
        if not (self.orthogonal or self.general_metrics):
            msg = (
                f"{geometry!r}: the parametrisation is not orthogonal (a_12 != 0); "
                f"{type(self).__name__} needs orthogonal coordinates (use method='fd', "
                "whose finite volumes take any regular parametrisation)"
            )
            raise ValueError(msg)
        self.scale_factors = along_theta2(np.sqrt(np.array([metric[0, 0], metric[1, 1]])))
        """|a_α| = √a_αα at cell centres: physical component = |a_α| × contravariant."""
        self.sqrt_det = along_theta2(np.broadcast_to(geometry.sqrt_det_metric(t1, t2), self.shape))
        self._tensors: dict[str, Array] = {}
        self._diagonal: dict[str, bool] = {}  # tensors with T^{12} = T^{21} = 0 exactly
        self._heat: dict[str, Any] = {}  # the eigenbasis of Δ, built on first use

    @classmethod
    def theta2_nodes(cls, n2: int, nodes: str) -> Array:
        """The θ2 of the n2 rings of a grid of ``nodes`` other than "uniform" (ascending).

        Raises:
            ValueError: the family has no such grid.
        """
        msg = f"{cls.__name__} has no {nodes!r} nodes; choose one of {list(cls.node_kinds)}"
        raise ValueError(msg)

    # --- geometric data, built on first use only ------------------------------------------
    def tensor(self, name: str) -> Array:
        """Contravariant tensor ``name`` ∈ TENSORS at the cell centres, ``(2, 2, n1, n2)``.

        Computed on first use, so a grid whose models never ask for curvature builds none;
        where it does not vary along θ1 (surfaces of revolution) it is one θ1 column seen
        along all of them (:func:`along_theta2`, read-only).
        """
        if name not in self._tensors:
            tensor = along_theta2(self._compute_tensor(name))
            self._tensors[name] = tensor
            self._diagonal[name] = not np.any(tensor[0, 1]) and not np.any(tensor[1, 0])
        return self._tensors[name]

    def built_tensors(self) -> set[str]:
        """Names of the tensors this family has computed so far (for pruning checks)."""
        return set(self._tensors)

    def _compute_tensor(self, name: str) -> Array:
        t1, t2 = self.coordinates
        return np.array(np.broadcast_to(self.tensor_function(name)(t1, t2), (2, 2, *self.shape)))

    def tensor_function(self, name: str) -> Callable[[Array, Array], Array]:
        """The geometry's function (θ1, θ2) → T^{αβ} for ``name`` ∈ TENSORS."""
        functions = {
            "metric": self.geometry.inverse_metric,
            "curvature": self.geometry.curvature_upper,
            "third_form": self.geometry.third_form_upper,
        }
        if name not in functions:
            msg = f"unknown tensor {name!r}; valid: {list(TENSORS)}"
            raise ValueError(msg)
        return functions[name]

    def diagonal_basis(self) -> DiagonalBasis | None:
        """The basis in which this family's Δ is diagonal, or None where there is none."""
        return None

    def laplacian_eigenbasis(self) -> DiagonalBasis | None:
        """A basis in which this family's Δ is diagonal, or None; built once and cached.

        :meth:`diagonal_basis` where the family has one (spherical harmonics, the plane's
        FFT); else the eigenvectors of the θ1-mode blocks of :meth:`laplace_blocks`
        (surfaces of revolution, the torus), which are self-adjoint for the cell volumes
        (:meth:`BlockDiagonalBasis.eigenbasis`); None where Δ has neither form."""
        cache = self.__dict__.setdefault("_heat", {})
        if "basis" in cache:
            return cache["basis"]
        basis = self.diagonal_basis()
        if basis is None:
            volumes = np.asarray(self.cell_volumes(), dtype=float) * np.ones(self.shape)
            try:
                blocks = self.laplace_blocks()
            except ValueError:
                blocks = None
            uniform = np.max(np.abs(volumes - volumes[:1])) <= 1e-12 * np.max(volumes)
            if blocks is not None and uniform:
                basis = blocks.eigenbasis(volumes[0])
        cache["basis"] = basis
        return basis

    def heat_kernel(self, u: Array, time: float) -> Array:
        """exp(time Δ) u: the heat semigroup of this family's Δ, in its own basis.

        In the basis of :meth:`laplacian_eigenbasis` the symbol exp(time λ); otherwise
        the action of the matrix exponential of :meth:`laplace_matrix`
        (``scipy.sparse.linalg.expm_multiply``). exp(σ²Δ/2) is the surface's Gaussian
        filter of width σ (the plane: a Fourier mode k is multiplied by exp(−σ²k²/2)).

        Args:
            u: real grid values ``(n1, n2)``.
            time: t ≥ 0 in units of h² (the grid's length unit squared).

        Raises:
            ValueError: for t < 0, or where the family has neither an eigenbasis of Δ nor
                a sparse Laplacian (the grid then falls back to finite volumes).
        """
        time = float(time)
        if not (np.isfinite(time) and time >= 0):
            msg = f"heat kernel time={time!r} must be a finite number >= 0"
            raise ValueError(msg)
        u = np.asarray(u, dtype=float)
        if time == 0:
            return u.copy()
        basis = self.laplacian_eigenbasis()
        if basis is not None:
            return np.asarray(basis.apply(np.exp(time * basis.laplacian_eigenvalues), u))
        try:
            matrix = self.laplace_matrix()
        except ValueError as err:
            msg = (
                f"{type(self).__name__} on {self.geometry!r} has no eigenbasis of Δ and no "
                "sparse Laplacian for the heat kernel"
            )
            raise ValueError(msg) from err
        from scipy.sparse.linalg import expm_multiply

        return expm_multiply(time * matrix, u.ravel()).reshape(self.shape)

    def project(self, values: Array) -> Array:
        """The part of grid values the discretisation represents (identity by default).

        A basis with fewer coefficients than grid points (spherical harmonics) drops the
        rest; a rate computed pointwise on the grid must be projected to be the rate of
        the discrete equation."""
        return values

    def laplace_matrix(self) -> csr_matrix:
        """Δ as a sparse matrix on ``u.ravel()``; only finite volumes have one.

        Raises:
            ValueError: always here; the message names the representation to use.
        """
        msg = (
            f"{type(self).__name__} on {self.geometry!r} has no sparse Laplacian matrix; "
            f"{self._representation_hint()}"
        )
        raise ValueError(msg)

    def laplace_blocks(self) -> BlockDiagonalBasis:
        """Δ block diagonal in θ1 Fourier modes; only Fourier families on θ1-invariant metrics.

        Raises:
            ValueError: always here; the message names the representation to use.
        """
        msg = (
            f"{type(self).__name__} on {self.geometry!r} has no block-diagonal Laplacian; "
            f"{self._representation_hint()}"
        )
        raise ValueError(msg)

    def _representation_hint(self) -> str:
        """Which representation of Δ this family does offer, for error messages."""
        if self.diagonal_basis() is not None:
            return "use diagonal_basis(), in which Δ is diagonal"
        if type(self).laplace_matrix is not OperatorFamily.laplace_matrix:
            return "use laplace_matrix() (sparse, finite volumes)"
        if type(self).laplace_blocks is not OperatorFamily.laplace_blocks:
            return "use laplace_blocks() (block diagonal in θ1 Fourier modes)"
        return "use a grid with method='fd', whose laplace_matrix() works on every surface"

    def cell_volumes(self) -> Array:
        """Quadrature weights: Σ cell_volumes × f ≈ ∫ f dω."""
        return self.sqrt_det * self.spacing[0] * self.spacing[1]

    # --- primitives -------------------------------------------------------------------
    @abstractmethod
    def covariant_gradient(self, u: Array) -> Array:
        """∂_α u, shape ``(2, n1, n2)``."""

    @abstractmethod
    def divergence_contravariant(self, vector: Array) -> Array:
        """∇_α V^α = (1/√a) ∂_α(√a V^α) of contravariant components V^α."""

    # --- derived operators ----------------------------------------------------------------
    def gradient(self, u: Array) -> Array:
        """Surface gradient ∇u in the frame e_α: |a_α| a^{αβ} ∂_β u (∂_α u / |a_α| where
        the parametrisation is orthogonal)."""
        if not self.orthogonal:
            return self.contracted_gradient(u, "metric")
        return self.covariant_gradient(u) / self.scale_factors

    def divergence(self, vector: Array) -> Array:
        """Surface divergence of a vector given in the orthonormal frame."""
        return self.divergence_contravariant(vector / self.scale_factors)

    def _raised(self, tensor: str, du: Array) -> Array:
        """T^{αβ} ∂_β u from the covariant gradient (explicit sums: faster than einsum)."""
        t = self.tensor(tensor)
        if self._diagonal[tensor]:
            return np.array([t[0, 0] * du[0], t[1, 1] * du[1]])
        return np.array([t[0, 0] * du[0] + t[0, 1] * du[1], t[1, 0] * du[0] + t[1, 1] * du[1]])

    # ``du`` passes a covariant gradient the caller has computed already, so that models
    # using several of these forms transform u once.
    def contracted_gradient(
        self, u: Array, tensor: str = "metric", du: Array | None = None
    ) -> Array:
        """The vector T^{αβ} ∂_β u in the orthonormal frame."""
        du = self.covariant_gradient(u) if du is None else du
        return self._raised(tensor, du) * self.scale_factors

    def quadratic_form(self, u: Array, tensor: str = "metric", du: Array | None = None) -> Array:
        """T^{αβ} ∂_α u ∂_β u; with the metric this is (∇u)²."""
        du = self.covariant_gradient(u) if du is None else du
        t = self.tensor(tensor)
        if self._diagonal[tensor]:
            out = np.empty(self.shape)
            _diagonal_quadratic(t[0, 0], t[1, 1], du[0], du[1], out)
            return out
        raised = self._raised(tensor, du)
        return du[0] * raised[0] + du[1] * raised[1]

    def gradient_squared(self, u: Array, du: Array | None = None) -> Array:
        """(∇u)² = a^{αβ} ∂_α u ∂_β u."""
        return self.quadratic_form(u, "metric", du)

    def divergence_form(
        self,
        u: Array,
        tensor: str = "metric",
        weight: Array | None = None,
        du: Array | None = None,
    ) -> Array:
        """∇_β(w T^{αβ} ∇_α u) for a weight field w (1 if omitted)."""
        flux = self._raised(tensor, self.covariant_gradient(u) if du is None else du)
        if weight is not None:
            flux = flux * weight
        return self.divergence_contravariant(flux)

    def divergence_form_sum(
        self, u: Array, weights: dict[str, Array | float], du: Array | None = None
    ) -> Array:
        """Σ_T ∇_β(w_T T^{αβ} ∇_α u) over tensors T ∈ TENSORS: one divergence of the sum."""
        du = self.covariant_gradient(u) if du is None else du
        flux = np.zeros((2, *self.shape))
        for tensor, weight in weights.items():
            t = self.tensor(tensor)
            if self._diagonal[tensor]:
                w = np.broadcast_to(np.asarray(weight, dtype=float), self.shape)
                _add_diagonal_flux(t[0, 0], t[1, 1], w, du[0], du[1], flux)
            else:
                flux += weight * self._raised(tensor, du)
        return self.divergence_contravariant(flux)

    def laplace(self, u: Array) -> Array:
        """Laplace–Beltrami operator Δu = (1/√a) ∂_α(√a a^{αβ} ∂_β u) (Eq. 10)."""
        return self.divergence_form(u, "metric")

    def bilaplace(self, u: Array) -> Array:
        """Δ²u = Δ(Δu)."""
        return self.laplace(self.laplace(u))
