"""The ellipsoid study (issue 23 item 4, sandbox/studies/ellipsoid.py): the area quantile
and the null model against exact results (Gauss–Bonnet, a calibrated p-value, the extreme
cells), the regions by K, the defect pipeline on the ellipsoid's grid (a synthetic
icosadeltahedral lattice: its 12 five-fold sites and their K), where hexagons give way
on a synthetic scan, and the report of a tiny real sweep with its check against itself."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import geometries
from sandbox.cli import main
from sandbox.patterns import synthetic
from sandbox.patterns.defects import analyse_defects, analyse_points
from sandbox.studies import ReportError
from sandbox.studies import ellipsoid as study
from sandbox.yamlio import dump_yaml


def _ellipsoid_cells(shape: tuple[int, int]):
    """The ellipsoid 16 : 20 : 24 h on ``shape`` fd cells: geometry, grid and (K, area)
    of its cells."""
    geometry = geometries.get("ellipsoid", a=16.0, b=20.0, c=24.0)
    grid = geometry.make_grid(shape, "fd")
    K, area = study._cells(grid)
    return geometry, grid, K, area


@pytest.fixture(scope="module")
def coarse():
    """The ellipsoid on 96 x 48 cells (:func:`_ellipsoid_cells`)."""
    return _ellipsoid_cells((96, 48))


@pytest.fixture(scope="module")
def surface():
    """The ellipsoid on 192 x 96 cells (:func:`_ellipsoid_cells`)."""
    return _ellipsoid_cells((192, 96))


def _geodesic_points() -> np.ndarray:
    """The geodesic lattice of frequency 4 (162 unit vectors), turned by 0.1 rad about x
    so that no point sits on a pole (where the coordinates are singular)."""
    c, s = math.cos(0.1), math.sin(0.1)
    turn = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return synthetic.geodesic_points(4) @ turn.T


def _lattice_on(geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The geodesic lattice's points projected radially onto ``geometry``: their
    coordinates (θ1, θ2), positions in R³ and distances (the diagonal infinite)."""
    points = _geodesic_points()
    theta = np.stack(
        [np.mod(np.arctan2(points[:, 1], points[:, 0]), 2 * np.pi), np.arccos(points[:, 2])], -1
    )
    positions = np.asarray(geometry.embedding(theta[:, 0], theta[:, 1])).T
    distance = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
    np.fill_diagonal(distance, np.inf)
    return theta, positions, distance


def test_the_area_quantile_is_the_area_fraction_below():
    K = np.array([3.0, 1.0, 2.0, 4.0])
    area = np.array([1.0, 2.0, 1.0, 4.0])  # total 8: K = 1 holds 2/8, K <= 2 3/8, ...
    q = study.area_quantile(np.array([0.5, 1.5, 2.5, 3.5, 5.0]), K, area)
    np.testing.assert_allclose(q, [0.0, 0.25, 0.375, 0.5, 1.0])
    ties = study.area_quantile(np.array([2.0]), K, area)  # half of the cell of equal K
    np.testing.assert_allclose(ties, [(0.25 + 0.375) / 2])


def test_the_null_mean_K_is_gauss_bonnet(coarse):
    """The null model's mean K is the area mean: ∫K dω / A = 4π / A on a closed surface
    of genus 0 (here the cell-centre K times the cell areas, a second-order quadrature:
    2e-4 off on 96 x 48 cells)."""
    _, _, K, area = coarse
    test = study.null_test(np.array([K.max()]), K, area, draws=100)
    assert test["mean_K_null"] * area.sum() == pytest.approx(4 * math.pi, rel=5e-4)


def test_points_placed_uniformly_by_area_are_not_significant_at_the_nominal_rate(coarse):
    """Under the null the p-values are uniform: of 300 sets of 12 cells drawn ∝ area,
    about 5 % have p < 0.05 (one-sided Monte Carlo and Kolmogorov–Smirnov; 300 sets:
    the binomial 95 % range of the count is 8–23)."""
    _, _, K, area = coarse
    rng = np.random.default_rng(3)
    p = area / area.sum()
    small, small_ks = 0, 0
    for trial in range(300):
        points = K[rng.choice(len(K), size=12, p=p)]
        test = study.null_test(points, K, area, draws=500, seed=trial)
        small += test["p_high_K"] < 0.05
        small_ks += test["ks_p"] < 0.05
    assert 6 <= small <= 27 and 3 <= small_ks <= 27


