"""Accuracy of the surface operators against exact results.

- sphere, spectral: real spherical harmonics are eigenfunctions of Δ and Δ², and
  ∇·∇ = Δ, to round-off;
- sphere, finite volumes: (at least) second-order convergence of Δ in the max norm
  over the whole grid, the rings next to the poles included, for every m, and in the
  area-weighted L2 norm (see :func:`test_sphere_fd_laplace_convergence`);
- torus: manufactured solutions, with Δu and ∇u derived here with sympy from
  Δu = (1/√a) ∂_α(√a a^{αβ} ∂_β u), √a = R2 (R1 + R2 cos θ2);
- plane: Fourier modes of a periodic box.

Errors are relative max-norm errors, ``max|approx − exact| / max|exact|``; convergence
orders are ``log2(err_coarse / err_fine)`` between resolutions that double.
``pytest -s`` prints the measured convergence tables.
"""

from __future__ import annotations

import functools

import numpy as np
import pde
import pytest
import sympy as sp
from scipy.special import sph_harm_y

import geometries

SPECTRAL_TOLERANCE = 1e-10
SECOND_ORDER = 1.8
"""Smallest observed order accepted as second-order convergence."""


# --- helpers --------------------------------------------------------------------------
def relative_error(approx: np.ndarray, exact: np.ndarray, scale: float | None = None) -> float:
    """max|approx − exact| / scale, where the scale defaults to max|exact|."""
    scale = float(np.max(np.abs(exact))) if scale is None else scale
    return float(np.max(np.abs(np.asarray(approx) - exact))) / scale


def orders(errors: list[float]) -> np.ndarray:
    """Observed orders log2(e_coarse/e_fine) between successive halvings of the spacing."""
    errors_array = np.asarray(errors)
    return np.log2(errors_array[:-1] / errors_array[1:])


