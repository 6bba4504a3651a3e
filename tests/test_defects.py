"""Defect analysis of dimple lattices (sandbox.patterns.defects) on synthetic lattices
with known defects: icosadeltahedral lattices (12 five-fold sites), a planar lattice with
inserted dislocations, a torus lattice with 5–7 pairs on its inner rim; no lattice where
there is none; the clusters of a chain."""

from __future__ import annotations

import math

import numpy as np
import pytest

import geometries
from sandbox.patterns import synthetic
from sandbox.patterns.defects import (
    SCALARS,
    analyse_defects,
    analyse_points,
    defect_clusters,
    triangulate,
)
from sandbox.patterns.lattice import coordination_numbers
from sandbox.patterns.surface import Isothermal


def _sphere_theta(points: np.ndarray) -> np.ndarray:
    return np.stack(
        [np.mod(np.arctan2(points[:, 1], points[:, 0]), 2 * np.pi), np.arccos(points[:, 2])],
        axis=-1,
    )


@pytest.mark.parametrize("frequency", [2, 3, 5, 8])
def test_icosadeltahedral_lattice_has_twelve_disclinations(frequency):
    grid = geometries.Sphere(1.0).make_grid((16, 8))
    analysis = analyse_points(_sphere_theta(synthetic.geodesic_points(frequency)), grid)
    assert analysis.lattice, analysis.reason
    n = 10 * frequency**2 + 2
    assert analysis.scalars() == {
        "n_dimples": n,
        "n_disclinations": 12,
        "n_dislocations": 0,
        "n_scars": 0,
        "defect_charge": 12,
        "excess_defects": 0,
    }
    assert analysis.coordination_counts == {5: 12, 6: n - 12}
    assert [c.kind for c in analysis.clusters] == ["disclination"] * 12
    np.testing.assert_allclose(analysis.K, 1.0)  # K = 1/R² at every site
    assert all(math.isnan(c.angle) for c in analysis.clusters)  # ∇K = 0 on a sphere


def test_the_lattice_module_uses_the_same_triangulation():
    grid = geometries.Torus(80.0, 16.0).make_grid((64, 32))
    rng = np.random.default_rng(3)
    theta = rng.uniform(0, 2 * np.pi, size=(300, 2))
    z, edges, lengths = coordination_numbers(theta, grid)
    tri = triangulate(theta, grid)
    np.testing.assert_array_equal(z, tri.z)
    np.testing.assert_array_equal(edges, tri.edges)
    np.testing.assert_array_equal(lengths, tri.lengths)
    assert tri.valid and tri.charge == 0 and tri.euler_characteristic == 0


def test_sphere_frame_sub_grid_dimples():
    """The whole path from a field: geodesic dimples on a sphere of R = 24 h, found on
    the grid with sub-grid positions, classified hexagons, 12 five-fold sites at the
    icosahedron's vertices."""
    grid = geometries.Sphere(24.0).make_grid((192, 96), "spectral")
    u = synthetic.sphere_hexagons(grid, k_c=0.734)
    analysis = analyse_defects(u, grid)
    assert analysis.lattice, analysis.reason
    assert analysis.n_dimples == 92 and analysis.n_disclinations == 12
    assert analysis.defect_charge == 12 and analysis.excess_defects == 0
    points = analysis.positions[analysis.sites] / 24.0
    vertices = synthetic.geodesic_points(1)
    nearest = np.min(np.linalg.norm(points[:, None] - vertices[None], axis=-1), axis=1)
    assert np.max(nearest) < 0.02  # within 0.5 h of the vertices: sub-grid (cells ~0.8 h)


