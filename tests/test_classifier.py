"""The pattern classifier on constructed patterns (and one short sphere run)."""

from __future__ import annotations

import math

import numpy as np
import pde
import pytest

import geometries
from sandbox import theory
from sandbox.patterns import PATTERNS, PatternReport, classify, synthetic, thresholds
from sandbox.patterns.dimples import find_dimples
from sandbox.patterns.lattice import coordination_numbers
from sandbox.patterns.surface import required_charge
from sandbox.patterns.topology import cell_complex, euler_characteristic

KC = theory.critical_wavenumber(-0.08)  # k_c = sqrt(6 |γ0|) ≈ 0.69


def hexagon_plane(nx: int = 6, ny: int = 6, points: int = 8):
    """A plane commensurate with the hexagons of Eq. (71): nx × ny cells of 2 dimples."""
    Lx = nx * 4 * np.pi / KC
    Ly = ny * 4 * np.pi / (np.sqrt(3) * KC)
    n1 = 2 * round(Lx * KC / (2 * np.pi) * points / 2)
    n2 = 2 * round(Ly * KC / (2 * np.pi) * points / 2)
    return geometries.Plane(Lx, Ly).make_grid((n1, n2), "spectral")


@pytest.fixture(scope="module")
def plane():
    return hexagon_plane()


def band_passed_noise(grid, seed: int) -> np.ndarray:
    """A random labyrinth: white noise band-passed at k_c by FFT, unit variance."""
    rng = np.random.default_rng(seed)
    n1, n2 = grid.shape
    Lx, Ly = grid.geometry.Lx, grid.geometry.Ly
    spectrum = np.fft.fft2(rng.normal(size=grid.shape))
    k1 = 2 * np.pi * np.fft.fftfreq(n1, Lx / n1)
    k2 = 2 * np.pi * np.fft.fftfreq(n2, Ly / n2)
    k = np.hypot(k1[:, None], k2[None, :])
    u = np.real(np.fft.ifft2(spectrum * np.exp(-(((k - KC) / (0.1 * KC)) ** 2))))
    return u / u.std()


def half_and_half(grid, stripes_along: str = "y") -> tuple[np.ndarray, np.ndarray]:
    """Hexagons near x = 0 (≡ Lx), stripes in the middle of the box; and the hexagon mask."""
    x, y = grid.coordinate_arrays
    Lx, Ly = grid.geometry.Lx, grid.geometry.Ly
    window = 0.5 * (1 + np.tanh(np.cos(2 * np.pi * x / Lx) / 0.1)) + 0 * y
    hexagons = theory.hexagon_field(x, y, -1.0, KC) / np.sqrt(1.5)
    if stripes_along == "y":  # crests along x: k = (0, 8 · 2π/Ly) ≈ k_c
        stripes = np.sqrt(2) * np.cos(2 * np.pi * 8 / Ly * y) + 0 * x
    else:  # crests along y, parallel to the domain walls
        stripes = np.sqrt(2) * np.cos(KC * x) + 0 * y
    return window * hexagons + (1 - window) * stripes, window > 0.5


# ----------------------------------------------------------------------------- plane
@pytest.mark.parametrize("shift", [(0.0, 0.0), (1.3, 0.7), (4.1, -2.9)])
def test_analytic_hexagons(plane, shift):
    x, y = plane.coordinate_arrays
    u = theory.hexagon_field(x - shift[0], y - shift[1], -0.4, KC)  # Eq. (71), A < 0: dimples
    report = classify(u, plane)
    assert report.pattern == "hexagons", report.reason
    assert report.spot_sign == -1
    assert report.skewness == pytest.approx(-2 / np.sqrt(6), abs=0.01)
    assert report.n_dimples == 72  # 6 × 6 cells of two dimples
    assert report.six_fold_fraction >= 0.95
    assert report.defect_charge == 0
    assert report.euler_density == pytest.approx(1.0, abs=0.05)
    assert report.hex_area_fraction == pytest.approx(1.0, abs=0.05)
    assert report.spacing == pytest.approx(4 * np.pi / (np.sqrt(3) * KC), rel=0.02)
    assert report.wavenumber == pytest.approx(KC, rel=0.02)
    assert report.elongation < 1.3
    assert report.dimple_positions.shape == (72, 3)


