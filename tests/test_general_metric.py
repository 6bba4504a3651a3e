"""Finite volumes on non-orthogonal parametrisations (issue 23 item 1): the ellipsoid and
bumpy-sphere plugins, cross fluxes, Δ and Δ² at their designed (second) order, Gauss–
Bonnet, conservation, symmetry, Eq. (34) against Eq. (43) and the surface of revolution.

Manufactured solutions: u = F restricted to the surface for an ambient polynomial F, whose
exact Laplace–Beltrami operator is Δu = tr Hess F − nᵀ (Hess F) n + 2H ∇F·n (ΔΘ = 2Hn);
for Δ² the same formula is applied to G = that expression with the ellipsoid's ambient
normal n = ∇φ/|∇φ| and 2H = −∇·n (φ = x²/a² + y²/b² + z²/c²), differentiated by sympy.
"""

from __future__ import annotations

import itertools
import subprocess
import sys

import numpy as np
import pde
import pytest

import geometries
from geometries.bumpy_sphere import BumpySphere
from geometries.ellipsoid import Ellipsoid
from geometries.radial import RadialSurface
from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE

S2 = {"gamma0": -0.079, "gamma2": 1 / 12, "a": 0.017, "c": 0.075, "nu": 0.5, "b": 0.02}
TRIAXIAL = Ellipsoid(1.0, 1.25, 1.5)
BUMPY = BumpySphere(1.0, 3, 2, 0.2)


def ambient_polynomial():
    """F = x y + z³ + x² + 0.3 y + x z² as a sympy expression in x, y, z."""
    import sympy

    x, y, z = sympy.symbols("x y z")
    return (x, y, z), x * y + z**3 + x**2 + sympy.Rational(3, 10) * y + x * z**2


def exact_laplacian_symbolic(F, xyz, normal, two_h):
    """tr Hess F − nᵀ Hess F n + 2H ∇F·n (sympy, ambient)."""
    import sympy

    hess = sympy.hessian(F, xyz)
    grad = sympy.Matrix([sympy.diff(F, v) for v in xyz])
    return hess.trace() - (normal.T * hess * normal)[0, 0] + two_h * (grad.T * normal)[0, 0]


def ellipsoid_exact(geometry: Ellipsoid):
    """(u, Δu, Δ²u) as functions of (θ1, θ2) for the manufactured F on an ellipsoid."""
    import sympy

    xyz, F = ambient_polynomial()
    a, b, c = (sympy.Float(v) for v in (geometry.a, geometry.b, geometry.c))
    phi = xyz[0] ** 2 / a**2 + xyz[1] ** 2 / b**2 + xyz[2] ** 2 / c**2
    grad_phi = sympy.Matrix([sympy.diff(phi, v) for v in xyz])
    normal = grad_phi / sympy.sqrt((grad_phi.T * grad_phi)[0, 0])  # outward
    two_h = -sum(sympy.diff(normal[k], xyz[k]) for k in range(3))
    g = exact_laplacian_symbolic(F, xyz, normal, two_h)
    gg = exact_laplacian_symbolic(g, xyz, normal, two_h)
    functions = [sympy.lambdify(xyz, e, "numpy", cse=True) for e in (F, g, gg)]

    def on_surface(function):
        return lambda t1, t2: function(*geometry.embedding(t1, t2))

    return [on_surface(f) for f in functions]


def laplacian_on(geometry, t1, t2) -> tuple[np.ndarray, np.ndarray]:
    """(u, Δu) of the manufactured F with the geometry's own normal and H."""
    import sympy

    xyz, F = ambient_polynomial()
    grad = sympy.lambdify(xyz, [sympy.diff(F, v) for v in xyz], "numpy")
    hess = sympy.lambdify(xyz, sympy.hessian(F, xyz).tolist(), "numpy")
    X = geometry.embedding(t1, t2)
    n, H = geometry.normal(t1, t2), geometry.mean_curvature(t1, t2)
    g = np.array([np.broadcast_to(v, t1.shape) for v in grad(*X)])
    hs = np.array([[np.broadcast_to(v, t1.shape) for v in row] for row in hess(*X)])
    exact = np.trace(hs) - np.einsum("i...,ij...,j...->...", n, hs, n)
    exact = exact + 2 * H * np.einsum("i...,i...->...", g, n)
    u = sympy.lambdify(xyz, F, "numpy")(*X)
    return u, exact


