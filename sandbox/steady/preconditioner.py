r"""A pattern-aware preconditioner M ≈ (J(u) − s)^{-1} for the steady-state Krylov solves.

J(u)v = P(Lv + N'(u)v), L = γ0Δ − γ2Δ² − a. On a pattern N'(u) is as large as L on the
pattern's band of degrees (where L's symbol is near its maximum, close to 0), and J is
indefinite there; (L − s)^{-1} alone leaves GMRES the whole band to resolve.

Coefficient fields. The models here are gradient flows: N'(u) is self-adjoint and of the
second-order form

    N'(u)v = C v + ∇·(D ∇v)                                                        (1)

(Eq. 43: C = −2bu − 3cu² + 2Γ1Δu + Γ2[(∇u)² + 2uΔu], D = 2Γ1u + Γ2u²). C and D are read
from the model's own ``nonlinear_jvp`` by probing: C = N'(u)1 and, on a sphere with the
Cartesian coordinates x_i (Δx_i = −2x_i/R², Σx_i² = R², Σx_i∇x_i = 0),
D = (C R² − Σ_i x_i N'(u)x_i)/2. Form (1) is then checked on u itself; a model for which
it does not hold gets the linear part's inverse (:meth:`SteadySystem.shifted_inverse`).

Two levels (spherical harmonics). With ⟨·⟩ the area mean, the mean operator
p(Δ) = L + ⟨C⟩ + ⟨D⟩Δ is diagonal. The *band* B is the set of degrees l where

    |p(μ_l) − s| < BAND_RATIO · (max|C − ⟨C⟩| + |μ_l| max|D − ⟨D⟩| + FLOOR · scale),

μ_l = −l(l+1)/R², i.e. where N'(u)'s fluctuation is not small against the mean operator
(the pattern's band around l ≈ k_c R, its second harmonic, and the low degrees when a is
small), at most MAX_BAND unknowns (those of smallest |p − s|/fluctuation kept). On B the
Galerkin matrix of J − s in the band's real spherical harmonics is assembled exactly,

    A = diag(L(μ) − s) + M[C − ½ΔD] + ½(μ M[D] + M[D] μ),   M[f]_{ij} = ⟨Y_i, f Y_j⟩,

(from (1): ⟨w, ∇·(D∇v)⟩ = −½⟨ΔD, wv⟩ + ½(μ_w + μ_v)⟨D, wv⟩ for eigenfunctions w, v of Δ)
by quadrature on the grid's own rings: per ring the Fourier coefficients of f along θ1
give the azimuthal integrals, the normalised Legendre functions λ_lm(θ2) (ducc0's
``alm2leg``) the polar ones; cost O(n_B² n_θ2). A is LU-factored (dense, n_B = Σ_B (2l+1)).
Off the band the mean operator is diagonal, and |p(μ) − s| exceeds N'(u)'s fluctuation
there: (p(μ) − s)^{-1}. With the band's solve S_B = V_B A^{-1} F_B (F_B: the band's
coefficients of f, V_B: their synthesis) and the off-band one S_O, the symmetric
multiplicative (Schwarz) combination is used,

    x = S_O f,   x += S_B (f − (J − s)x),   x += S_O (f − (J − s)x)                   (2)

(two more J applications per use; :data:`SMOOTHING` False gives the additive
S_B + S_O). Newton's bordered systems carry the phase conditions (J is singular along the
rotations G_k u): for s = 0 the band matrix is A − scale · Σ_k F_B g_k ⟨g_k, V_B ·⟩ (g_k the
orthonormal symmetry directions, scale the linear part's size), which the border makes
no difference to and which keeps A regular.

Measured (one thread; Table I, Σe = 0.6; GMRES iterations to a relative residual
1e-2 / 1e-6 / 1e-10 of a Newton system, or per Newton step):

- the band must hold the pattern's second harmonic: quickstart (R = 40 h, 192 × 96,
  t = 4000, l_c ≈ 28), additive form, band l ≤ 48 / 58 / 72: 600+ / 55 / 12 iterations
  to 1e-2 (t = 10000 state; 12 / 21 / 26 for the three tolerances with l ≤ 72). So
  BAND_RATIO = 2 (l ≤ 72 there, 5329 unknowns, 5 s to build);
- replacing the outer part of that band by its mean diagonal but keeping its coupling
  (a Schur complement) works only while the core holds l ≈ 20–60: 24 iterations; cores
  l 20–40 ∪ 46–62 or 24–52: 43 / 53;
- R = 80 h, 576 × 288 (l_c ≈ 54, a cleaner hexagon state): the band 38–71 already gives
  9 iterations to 1e-2 but 48 / 77–87 to 1e-6 / 1e-10, whatever is added (0–92: 42 / 76;
  38–71 ∪ 98–118 exactly: 44 / 80): the residual left lies at l = 90–200, off the band,
  where N'(u) is up to 0.8 of |p(μ)| near the band's edge. The multiplicative form (2)
  halves that: 5 / 27 / 41. So SMOOTHING = True;
- the Galerkin matrix matches the discrete J on the band to 2e-7 at R = 80 h, 5e-4 at
  R = 40 h (aliasing of the pattern's harmonics on the coarser grid).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from threadpoolctl import threadpool_limits

from geometries.operators import threads

Array = np.ndarray

BAND_RATIO = 2.0
"""Degrees where |p(μ) − s| < BAND_RATIO × N'(u)'s fluctuation are solved exactly."""
FLOOR = 0.05
"""|p(μ) − s| below FLOOR × the linear scale is in the band whatever N' is (the flat state:
no division by L's symbol near 0)."""
SMOOTHING = True
"""Symmetric multiplicative form of Eq. (2) (two more J applications per use)."""
MAX_BAND = 6000
"""Most band unknowns (dense LU); a wider band is cut to the degrees of smallest |p − s|.
A build costs as the cube (LU) and the square (the Galerkin products) of the band, but a
smaller cap does not pay: along the R = 60 h hexagon branch (288 × 144) a cap of 3000 cut a
stable point's builds (19 against 37 CPU s, the same GMRES counts) and doubled or tripled
the GMRES counts on the unstable branch past the fold (Σe ≈ 0.0166: [33, 106, 32] against
[16, 37, 13] per Newton step, 71 against 30 CPU s; up to the 600-iteration cap)."""
FORM_RTOL = 0.1
"""Form (1) must reproduce N'(u)u to this relative error, else the linear part is used. A
model of another form misses by O(1); form (1) itself misses by the aliasing of
D = 2Γ1u + Γ2u² beyond lmax in ∇D (measured: 1e-4 at R = 40 h on 192 × 96, 1.6e-2 at
R = 16 h on 128 × 64)."""