def test_hexagons_of_bumps(plane):
    x, y = plane.coordinate_arrays
    report = classify(theory.hexagon_field(x, y, +0.4, KC), plane)
    assert report.pattern == "hexagons"
    assert report.spot_sign == +1  # spots are maxima
    assert report.skewness == pytest.approx(2 / np.sqrt(6), abs=0.01)


def test_stripes(plane):
    x, y = plane.coordinate_arrays
    Ly = plane.geometry.Ly
    for u in (np.cos(KC * x) + 0 * y, np.cos(2 * np.pi * 8 / Ly * y) + 0 * x):
        report = classify(u, plane)
        assert report.pattern == "labyrinths", report.reason
        assert abs(report.skewness) < 1e-6
        assert report.euler_characteristic == pytest.approx(0.0, abs=1e-9)
        assert report.n_dimples == 0  # a trough is a plateau closed around the plane
        assert report.hex_area_fraction == 0.0
        assert math.isinf(report.elongation)


@pytest.mark.parametrize("seed", range(4))
def test_random_labyrinth(plane, seed):
    report = classify(band_passed_noise(plane, seed), plane)
    assert report.pattern == "labyrinths", report.reason
    assert abs(report.skewness) < thresholds.SKEW_LABYRINTHS
    assert report.euler_density < thresholds.EULER_LABYRINTHS
    assert report.hex_area_fraction < thresholds.HEX_AREA_LABYRINTHS


def test_flat(plane):
    x, y = plane.coordinate_arrays
    assert classify(np.zeros(plane.shape), plane).pattern == "flat"
    tiny = 1e-3 * theory.hexagon_field(x, y, -0.4, KC)
    report = classify(tiny, plane)
    assert report.pattern == "flat"
    assert report.amplitude < thresholds.FLAT_AMPLITUDE
    # the other measures do not depend on the scale
    assert classify(tiny, plane, flat_amplitude=1e-4).pattern == "hexagons"


@pytest.mark.parametrize("stripes_along", ["x", "y"])
def test_mixed_and_regions(plane, stripes_along):
    u, hexagon_half = half_and_half(plane, stripes_along)
    report = classify(u, plane)
    assert report.pattern == "mixed", report.reason
    assert 0.25 < report.hex_area_fraction < thresholds.HEX_AREA_HEXAGONS
    inside = classify(u, plane, mask=hexagon_half)
    assert inside.pattern == "hexagons", inside.reason
    outside = classify(u, plane, mask=~hexagon_half)
    assert outside.pattern == "labyrinths", outside.reason
    assert inside.area + outside.area == pytest.approx(plane.volume)


def test_scalar_field_input_and_report(plane):
    x, y = plane.coordinate_arrays
    field = pde.ScalarField(plane, theory.hexagon_field(x, y, -0.4, KC))
    report = classify(field)
    assert isinstance(report, PatternReport)
    assert report.pattern in PATTERNS
    data = report.as_dict()
    assert data["pattern"] == "hexagons"
    assert data["coordination_counts"] == {6: 72}
    assert "dimple_positions" not in data


def test_invalid_input(plane):
    u = np.zeros(plane.shape)
    u[3, 4] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        classify(u, plane)
    with pytest.raises(ValueError, match="shape"):
        classify(np.zeros((3, 3)), plane)
    with pytest.raises(ValueError, match="mask"):
        classify(np.zeros(plane.shape), plane, mask=np.zeros((3, 3), dtype=bool))
    with pytest.raises(ValueError, match="no grid cell"):
        classify(np.ones(plane.shape), plane, mask=np.zeros(plane.shape, dtype=bool))


# ----------------------------------------------------------------------------- building blocks
@pytest.mark.parametrize(
    ("geometry", "charge"),
    [
        (geometries.Plane(30.0, 50.0), 0),
        (geometries.Torus(80.0, 16.0), 0),
        (geometries.Sphere(10.0), 12),
    ],
)
def test_triangulation_charge(geometry, charge):
    """Σ(6 − z) is the Euler characteristic × 6: 0 on plane and torus, 12 on the sphere."""
    grid = geometry.make_grid((32, 16))
    rng = np.random.default_rng(7)
    (lo1, hi1), (lo2, hi2) = grid.axes_bounds
    theta = np.stack([rng.uniform(lo1, hi1, 400), rng.uniform(lo2, hi2, 400)], axis=-1)
    z, edges, lengths = coordination_numbers(theta, grid)
    assert len(z) == 400
    assert int(np.sum(6 - z)) == charge
    assert len(edges) == int(np.sum(z)) // 2
    assert np.all(lengths > 0)