def test_planar_lattice_with_inserted_dislocations():
    """Rows of 20 points below, 21 above: one extra half-plane of points, two seams; a
    periodic box holds dislocations in pairs, so one bound 5–7 pair on each seam."""
    rows, n = 24, 20
    plane = geometries.Plane(100.0, 100.0 * math.sqrt(3) / 2 * rows / n).make_grid((32, 32))
    counts = [n] * (rows // 2) + [n + 1] * (rows // 2)
    analysis = analyse_points(synthetic.ring_lattice(plane, counts), plane)
    assert analysis.lattice, analysis.reason
    assert analysis.scalars() == {
        "n_dimples": 492,
        "n_disclinations": 4,
        "n_dislocations": 2,
        "n_scars": 0,
        "defect_charge": 0,
        "excess_defects": 4,
    }
    assert sorted(c.kind for c in analysis.clusters) == ["dislocation", "dislocation"]
    seams = (0.0, plane.axes_bounds[1][1] / 2)  # y at the two seams (0 = the periodic one)
    period = plane.axes_bounds[1][1]
    spacing = 100.0 / n
    for cluster in analysis.clusters:
        y = cluster.centre[1]
        gap = min(min(abs(y - s), period - abs(y - s)) for s in seams)
        assert gap < 1.5 * spacing


@pytest.mark.parametrize("missing", [1, 2])
def test_torus_lattice_with_dislocations_on_the_inner_rim(missing):
    """A defect-free conformal lattice of 60 points per ring on a torus (R1 = 80, R2 = 16),
    with ``missing`` points fewer per ring in a band about the inner rim (θ2 = π): that
    many 5–7 pairs on each of its two seams, all where K < 0, charge 0."""
    grid = geometries.Torus(80.0, 16.0).make_grid((64, 32))
    iso = Isothermal(grid)
    n, rows = 60, 14
    theta2 = iso.theta2((np.arange(rows) + 0.5) * iso.periods[1] / rows)
    perfect = analyse_points(synthetic.ring_lattice(grid, [n] * rows), grid)
    assert perfect.lattice and perfect.n_disclinations == 0 and perfect.n_dimples == n * rows
    counts = [n - missing if abs(t - np.pi) < 0.6 else n for t in theta2]
    analysis = analyse_points(synthetic.ring_lattice(grid, counts), grid)
    assert analysis.lattice, analysis.reason
    assert analysis.defect_charge == 0
    assert analysis.n_dislocations == 2 * missing
    assert analysis.n_disclinations == 4 * missing
    assert analysis.excess_defects == 4 * missing
    assert analysis.n_scars == 0
    assert np.all(analysis.K < 0)  # on the inner, saddle-shaped side
    assert sorted(analysis.coordination_counts) == [5, 6, 7]
    for cluster in analysis.clusters:  # each 5–7 axis along ∇K (Burgers vector along θ1)
        assert cluster.kind == "dislocation"
        assert cluster.angle < 20


def test_clusters_of_a_chain():
    """A chain 5–7–5–7–5 is one scar of net charge +1 with two bound pairs; a separate
    5–7 pair a dislocation; a lone 7 a disclination; a 5–5 pair a pair."""
    z = np.array([5, 7, 5, 7, 5, 6, 5, 7, 6, 7, 6, 5, 5])
    edges = np.array([[k, k + 1] for k in range(12)])
    labels, members, bound = defect_clusters(z, edges)
    assert [m.tolist() for m in members] == [[0, 1, 2, 3, 4], [6, 7], [9], [11, 12]]
    assert labels.tolist() == [0, 0, 0, 0, 0, -1, 1, 1, -1, 2, -1, 3, 3]
    assert bound == 3  # two in the scar, one in the dislocation


def test_no_lattice_for_flat_and_stripes():
    grid = geometries.Sphere(24.0).make_grid((192, 96), "spectral")
    for u in (np.zeros(grid.shape), synthetic.zonal_stripes(grid, 0.734)):
        analysis = analyse_defects(u, grid)
        assert not analysis.lattice and "no lattice" in analysis.reason
        scalars = analysis.scalars()
        assert set(scalars) == set(SCALARS)
        assert all(scalars[k] == -1 for k in SCALARS if k != "n_dimples")
    few = analyse_points(np.array([[0.1, 1.0], [1.0, 1.0]]), grid)
    assert not few.lattice and "too few" in few.reason


# ----------------------------------------------------------------------------- the tracker
def _run(tmp_path, initial, name):
    from sandbox.config import validate
    from sandbox.experiment import run_scene

    raw = {
        "geometry": {"kind": "sphere", "radius": 24},
        "grid": {"shape": [192, 96]},
        "model": {"material": {"eta": 0.329, "sigma_e": 0.6}},
        "initial": initial,
        "solver": {"name": "etdrk2", "dt": 0.5},
        "time": {"t_end": 2, "save_every": 1},
        "trackers": {"progress": False, "defects": True},
        "output": {"path": str(tmp_path / f"{name}.nc")},
    }
    scene = validate(raw, "<test>")
    with open(tmp_path / "log.txt", "w") as log:
        run_scene(scene, stream=log)
    return tmp_path / f"{name}.nc"


@pytest.mark.slow
def test_defect_tracker_end_to_end(tmp_path):
    import netCDF4

    from sandbox.plotting import plot_result

    path = _run(tmp_path, {"kind": "hexagons", "amplitude": 1.0, "seed": 1}, "hex")
    with netCDF4.Dataset(path) as ds:
        ds.set_auto_mask(False)
        assert ds["lattice"][:].tolist() == [1, 1, 1]
        assert ds["n_dimples"][:].tolist() == [92, 92, 92]
        assert ds["n_disclinations"][:].tolist() == [12, 12, 12]
        assert ds["defect_charge"][:].tolist() == [12, 12, 12]
        assert ds["defect_charge"].expected == 12
        assert ds["n_dislocations"][-1] == 0 and ds["n_scars"][-1] == 0
        assert ds["excess_defects"][-1] == 0
        z = ds["defect_z"][-1]
        assert np.sum(z == 5) == 12 and np.all(z[12:] == -1)
        np.testing.assert_allclose(ds["defect_K"][-1][:12], 1 / 24**2)
        assert np.all(ds["chain_size"][-1][:12] == 1)
    image = plot_result(path, tmp_path / "hex.png")  # sandbox plot: a defects panel
    assert image.stat().st_size > 10_000
    _picture(path)


def _picture(path):
    """plot_defects draws the dimples coloured by coordination (12 red five-folds)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sandbox.analysis import open_result
    from sandbox.plotting import plot_defects

    fig = plt.figure()
    try:
        with open_result(path) as ds:
            drawn = plot_defects(fig.add_subplot(projection="3d"), ds)
        colours = [c.get_facecolors() for c in fig.axes[0].collections[1:]]
    finally:
        plt.close(fig)
    assert drawn["analysis"].n_disclinations == 12
    assert 0 < drawn["visible"].sum() < 92  # the side facing the viewer
    red = sum(int(np.sum(np.all(np.isclose(c, [1, 0, 0, 1]), axis=1))) for c in colours)
    assert 0 < red <= 12


def test_defect_tracker_no_lattice(tmp_path):
    import netCDF4

    path = _run(tmp_path, {"kind": "random", "amplitude": 0.01, "seed": 1}, "flat")
    with netCDF4.Dataset(path) as ds:
        ds.set_auto_mask(False)
        assert ds["lattice"][:].tolist() == [0, 0, 0]
        for name in SCALARS[1:]:
            assert ds[name][:].tolist() == [-1, -1, -1], name
        assert np.all(np.isnan(ds["defect_K"][:]))