@dataclass
class BandPreconditioner:
    """The two-level M of Eq. (2) for one (u, s); ``apply`` is f ↦ M f on grid values."""

    apply: object
    degrees: tuple[int, int] | None
    size: int
    seconds: float
    info: dict = field(default_factory=dict)

    def __call__(self, f: Array) -> Array:
        return self.apply(f)


_KEPT: list = []
"""(weak reference to a PreconditionerCache, key) of the kept preconditioners, oldest first."""
MAX_KEPT = 4
"""Most preconditioners kept over all caches (each holds a dense LU of the band)."""


def remember(cache, key) -> None:
    """Note that ``cache`` (a :class:`~.system.PreconditionerCache`) keeps a
    preconditioner under ``key``; drop the oldest ones beyond :data:`MAX_KEPT` (the
    systems of several continuations, or Davidson's shifts, would otherwise hold one each)."""
    import weakref

    _KEPT[:] = [(r, k) for r, k in _KEPT if r() is not None and (r() is not cache or k != key)]
    _KEPT.append((weakref.ref(cache), key))
    while len(_KEPT) > MAX_KEPT:
        ref, k = _KEPT.pop(0)
        owner = ref()
        if owner is not None:
            owner.pop(k, None)


def cartesian_coordinates(grid) -> Array:
    """x_i = R n_i on the sphere's grid, shape (3, n1, n2)."""
    phi, theta = grid.coordinate_arrays
    radius = float(grid.geometry.radius)
    return radius * np.array(
        [np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)]
    )


