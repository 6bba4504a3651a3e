"""Studies (sandbox.studies, sandbox report): the reduced wavelength study end to end, its
theory against brute force, the degree spectrum against Parseval and pure harmonics, and
the errors of report and of a sweep's ``study`` key."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import geometries
from sandbox import sweep, theory
from sandbox.analysis import degree_power, dominant_degree
from sandbox.config import SceneError
from sandbox.studies import STUDIES, ReportError
from sandbox.studies.hysteresis import EDGES
from sandbox.studies.pages import write_report
from sandbox.studies.wavelength import linear_degree


def _study_sweep(tmp_path, radii=(20, 24), t_end=900.0, study="wavelength", sigma_e=1.0) -> dict:
    """A reduced sphere study: Table I spheres of the given radii from small random data."""
    return {
        "study": study,
        "base": {
            "geometry": {"kind": "sphere", "radius": 20},
            "grid": {"shape": "auto", "method": "spectral", "nodes": "gauss_legendre"},
            "model": {"equation": "eq43", "material": {"eta": 0.329, "sigma_e": sigma_e}},
            "initial": {"kind": "random", "amplitude": 0.01, "seed": 0},
            "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
            "time": {"t_end": t_end, "save_every": t_end},
        },
        "vary": {"geometry.radius": list(radii)},
        "output": {"path": str(tmp_path / "out" / f"{study}.nc")},
    }


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    """The reduced wavelength study, run once: two radii, one seed, to t = 900."""
    tmp_path = tmp_path_factory.mktemp("study")
    with open(tmp_path / "progress.txt", "w") as stream:
        sweep.run(_study_sweep(tmp_path), workers=1, stream=stream)
    return tmp_path / "out" / "wavelength.nc"


@pytest.mark.slow
def test_the_reduced_wavelength_study_reports_from_its_file(study_file, tmp_path):
    written = write_report(study_file, tmp_path / "report")
    assert sorted(p.suffix for p in written.values()) == [".csv", ".md", ".png"]
    table = pd.read_csv(written["csv"])
    with xr.open_dataset(study_file) as ds:
        assert ds.attrs["study"] == "wavelength"
        assert table["degree"].tolist() == ds["degree"].values.astype(int).tolist()
    eta, nu = 0.329, 0.5
    for row in table.itertuples():
        kappa = 1 / row.radius
        coefficients = theory.table1(kappa, eta, nu, 0.0188, 1.0)
        gamma0 = float(coefficients["gamma0"])
        assert row.lambda_47b == pytest.approx(float(theory.critical_wavelength(gamma0)))
        exact = float(theory.curved_gamma0(kappa, eta, nu))
        assert row.lambda_57 == pytest.approx(float(theory.critical_wavelength(exact)))
        assert row.degree_linear == linear_degree(row.radius, gamma0, 1 / 12)
        spectral = 2 * math.pi * row.radius / math.sqrt(row.degree * (row.degree + 1))
        assert row.wavelength_spectral == pytest.approx(spectral)
        # the pattern of Table I spheres at these radii sits on the linear degree
        assert abs(row.degree - row.degree_linear) <= 1
    text = written["md"].read_text(encoding="utf-8")
    assert "Eq. (47b)" in text and f"of {len(table)} radii" in text
    assert "| radius | kappa |" in text


@pytest.mark.slow
def test_a_wavelength_rerun_is_checked_radius_by_radius(study_file, tmp_path):
    data = _study_sweep(tmp_path, radii=(20,), t_end=1800.0)
    data["base"]["grid"]["shape"] = [256, 128]
    with open(tmp_path / "progress.txt", "w") as stream:
        rerun = sweep.run(data, workers=1, stream=stream)
    checked = write_report(tmp_path / "out" / "wavelength.nc", reference=study_file)
    check = pd.read_csv(checked["check"])
    assert check["radius"].tolist() == [20]  # R = 24 h is not rerun: left out
    entry = check.iloc[0]
    assert (entry["shape"], entry["shape_rerun"]) == ("192x96", "256x128")
    assert entry["degree_rerun"] == int(rerun["degree"].values[0])
    with xr.open_dataset(study_file) as before:
        assert entry["degree"] == int(before["degree"].sel(radius=20))
    assert entry["degree change"] == entry["degree_rerun"] - entry["degree"]
    assert bool(entry["same degrees"]) == (entry["degrees_seen"] == entry["degrees_seen_rerun"])
    assert "degrees of most power seen over the seeds" in checked["md"].read_text("utf-8")


@pytest.mark.slow
def test_report_refuses_to_overwrite_and_needs_a_study(study_file, tmp_path):
    write_report(study_file, tmp_path)
    with pytest.raises(ReportError, match="exists; pass --overwrite"):
        write_report(study_file, tmp_path)
    write_report(study_file, tmp_path, overwrite=True)

    plain = tmp_path / "plain.nc"
    xr.Dataset({"x": ("a", [1.0])}).to_netcdf(plain)
    command = [sys.executable, "-m", "sandbox.cli", "report", str(plain)]
    result = subprocess.run(command, capture_output=True, text=True, check=False, timeout=120)
    assert result.returncode == 2
    assert "names no study" in result.stderr and "Traceback" not in result.stderr
    text = tmp_path / "text.nc"
    text.write_text("not netCDF")
    result = subprocess.run(
        [*command[:-1], str(text)], capture_output=True, text=True, check=False, timeout=120
    )
    assert result.returncode == 2 and "Traceback" not in result.stderr


def test_a_bad_study_key_names_the_valid_ones(tmp_path):
    data = _study_sweep(tmp_path)
    data["study"] = "wavelenght"
    with pytest.raises(SceneError) as info:
        sweep.load(data)
    assert any(
        p.startswith("study: 'wavelenght' is not valid") and str(sorted(STUDIES)) in p
        for p in info.value.problems
    )


def test_linear_degree_is_the_brute_force_maximum_of_the_growth_rate():
    for radius in (5.0, 20.0, 37.5, 80.0, 400.0):
        for gamma0 in (-0.08, -0.0943, -0.2):
            degrees = np.arange(1, 2000)
            k2 = degrees * (degrees + 1) / radius**2
            growth = -gamma0 * k2 - k2**2 / 12
            assert linear_degree(radius, gamma0, 1 / 12) == degrees[np.argmax(growth)]


def _result(tmp_path, grid, u) -> xr.Dataset:
    """A minimal result dataset of one frame on ``grid``."""
    ds = xr.Dataset(
        {"u": (("time", "theta1", "theta2"), u[None])},
        coords={"time": [0.0]},
        attrs={"grid": json.dumps(grid.state)},
    )
    return ds


def test_degree_power_obeys_parseval_and_finds_a_pure_harmonic(tmp_path):
    radius = 12.0
    grid = geometries.Sphere(radius).make_grid((64, 32), nodes="gauss_legendre")
    operators = grid.operators
    random = np.random.default_rng(0).standard_normal(grid.shape)
    u = operators.synthesis(operators.analysis(random))  # band-limited exactly
    total = float(np.sum(grid.cell_volumes * u**2)) / radius**2
    assert float(degree_power(_result(tmp_path, grid, u)).sum()) == pytest.approx(total, rel=1e-12)

    orders = np.concatenate([np.full(operators.lmax + 1 - m, m) for m in range(operators.lmax + 1)])
    coefficients = np.zeros_like(operators.analysis(random))
    coefficients[(operators.degree == 7) & (orders == 3)] = 0.4 - 0.2j  # Y_7^3
    coefficients[0] = 2.0  # a mean larger than the pattern
    pure = _result(tmp_path, grid, operators.synthesis(coefficients))
    power = degree_power(pure)
    assert dominant_degree(pure) == 7  # not 0: the mean carries no scale
    assert np.count_nonzero(power.values > 1e-20) == 2
    fd = geometries.Sphere(radius).make_grid((64, 32), method="fd")
    with pytest.raises(ValueError, match="needs a spectral sphere"):
        degree_power(_result(tmp_path, fd, np.zeros(fd.shape)))


@pytest.mark.slow
def test_the_reduced_torus_study_reports_each_region(tmp_path):
    from sandbox.studies import transition

    data = {
        "study": "torus",
        "base": {
            "geometry": {"kind": "torus", "R1": 20, "R2": 6},
            "grid": {"shape": [180, 72], "method": "spectral"},
            "model": {
                "equation": "eq34",
                "coefficients": {"gamma0": -0.079, "a": 0.016, "c": 0.075, "nu": 0.5},
            },
            "initial": {"kind": "random", "amplitude": 0.01, "seed": 1},
            "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
            "time": {"t_end": 400, "save_every": 400},
        },
        "vary": {"model.coefficients.a": [0.016, 0.007]},
        "output": {"path": str(tmp_path / "out" / "torus.nc")},
    }
    with open(tmp_path / "progress.txt", "w") as stream:
        sweep.run(data, workers=1, stream=stream)
    written = write_report(tmp_path / "out" / "torus.nc")
    table = pd.read_csv(written["csv"])
    assert table["a"].tolist() == [0.016, 0.007]  # from large to small a
    for region in ("outer", "inner"):
        assert set(table[f"pattern_{region}"]) <= {"flat", "hexagons", "labyrinths", "mixed"}
        assert np.all(np.isfinite(table[f"amplitude_{region}"]))
    assert table["seed_inner"].tolist() == ["labyrinths", "labyrinths"]
    assert "inner (K < 0)" in written["md"].read_text(encoding="utf-8")

    # a rerun of a = 0.016 on a finer grid for longer, checked against the sweep
    data["base"]["grid"]["shape"] = [240, 96]
    data["base"]["time"] = {"t_end": 600, "save_every": 600}
    data["vary"] = {"model.coefficients.a": [0.016]}
    data["output"] = {"path": str(tmp_path / "out" / "rerun.nc")}
    with open(tmp_path / "progress.txt", "w") as stream:
        sweep.run(data, workers=1, stream=stream)
    checked = write_report(tmp_path / "out" / "rerun.nc", reference=tmp_path / "out" / "torus.nc")
    check = pd.read_csv(checked["check"])
    assert check["a"].tolist() == [0.016]
    assert check[["shape", "shape_rerun", "t_reached_rerun"]].values.tolist() == [
        ["180x72", "240x96", 600.0]
    ]
    assert check["pattern_inner"].tolist() == table["pattern_inner"].tolist()[:1]
    assert "values of a keep both regional classes" in checked["md"].read_text(encoding="utf-8")

    a = np.array([0.017, 0.016, 0.015, 0.007])
    hexagons_first = ["hexagons", "hexagons", "mixed", "labyrinths"]
    assert transition(a, hexagons_first, "hexagons", ascending=False) == (0.016, 0.015)
    assert transition(a[::-1], hexagons_first[::-1], "hexagons", ascending=False) == (
        0.016,
        0.015,
    )
    assert transition(a, hexagons_first, "labyrinths") == (0.007, 0.015)  # scanning up
    assert transition(a, ["labyrinths"] * 4, "hexagons", ascending=False) is None
    assert transition(a, ["hexagons"] * 4, "hexagons", ascending=False) is None


def test_a_torus_check_names_the_classifier_votes_a_changed_class_crossed():
    """The a = 0.0165 rerun at rtol 1e-4 of the torus study: the inner region goes from
    hexagons to mixed while only its relative hex area crosses 0.65 (0.6599 → 0.6496)."""
    from sandbox.studies.pages.torus import check_findings, crossed_votes

    row = {
        "a": 0.0165,
        "shape": "512x128",
        "t_reached": 20000.0,
        "shape_rerun": "512x128",
        "t_reached_rerun": 20000.0,
        "same classes": False,
        "seed_outer": "",
        "seed_inner": "",
    }
    classes = (("outer", "hexagons", "hexagons"), ("inner", "hexagons", "mixed"))
    for region, before, after in classes:
        row[f"pattern_{region}"], row[f"pattern_{region}_rerun"] = before, after
        row[f"six_fold_fraction_{region}"] = row[f"six_fold_fraction_{region}_rerun"] = 0.85
    row.update(skewness_outer=-0.84, skewness_outer_rerun=-0.84)
    row.update(euler_density_outer=0.99, euler_density_outer_rerun=0.98)
    row.update(hex_area_relative_outer=0.92, hex_area_relative_outer_rerun=0.93)
    row.update(skewness_inner=-0.7157, skewness_inner_rerun=-0.7131)
    row.update(euler_density_inner=0.8071, euler_density_inner_rerun=0.8039)
    row.update(hex_area_relative_inner=0.6599, hex_area_relative_inner_rerun=0.6496)
    assert crossed_votes(row, "inner") == ["relative hex area 0.6599 → 0.6496"]
    assert crossed_votes(row, "outer") == []
    # a skewness of -0.41 → 0.39 crosses |skewness| ≥ 0.4; a NaN Euler density votes as 0
    lost = dict(row, skewness_inner=-0.41, skewness_inner_rerun=0.39)
    lost.update(euler_density_inner_rerun=float("nan"))
    assert crossed_votes(lost, "inner") == [
        "|skewness| 0.410 → 0.390",
        "Euler density 0.807 → nan",
        "relative hex area 0.6599 → 0.6496",
    ]
    rows = pd.DataFrame([row])
    rows["finer grid"], rows["longer"], rows["tighter time step"] = False, False, True
    rows["time step"], rows["time step rerun"] = "rtol 0.001", "rtol 0.0001"
    first, crossing = check_findings(rows)
    assert first.startswith(
        "Rerun at a tighter time step (rtol 0.001 → rtol 0.0001): 0 of 1 values of a keep "
        "both regional classes: a = 0.0165: outer hexagons → hexagons, inner hexagons → mixed"
    )
    assert "relative hex area 0.6599 → 0.6496)" in first
    assert crossing.endswith(
        "relative hex area ≥ 0.65): a = 0.0165, inner: relative hex area 0.6599 → 0.6496."
    )
    assert len(check_findings(rows.assign(pattern_inner_rerun="hexagons"))) == 1  # kept


def test_hysteresis_pieces_against_exact_cases():
    from sandbox.studies.hysteresis import _bu_star, _edge, _segments, branches

    sigma = np.array([0.1, 0.5, 1.0, 0.5, 0.0, -0.1, 0.0, 0.2])
    labels = branches(sigma)
    assert labels == ["start", "up", "up", "down", "down", "down", "up", "up"]
    assert _segments(labels) == [("up", [0, 1, 2]), ("down", [2, 3, 4, 5]), ("up", [5, 6, 7])]
    classes = ["hexagons", "hexagons", "labyrinths", "labyrinths", "hexagons", "flat", "flat", "x"]
    assert _edge(sigma, classes, [0, 1, 2], lambda c: c == "hexagons") == (0.5, 1.0)
    assert _edge(sigma, classes, [2, 3, 4, 5], lambda c: c == "labyrinths") == (0.5, 0.0)
    assert _edge(sigma, classes, [0, 1], lambda c: c == "hexagons") is None
    # a branch that keeps its state to the end is told from one that never has it
    from sandbox.studies.hysteresis import ABSENT, NEVER_LEFT, _summary

    kept = ["hexagons"] * 5 + ["flat"] * 3
    row = _summary(60.0, 1 / 60, 0.0188, sigma, np.ones(8), kept, [False] * 8, labels, {})
    assert row["hexagons_up_to"] == NEVER_LEFT
    assert row["labyrinths_down_to"] == ABSENT
    assert row["pattern_down_to"] == "0 → -0.1"
    assert row["pattern_returns_at"] == NEVER_LEFT
    for bu in (0.05, 0.2, 0.6):
        for s in (-0.01, 0.0, 0.3, 2.0):
            amplitude = theory.hexagon_amplitude_from_excess_stress(s, bu)
            if np.isfinite(amplitude):
                U = float(theory.hexagon_peak_to_peak(amplitude))
                assert _bu_star(s, U) == pytest.approx(bu, rel=1e-12)


@pytest.mark.slow
def test_the_reduced_hysteresis_study_reports_edges_and_shifts(tmp_path):
    data = {
        "study": "hysteresis",
        "base": {
            "geometry": {"kind": "sphere", "radius": 24},
            "grid": {"shape": "auto", "method": "spectral", "nodes": "gauss_legendre"},
            "model": {"equation": "eq43", "material": {"eta": 0.329}},
            "initial": {"kind": "random", "amplitude": 0.3, "seed": 0},
            "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
            "time": {"save_every": 150},
            "protocol": {
                "continuation": {
                    "key": "model.material.sigma_e",
                    "values": [1.0, 3.0, 1.0, 0.0, -0.5, 0.5],
                    "until": "time",
                    "t_max": 300,
                }
            },
        },
        "vary": {"geometry.radius": [24]},
        "output": {"path": str(tmp_path / "out" / "hysteresis.nc")},
    }
    with open(tmp_path / "progress.txt", "w") as stream:
        ds = sweep.run(data, workers=1, stream=stream)
    assert ds["status"].values.tolist() == ["ok"]
    written = write_report(tmp_path / "out" / "hysteresis.nc")
    summary = pd.read_csv(written["csv"])
    stages = pd.read_csv(written["stages"])
    assert len(summary) == 1 and len(stages) == 6
    assert stages["branch"].tolist() == ["start", "up", "down", "down", "down", "up"]
    kappa, c1 = 1 / 24, 0.0188
    row = summary.iloc[0]
    assert row["hexagons_until_averaged"] == pytest.approx(4 * kappa**2 / c1**2)
    assert row["hexagons_until_triad"] == pytest.approx(9 * kappa**2 / c1**2)
    assert row["dU_H_averaged"] == pytest.approx(float(theory.hysteresis_shifts(kappa)["U_H"]))
    with xr.open_dataset(ds["path"].values[0]) as run:
        np.testing.assert_allclose(stages["U"], run["amplitude_stage"].values)
    from sandbox.studies.phase import uniform_onset  # Table I's a = 0, in units of ρκ²

    a_zero = uniform_onset(kappa, {"c1": c1, "eta": 0.329, "nu": 0.5}) * kappa**2 / c1**2
    assert row["sigma_a_zero"] == pytest.approx(a_zero)
    assert stages["a_negative"].tolist() == (stages["sigma_e"] > a_zero).tolist()
    assert row["stages_a_negative"] == int((stages["sigma_e"] > a_zero).sum())
    text = written["md"].read_text(encoding="utf-8")
    assert "R = 24 h" in text and "Bu*" in text

    # the continuation rerun on a finer grid with longer stages, checked against it
    data["base"]["grid"]["shape"] = [256, 128]
    data["base"]["protocol"]["continuation"]["t_max"] = 600
    data["output"] = {"path": str(tmp_path / "out" / "rerun.nc")}
    with open(tmp_path / "progress.txt", "w") as stream:
        sweep.run(data, workers=1, stream=stream)
    checked = write_report(
        tmp_path / "out" / "rerun.nc", reference=tmp_path / "out" / "hysteresis.nc"
    )
    check = pd.read_csv(checked["check"], keep_default_na=False)
    assert check["radius"].tolist() == [24]
    assert check["hexagons_up_to"].tolist() == summary["hexagons_up_to"].fillna("").tolist()
    same = all(check[e].iloc[0] == check[f"{e}_rerun"].iloc[0] for e in EDGES)
    assert bool(check["same edges"].iloc[0]) == same
    assert "256x128" in checked["md"].read_text(encoding="utf-8")


def test_the_planar_hexagon_of_fig_s1_is_the_seeds_number():
    """NOTES.md: Fig. S1's coefficients give U_H ≈ 1.83 by Eqs. (78, 79), and 2.01 with the
    triad's B (docs/guide/models.md: 1.834 for the planar normal form)."""
    from sandbox.studies.hexagons import _planar_U

    fig_s1 = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151, "b": 8.7890625e-06}
    fig_s1 |= {"c": 0.0095, "Gamma1": 0.009375, "Gamma2": 1.171875e-4}
    assert _planar_U(fig_s1, "averaged") == pytest.approx(1.834, abs=0.005)
    assert _planar_U(fig_s1, "triad") == pytest.approx(2.01, abs=0.01)