def test_points_at_the_highest_K_are_significant_and_at_the_lowest_not(coarse):
    _, _, K, area = coarse
    order = np.argsort(K)
    high = study.null_test(K[order[-12:]], K, area, draws=4000)
    assert high["p_high_K"] == pytest.approx(1 / 4001)
    assert high["p_two_sided"] == pytest.approx(1 / 4001)
    assert high["mean_quantile"] > 0.99 and high["ks_p"] < 1e-8
    low = study.null_test(K[order[:12]], K, area, draws=4000)
    assert low["p_high_K"] == 1.0 and low["p_two_sided"] == pytest.approx(1 / 4001)
    assert low["mean_quantile"] < 0.01
    with pytest.raises(ReportError, match="no defect"):
        study.null_test(np.array([]), K, area)


def test_the_thirds_by_K_hold_a_third_of_the_area_each(coarse):
    """Each region a third of the area (to one set of cells of equal K: a cell's eight
    mirror images, which fall on one side together); the tips of the longest axis (the
    poles, K = (c/ab)²) high, the tips of the shortest (θ1 = 0, π on the equator) low."""
    geometry, grid, K, area = coarse
    regions = study.curvature_terciles(K, area)
    largest = 8 * area.max() / area.sum()
    for k in range(3):
        assert np.sum(area[regions == k]) / area.sum() == pytest.approx(1 / 3, abs=largest)
    regions = regions.reshape(grid.shape)
    assert (regions[:, 0] == 2).all() and (regions[:, -1] == 2).all()
    assert (
        regions[0, grid.shape[1] // 2] == 0 and regions[grid.shape[0] // 2, grid.shape[1] // 2] == 0
    )
    a, b, c = geometry.a, geometry.b, geometry.c
    assert K.max() == pytest.approx((c / (a * b)) ** 2, rel=1e-2)
    assert K.min() == pytest.approx((a / (b * c)) ** 2, rel=1e-2)


def test_the_twelve_fivefold_sites_of_a_lattice_on_the_ellipsoid(surface):
    """The geodesic lattice of frequency 4 (162 points) projected radially onto the
    ellipsoid, drawn as dimples on its grid: the classifier calls it hexagons, the defect
    analysis finds exactly its 12 five-fold sites (Σ(6 − z) = 12) at the icosahedron's
    vertices, each its own cluster of charge +1 with the closed-form K of its position."""
    geometry, grid, K_cells, area = surface
    theta, positions, distance = _lattice_on(geometry)
    u = synthetic.dimple_lattice(grid, positions, float(distance.min()))  # narrow: no merging
    analysis = analyse_defects(u, grid)
    assert analysis.lattice, analysis.reason
    assert analysis.n_dimples == 162 and analysis.defect_charge == 12
    assert analysis.coordination_counts == {5: 12, 6: 150}
    sites, clusters = study.defect_rows(analysis, K_cells, area)
    assert len(sites) == 12 and len(clusters) == 12
    assert all(c["kind"] == "disclination" and c["charge"] == 1 for c in clusters)
    vertices = positions[analyse_points(theta, grid).sites]  # the input's five-fold points
    assert len(vertices) == 12
    for site in sites:
        found = np.array([site["x"], site["y"], site["z_position"]])
        assert np.min(np.linalg.norm(vertices - found, axis=1)) < 0.15 * distance.min()
        exact = geometry.gaussian_curvature_closed_form(
            np.array(site["theta1"]), np.array(site["theta2"])
        )
        assert site["K"] == pytest.approx(float(exact), rel=1e-6)
        assert 0 <= site["K_quantile"] <= 1
    K = study.carriers(clusters)
    np.testing.assert_allclose(np.sort(K), np.sort([s["K"] for s in sites]))


def test_where_hexagons_give_way_on_a_scan():
    rows = []
    classes = {
        "low K": ["hexagons", "mixed", "labyrinths", "labyrinths"],
        "middle K": ["hexagons", "hexagons", "mixed", "labyrinths"],
        "high K": ["hexagons", "hexagons", "hexagons", "hexagons"],
    }
    for region, patterns in classes.items():
        for sigma, pattern in zip([0.3, 0.6, 0.9, 1.3], patterns, strict=True):
            rows.append({"sigma_e": sigma, "region": region, "pattern": pattern})
    edges = study.give_way(pd.DataFrame(rows))
    assert edges == {"low K": (0.3, 0.6), "middle K": (0.6, 0.9), "high K": None}
    assert study.first_to_give_way(edges) == "low K"
    assert study.first_to_give_way({**edges, "middle K": (0.3, 0.6)}) == "low K and middle K"
    assert study.first_to_give_way(dict.fromkeys(study.REGIONS)) == "none"
    late = pd.DataFrame(rows)  # the low-K third mixed from the start: it gave way first
    late.loc[late["region"] == "low K", "pattern"] = "mixed"
    edges = study.give_way(late)
    assert math.isnan(edges["low K"][0]) and edges["low K"][1] == 0.3
    assert study.first_to_give_way(edges) == "low K"
    assert study.edge_words(late, "low K") == "≤ 0.3: not hexagons at 0.3 (mixed)"
    assert study.edge_words(late, "high K") == "kept to 1.3"


# ------------------------------------------------------------------ a tiny real sweep
TINY = {
    "study": "ellipsoid",
    "base": {
        "geometry": {"kind": "ellipsoid", "a": 12, "b": 15, "c": 18},
        "grid": {"shape": [96, 48], "method": "fd", "resolution_check": False},
        "model": {
            "equation": "eq34",
            "material": {"kappa": 0.0669, "eta": 0.329, "nu": -0.5, "c1": 0.0188},
        },
        "initial": {"kind": "random", "amplitude": 1.0, "seed": 0},
        "solver": {"name": "sbdf2", "dt": 5.0, "accuracy": {"action": "off"}},
        "time": {"save_every": 1000},
        "trackers": {"defects": True, "resolution": False},
        "protocol": {
            "continuation": {
                "key": "model.material.sigma_e",
                "values": [0.3, 4.0],
                "until": "steady",
                "t_max": 1000,
                "rtol": 1e-5,
                "tol": 1e-12,
            }
        },
    },
    "vary": {"initial.seed": [0, 1]},
}


@pytest.mark.slow
def test_the_report_of_a_tiny_sweep_and_its_check(tmp_path: Path, capsys):
    """Two seeds on a small ellipsoid (R/λc ≈ 1.7): the report writes the page, the
    tables (defects, clusters, null tests, stages, regions) and the figure; per lattice
    Σ(6 − z) = 12; the check of the sweep against itself keeps every conclusion."""
    sweep = tmp_path / "tiny.yaml"
    sweep.write_text(dump_yaml({**TINY, "output": {"path": str(tmp_path / "tiny.nc")}}))
    assert main(["sweep", str(sweep), "--workers", "1"]) == 0
    out = tmp_path / "report"
    assert main(["report", str(tmp_path / "tiny.nc"), "-o", str(out)]) == 0
    page = (out / "tiny.ellipsoid.md").read_text()
    assert "Where the hexagons give way" in page and "Eq. (75)" in page
    table = pd.read_csv(out / "tiny.ellipsoid.csv")
    assert sorted(table["seed"]) == [0, 1]
    assert (table.loc[table["lattice"], "defect_charge"] == 12).all()
    stages = pd.read_csv(out / "tiny.ellipsoid.stages.csv")
    assert len(stages) == 2 * 2 * 3  # seeds x stages x regions
    assert set(stages["region"]) == set(study.REGIONS)
    regions = pd.read_csv(out / "tiny.ellipsoid.regions.csv")
    assert regions["area_fraction"].sum() == pytest.approx(1.0)
    if table["lattice"].any():
        tests = pd.read_csv(out / "tiny.ellipsoid.null.csv")
        assert ((tests["p_high_K"] > 0) & (tests["p_high_K"] <= 1)).all()
        assert "uniformly by area" in page
    else:
        assert "No lattice" in page
    assert (out / "tiny.ellipsoid.png").stat().st_size > 20_000
    again = tmp_path / "self"
    status = main(
        [
            "report",
            str(tmp_path / "tiny.nc"),
            "--reference",
            str(tmp_path / "tiny.nc"),
            "-o",
            str(again),
        ]
    )
    assert status == 0
    check = pd.read_csv(again / "tiny.ellipsoid.check.csv")
    assert len(check) == 2 and check["same conclusions"].all()
    assert check[list(study.CHECK_PARTS)].astype(bool).all().all()  # each kept on its own
    assert not check[["finer grid", "longer", "tighter time step"]].any().any()
    capsys.readouterr()


@pytest.mark.slow
def test_the_report_of_two_synthetic_continuations(surface):
    """Two runs measured from synthetic stages (:func:`measure_run`): the geodesic lattice
    at Σe = 0.3, stripes in the low-K third at 0.6 (the lattice elsewhere), stripes
    everywhere at 0.9. The table: 12 five-fold sites, Σ(6 − z) = 12, the carriers' mean K
    quantile that of their closed-form K; the low-K third gives way first, between 0.3
    and 0.6, the others between 0.6 and 0.9; the null tests per run and pooled (24
    charges); the page's findings and its figure."""
    from sandbox.studies import Result
    from sandbox.studies.pages import page

    geometry, grid, K_cells, area = surface
    _, positions, distance = _lattice_on(geometry)
    lattice = synthetic.dimple_lattice(grid, positions, float(distance.min()))
    k_c = 2 * np.pi / float(np.median(distance.min(axis=1)))
    stripes = synthetic.zonal_stripes(grid, k_c, 0.5)
    low = study.curvature_terciles(K_cells, area).reshape(grid.shape) == 0
    states = {0: lattice, 1: np.where(low, stripes, lattice), 2: stripes}
    stages = {0: (0.3, 100.0, True), 1: (0.6, 200.0, True), 2: (0.9, 300.0, False)}
    material = {"kappa": 0.0188, "eta": 0.329, "nu": -0.5, "c1": 0.0188}
    runs = [
        study.measure_run(
            {"initial": {"seed": s}, "model": {"material": material}}, grid, states, stages
        )
        for s in (0, 1)
    ]
    table, tables, data = study.tables_of(runs)
    assert (table["n_fivefold"] == 12).all() and (table["defect_charge"] == 12).all()
    assert (table["n_sevenfold"] == 0).all() and (table["carriers"] == 12).all()
    sites = tables["defects"][tables["defects"]["seed"] == 0]
    exact = geometry.gaussian_curvature_closed_form(
        sites["theta1"].to_numpy(), sites["theta2"].to_numpy()
    )
    expected = float(np.mean(study.area_quantile(exact, K_cells, area)))
    assert table["mean_K_quantile"].iloc[0] == pytest.approx(expected, rel=1e-6)
    assert list(table["give_way low K"]) == ["0.3 → 0.6"] * 2
    assert list(table["give_way high K"]) == ["0.6 → 0.9"] * 2
    assert list(table["first to give way"]) == ["low K"] * 2
    assert (table["sigma_e first non-hexagonal"] == 0.6).all()
    null = tables["null"].set_index("runs")
    assert null.loc["pooled", "n"] == 24 and null.loc["seed 0", "n"] == 12
    assert ((null["p_high_K"] > 0) & (null["p_high_K"] <= 1)).all()
    regions = tables["regions"].set_index("region")
    assert regions["curvature_share"].sum() == pytest.approx(1.0)  # of ∫K dω = 4π
    assert (
        regions.loc["low K", "curvature_share"] < 1 / 3 < regions.loc["high K", "curvature_share"]
    )
    # R = sqrt(A/4π) of the 16 : 20 : 24 ellipsoid: 1.24675 a; λc from Table I's γ0
    assert data["size"]["R"] == pytest.approx(1.246747 * 16.0, rel=5e-4)
    from sandbox.theory import table1

    gamma0 = table1(0.0188, 0.329, -0.5, 0.0188, 0.3)["gamma0"]
    assert data["size"]["lambda_c"] == pytest.approx(2 * math.pi / math.sqrt(-6 * gamma0))
    report = page(Result("ellipsoid", table, {}, tables, data))
    text = " ".join(report.findings)
    assert "first: low K" in text and "pooled: 24 charges" in text and "Eq. (75)" in text
    assert len(report.figure.axes) >= 3
    # the region kept to the end, and one never hexagonal
    kept = tables["stages"][tables["stages"]["seed"] == 0].copy()
    kept.loc[kept["region"] == "high K", "pattern"] = "hexagons"
    assert study.edge_words(kept, "high K") == "kept to 0.9"
    kept.loc[kept["region"] == "low K", "pattern"] = "mixed"
    assert study.edge_words(kept, "low K") == "≤ 0.3: not hexagons at 0.3 (mixed)"