def errors(ops, approx: np.ndarray, exact: np.ndarray) -> tuple[float, float]:
    """(max, area-weighted L2) norms of the error."""
    volumes = ops.cell_volumes()
    diff = approx - exact
    return float(np.abs(diff).max()), float(np.sqrt((volumes * diff**2).sum() / volumes.sum()))


def orders(values: list[float]) -> list[float]:
    return [float(np.log2(a / b)) for a, b in itertools.pairwise(values)]


# --- geometry -------------------------------------------------------------------------------------
def test_the_plugins_are_found_by_name_and_rebuild_from_their_description():
    for geometry in (TRIAXIAL, BUMPY):
        assert geometries.get(**geometry.description) == geometry
    assert "ellipsoid" in geometries.available() and "bumpy_sphere" in geometries.available()


def test_ellipsoid_curvature_matches_its_closed_form_and_the_metric_is_not_orthogonal():
    t1, t2 = np.meshgrid(np.linspace(0.1, 6.2, 40), np.linspace(0.05, 3.1, 30), indexing="ij")
    K = TRIAXIAL.gaussian_curvature(t1, t2)
    assert np.abs(K / TRIAXIAL.gaussian_curvature_closed_form(t1, t2) - 1).max() < 1e-12
    x, y, z = TRIAXIAL.embedding(t1, t2)
    assert np.abs(x**2 + y**2 / 1.25**2 + z**2 / 1.5**2 - 1).max() < 1e-14
    metric = TRIAXIAL.metric(t1, t2)
    assert np.abs(metric[0, 1]).max() > 1e-2  # a_12 ≠ 0: what the issue is about
    # the outward normal: H < 0 everywhere on a convex closed surface (sphere: −1/R)
    assert TRIAXIAL.mean_curvature(t1, t2).max() < 0


def test_bumpy_sphere_harmonic_is_the_orthonormal_real_spherical_harmonic():
    from scipy.special import sph_harm_y

    t1, t2 = np.meshgrid(np.linspace(0.1, 6.2, 17), np.linspace(0.05, 3.1, 13), indexing="ij")
    y = BUMPY.harmonic(t1, t2)[0]
    complex_y = sph_harm_y(3, 2, t2, t1)  # (l, m, polar, azimuth)
    assert np.abs(np.abs(y) - np.sqrt(2) * np.abs(complex_y.real)).max() < 1e-12
    # the derivatives against central differences
    h = 1e-5
    values = BUMPY.harmonic(t1, t2)
    d1 = (BUMPY.harmonic(t1 + h, t2)[0] - BUMPY.harmonic(t1 - h, t2)[0]) / (2 * h)
    d22 = (BUMPY.harmonic(t1, t2 + h)[2] - BUMPY.harmonic(t1, t2 - h)[2]) / (2 * h)
    assert np.abs(d1 - values[1]).max() < 1e-7 and np.abs(d22 - values[5]).max() < 1e-6


@pytest.mark.parametrize("geometry", [TRIAXIAL, BUMPY], ids=["ellipsoid", "bumpy_sphere"])
def test_gauss_bonnet_to_1e8_on_the_finest_test_grid(geometry):
    ops = geometry.make_grid((128, 64), method="fd").operators
    # measured: ellipsoid −2.7e-13, bumpy sphere 7e-15 (4 × 4 Gauss points per cell)
    total = ops.cell_integrals(geometry.gaussian_curvature).sum()
    assert abs(total - 4 * np.pi) < 1e-8
    # the grid's own quadrature of the sampled K converges at second order
    sampled = [
        abs(
            (
                g.operators.cell_volumes() * g.geometry.gaussian_curvature(*g.operators.coordinates)
            ).sum()
            - 4 * np.pi
        )
        for g in (geometry.make_grid((2 * n, n), method="fd") for n in (32, 64))
    ]
    assert orders(sampled)[0] > 1.9