@pytest.mark.slow
def test_the_reduced_hexagons_study_reports_the_lattice(tmp_path):
    data = _study_sweep(tmp_path, radii=(20,), t_end=800.0, study="hexagons", sigma_e=3.5)
    with open(tmp_path / "progress.txt", "w") as stream:
        ds = sweep.run(data, workers=1, stream=stream)
    written = write_report(tmp_path / "out" / "hexagons.nc")
    table = pd.read_csv(written["csv"])
    assert len(table) == 1
    row = table.iloc[0]
    assert row["U"] == pytest.approx(float(ds["amplitude"].values[0]))
    assert row["defect_charge"] == pytest.approx(float(ds["defect_charge"].values[0]))
    assert row["U_over_U_H_triad"] == pytest.approx(row["U"] / row["U_H_triad"])
    assert "Σ(6 − z) = 12" in written["md"].read_text(encoding="utf-8")
    runs = pd.read_csv(written["runs"])  # the class is redone from the run file: the same
    assert runs["pattern"].tolist() == ds["pattern"].values.ravel().tolist()
    assert runs["n_dimples"].iloc[0] > 12

    # the study rerun on a finer grid for longer, checked against it run by run
    data["base"]["grid"]["shape"] = [256, 128]
    data["base"]["time"] = {"t_end": 1600.0, "save_every": 1600.0}
    data["output"] = {"path": str(tmp_path / "out" / "rerun.nc")}
    with open(tmp_path / "progress.txt", "w") as stream:
        rerun = sweep.run(data, workers=1, stream=stream)
    checked = write_report(
        tmp_path / "out" / "rerun.nc", reference=tmp_path / "out" / "hexagons.nc"
    )
    check = pd.read_csv(checked["check"])
    assert check[["radius", "seed"]].values.tolist() == [[20, 0]]
    entry = check.iloc[0]
    assert (entry["shape"], entry["shape_rerun"]) == ("192x96", "256x128")
    assert entry["U_rerun"] == pytest.approx(float(rerun["amplitude"].values[0]))
    assert entry["U change"] == pytest.approx(entry["U_rerun"] / entry["U"] - 1)
    assert bool(entry["same class"]) == (entry["pattern"] == entry["pattern_rerun"])
    assert "t × 2" in checked["md"].read_text(encoding="utf-8")