def print_table(title: str, header: list[str], rows: list[list[str]]) -> None:
    """A small aligned table on stdout (shown by ``pytest -s``)."""
    widths = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(header)]
    print(f"\n{title}")
    print("  ".join(h.rjust(w) for h, w in zip(header, widths, strict=True)))
    for row in rows:
        print("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)))


def convergence_rows(labels: list[str], errors: dict[str, list[float]]) -> list[list[str]]:
    """Rows 'resolution, err, order, err, order, ...' for :func:`print_table`."""
    rows = []
    for k, label in enumerate(labels):
        row = [label]
        for values in errors.values():
            order = "" if k == 0 else f"{orders(values)[k - 1]:.3f}"
            row += [f"{values[k]:.3e}", order]
        rows.append(row)
    return rows


def real_harmonic(l: int, m: int, part: str, theta1: np.ndarray, theta2: np.ndarray) -> np.ndarray:
    """Re or Im of scipy's Y_l^m(θ2 polar, θ1 azimuth): a real eigenfunction of Δ."""
    y = sph_harm_y(l, m, theta2, theta1)
    return y.real if part == "re" else y.imag


def real_harmonic_gradient(
    l: int, m: int, part: str, radius: float, theta1: np.ndarray, theta2: np.ndarray
) -> np.ndarray:
    """Orthonormal-frame gradient (∂_θ1 u/(R sin θ2), ∂_θ2 u/R) of :func:`real_harmonic`."""
    _, jacobian = sph_harm_y(l, m, theta2, theta1, diff_n=1)
    d_polar, d_azimuth = np.moveaxis(jacobian, -1, 0)  # scipy puts (∂_θ, ∂_φ) last
    pick = np.real if part == "re" else np.imag
    return np.array([pick(d_azimuth) / (radius * np.sin(theta2)), pick(d_polar) / radius])


def apply(field, operator: str):
    """``field.apply_operator(operator, bc=None)`` with py-pde's numpy backend.

    The numba backend wraps the family in a fresh njit function per grid (~0.4 s to
    compile each); the numpy backend calls the same family, so the many grids here use
    it, and :func:`test_sphere_field_api_matches_operator_family` checks that the
    default backend agrees.
    """
    return field.apply_operator(operator, bc=None, backend="numpy")


def harmonic_field(grid, l: int, m: int, part: str) -> pde.ScalarField:
    t1, t2 = grid.coordinate_arrays
    return pde.ScalarField(grid, real_harmonic(l, m, part, t1, t2))


def sphere_grid(radius: float, n: int, method: str):
    """Sphere grid of shape (2n, n): lmax = n − 1 for the spectral family."""
    return geometries.Sphere(radius).make_grid((2 * n, n), method=method)


# --- sphere, spectral -----------------------------------------------------------------
HARMONICS = [
    (0, 0, "re"),
    (1, 0, "re"),
    (1, 1, "re"),
    (1, 1, "im"),
    (2, 0, "re"),
    (3, 2, "im"),
    (5, 3, "re"),
    (10, 0, "re"),
    (12, 7, "im"),
    (20, 0, "re"),
    (20, 1, "re"),
    (20, 13, "im"),
    (20, 20, "re"),
]
RADII = [1.0, 80.0]


def _harmonic_id(case: tuple[int, int, str]) -> str:
    l, m, part = case
    return f"{part}Y{l}_{m}"


def _spectral_n(l: int) -> int:
    """n of the smaller of the grids (32, 16), (64, 32) that resolves degree l, for Δ².

    Δ² multiplies the round-off (~1e-15) that analysis leaves in every coefficient by
    (l(l+1)/R²)², up to (lmax(lmax+1)/R²)² for the highest degree on the grid. That
    is conditioning, not a defect: on (64, 32) it limits Δ² of Y_0, Y_1 to relative
    errors of ~1e-9 (4e-10 on (48, 24), ~1e-7 on (128, 64)), so Δ² is checked on the
    coarsest of the two grids that holds the harmonic (measured ≤ 2e-11 there).
    """
    return 16 if l < 16 else 32


@pytest.mark.parametrize("radius", RADII)
@pytest.mark.parametrize("case", HARMONICS, ids=_harmonic_id)
def test_sphere_spectral_harmonics(case, radius):
    """Δ Y = −l(l+1)/R² Y, Δ² Y = (l(l+1)/R²)² Y, ∇·∇Y = ΔY and the gradient, exactly."""
    l, m, part = case
    eigenvalue = -l * (l + 1) / radius**2
    # errors in units of |eigenvalue| max|u| = max|Δu|; ΔY_0 = 0, so for l = 0 the
    # unit is the smallest non-zero |eigenvalue|, 2/R², times max|u|
    unit = l * (l + 1) / radius**2 if l else 2 / radius**2

    u = harmonic_field(sphere_grid(radius, 32, "spectral"), l, m, part)
    u_max = float(np.max(np.abs(u.data)))
    laplace = apply(u, "laplace")
    assert isinstance(laplace, pde.ScalarField)
    assert relative_error(laplace.data, eigenvalue * u.data, unit * u_max) <= SPECTRAL_TOLERANCE

    div_grad = apply(apply(u, "gradient"), "divergence")
    assert relative_error(div_grad.data, eigenvalue * u.data, unit * u_max) <= SPECTRAL_TOLERANCE

    t1, t2 = u.grid.coordinate_arrays
    exact_gradient = real_harmonic_gradient(l, m, part, radius, t1, t2)
    gradient_scale = max(float(np.max(np.abs(exact_gradient))), u_max / radius)
    gradient = apply(u, "gradient")
    assert gradient.data.shape == (2, *u.grid.shape)
    assert relative_error(gradient.data, exact_gradient, gradient_scale) <= SPECTRAL_TOLERANCE

    v = harmonic_field(sphere_grid(radius, _spectral_n(l), "spectral"), l, m, part)
    bilaplace = apply(v, "bilaplace")
    v_max = float(np.max(np.abs(v.data)))
    error = relative_error(bilaplace.data, eigenvalue**2 * v.data, unit**2 * v_max)
    assert error <= SPECTRAL_TOLERANCE


@pytest.mark.parametrize("method", ["spectral", "fd"])
def test_sphere_field_api_matches_operator_family(method):
    """py-pde's default (numba) and numpy backends return what the family computes."""
    grid = sphere_grid(80.0, 16, method)
    u = harmonic_field(grid, 7, 3, "re") + harmonic_field(grid, 4, 0, "re")
    ops = grid.operators
    vector = ops.gradient(u.data)
    expected = {
        "laplace": (u, ops.laplace(u.data)),
        "bilaplace": (u, ops.bilaplace(u.data)),
        "gradient": (u, vector),
        "gradient_squared": (u, ops.gradient_squared(u.data)),
        "divergence": (pde.VectorField(grid, vector), ops.divergence(vector)),
    }
    for name, (field, values) in expected.items():
        for backend in ("default", "numpy"):
            result = field.apply_operator(name, bc=None, backend=backend)
            np.testing.assert_array_equal(result.data, values, err_msg=f"{name}, {backend}")
    np.testing.assert_array_equal(u.laplace(bc=None).data, ops.laplace(u.data))


def test_sphere_spectral_gradient_squared():
    """(∇u)² = |∇u|² of the exact gradient, for a sum of two harmonics."""
    grid = sphere_grid(80.0, 32, "spectral")
    u = harmonic_field(grid, 7, 3, "re") + harmonic_field(grid, 4, 0, "re")
    t1, t2 = grid.coordinate_arrays
    exact = sum(real_harmonic_gradient(l, m, "re", 80.0, t1, t2) for l, m in [(7, 3), (4, 0)])
    squared = apply(u, "gradient_squared").data
    assert relative_error(squared, np.sum(exact**2, axis=0)) <= SPECTRAL_TOLERANCE


# --- sphere, finite volumes -----------------------------------------------------------
FD_SPHERE_N = [16, 32, 64]  # shapes (32, 16), (64, 32), (128, 64)
FD_SPHERE_HARMONICS = [
    # (l, m): m = 1 and m = 3 are the hard cases at the poles (u ∝ sin^m θ2 there)
    (1, 0),
    (2, 0),
    (1, 1),
    (2, 1),
    (3, 1),
    (3, 2),
    (3, 3),
    (5, 5),
]
POLE_RINGS = 2
AWAY_FROM_POLES = 3 * np.pi / 8
"""|θ2 − π/2| ≤ this is the fixed band, away from the poles, of the 'band' error."""
SECOND_ORDER_FD_SPHERE = 1.9
"""Smallest order accepted on the FD sphere, for every norm and every pair of grids."""


def sphere_fd_errors(l: int, m: int, radius: float, n: int) -> dict[str, float]:
    """Relative errors of the FD Laplacian of Re Y_l^m on the (2n, n) sphere grid.

    Against the exact centre values −l(l+1)/R² Y_l^m; 'global' and 'pole' (the
    ``POLE_RINGS`` rings next to each pole) in the max norm, 'band' in the max norm on
    |θ2 − π/2| ≤ 3π/8, 'L2' area-weighted.
    """
    u = harmonic_field(sphere_grid(radius, n, "fd"), l, m, "re")
    exact = -l * (l + 1) / radius**2 * u.data
    difference = apply(u, "laplace").data - exact
    scale = float(np.max(np.abs(exact)))
    error = np.abs(difference) / scale
    rings = np.r_[0:POLE_RINGS, n - POLE_RINGS : n]
    theta2 = u.grid.axes_coords[1]
    band = np.abs(theta2 - np.pi / 2) <= AWAY_FROM_POLES
    area = u.grid.cell_volumes
    return {
        "global": float(error.max()),
        "pole": float(error[:, rings].max()),
        "band": float(error[:, band].max()),
        "L2": float(np.sqrt(np.sum(area * difference**2) / np.sum(area * exact**2))),
    }


@pytest.mark.parametrize("radius", RADII, ids=lambda r: f"R{r:g}")
@pytest.mark.parametrize("case", FD_SPHERE_HARMONICS, ids=lambda c: f"Y{c[0]}_{c[1]}")
def test_sphere_fd_laplace_convergence(case, radius):
    """Second order (or better) in the max norm everywhere, the poles included, for all m.

    For m = 1, u ∝ sin θ2 near a pole: the θ1 and θ2 parts of Δu are each O(1/θ2) and
    cancel to O(θ2), so any O(h²) relative error of either part would leave O(h²/θ2), i.e.
    first order in the rings next to a pole (the compact 5-point scheme measured orders
    0.97–0.99 there, for m = 1 and m = 3). The point-value scheme of pole grids (fourth
    order away from the poles, pole blocks fitted to be exact on polynomials across the
    pole) measures orders 2.6–4.2 on these grids; ``pytest -s`` prints the tables, whose
    'pole' column is the largest error in the two rings next to each pole.
    """
    l, m = case
    measured = [sphere_fd_errors(l, m, radius, n) for n in FD_SPHERE_N]
    errors = {key: [e[key] for e in measured] for key in measured[0]}
    found = {key: orders(values) for key, values in errors.items()}

    header = ["shape"] + [h for key in errors for h in (key, "order")]
    labels = [f"({2 * n},{n})" for n in FD_SPHERE_N]
    print_table(
        f"sphere FD Laplace, Re Y_{l}^{m}, R={radius:g} (pole = {POLE_RINGS} rings per pole, "
        f"band = |θ2−π/2| ≤ 3π/8)",
        header,
        convergence_rows(labels, errors),
    )

    assert all(np.diff(errors["global"]) < 0), "the error must fall with resolution"
    for key in ("global", "pole", "band", "L2"):
        assert np.all(found[key] >= SECOND_ORDER_FD_SPHERE), (key, found[key])


# --- torus, manufactured solutions ----------------------------------------------------
THETA1, THETA2, R1_SYMBOL, R2_SYMBOL = sp.symbols("theta1 theta2 R1 R2", real=True)
TORUS_FUNCTIONS = [
    "cos(theta2)",
    "sin(2*theta1)*cos(theta2)",
    "exp(sin(theta1))*cos(2*theta2)",
    "sin(theta1 - theta2) + exp(cos(theta2))",
]
TORI = [(80.0, 16.0), (3.0, 1.0)]
FD_TORUS_N = [32, 64, 128]


@functools.cache
def torus_exact(expression: str):
    """Numerical u, Δu and (∇u)_frame as functions of (θ1, θ2, R1, R2), from sympy."""
    u = sp.sympify(expression, locals={"theta1": THETA1, "theta2": THETA2})
    rho = R1_SYMBOL + R2_SYMBOL * sp.cos(THETA2)
    sqrt_a = R2_SYMBOL * rho
    inverse_metric = (1 / rho**2, 1 / R2_SYMBOL**2)
    flux = [
        sqrt_a * g * sp.diff(u, t) for g, t in zip(inverse_metric, (THETA1, THETA2), strict=True)
    ]
    laplace = (sp.diff(flux[0], THETA1) + sp.diff(flux[1], THETA2)) / sqrt_a
    gradient = [sp.diff(u, THETA1) / rho, sp.diff(u, THETA2) / R2_SYMBOL]
    args = (THETA1, THETA2, R1_SYMBOL, R2_SYMBOL)
    return tuple(sp.lambdify(args, f, "numpy") for f in (u, laplace, *gradient))


def torus_case(expression: str, R1: float, R2: float, shape: tuple[int, int], method: str):
    """(field u, exact Δu, exact gradient) on a torus grid."""
    grid = geometries.Torus(R1, R2).make_grid(shape, method=method)
    t1, t2 = grid.coordinate_arrays
    u, laplace, *gradient = (
        np.broadcast_to(f(t1, t2, R1, R2), grid.shape) for f in torus_exact(expression)
    )
    return pde.ScalarField(grid, np.array(u)), laplace, np.array(gradient)


def test_torus_sympy_laplacian_matches_known_formula():
    """The sympy derivation reproduces Δ cos θ2 worked by hand (guards the helper itself)."""
    _, laplace, *_ = torus_exact("cos(theta2)")
    t2 = np.linspace(0, 2 * np.pi, 7)
    R1, R2 = 3.0, 1.0
    rho = R1 + R2 * np.cos(t2)
    # (1/(R2 ρ)) ∂2(ρ/R2 · (−sin θ2)) = −(ρ cos θ2 − R2 sin² θ2)/(R2² ρ)
    by_hand = -(rho * np.cos(t2) - R2 * np.sin(t2) ** 2) / (R2**2 * rho)
    np.testing.assert_allclose(laplace(0.0, t2, R1, R2), by_hand, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize("torus", TORI, ids=lambda t: f"R1={t[0]:g},R2={t[1]:g}")
@pytest.mark.parametrize("expression", TORUS_FUNCTIONS)
def test_torus_spectral_manufactured(expression, torus):
    u, laplace, gradient = torus_case(expression, *torus, (64, 64), "spectral")
    assert relative_error(apply(u, "laplace").data, laplace) <= SPECTRAL_TOLERANCE
    assert relative_error(apply(u, "gradient").data, gradient) <= SPECTRAL_TOLERANCE


def torus_fd_errors(expression: str, R1: float, R2: float, n: int) -> tuple[float, float]:
    u, laplace, gradient = torus_case(expression, R1, R2, (n, n), "fd")
    return (
        relative_error(apply(u, "laplace").data, laplace),
        relative_error(apply(u, "gradient").data, gradient),
    )


@pytest.mark.parametrize("torus", TORI, ids=lambda t: f"R1={t[0]:g},R2={t[1]:g}")
@pytest.mark.parametrize("expression", TORUS_FUNCTIONS)
def test_torus_fd_convergence(expression, torus):
    measured = np.array([torus_fd_errors(expression, *torus, n) for n in FD_TORUS_N])
    errors = {"laplace": list(measured[:, 0]), "gradient": list(measured[:, 1])}
    print_table(
        f"torus FD, u = {expression}, R1={torus[0]:g}, R2={torus[1]:g}",
        ["shape", "Δu err", "order", "∇u err", "order"],
        convergence_rows([f"({n},{n})" for n in FD_TORUS_N], errors),
    )
    for values in errors.values():
        assert np.all(orders(values) >= SECOND_ORDER)


# --- plane ----------------------------------------------------------------------------
PLANES = [(10.0, 7.0), (2 * np.pi, 1.0)]
FD_PLANE_N = [32, 64, 128]


def plane_case(Lx: float, Ly: float, n: int, method: str) -> tuple[pde.ScalarField, np.ndarray]:
    """u = sin(2πx/Lx) cos(4πy/Ly) and its exact Laplacian."""
    grid = geometries.Plane(Lx, Ly).make_grid((n, n), method=method)
    x, y = grid.coordinate_arrays
    u = np.sin(2 * np.pi * x / Lx) * np.cos(4 * np.pi * y / Ly)
    eigenvalue = -((2 * np.pi / Lx) ** 2 + (4 * np.pi / Ly) ** 2)
    return pde.ScalarField(grid, u), eigenvalue * u


@pytest.mark.parametrize("box", PLANES, ids=lambda b: f"{b[0]:.3g}x{b[1]:.3g}")
def test_plane_spectral_mode(box):
    u, laplace = plane_case(*box, 32, "spectral")
    assert relative_error(apply(u, "laplace").data, laplace) <= SPECTRAL_TOLERANCE


@pytest.mark.parametrize("box", PLANES, ids=lambda b: f"{b[0]:.3g}x{b[1]:.3g}")
def test_plane_fd_convergence(box):
    errors = []
    for n in FD_PLANE_N:
        u, laplace = plane_case(*box, n, "fd")
        errors.append(relative_error(apply(u, "laplace").data, laplace))
    print_table(
        f"plane FD Laplace, Lx={box[0]:.4g}, Ly={box[1]:.4g}",
        ["shape", "Δu err", "order"],
        convergence_rows([f"({n},{n})" for n in FD_PLANE_N], {"laplace": errors}),
    )
    assert np.all(orders(errors) >= SECOND_ORDER)