# --- the operator ---------------------------------------------------------------------------------
# Manufactured solutions: u = F on the surface, f from the exact operator, the discrete
# problem solved with the sparse matrices; max-norm errors of u (orders between grids):
#
#   problem                                (32,16)  (64,32)  (128,64) (256,128)  orders
#   ellipsoid 1:1.25:1.5  (1 − Δ) u = f    1.7e-1   4.3e-2   1.1e-2   2.6e-3     2.0 2.0 2.0
#                         (1 + Δ²) u = f   1.2e+0   2.6e-1   6.3e-2   1.6e-2     2.2 2.0 2.0
#   bumpy sphere l=3, m=2 (1 − Δ) u = f    3.6e-2   8.9e-3   2.2e-3   5.5e-4     2.0 2.0 2.0
#   ellipsoid (1 − ∇·(−b∇)) u = f         2.7e-1   6.4e-2   1.6e-2   4.4e-3     2.0 2.0 1.9
#
# Truncation errors (the operator on the exact u) are second order over the surface (L2)
# but first order in the rings next to the poles for Δ (ellipsoid: max 3.2, 1.4, 0.59, 0.26
# on the grids above; L2 0.32, 0.085, 0.023, 0.006), and do not converge there for Δ² and
# for the cross fluxes of b, c, whose corner coefficients √a T^{12} stay finite on the axis:
# the compact scheme of non-orthogonal pole grids (module docstring of
# geometries/operators/finite_volume.py). The solutions are second order nonetheless: the
# designed order, asserted here.


def solution_errors(geometry, problem, sizes) -> list[float]:
    """Max-norm errors of the discrete solutions of ``problem`` on (2n, n) grids."""
    import scipy.sparse.linalg

    table = []
    for n2 in sizes:
        ops = geometry.make_grid((2 * n2, n2), method="fd").operators
        matrix, u, f = problem(ops)
        solution = scipy.sparse.linalg.spsolve(matrix.tocsc(), f.ravel()).reshape(ops.shape)
        table.append(float(np.abs(solution - u).max()))
    return table


def helmholtz(geometry):
    import scipy.sparse

    def problem(ops):
        u, laplace_u = laplacian_on(geometry, *ops.coordinates)
        identity = scipy.sparse.identity(u.size)
        return identity - ops.laplace_matrix(), u, u - laplace_u

    return problem


@pytest.mark.parametrize("geometry", [TRIAXIAL, BUMPY], ids=["ellipsoid", "bumpy_sphere"])
def test_manufactured_solutions_of_the_laplacian_converge_at_second_order(geometry):
    table = solution_errors(geometry, helmholtz(geometry), (16, 32, 64))
    assert min(orders(table)) > 1.9, table


@pytest.mark.slow
def test_manufactured_solutions_of_the_bilaplacian_converge_at_second_order():
    import scipy.sparse

    u_of, _, bilaplace_of = ellipsoid_exact(TRIAXIAL)

    def problem(ops):
        u, f = u_of(*ops.coordinates), bilaplace_of(*ops.coordinates)
        laplace = ops.laplace_matrix()
        return scipy.sparse.identity(u.size) + laplace @ laplace, u, u + f

    table = solution_errors(TRIAXIAL, problem, (32, 64, 128))
    assert min(orders(table)) > 1.9, table


def exact_divergence_form(geometry, tensor: str, t1, t2, step: float = 1e-5):
    """(1/√a) ∂_β(√a T^{αβ} ∂_α u) of the manufactured u, the flux Φ^β = √a T^{αβ} ∂_α u
    exact (∂_α u = ∇F·a_α) and its divergence by central differences of step 1e-5 (an error
    of ~1e-9, far below the discretisation's)."""
    import sympy

    xyz, F = ambient_polynomial()
    grad = sympy.lambdify(xyz, [sympy.diff(F, v) for v in xyz], "numpy")
    upper = {"metric": geometry.inverse_metric, "curvature": geometry.curvature_upper}
    upper["third_form"] = geometry.third_form_upper

    def flux(beta, s1, s2):
        g = np.array([np.broadcast_to(v, s1.shape) for v in grad(*geometry.embedding(s1, s2))])
        du = np.einsum("i...,ai...->a...", g, geometry.tangents(s1, s2))
        t = upper[tensor](s1, s2)
        return geometry.sqrt_det_metric(s1, s2) * (t[0, beta] * du[0] + t[1, beta] * du[1])

    total = (flux(0, t1 + step, t2) - flux(0, t1 - step, t2)) / (2 * step)
    total = total + (flux(1, t1, t2 + step) - flux(1, t1, t2 - step)) / (2 * step)
    return total / geometry.sqrt_det_metric(t1, t2)