def test_a_hexagons_rerun_at_a_tighter_step_names_no_longer_horizon():
    """A tolerance rerun of the hexagons study keeps t_end: its finding names the time step
    and no "t × 1"; a rerun for longer names its factor."""
    from sandbox.studies.pages.hexagons import check_findings

    rows = pd.DataFrame(
        {
            "radius": [20.0, 80.0],
            "seed": [1, 0],
            "shape": ["192x96", "384x192"],
            "shape_rerun": ["192x96", "384x192"],
            "t_reached": [20000.0, 20000.0],
            "t_reached_rerun": [20000.0, 20000.0],
            "pattern": ["mixed", "hexagons"],
            "pattern_rerun": ["hexagons", "hexagons"],
            "n_defects": [40, 116],
            "n_defects_rerun": [33, 110],
            "same class": [False, True],
            "U change": [0.02, -0.004],
            "wavelength change": [0.0, 0.054],
            "finer grid": [False, False],
            "longer": [False, False],
            "tighter time step": [True, True],
            "time step": ["rtol 0.001"] * 2,
            "time step rerun": ["rtol 0.0001"] * 2,
        }
    )
    first, changed = check_findings(rows)
    assert first == (
        "Rerun at a tighter time step (rtol 0.001 → rtol 0.0001): 1 of 2 runs keep their "
        "class; U moves by 2.0% at most, the wavelength of the degree of most power by 5.4%."
    )
    assert changed == (
        "Not hexagons before or after: R = 20 h, seed 1: mixed on 192x96 to t = 20000 (40 "
        "not six-fold) → hexagons on 192x96 to t = 20000 (33 not six-fold)."
    )
    longer = rows.assign(t_reached_rerun=40000.0, longer=True, **{"tighter time step": False})
    assert check_findings(longer)[0].startswith("Rerun for longer (t × 2): 1 of 2 runs")