def test_required_charge_is_gauss_bonnet():
    """(3/π)|∫K dω|: 12 on a sphere, 0 on a torus and a plane, 12 on each torus half."""
    sphere = geometries.Sphere(24.0).make_grid((64, 32))
    assert required_charge(sphere, np.ones(sphere.shape, bool)) == pytest.approx(12, abs=1e-9)
    plane = geometries.Plane(30.0, 50.0).make_grid((32, 16))
    assert required_charge(plane, np.ones(plane.shape, bool)) == 0.0
    torus = geometries.Torus(80.0, 16.0)
    grid = torus.make_grid((128, 64))
    K = torus.curvature_fields(grid)["K"].data
    assert required_charge(grid, np.ones(grid.shape, bool)) == pytest.approx(0, abs=1e-9)
    for half in (K > 0, K < 0):  # ∫K = ±4π over each half, to the grid's edge cells
        assert required_charge(grid, half) == pytest.approx(12, abs=0.01)


def test_euler_characteristic_of_simple_sets():
    torus = geometries.Torus(3.0, 1.0).make_grid((32, 16))
    full = np.ones(torus.shape, dtype=bool)
    assert euler_characteristic(full, torus) == (0, 1)
    ring = np.zeros(torus.shape, dtype=bool)
    ring[:, 4:8] = True  # a band around the torus
    assert euler_characteristic(ring, torus) == (0, 1)
    disks = np.zeros(torus.shape, dtype=bool)
    disks[2:5, 2:5] = disks[10:14, 9:12] = True
    assert euler_characteristic(disks, torus) == (2, 2)
    annulus = np.zeros(torus.shape, dtype=bool)
    annulus[2:9, 2:9] = True
    annulus[4:7, 4:7] = False
    assert euler_characteristic(annulus, torus) == (0, 1)
    sphere = geometries.Sphere(2.0).make_grid((32, 16))
    complex_ = cell_complex(np.ones(sphere.shape, dtype=bool), sphere, (True, True))
    assert complex_.chi == 2
    assert complex_.local.sum() + complex_.pole_local.sum() == pytest.approx(2.0)
    cap = np.zeros(sphere.shape, dtype=bool)
    cap[:, :3] = True  # a polar cap: a disk once the pole closes it
    assert euler_characteristic(cap, sphere, (True, False)) == (1, 1)
    assert euler_characteristic(cap, sphere, (False, False)) == (0, 1)  # an annulus


@pytest.mark.parametrize("centre", [(0, 0, 10), (0, 0, -10), (10, 0, 0), (0, 0.5, 9.98)])
def test_dimple_at_or_near_a_pole_is_found_once(centre):
    """Neighbours across the pole: a dimple on a pole is one dimple, not a ring of them."""
    grid = geometries.Sphere(10.0).make_grid((64, 32))
    points = grid.geometry.embedding(*grid.coordinate_arrays)
    distance2 = sum((points[k] - centre[k]) ** 2 for k in range(3))
    u = -np.exp(-distance2 / 4)
    noise = 1e-9 * np.random.default_rng(1).normal(size=grid.shape)
    for data in (u, u + noise):
        i, _, theta = find_dimples(data, grid, -0.5, merge_distance=2.0)
        assert len(i) == 1
        found = grid.geometry.embedding(theta[0, 0], theta[0, 1])
        assert np.linalg.norm(found - np.array(centre)) < 1.0