@pytest.mark.parametrize(("tensor", "sign"), [("curvature", -1.0), ("third_form", 1.0)])
def test_manufactured_solutions_of_the_curvature_forms_converge_at_second_order(tensor, sign):
    """T = −b (b is negative definite with the outward normal) and T = c are positive
    definite: (1 − ∇·(T∇)) u = f is elliptic like (1 − Δ) u = f."""
    import scipy.sparse
    import sympy

    xyz, F = ambient_polynomial()
    values = sympy.lambdify(xyz, F, "numpy")

    def problem(ops):
        t1, t2 = ops.coordinates
        u = values(*TRIAXIAL.embedding(t1, t2))
        exact = sign * exact_divergence_form(TRIAXIAL, tensor, t1, t2)
        matrix = sign * ops.divergence_form_matrix(tensor)
        rng = np.random.default_rng(0)
        v = rng.normal(size=u.shape)
        assert np.abs(matrix @ v.ravel() - sign * ops.divergence_form(v, tensor).ravel()).max() < (
            1e-10 * abs(matrix).max()
        )
        return scipy.sparse.identity(u.size) - matrix, u, u - exact

    table = solution_errors(TRIAXIAL, problem, (16, 32, 64))
    assert min(orders(table)) > 1.85, table


@pytest.mark.parametrize("geometry", [TRIAXIAL, BUMPY], ids=["ellipsoid", "bumpy_sphere"])
def test_truncation_errors_are_second_order_over_the_surface(geometry):
    """Δ on the exact u: second order in the area-weighted L2 norm, first in the max norm
    (the rings next to the poles); Δ² second order away from the poles (|θ2 − π/2| < π/4)."""
    table = []
    for n2 in (16, 32, 64):
        ops = geometry.make_grid((2 * n2, n2), method="fd").operators
        u, exact = laplacian_on(geometry, *ops.coordinates)
        table.append(errors(ops, ops.laplace(u), exact))
    assert min(orders([row[1] for row in table])) > 1.85, table
    assert min(orders([row[0] for row in table])) > 1.1, table
    # the metric's cross fluxes against the exact divergence form of the metric alone
    ops = geometry.make_grid((64, 32), method="fd").operators
    reference = exact_divergence_form(geometry, "metric", *ops.coordinates)
    assert np.abs(reference - laplacian_on(geometry, *ops.coordinates)[1]).max() < 1e-6


@pytest.mark.slow
def test_bilaplace_truncation_converges_at_second_order_away_from_the_poles():
    u_of, laplace_of, bilaplace_of = ellipsoid_exact(TRIAXIAL)
    table = []
    for n2 in (32, 64, 128):
        ops = TRIAXIAL.make_grid((2 * n2, n2), method="fd").operators
        t1, t2 = ops.coordinates
        u = u_of(t1, t2)
        assert errors(ops, laplace_of(t1, t2), laplacian_on(TRIAXIAL, t1, t2)[1])[0] < 1e-9
        band = (t2 > np.pi / 4) & (t2 < 3 * np.pi / 4)
        table.append(float(np.abs((ops.bilaplace(u) - bilaplace_of(t1, t2))[band]).max()))
    assert min(orders(table)) > 1.8, table


@pytest.mark.parametrize("geometry", [TRIAXIAL, BUMPY], ids=["ellipsoid", "bumpy_sphere"])
def test_conservation_symmetry_and_the_matrix(geometry):
    grid = geometry.make_grid((48, 24), method="fd")
    ops = grid.operators
    assert not ops.orthogonal
    rng = np.random.default_rng(3)
    u, v, w = rng.normal(size=(3, *grid.shape))
    volumes = ops.cell_volumes()
    for tensor in ("metric", "curvature", "third_form"):
        for weight in (None, 1.5 + np.tanh(w)):
            du, dv = (ops.divergence_form(f, tensor, weight) for f in (u, v))
            scale = np.abs(volumes * du).max()
            assert abs((volumes * du).sum()) < 1e-11 * scale * du.size  # ∫ ∇·(w T ∇u) = 0
            # self-adjoint in the surface inner product ⟨f, g⟩ = Σ V f g
            assert (
                abs((volumes * v * du).sum() - (volumes * u * dv).sum()) < 1e-11 * scale * du.size
            )
    laplace_u = ops.laplace(u)
    assert (volumes * u * laplace_u).sum() < 0  # negative definite off the constants
    matrix = ops.laplace_matrix()
    assert np.abs(matrix @ u.ravel() - laplace_u.ravel()).max() < 1e-11 * np.abs(laplace_u).max()
    weighted = scipy_diags(volumes.ravel()) @ matrix
    assert abs(weighted - weighted.T).max() < 1e-12 * abs(weighted).max()
    assert np.abs(matrix @ np.ones(u.size)).max() < 1e-10 * abs(matrix).max()
    # the largest eigenvalues of the symmetric form are ≤ 0 (semi-definite)
    dense = weighted.toarray()
    assert np.linalg.eigvalsh(0.5 * (dense + dense.T)).max() < 1e-10 * abs(dense).max()