@pytest.mark.slow
def test_every_study_has_a_shipped_sweep_that_validates():
    from pathlib import Path

    experiments = Path(__file__).resolve().parent.parent / "experiments"
    studies = {}
    for path in sorted(experiments.glob("*_sweep.yaml")):
        spec = sweep.load(path)  # the whole sweep validates, every point's scene included
        if spec.study is not None:
            studies[spec.study] = path.name
            assert spec.study in path.name  # the file says which study it is
    assert set(studies) == set(STUDIES), studies


def test_a_mixed_run_of_isolated_dimples_is_named_a_disordered_dimple_phase():
    from sandbox.studies.pages.hexagons import _not_hexagons

    common = {"radius": 20.0, "n_dimples": 72, "n_defects": 38, "hex_area_relative": 0.59}
    runs = pd.DataFrame(
        [
            common | {"seed": 0, "pattern": "hexagons", "n_isolated": 72, "reason": "all"},
            common
            | {
                "seed": 1,
                "pattern": "mixed",
                "n_isolated": 72,
                "reason": "hexagon evidence: |skewness| 2.10 >= 0.4; labyrinth evidence: none",
            },
            common
            | {
                "seed": 2,
                "pattern": "mixed",
                "n_isolated": 50,
                "reason": "hexagon evidence: none; labyrinth evidence: |skewness| 0.1 < 0.3",
            },
        ]
    )
    (finding,) = _not_hexagons(runs)
    assert "seed 0" not in finding  # hexagons are not listed
    one, two = finding.split("; R = ")
    assert "seed 1" in one and "0.59" in one and "a dimple phase whose lattice is disordered" in one
    assert "seed 2" in two and "disordered" not in two  # it has labyrinth evidence
    assert _not_hexagons(runs.iloc[:1]) == []