# ----------------------------------------------------------------------------- torus regions
def test_torus_regions():
    """Hexagons on the outer (K > 0) and stripes on the inner (K < 0) half of a torus.

    The hexagons of Eq. (71) are laid out in the torus's isothermal coordinates (θ1, ψ),
    ψ = ∫ R2/(R1 + R2 cos θ2) dθ2, with R2 chosen so that 18 × 8 cells fit exactly.
    """
    n_cells, m_cells = 18, 8
    q = m_cells / (np.sqrt(3) * n_cells)  # ψ period / 2π = R2 / sqrt(R1² − R2²)
    R1 = 80.0
    R2 = R1 * q / np.sqrt(1 + q * q)
    torus = geometries.Torus(R1, R2)
    grid = torus.make_grid((288, 144), "spectral")
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    # ψ(θ2) = 2R2/sqrt(R1² − R2²) · atan(sqrt((R1 − R2)/(R1 + R2)) tan(θ2/2)), continued
    c = np.sqrt((R1 - R2) / (R1 + R2))
    psi = 2 * R2 / np.sqrt(R1**2 - R2**2) * np.arctan2(c * np.sin(t2 / 2), np.cos(t2 / 2))
    k = 2 * n_cells
    hexagons = theory.hexagon_field(t1 - 0.3, psi - 0.2, -1.0, k) / np.sqrt(1.5)
    stripes = np.sqrt(2) * np.cos(k * t1)
    outer = 0.5 * (1 + np.tanh(np.cos(t2) / 0.15))
    K = torus.curvature_fields(grid)["K"].data
    pure = classify(hexagons, grid)
    assert pure.pattern == "hexagons", pure.reason
    assert pure.n_dimples == 2 * n_cells * m_cells
    assert pure.six_fold_fraction == 1.0
    assert pure.defect_charge == 0
    assert classify(stripes, grid).pattern == "labyrinths"
    u = outer * hexagons + (1 - outer) * stripes
    assert classify(u, grid).pattern == "mixed"
    report_outer = classify(u, grid, mask=K > 0)
    assert report_outer.pattern == "hexagons", report_outer.reason
    report_inner = classify(u, grid, mask=K < 0)
    assert report_inner.pattern == "labyrinths", report_inner.reason


# ----------------------------------------------------------------------------- sphere run
@pytest.mark.slow
def test_sphere_hexagons_from_a_run():
    """Fig. S1 coefficients on R = 40 from random data: hexagons with Σ(6 − z) = 12."""
    import sandbox.solvers  # noqa: F401 - registers the solvers
    from sandbox.models import SphereWrinklingPDE

    table = theory.table1(1 / 80, 0.329, 0.5, 0.0188, 0.6)
    model = SphereWrinklingPDE(
        gamma0=-0.08,
        gamma2=1 / 12,
        a=0.0151,
        b=table["b"],
        c=0.0095,
        Gamma1=table["Gamma1"],
        Gamma2=table["Gamma2"],
    )
    grid = geometries.Sphere(40.0).make_grid((192, 96), "spectral")
    state = pde.ScalarField.random_normal(grid, 0, 0.1, rng=np.random.default_rng(3))
    result = model.solve(state, t_range=8000, dt=1.0, solver="etdrk2", adaptive=True, tracker=None)
    report = classify(result)
    assert report.pattern == "hexagons", report.reason
    assert report.spot_sign == -1  # dimples
    assert report.defect_charge == 12
    assert report.six_fold_fraction > 0.75
    assert 150 < report.n_dimples < 300  # area / ((√3/2) d²) ≈ 210 for d = 4π/(√3 k_c)


def relaxed_table1_sphere(radius: float, sigma_e: float, seed: int, shape=(192, 96)):
    """Eq. (43) with Table I (η = 0.329, ν = 0.5, κ = h/R) from 0.01 × grid noise to t = 3000
    (etdrk2 adaptive, rtol 1e-3)."""
    import sandbox.solvers  # noqa: F401 - registers the solvers
    from sandbox.models import SphereWrinklingPDE

    table = theory.table1(1 / radius, 0.329, 0.5, 0.0188, sigma_e)
    keys = ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")
    model = SphereWrinklingPDE(**{k: table[k] for k in keys})
    grid = geometries.Sphere(radius).make_grid(shape, "spectral")
    noise = 0.01 * np.random.default_rng(seed).standard_normal(grid.shape)
    state = pde.ScalarField(grid, noise)
    return model.solve(state, 3000, dt=1.0, solver="etdrk2", adaptive=True, rtol=1e-3, tracker=None)