def scipy_diags(values):
    import scipy.sparse

    return scipy.sparse.diags(values)


def test_orthogonal_surfaces_keep_their_schemes_bit_for_bit():
    """An ellipsoid with a = b is a spheroid: no cross flux, the point-value scheme, and the
    same operator as the surface of revolution of its profile (to round-off)."""
    spheroid = Ellipsoid(40.0, 40.0, 60.0)
    profile = geometries.SurfaceOfRevolution(
        "sin(theta2)/sqrt(sin(theta2)**2/a**2 + cos(theta2)**2/c**2)",
        "cos(theta2)/sqrt(sin(theta2)**2/a**2 + cos(theta2)**2/c**2)",
        {"a": 40.0, "c": 60.0},
    )
    grids = [g.make_grid((64, 32), method="fd") for g in (spheroid, profile)]
    ops = [g.operators for g in grids]
    assert all(type(o).__name__ == "PointValueFiniteVolumes" for o in ops)
    rng = np.random.default_rng(5)
    u = rng.normal(size=grids[0].shape)
    for tensor in ("metric", "curvature", "third_form"):
        a, b = (o.divergence_form(u, tensor, 1 + u**2) for o in ops)
        assert np.abs(a - b).max() < 1e-9 * np.abs(b).max()
    assert np.abs(ops[0].cell_volumes() - ops[1].cell_volumes()).max() < 1e-12 * 60**2
    # Eq. (34) on both: the same rates
    state = [pde.ScalarField(g, 0.5 * np.cos(3 * g.operators.coordinates[0])) for g in grids]
    rates = [
        SurfaceWrinklingPDE(g.geometry, **S2).evolution_rate(s).data
        for g, s in zip(grids, state, strict=True)
    ]
    assert np.abs(rates[0] - rates[1]).max() < 1e-9 * np.abs(rates[1]).max()


def test_triaxial_spheroid_limit_converges_to_the_surface_of_revolution():
    """a → b: the triaxial operator (cross fluxes, compact scheme) and the spheroid's agree
    to the discretisation error, which shrinks at second order."""
    differences = []
    for n2 in (16, 32):
        near = Ellipsoid(1.0, 1.0 + 1e-3, 1.5)
        ops = near.make_grid((2 * n2, n2), method="fd").operators
        u, exact = laplacian_on(near, *ops.coordinates)
        differences.append(errors(ops, ops.laplace(u), exact)[1])
    assert orders(differences)[0] > 1.8