def coefficient_fields(system, u: Array) -> tuple[Array, Array] | None:
    """(C, D) of form (1), probed from the model's ``nonlinear_jvp`` on a sphere; None
    where the grid is not a spherical-harmonic sphere or the form does not hold."""
    grid, pde = system.grid, system.pde
    if getattr(grid.geometry, "kind", "") != "sphere" or not hasattr(grid.operators, "lmax"):
        return None
    operators = grid.operators
    ones = np.ones(system.shape)
    c = np.asarray(pde.nonlinear_jvp(u, ones, grid), dtype=float)
    radius = float(grid.geometry.radius)
    xs = cartesian_coordinates(grid)
    total = sum(x * np.asarray(pde.nonlinear_jvp(u, x, grid), dtype=float) for x in xs)
    d = 0.5 * (c * radius**2 - total)
    # check (1) on v = u: C u + D Δu + ∇D·∇u
    laplace_u = operators.laplace(u)
    du, dd = operators.covariant_gradient(u), operators.covariant_gradient(d)
    metric = operators.tensor("metric")
    inverse = (metric[0, 0], metric[0, 1], metric[1, 1])
    cross = inverse[0] * du[0] * dd[0] + inverse[2] * du[1] * dd[1]
    if np.any(inverse[1]):
        cross = cross + inverse[1] * (du[0] * dd[1] + du[1] * dd[0])
    form = system.project(c * u + d * laplace_u + cross)
    exact = system.project(np.asarray(pde.nonlinear_jvp(u, u, grid), dtype=float))
    scale = system.norm(exact) + system.norm(c * u) + 1e-300
    if not system.norm(form - exact) <= FORM_RTOL * scale:
        return None
    return c, d


class SphericalBand:
    """Real spherical-harmonic unknowns of a set of degrees in ducc0's coefficient layout
    (m-major complex a_lm, a_l0 real), their Legendre functions on the grid's rings and
    the Galerkin matrices of multiplications."""

    def __init__(self, operators, degrees: Array):
        self.operators = operators
        lmax = operators.lmax
        self.degrees = np.asarray(sorted(int(d) for d in degrees))
        top = int(self.degrees.max())
        theta = np.asarray(operators.axes_coords[1], dtype=float)
        self.theta = theta
        # λ_lm(θ) for the band's degrees: one alm2leg per degree l (lmax = l, all m ≤ l
        # read the same entry: mstart = 0)
        self.legendre = {}
        import ducc0

        for ell in self.degrees:
            alm = np.zeros((1, ell + 1), dtype=complex)
            alm[0, ell] = 1.0
            leg = ducc0.sht.alm2leg(
                alm=alm,
                lmax=int(ell),
                theta=theta,
                mval=np.arange(ell + 1, dtype=np.uintp),
                mstart=np.zeros(ell + 1, dtype=np.uintp),
            )
            self.legendre[int(ell)] = leg[0].real  # (n_theta, m)
        # unknowns: (l, m, part), part 0 = Re a_lm, 1 = Im a_lm (m > 0)
        # sorted by the angular function (then l), so that each angle is one slice
        ls, ms, parts = [], [], []
        for m in range(top + 1):
            for part in (0, 1) if m else (0,):
                for ell in self.degrees[self.degrees >= m]:
                    ls.append(ell)
                    ms.append(m)
                    parts.append(part)
        self.l = np.array(ls)
        self.m = np.array(ms)
        self.part = np.array(parts)
        self.size = len(ls)
        offsets = np.concatenate([[0], np.cumsum([lmax + 1 - m for m in range(lmax + 1)])])
        self.index = offsets[self.m] + self.l - self.m  # position of a_lm in ducc0's layout
        self.values = np.array(
            [self.legendre[ll][:, mm] for ll, mm in zip(self.l, self.m, strict=True)]
        ).T  # (n_theta, n_B)
        # angular functions h: cos mφ (part 0), −sin mφ (part 1); index 2m + part − 1, m>0
        self.top = top
        self.angle = np.where(self.m == 0, 0, 2 * self.m - 1 + self.part)
        bounds = np.searchsorted(self.angle, np.arange(2 * top + 2))
        self.slices = [slice(int(bounds[j]), int(bounds[j + 1])) for j in range(2 * top + 1)]
        self.factor = np.where(self.m == 0, 1.0, 2.0)  # synthesis: 2 Re(a e^{imφ}) for m > 0
        n1 = operators.shape[0]
        self.n1 = n1
        self.phi0 = float(operators.axes_coords[0][0])
        weights = np.asarray(operators._weights, dtype=float)  # Σ_ring w/n1 f = ∫ f dΩ
        self.ring_weights = weights / (2 * np.pi)  # × ∫ f dφ

    # --- coefficients ----------------------------------------------------------------------
    def gather(self, coefficients: Array) -> Array:
        """The band's real unknowns of ducc0 coefficients."""
        a = coefficients[self.index]
        return np.where(self.part == 0, a.real, a.imag)

    def scatter(self, x: Array, coefficients: Array) -> Array:
        """``coefficients`` with the band's entries set from real unknowns x."""
        out = np.array(coefficients, dtype=complex)
        out[self.index] = 0.0
        np.add.at(out, self.index, np.where(self.part == 0, x, 1j * x))
        return out

    # --- Galerkin matrices -----------------------------------------------------------------
    def multiplication(self, f: Array) -> Array:
        """M[f]_{ij} = ∫ ψ_i f φ_j dΩ on the band (ψ_i the dual function that extracts
        unknown i, φ_j the synthesis of unknown j): per pair of angular functions (h_p,
        h_q) the block Σ_θ w_θ λ_i(θ) H_θ[p, q] λ_j(θ) · factor_j."""
        out = np.empty((self.size, self.size))
        h = _angular(self, f, self.top)  # (n_theta, count, count)
        weighted = h * self.ring_weights[:, None, None]
        for p, rows in enumerate(self.slices):
            if rows.start == rows.stop:
                continue
            # all columns at once: one (rows × n_theta) @ (n_theta × n_B) product per
            # angular function (per block pair, 3e4 small ones took 2.3 s of a 6 s build)
            right = self.values * weighted[:, p, self.angle]
            out[rows] = self.values[:, rows].T @ right
        out *= self.factor[None, :]
        return out