def test_each_study_is_numbers_and_a_page_and_imports_run_one_way():
    """sandbox.studies.<name> computes (compute, check), sandbox.studies.pages.<name> words
    it (findings, figure, check_findings); no numerical module imports a page module,
    and importing them all loads no page."""
    import ast
    import importlib
    from pathlib import Path

    import sandbox.studies

    folder = Path(sandbox.studies.__file__).parent
    for name in STUDIES:
        numbers = importlib.import_module(f"sandbox.studies.{name}")
        page = importlib.import_module(f"sandbox.studies.pages.{name}")
        assert callable(numbers.compute) and callable(numbers.check), name
        for function in ("findings", "figure", "check_findings"):
            assert callable(getattr(page, function)), (name, function)
        assert not hasattr(numbers, "report") and not hasattr(numbers, "_findings"), name
        tree = ast.parse((folder / f"{name}.py").read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                module = "." * node.level + (node.module or "")
                names = [alias.name for alias in node.names]
                assert "pages" not in module.split(".") and "pages" not in names, (name, module)
            elif isinstance(node, ast.Import):
                assert all("pages" not in a.name.split(".") for a in node.names), name
    modules = ", ".join(f"sandbox.studies.{name}" for name in STUDIES)
    code = f"import sys, {modules}; print(any('studies.pages' in m for m in sys.modules))"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert result.stdout.strip() == "False"


def test_the_page_of_a_report_is_its_findings_notes_and_table():
    from sandbox.studies.pages import Report, markdown

    table = pd.DataFrame({"radius": [20.0, 30.0], "pattern": ["hexagons", "mixed"]})
    report = Report("hexagons", table, ["One.", "Two."], None, {"runs": 2})
    assert (
        markdown(report, "Title")
        == report.markdown("Title")
        == (
            "# Title\n\n- One.\n- Two.\n\n| setting | value |\n| --- | --- |\n| runs | 2 |\n\n"
            "| radius | pattern |\n| --- | --- |\n| 20 | hexagons |\n| 30 | mixed |\n"
        )
    )


def test_the_spread_of_three_realisations_of_a_continuation():
    from sandbox.studies.hysteresis import ABSENT, NEVER_LEFT, spread
    from sandbox.studies.pages.hysteresis import _spread

    nan = float("nan")
    table = pd.DataFrame(
        {
            "radius": [60.0] * 3,
            "realisation": ["seed 0", "seed 1", "seed 2"],
            "hexagons_up_to": ["1 → 2", "2 → 3", "4 → 5"],
            "labyrinths_down_to": [NEVER_LEFT, "1 → 0.5", ABSENT],
            "pattern_down_to": ["0 → -0.1"] * 3,
            "pattern_returns_at": [NEVER_LEFT] * 3,
            "B_u_star_measured": [0.3, 0.5, nan],
            "dU_H_measured": [1.0, 2.0, 4.0],
        }
    )
    rows = spread(table).set_index("edge")
    up = rows.loc["hexagons_up_to"]
    assert (up["realisations"], up["found"]) == (3, 3)
    assert [up[k] for k in ("min", "median", "max", "lowest", "highest")] == [1.5, 2.5, 4.5, 1, 5]
    down = rows.loc["labyrinths_down_to"]
    assert (down["found"], down["never_left"], down["absent"]) == (1, 1, 1)
    assert down["min"] == down["median"] == down["max"] == 0.75
    assert rows.loc["pattern_down_to", "median"] == pytest.approx(-0.05)
    back = rows.loc["pattern_returns_at"]
    assert back["found"] == 0 and back["never_left"] == 3 and np.isnan(back["median"])
    bu = rows.loc["B_u_star_measured"]
    assert (bu["found"], bu["min"], bu["median"], bu["max"]) == (2, 0.3, 0.4, 0.5)
    assert rows.loc["dU_H_measured", "median"] == 2.0
    (finding,) = _spread(spread(table))
    assert finding.startswith("R = 60 h over 3 realisations")
    assert "1.5 / 2.5 / 4.5 (min / median / max of 3; ends 1 … 5)" in finding
    assert f"1 {NEVER_LEFT}, 1 {ABSENT}" in finding
    assert _spread(spread(table.iloc[:1])) == []  # one realisation: no spread to state


def test_a_class_is_confirmed_only_where_it_survives_all_three_reruns():
    from sandbox.studies import confirm

    keys = {"radius": [40.0, 80.0, 120.0]}
    grid = pd.DataFrame(
        keys
        | {
            "same class": [True, True, False],
            "finer grid": True,
            "longer": True,
            "tighter time step": False,
            "time step": "rtol 0.001",
            "time step rerun": "rtol 0.001",
        }
    )
    tolerance = pd.DataFrame(
        {
            "radius": [80.0, 40.0],  # another order, and R = 120 h not rerun
            "same class": [False, True],
            "finer grid": False,
            "longer": False,
            "tighter time step": True,
            "time step": "rtol 0.001",
            "time step rerun": "rtol 0.0001",
        }
    )
    alone = confirm([grid], ["radius"], "same class")
    assert alone["kept: finer grid"].tolist() == [True, True, False]
    assert alone["kept: tighter time step"].tolist() == [None, None, None]
    assert not alone["confirmed"].any()  # never rerun at a tighter time step
    table = confirm([grid, tolerance], ["radius"], "same class")
    assert table["same class (rerun 2)"].tolist() == [True, False, None]
    assert table["time step (rerun 2)"].tolist() == ["rtol 0.0001", "rtol 0.0001", ""]
    assert table["kept: tighter time step"].tolist() == [True, False, None]
    assert table["kept: longer"].tolist() == [True, True, False]
    assert table["confirmed"].tolist() == [True, False, False]


def test_a_tighter_time_step_is_rtol_over_ten_or_a_smaller_step(tmp_path):
    from sandbox.studies import rerun_changes, tighter_time_step
    from sandbox.yamlio import dump_yaml

    def settings(**solver):
        return {"adaptive": True, "rtol": 1e-3, "dt": 1.0, "dt_max": math.inf} | solver

    assert tighter_time_step(settings(), settings(rtol=1e-4))
    assert not tighter_time_step(settings(), settings(rtol=5e-4))  # not ten times
    assert tighter_time_step(settings(), settings(dt_max=2.5))  # a cap added
    assert not tighter_time_step(settings(), settings(adaptive=False, dt=0.1))  # unknown
    fixed = settings(adaptive=False, dt=2.5)
    assert tighter_time_step(fixed, settings(adaptive=False, dt=1.25))
    assert not tighter_time_step(fixed, settings(adaptive=False, dt=2.0))
    assert tighter_time_step(fixed, settings(dt_max=1.0)) and not tighter_time_step({}, fixed)

    def run_file(name, shape, t_end, **solver):
        config = {"grid": {"shape": shape}, "time": {"t_end": t_end}, "solver": solver}
        path = tmp_path / f"{name}.nc"
        xr.Dataset(attrs={"config": dump_yaml(config)}).to_netcdf(path)
        return path

    study = run_file("study", [192, 96], 1e4, adaptive=True, rtol=1e-3)
    finer = run_file("finer", [288, 144], 2e4, adaptive=True, rtol=1e-3)
    tight = run_file("tight", [192, 96], 1e4, adaptive=True, rtol=1e-4)
    assert rerun_changes(study, finer) == {
        "finer grid": True,
        "longer": True,
        "tighter time step": False,
        "time step": "rtol 0.001",
        "time step rerun": "rtol 0.001",
    }
    changes = rerun_changes(study, tight)
    assert [changes[a] for a in ("finer grid", "longer", "tighter time step")] == [0, 0, 1]
    assert changes["time step rerun"] == "rtol 0.0001"
    assert not any(rerun_changes(study, "").get(a) for a in ("finer grid", "longer"))


@pytest.mark.slow
def test_a_tiny_realisations_sweep_reports_the_spread_of_its_edges(tmp_path):
    """experiments/hysteresis_realisations_sweep.yaml shrunk to R = 24 h and 4 short
    stages: three seeded, kicked continuations and the spread of their edges."""
    from pathlib import Path

    from sandbox.config import read_scene_file

    path = Path(__file__).resolve().parent.parent / "experiments"
    data = read_scene_file(path / "hysteresis_realisations_sweep.yaml")
    assert data["base"]["protocol"]["continuation"]["kick"] == {"amplitude": 1e-3, "seed": 0}
    assert data["vary"]["initial.seed"] == data["vary"]["protocol.continuation.kick.seed"]
    data["base"]["protocol"]["continuation"].update(values=[1.0, 3.0, -0.5, 0.5], t_max=150)
    data["base"]["time"] = {"save_every": 150}
    data["base"]["initial"]["amplitude"] = 0.3
    for key in ("geometry.radius", "grid.shape", "protocol.continuation.values"):
        del data["vary"][key]
    data["base"]["geometry"]["radius"] = 24
    data["zip"] = [["initial.seed", "protocol.continuation.kick.seed"]]
    data["output"] = {"path": str(tmp_path / "out" / "realisations.nc")}
    with open(tmp_path / "progress.txt", "w") as stream:
        ds = sweep.run(data, workers=1, stream=stream)
    assert ds["status"].values.tolist() == ["ok"] * 3
    written = write_report(tmp_path / "out" / "realisations.nc")
    summary = pd.read_csv(written["csv"])
    assert summary["realisation"].tolist() == [
        f"seed {k}, kicks 0.001 (seed {k})" for k in range(3)
    ]
    spread = pd.read_csv(written["spread"]).set_index("edge")
    assert (spread["realisations"] == 3).all()
    assert spread.loc["pattern_down_to", "found"] + spread.loc["pattern_down_to", "never_left"] == 3
    assert "over 3 realisations" in written["md"].read_text(encoding="utf-8")