def test_eq34_on_the_round_ellipsoid_is_eq34_and_eq43_on_the_sphere():
    """a = b = c: the same finite-volume grid as the sphere's, so Eq. (34) gives the same
    rates and energy as on the Sphere plugin (to round-off), and its linear part is Eq.
    (43)'s; the full rates of Eq. (34) and Eq. (43) (Γ1 = (1+ν)/(2R), Γ2 = (1+ν)/(2R²))
    differ only by the discretisation of their curvature terms, which shrinks with h."""
    radius = 20.0
    nu = S2["nu"]
    model43 = SphereWrinklingPDE(
        S2["gamma0"],
        S2["gamma2"],
        S2["a"],
        S2["b"],
        S2["c"],
        Gamma1=(1 + nu) / (2 * radius),
        Gamma2=(1 + nu) / (2 * radius**2),
    )
    gaps = []
    for shape in ((64, 32), (128, 64)):
        grids = [
            g.make_grid(shape, method="fd")
            for g in (Ellipsoid(radius, radius, radius), geometries.Sphere(radius))
        ]
        t1, t2 = grids[0].operators.coordinates
        data = 0.8 * np.sin(2 * t2) ** 2 * np.cos(3 * t1) + 0.3 * np.cos(t2)
        states = [pde.ScalarField(g, data) for g in grids]
        models = [SurfaceWrinklingPDE(g.geometry, **S2) for g in grids]
        rates = [m.evolution_rate(st).data for m, st in zip(models, states, strict=True)]
        assert np.abs(rates[0] - rates[1]).max() <= 1e-9 * np.abs(rates[1]).max()
        assert models[0].energy(states[0]) == pytest.approx(models[1].energy(states[1]), rel=1e-9)
        rate43 = model43.evolution_rate(states[1]).data
        gaps.append(float(np.abs(rates[0] - rate43).max() / np.abs(rate43).max()))
    assert gaps[1] < 0.5 * gaps[0], gaps
    linear = [m.linear_matrix(g) for m, g in ((models[0], grids[0]), (model43, grids[1]))]
    assert abs(linear[0] - linear[1]).max() < 1e-9 * abs(linear[1]).max()


# --- bad input ------------------------------------------------------------------------------------
def test_a_singular_parametrisation_is_refused_naming_the_key():
    with pytest.raises(ValueError, match=r"epsilon=2\.0 makes the parametrisation singular"):
        BumpySphere(1.0, 3, 2, 2.0)
    with pytest.raises(ValueError, match="m=1 is invalid"):
        BumpySphere(1.0, 3, 1, 0.1)


class _GeographicEllipsoid(RadialSurface):
    """Θ = (a s2 c1, b s2 s1, c c2): its coordinate lines cross obliquely at the poles."""

    kind = "geographic_ellipsoid_test"

    def parameters(self):
        return {}

    def radius(self, theta1, theta2):
        raise NotImplementedError

    def embedding(self, t1, t2):
        return np.array(
            np.broadcast_arrays(
                np.sin(t2) * np.cos(t1), 1.25 * np.sin(t2) * np.sin(t1), 1.5 * np.cos(t2)
            )
        )

    def tangents(self, t1, t2):
        c1, s1, c2, s2 = np.broadcast_arrays(np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2))
        zero = np.zeros_like(c1)
        return np.array([[-s2 * s1, 1.25 * s2 * c1, zero], [c2 * c1, 1.25 * c2 * s1, -1.5 * s2]])

    def second_derivatives(self, t1, t2):
        c1, s1, c2, s2 = np.broadcast_arrays(np.cos(t1), np.sin(t1), np.cos(t2), np.sin(t2))
        zero = np.zeros_like(c1)
        d12 = [-c2 * s1, 1.25 * c2 * c1, zero]
        return np.array(
            [
                [[-s2 * c1, -1.25 * s2 * s1, zero], d12],
                [d12, [-s2 * c1, -1.25 * s2 * s1, -1.5 * c2]],
            ]
        )


def test_coordinates_oblique_at_a_pole_are_refused_by_the_finite_volumes():
    grid = _GeographicEllipsoid().make_grid((16, 8), method="fd")
    with pytest.raises(ValueError, match="not orthogonal at the pole"):
        grid.operators.laplace(np.ones(grid.shape))


def test_spectral_families_still_refuse_a_non_orthogonal_metric():
    with pytest.raises(ValueError, match="no spectral basis"):
        TRIAXIAL.make_grid((16, 8), method="spectral")


def test_cli_validate_names_the_key_of_a_singular_bump(tmp_path):
    scene = tmp_path / "bump.yaml"
    scene.write_text(
        "geometry: {kind: bumpy_sphere, R: 20, l: 3, m: 2, epsilon: 3.0}\n"
        "grid: {shape: [64, 32], method: fd}\n"
        "model: {equation: eq34, coefficients: {gamma0: -0.079, gamma2: 0.0833333333, "
        "a: 0.017, c: 0.075, nu: 0.5}}\n"
        "time: {t_end: 1}\n"
    )
    done = subprocess.run(
        [sys.executable, "-m", "sandbox.cli", "validate", str(scene)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert done.returncode == 2, done.stdout + done.stderr
    assert "geometry.epsilon" in done.stdout + done.stderr
    assert "Traceback" not in done.stderr