def _angular(self, f: Array, top: int) -> Array:
    """H[θ, p, q] = ∫ f h_p h_q dφ on each ring, h = (1, cos φ, −sin φ, cos 2φ, …): with
    F(k) = ∫ f e^{−ikφ} dφ (the ring's FFT; any integer k, so aliasing is the grid's),
    ∫ f cos mφ cos nφ = ½Re[F(m−n) + F(m+n)], ∫ f sin mφ sin nφ = ½Re[F(m−n) − F(m+n)],
    ∫ f cos mφ sin nφ = ½Im[F(m−n) − F(m+n)]."""
    n1 = self.n1
    ring = np.asarray(f, dtype=float).T  # (n_theta, n1)
    k = np.arange(-2 * top, 2 * top + 1)
    spectrum = np.fft.fft(ring, axis=1)[:, np.mod(k, n1)]
    spectrum *= (2 * np.pi / n1) * np.exp(-1j * k * self.phi0)[None, :]
    count = 2 * top + 1
    mm = np.zeros(count, dtype=int)
    sine = np.zeros(count, dtype=bool)
    mm[1::2] = np.arange(1, top + 1)
    mm[2::2] = np.arange(1, top + 1)
    sine[2::2] = True
    difference = mm[:, None] - mm[None, :] + 2 * top
    total = mm[:, None] + mm[None, :] + 2 * top
    sp, sq = sine[:, None], sine[None, :]
    # h = cos or −sin: cos·cos and (−sin)(−sin) take Re, cos·(−sin) and (−sin)·cos Im
    real_d = np.where(sp == sq, 0.5, 0.0)
    real_s = np.where(sp == sq, np.where(sp, -0.5, 0.5), 0.0)
    imag_d = np.where(sp != sq, np.where(sq, -0.5, 0.5), 0.0)
    imag_s = np.where(sp != sq, 0.5, 0.0)
    fd, fs = spectrum[:, difference], spectrum[:, total]  # (n_theta, count, count)
    return real_d * fd.real + real_s * fs.real + imag_d * fd.imag + imag_s * fs.imag


def _band_degrees(symbol: Array, fluctuation: Array, ratio: float, max_size: int) -> Array:
    """Degrees l (index = l) with |symbol| < ratio × fluctuation, at most max_size unknowns
    (the smallest |symbol| / fluctuation first)."""
    inside = np.abs(symbol) < ratio * fluctuation
    degrees = np.flatnonzero(inside)
    sizes = 2 * degrees + 1
    if sizes.sum() > max_size:
        order = np.argsort(np.abs(symbol[degrees]) / fluctuation[degrees], kind="stable")
        kept = order[np.cumsum(sizes[order]) <= max_size]
        degrees = np.sort(degrees[kept])
    return degrees