@pytest.mark.slow
def test_strongly_nonlinear_hexagons_counted_per_lattice_cell():
    """Regression: Table I hexagons on R = 20 h (B = 1.37; Σe = 0.4, seed 0) were "mixed":
    their harmonics pull the Rayleigh-quotient wavelength to 0.78 λc, and χ per hexagon cell
    of that wavelength is 0.72 < 0.75. Per cell of the dimples' own spacing it is 1."""
    report = classify(relaxed_table1_sphere(20.0, 0.4, seed=0))
    assert report.pattern == "hexagons", report.reason
    gamma0 = theory.table1(1 / 20, 0.329, 0.5, 0.0188, 0.4)["gamma0"]
    assert report.wavelength < 0.8 * theory.critical_wavelength(gamma0)
    wavelength_cell = 2 * report.wavelength**2 / np.sqrt(3)
    assert report.euler_characteristic * wavelength_cell / report.area < thresholds.EULER_HEXAGONS
    lattice_cell = np.sqrt(3) / 2 * report.spacing**2
    expected = report.euler_characteristic * lattice_cell / report.area
    assert report.euler_density == pytest.approx(expected)
    assert report.euler_density == pytest.approx(1.0, abs=0.05)


@pytest.mark.slow
def test_small_sphere_hexagons_with_their_required_defects():
    """Regression: Table I hexagons on R = 24 h (192 × 96, Σe = 0.4, η = 0.329, κ = h/R;
    grid noise 0.01, seed 3, t = 3000) were "mixed": 59 of 96 dimples six-fold, raw
    hexagonal area 0.63 < 0.65. Gauss–Bonnet requires 12 of the 96 to be defects, so at
    most 84/96 = 0.875 of the area can be six-fold; relative to that the area is 0.72."""
    report = classify(relaxed_table1_sphere(24.0, 0.4, seed=3))
    assert report.pattern == "hexagons", report.reason
    assert report.required_charge == pytest.approx(12.0, abs=1e-9)
    assert report.defect_charge == 12
    assert report.n_isolated == report.n_dimples  # every dimple a round, separate spot
    attainable = (report.n_dimples - 12) / report.n_dimples
    assert report.hex_area_fraction < thresholds.HEX_AREA_HEXAGONS  # the raw measure: "mixed"
    assert report.hex_area_relative == pytest.approx(report.hex_area_fraction / attainable)
    assert report.hex_area_relative >= thresholds.HEX_AREA_HEXAGONS
    assert report.six_fold_relative == pytest.approx(report.six_fold_fraction / attainable)


# ----------------------------------------------------------------------------- known starts
@pytest.mark.parametrize("frequency", [1, 2, 3, 7])
def test_geodesic_lattice_has_only_the_required_defects(frequency):
    points = synthetic.geodesic_points(frequency)
    assert len(points) == 10 * frequency**2 + 2
    np.testing.assert_allclose(np.linalg.norm(points, axis=1), 1.0, rtol=1e-14)
    sphere = geometries.Sphere(1.0).make_grid((16, 8))
    theta = np.stack([np.arctan2(points[:, 1], points[:, 0]), np.arccos(points[:, 2])], axis=-1)
    z, _, _ = coordination_numbers(theta, sphere)
    assert np.sum(z == 5) == 12 and np.sum(z == 6) == len(points) - 12


def test_sphere_hexagons_read_one_relative_to_the_required_defects():
    """Dimples on the geodesic lattice (R = 24 h, 92 dimples): six-fold fraction 80/92, all
    that a sphere allows, which the relative measure reads as 1."""
    grid = geometries.Sphere(24.0).make_grid((192, 96), "spectral")
    report = classify(synthetic.sphere_hexagons(grid, k_c=0.734), grid)
    assert report.pattern == "hexagons", report.reason
    assert report.coordination_counts == {5: 12, 6: 80}
    assert report.six_fold_fraction == pytest.approx(80 / 92)
    assert report.six_fold_relative == pytest.approx(1.0)


def test_triad_hexagons_and_zonal_stripes_on_the_torus():
    grid = geometries.Torus(80.0, 16.0).make_grid((512, 128), "spectral")
    hexagons = classify(synthetic.triad_hexagons(grid, k_c=0.6885), grid)
    assert hexagons.pattern == "hexagons", hexagons.reason
    assert hexagons.defect_charge == 0 and hexagons.six_fold_fraction == 1.0
    assert classify(synthetic.zonal_stripes(grid, k_c=0.6885), grid).pattern == "labyrinths"
