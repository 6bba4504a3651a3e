"""The pattern classifier and the defect analysis on the ``mesh`` geometry (issue 23 item
3): dimples as vertex minima, their triangulation as the dual of geodesic Voronoi cells on
the mesh (sandbox.patterns.on_mesh), on synthetic lattices laid on icospheres and tori."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

import geometries
from geometries.mesh import Mesh
from geometries.mesh_samples import icosphere, torus_triangulation, write_surface
from sandbox.patterns import classify, on_mesh
from sandbox.patterns.defects import analyse_defects, analyse_mesh_points
from sandbox.patterns.synthetic import dimple_lattice, geodesic_points, ring_lattice

pytest.importorskip("robust_laplacian")
pytest.importorskip("igl")

RADIUS = 20.0
R1, R2 = 20.0, 8.0


def sphere_mesh(tmp_path, level=4) -> Mesh:
    path = tmp_path / f"icosphere_{level}.obj"
    write_surface(path, *icosphere(RADIUS, level))
    return Mesh(path)


def torus_mesh(tmp_path, n1=128, n2=64) -> Mesh:
    path = tmp_path / f"torus_{n1}x{n2}.obj"
    write_surface(path, *torus_triangulation(R1, R2, n1, n2))
    return Mesh(path)


def geodesic_field(grid, frequency, rotation=None):
    """Gaussian dimples (depth 1) on the geodesic lattice of ``frequency`` (10m² + 2
    points, 12 five-fold), turned by ``rotation`` so that they do not sit on vertices."""
    points = geodesic_points(frequency)
    if rotation is not None:
        points = rotation.apply(points)
    spacing = RADIUS * float(np.min(np.linalg.norm(points[1:] - points[0], axis=1)))
    return dimple_lattice(grid, RADIUS * points, spacing), RADIUS * points


def test_angle_defects_sum_to_2_pi_chi(tmp_path):
    assert sphere_mesh(tmp_path, 3).angle_defects().sum() == pytest.approx(4 * np.pi, rel=1e-12)
    assert abs(torus_mesh(tmp_path, 48, 24).angle_defects().sum()) < 1e-10


@pytest.mark.parametrize("frequency", [2, 4])
def test_an_icosahedral_dimple_field_on_an_icosphere(tmp_path, frequency):
    """10m² + 2 dimples off the vertices: all found within a fraction of an edge, 12
    five-fold sites, charge 12 = 6χ, "hexagons", and the defect analysis: 12 isolated
    disclinations at K = 1/R², no excess."""
    grid = sphere_mesh(tmp_path, 5).make_grid()
    u, points = geodesic_field(grid, frequency, Rotation.from_euler("xyz", [0.3, 0.5, 0.7]))
    report = classify(u, grid)
    n = 10 * frequency**2 + 2
    assert report.pattern == "hexagons", report.reason
    assert report.n_dimples == n
    assert report.coordination_counts == {5: 12, 6: n - 12}
    assert report.defect_charge == 12 and report.required_charge == pytest.approx(12, abs=1e-9)
    # the sub-vertex positions: measured within 0.0072 (m = 2) and 0.022 (m = 4) mean edge
    # lengths (0.76 h) of the lattice points, the dimples' vertices up to 0.57 away
    distance, _ = cKDTree(points).query(report.dimple_positions)
    edge = grid.geometry.grid_spacing()
    assert distance.max() < 0.05 * edge
    moved = np.linalg.norm(grid.points[report.dimple_vertices] - report.dimple_positions, axis=1)
    assert 0.4 * edge < moved.max() < edge  # refined off the vertices, within a ring
    analysis = analyse_defects(u, grid, report=report)
    assert analysis.lattice, analysis.reason
    assert analysis.scalars() == {
        "n_dimples": n, "n_disclinations": 12, "n_dislocations": 0, "n_scars": 0,
        "defect_charge": 12, "excess_defects": 0,
    }  # fmt: skip
    np.testing.assert_allclose(analysis.K, 1 / RADIUS**2, rtol=1e-2)  # libigl's K
    assert all(c.kind == "disclination" for c in analysis.clusters)
    assert np.all(np.isnan(analysis.theta))  # a mesh has no (θ1, θ2)


def test_hexagons_on_a_torus_mesh_match_the_torus_plugin(tmp_path):
    """Eq. (71) laid out in (θ1, θ2) on the torus (as synthetic.triad_hexagons does on the
    plugin's grid): the same class, dimple count and coordination on the mesh, Σ(6 − z) = 0."""
    from sandbox.patterns.synthetic import triad_hexagons

    n1, n2, k_c = 128, 64, math.sqrt(6 * 0.08)
    grid = torus_mesh(tmp_path, n1, n2).make_grid()
    theta1 = 2 * np.pi * np.repeat(np.arange(n1), n2) / n1  # torus_triangulation's order
    theta2 = 2 * np.pi * np.tile(np.arange(n2), n1) / n2
    kx = 4 * math.pi * max(1, round(R1 * k_c / 2)) / (2 * math.pi * R1)
    ky = max(1, round(R2 * math.sqrt(3) / 2 * k_c)) / R2
    x, y = R1 * theta1, R2 * theta2
    u = -(np.cos(kx * x) + 2 * np.cos(kx * x / 2) * np.cos(ky * y))
    report = classify(u, grid)
    plugin_grid = geometries.Torus(R1, R2).make_grid((n1, n2), "fd")
    plugin = classify(triad_hexagons(plugin_grid, k_c), plugin_grid)
    assert report.pattern == plugin.pattern == "hexagons", report.reason
    assert report.n_dimples == plugin.n_dimples == 70
    assert report.coordination_counts == plugin.coordination_counts == {6: 70}
    analysis = analyse_defects(u, grid, report=report)
    assert analysis.lattice and analysis.defect_charge == 0 and analysis.n_disclinations == 0


def test_dislocations_on_a_torus_mesh(tmp_path):
    """A ring lattice of 4 rows of 16 and 4 of 17 dimples (synthetic.ring_lattice): two
    seams, one bound 5–7 pair each; Σ(6 − z) = 0 = 6χ; the pairs' angle to ∇K is finite."""
    torus = geometries.Torus(R1, R2)
    theta = ring_lattice(torus.make_grid((64, 32)), [16] * 4 + [17] * 4)
    points = np.asarray(torus.embedding(theta[:, 0], theta[:, 1]), dtype=float).T
    grid = torus_mesh(tmp_path).make_grid()
    vertices = cKDTree(grid.points).query(points)[1]
    analysis = analyse_mesh_points(vertices, points, grid)
    assert analysis.lattice, analysis.reason
    assert analysis.scalars() == {
        "n_dimples": 132, "n_disclinations": 4, "n_dislocations": 2, "n_scars": 0,
        "defect_charge": 0, "excess_defects": 4,
    }  # fmt: skip
    assert [c.kind for c in analysis.clusters] == ["dislocation", "dislocation"]
    assert all(0 <= c.angle <= 90 for c in analysis.clusters)
    # the same points found as dimples of a field: the same coordination
    u = dimple_lattice(grid, points, 4.7)
    found_vertices, found = on_mesh.find_dimples(u, grid, -0.5)
    assert len(found) == 132
    triangulation = on_mesh.triangulate(found_vertices, found, grid)
    assert triangulation.valid and sorted(np.unique(triangulation.z)) == [5, 6, 7]
    assert np.sum(triangulation.z == 5) == 2 and np.sum(triangulation.z == 7) == 2


def test_too_few_dimples_for_voronoi_cells_are_no_lattice(tmp_path):
    """12 dimples on a torus: their Voronoi cells wrap around the tube, the dual fails
    Σ(6 − z) = 0 and the analysis says so (no numbers read as a lattice's)."""
    torus = geometries.Torus(R1, R2)
    theta = ring_lattice(torus.make_grid((64, 32)), [6, 6])
    points = np.asarray(torus.embedding(theta[:, 0], theta[:, 1]), dtype=float).T
    grid = torus_mesh(tmp_path, 64, 32).make_grid()
    vertices = cKDTree(grid.points).query(points)[1]
    analysis = analyse_mesh_points(vertices, points, grid)
    assert not analysis.lattice and "fails Σ(6 − z) = 6χ = 0" in analysis.reason
    assert analysis.n_disclinations == -1


def test_a_stripe_field_is_labyrinths_on_a_mesh(tmp_path):
    grid = sphere_mesh(tmp_path, 5).make_grid()
    z = grid.points[:, 2]
    report = classify(np.cos(math.sqrt(6 * 0.08) * RADIUS * np.arccos(z / RADIUS)), grid)
    assert report.pattern == "labyrinths", report.reason
    assert report.elongation > 3 or not math.isfinite(report.elongation)
    flat = classify(1e-6 * z, grid)
    assert flat.pattern == "flat"


@pytest.mark.slow
def test_a_mesh_scene_classifies_and_counts_defects(tmp_path):
    """trackers: {pattern: true, defects: true} in a mesh scene started from the
    icosahedral dimples (an expression in x, y, z: 42 Gaussians). About 9 s: the sparse
    LU of the step (2.8 s) and the expression's parse (0.7 s each time)."""
    import xarray as xr

    from sandbox.experiment import run_scene
    from sandbox.plan import check_scene
    from sandbox.yamlio import read_yaml

    radius = 12.0  # 2562 vertices: 0.91 h apart, as fine as the resolution rule asks
    write_surface(tmp_path / "sphere.obj", *icosphere(radius, 4))
    points = radius * geodesic_points(2)
    spacing = float(np.min(np.linalg.norm(points[1:] - points[0], axis=1)))
    width = 2 * (spacing / 4) ** 2
    expression = " + ".join(
        f"-exp(-((x - {p[0]:.6f})**2 + (y - {p[1]:.6f})**2 + (z - {p[2]:.6f})**2)/{width:.6f})"
        for p in points
    )
    scene = f"""\
geometry: {{kind: mesh, path: sphere.obj}}
model:
  equation: eq43
  coefficients: {{gamma0: -0.08, gamma2: 0.0833333, a: 0.0151, b: 8.8e-6, c: 0.0095,
                 Gamma1: 0.009375, Gamma2: 0.000117}}
initial: {{kind: expression, expression: "{expression}"}}
solver: {{name: sbdf2, dt: 0.5}}
time: {{t_end: 1, save_every: 0.5}}
trackers: {{progress: false, pattern: true, defects: true}}
output: {{path: out.nc}}
"""
    path = tmp_path / "scene.yaml"
    path.write_text(scene)
    run_scene(check_scene(read_yaml(path.read_text()), str(path)), str(tmp_path / "out.nc"))
    with xr.open_dataset(tmp_path / "out.nc") as ds:
        assert list(ds["pattern"].values) == ["hexagons"] * ds.sizes["time"]
        assert np.all(ds["lattice"].values == 1)
        assert np.all(ds["n_dimples"].values == 42)
        assert np.all(ds["n_disclinations"].values == 12)
        assert np.all(ds["defect_charge"].values == 12) and ds["defect_charge"].expected == 12
        assert np.all(ds["excess_defects"].values == 0)