def build(
    system,
    u: Array,
    shift: float | None,
    *,
    ratio: float | None = None,
    smoothing: bool | None = None,
):
    """The preconditioner of Eq. (2) at u for J − s (s = ``shift``, 0 for None), or None
    where the grid or the model does not allow it (then the caller keeps (L − s)^{-1})."""
    ratio = BAND_RATIO if ratio is None else ratio
    smoothing = SMOOTHING if smoothing is None else smoothing
    started = time.perf_counter()
    fields = coefficient_fields(system, u)
    if fields is None:
        return None
    c, d = fields
    operators = system.grid.operators
    s = 0.0 if shift is None else float(shift)
    gamma0, gamma2, a = system.pde.linear_coefficients
    ones = np.ones(system.shape)
    mean_c = system.inner(c, ones) / system.area
    mean_d = system.inner(d, ones) / system.area
    radius = float(system.grid.geometry.radius)
    ell = np.arange(operators.lmax + 1)
    mu = -ell * (ell + 1.0) / radius**2
    symbol = gamma0 * mu - gamma2 * mu**2 - a + mean_c + mean_d * mu - s  # p(μ) − s
    _, scale = system.linear_extent
    fluctuation = (
        np.max(np.abs(c - mean_c)) + np.abs(mu) * np.max(np.abs(d - mean_d)) + FLOOR * scale
    )
    degrees = _band_degrees(symbol, fluctuation, ratio, MAX_BAND)
    basis = system.basis
    diagonal = symbol[operators.degree]
    off = ~np.isin(operators.degree, degrees)
    inverse_diagonal = np.where(off, 1.0 / np.where(off, diagonal, 1.0), 0.0)
    info = {"mean_c": float(mean_c), "mean_d": float(mean_d), "shift": s}
    if len(degrees) == 0:

        def apply_diagonal(f: Array) -> Array:
            coefficients = basis.forward(np.asarray(f, dtype=float).reshape(system.shape))
            return np.real(basis.backward(coefficients * inverse_diagonal))

        return BandPreconditioner(apply_diagonal, None, 0, time.perf_counter() - started, info)
    band = SphericalBand(operators, degrees)
    band_mu = -band.l * (band.l + 1.0) / radius**2
    # the Galerkin products and the dense LU are BLAS-3 work that the run's threads speed
    # up (the steady solvers hold the BLAS at one thread for their tall-skinny work)
    with threadpool_limits(threads.count(), user_api="blas"):
        matrix = band.multiplication(c - 0.5 * operators.laplace(d))
        matrix += 0.5 * (band_mu[:, None] + band_mu[None, :]) * band.multiplication(d)
        matrix[np.diag_indices(band.size)] += gamma0 * band_mu - gamma2 * band_mu**2 - a - s
        if shift is None:  # phase conditions: J is singular along the rotations
            from .symmetry import symmetry_directions

            directions, _ = symmetry_directions(system, u)
            for g in directions:
                column = band.gather(basis.forward(g))  # F_B g
                # ⟨g, V_B x⟩ = Σ_j x_j ⟨g, φ_j⟩ with ⟨g, φ_j⟩ = factor_j R² (F_B g)_j
                matrix -= scale * np.outer(column, band.factor * radius**2 * column)
        lu = scipy.linalg.lu_factor(matrix, overwrite_a=True, check_finite=False)

    def apply(f: Array) -> Array:
        coefficients = basis.forward(np.asarray(f, dtype=float).reshape(system.shape))
        x = scipy.linalg.lu_solve(lu, band.gather(coefficients), check_finite=False)
        solved = band.scatter(x, coefficients * inverse_diagonal)
        return np.asarray(np.real(basis.backward(solved)), dtype=float).reshape(system.shape)

    if smoothing:  # symmetric multiplicative: off-band, band, off-band, each on the residual
        jacobian = system.jacobian(u)

        def off_band(f: Array) -> Array:
            return np.real(basis.backward(basis.forward(f) * inverse_diagonal))

        def band_only(f: Array) -> Array:
            coefficients = basis.forward(f)
            x = scipy.linalg.lu_solve(lu, band.gather(coefficients), check_finite=False)
            return np.real(basis.backward(band.scatter(x, np.zeros_like(coefficients))))

        def apply(f: Array) -> Array:
            f = np.asarray(f, dtype=float).reshape(system.shape)
            x = off_band(f)
            x = x + band_only(f - jacobian(x) + s * x)
            return x + off_band(f - jacobian(x) + s * x)

    span = (int(degrees.min()), int(degrees.max()))
    info["band_degrees"] = len(degrees)
    return BandPreconditioner(apply, span, band.size, time.perf_counter() - started, info)
