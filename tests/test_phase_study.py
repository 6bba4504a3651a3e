"""The phase-diagram study (sandbox.studies.phase): its boundaries against Eqs. (75), (76)
and the triad's exact numbers, its predictions per start, the agreement count on known
classes, and a reduced study end to end with a rerun checked against it."""

from __future__ import annotations

import pandas as pd
import pytest
import xarray as xr

from sandbox import sweep, theory
from sandbox.studies import ReportError
from sandbox.studies.pages import report, write_report
from sandbox.studies.phase import EDGES, agreement, boundaries, predicted, uniform_onset

MATERIAL = {"eta": 0.329, "nu": 0.5, "c1": 0.0188}


def test_boundaries_are_eq76_the_triad_and_tend_to_them_unexpanded():
    near = boundaries(1 / 80, MATERIAL)
    assert [near["Eq. (76)"][e] for e in EDGES] == pytest.approx([-1 / 20, 1, 4])
    assert [near["triad (76)"][e] for e in EDGES] == pytest.approx([-9 / 80, 9 / 4, 9])
    flat = boundaries(1e-4, MATERIAL)  # κ → 0: Eq. (75) tends to its expansion (76)
    for expanded, full in (("Eq. (76)", "Eq. (75)"), ("triad (76)", "triad (75)")):
        assert [flat[full][e] for e in EDGES] == pytest.approx(
            [flat[expanded][e] for e in EDGES], rel=2e-3
        )
    # not expanded at R = 20 h the boundaries move by tens of percent (Eq. 75 vs 76)
    assert boundaries(1 / 20, MATERIAL)["Eq. (75)"]["bistable_labyrinth"] > 1.5 * 4


@pytest.mark.parametrize("radius", [20, 80, 200])
def test_the_uniform_mode_grows_beyond_the_sigma_e_where_a_vanishes(radius):
    kappa = 1 / radius
    ratio = uniform_onset(kappa, MATERIAL)
    rho_kappa2 = float(theory.rho(MATERIAL["c1"])) * kappa**2
    at = theory.table1(kappa, MATERIAL["eta"], MATERIAL["nu"], MATERIAL["c1"], ratio * rho_kappa2)
    assert float(at["a"]) == pytest.approx(0.0, abs=1e-12)
    beyond = theory.table1(
        kappa, MATERIAL["eta"], MATERIAL["nu"], MATERIAL["c1"], 1.01 * ratio * rho_kappa2
    )
    assert float(beyond["a"]) < 0  # L(k = 0) = −a > 0: the uniform mode grows
    assert 2.8 < ratio * rho_kappa2 < 5.2  # Σe ≈ 2.8 … 5.2 over R = 200 … 20


@pytest.mark.parametrize(
    ("start", "ratio", "expected"),
    [
        ("hexagons", -0.08, "flat"),  # below −1/20
        ("hexagons", -0.04, "hexagons"),  # subcritical: they survive
        ("hexagons", 3.9, "hexagons"),
        ("hexagons", 4.1, "labyrinths"),
        ("stripes", 0.9, "hexagons"),  # unstable below ρκ²
        ("stripes", 1.1, "labyrinths"),
        ("random", -0.01, "flat"),  # (76a)
        ("random", 0.5, "hexagons"),
        ("random", 2.0, None),  # bistable: either
        ("random", 4.5, "labyrinths"),
    ],
)
def test_predictions_per_start_follow_eq76(start, ratio, expected):
    edges = boundaries(1 / 80, MATERIAL)["Eq. (76)"]
    assert predicted(start, ratio, edges) == expected
    with pytest.raises(ValueError, match="start"):
        predicted("squares", 1.0, edges)


def test_agreement_counts_the_classes_against_each_theory():
    rows = []
    # hexagons start at 3 ρκ² (inside 4) and 6 ρκ² (inside the triad's 9, beyond 4)
    for ratio, pattern in ((3.0, "hexagons"), (6.0, "hexagons")):
        rows.append({"start": "hexagons", "ratio": ratio, "pattern": pattern})
    rows.append({"start": "random", "ratio": 0.5, "pattern": "flat", "grown": False})
    rows.append({"start": "random", "ratio": -0.5, "pattern": "flat", "grown": False})
    rows.append({"start": "stripes", "ratio": 9.0, "pattern": "mixed", "normal_form": False})
    edges = boundaries(1 / 80, MATERIAL)
    runs = pd.DataFrame(rows).fillna({"grown": True, "normal_form": True})
    runs["grown"] = runs["grown"].astype(bool)
    runs["normal_form"] = runs["normal_form"].astype(bool)
    for name, values in edges.items():
        runs[f"predicted {name}"] = [
            predicted(s, r, values) or "either"
            for s, r in zip(runs["start"], runs["ratio"], strict=True)
        ]
    table = agreement(runs).set_index("prediction")
    hexagons = table.loc["hexagons (lower < Σe < b2)"]
    assert (hexagons["Eq. (76) agree"], hexagons["Eq. (76) points"]) == (1, 1)
    assert (hexagons["triad (76) agree"], hexagons["triad (76) points"]) == (2, 2)
    beyond = table.loc["labyrinths (Σe ≥ b2)"]
    assert (beyond["Eq. (76) agree"], beyond["Eq. (76) points"]) == (0, 1)
    # a random start that did not grow is left out where a pattern is predicted ...
    assert table.loc["hexagons (0 < Σe < b1)", "Eq. (76) points"] == 0
    # ... and counts as flat where flat is predicted
    assert table.loc["flat (Σe ≤ 0)", "Eq. (76) agree"] == 1
    # outside the normal form (a ≤ 0) nothing is counted
    assert table.loc["labyrinths (Σe > b1)", "Eq. (76) points"] == 0


def _phase_sweep(tmp_path, name: str, ratios, t_end: float, **grid) -> dict:
    rho = float(theory.rho(MATERIAL["c1"]))
    radius = 40
    return {
        "study": "phase",
        "base": {
            "geometry": {"kind": "sphere", "radius": radius},
            "grid": {"shape": "auto", "method": "spectral", "nodes": "gauss_legendre", **grid},
            "model": {"equation": "eq43", "material": {**MATERIAL, "sigma_e": 1.0}},
            "initial": {"kind": "random", "amplitude": 0.01, "seed": 0},
            "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
            "time": {"t_end": t_end, "save_every": t_end},
        },
        "vary": {
            "model.material.sigma_e": [round(r * rho / radius**2, 6) for r in ratios],
            "geometry.radius": [radius] * len(ratios),
            "initial.kind": ["random", "hexagons", "stripes"],
            "initial.amplitude": [0.01, 1.0, 1.0],
        },
        "zip": [
            ["model.material.sigma_e", "geometry.radius"],
            ["initial.kind", "initial.amplitude"],
        ],
        "output": {"path": str(tmp_path / "out" / f"{name}.nc")},
    }


@pytest.mark.slow
def test_the_reduced_phase_study_reports_and_checks_a_rerun(tmp_path):
    # R = 40 h: 0.25 ρκ² (hexagons), 1.5 ρκ² (bistable), 3.3 ρκ² (a < 0: outside)
    with open(tmp_path / "progress.txt", "w") as stream:
        sweep.run(_phase_sweep(tmp_path, "phase", [0.25, 1.5, 3.3], 500), workers=1, stream=stream)
        rerun = _phase_sweep(tmp_path, "rerun", [1.5], 1000, points_per_wavelength=7.0)
        sweep.run(rerun, workers=1, stream=stream)
    main = tmp_path / "out" / "phase.nc"
    written = write_report(main)
    runs = pd.read_csv(written["runs"])
    assert len(runs) == 9 and set(runs["start"]) == {"random", "hexagons", "stripes"}
    assert runs["ratio"].round(3).unique().tolist() == [0.25, 1.5, 3.3]
    assert runs.loc[runs["ratio"].round(1) == 3.3, "normal_form"].eq(False).all()
    assert runs.loc[runs["ratio"].round(1) < 3, "normal_form"].all()
    table = pd.read_csv(written["csv"])
    assert table["asked by the issue"].sum() == 4
    page = written["md"].read_text(encoding="utf-8")
    assert "Outside the normal form" in page and "follow" in page
    assert written["png"].stat().st_size > 10_000

    checked = write_report(tmp_path / "out" / "rerun.nc", reference=main)
    check = pd.read_csv(checked["check"])
    assert len(check) == 3  # the point at 1.5 ρκ², from each start
    assert (check["shape rerun"] != check["shape"]).all()
    assert (check["t_reached rerun"] == 1000).all() and (check["t_reached"] == 500).all()
    with xr.open_dataset(main) as before:
        expected = sorted(str(v) for v in before["pattern"].values[1])
    assert sorted(check["pattern"]) == expected
    assert "Rerun on finer grids for longer" in checked["md"].read_text(encoding="utf-8")


def test_a_reference_of_another_study_is_refused(monkeypatch):
    phase = xr.Dataset(attrs={"study": "phase"})
    with pytest.raises(ReportError, match="'torus' result, not a 'phase' one"):
        report(phase, xr.Dataset(attrs={"study": "torus"}))
    import sandbox.studies.hexagons

    monkeypatch.delattr(sandbox.studies.hexagons, "check")  # a study module without one
    hexagons = xr.Dataset(attrs={"study": "hexagons"})
    with pytest.raises(ReportError, match="the hexagons study has no check"):
        report(hexagons, hexagons)


def _synthetic_runs(rows) -> pd.DataFrame:
    """A runs table at R = 80 h with every theory's prediction (phase._runs' columns)."""
    edges = boundaries(1 / 80, MATERIAL)
    runs = pd.DataFrame([{"grown": True, "normal_form": True} | row for row in rows])
    for name, values in edges.items():
        runs[f"predicted {name}"] = [
            predicted(s, r, values) or "either"
            for s, r in zip(runs["start"], runs["ratio"], strict=True)
        ]
    return runs


def test_persistence_and_the_null_model_are_counted_as_by_hand():
    from sandbox.studies.phase import NULL_MODEL, common_points, persistence

    runs = _synthetic_runs(
        [
            {"start": "hexagons", "ratio": 3.0, "pattern": "hexagons"},  # 1: all: persists
            {"start": "hexagons", "ratio": 6.0, "pattern": "hexagons"},  # 2: Eq. 76 change
            {"start": "stripes", "ratio": 0.5, "pattern": "hexagons"},  # 3: all: change
            {"start": "stripes", "ratio": 1.5, "pattern": "labyrinths"},  # 4: triad change
            {"start": "random", "ratio": 0.5, "pattern": "hexagons"},  # 5: all: change
            {"start": "random", "ratio": 2.0, "pattern": "labyrinths"},  # 6: Eq. 76 either
            {"start": "random", "ratio": -0.5, "pattern": "flat", "grown": False},  # 7: flat
        ]
    )
    assert common_points(runs).tolist() == [True] * 5 + [False, True]
    table = persistence(runs).set_index(["model", "start"])
    eq76, triad, null = (table.loc[(m, "all")] for m in ("Eq. (76)", "triad (76)", NULL_MODEL))
    # Eq. (76): persists on 1, 4, 7 (all agree); must change on 2, 3, 5 (3 and 5 agree)
    assert (eq76["points"], eq76["agree"]) == (6, 5)
    assert (eq76["persists points"], eq76["persists agree"]) == (3, 3)
    assert (eq76["must change points"], eq76["must change agree"]) == (3, 2)
    # the null model (hexagons stay hexagons, stripes labyrinths, random flat): 1, 2, 4, 7
    assert eq76["null model agree"] == 4 and eq76["null model agree where it must change"] == 1
    # triad: persists on 1, 2, 7; must change on 3, 4, 5, 6 (3 and 5 agree); 6 is counted
    assert (triad["persists points"], triad["persists agree"]) == (3, 3)
    assert (triad["must change points"], triad["must change agree"]) == (4, 2)
    assert triad["null model agree"] == 4 and triad["null model agree where it must change"] == 1
    # one common set (1-5, 7) for all: Eq. (76) 5, triad 5 (not 4), null model 4
    assert [table.loc[(m, "all"), "common points"] for m in ("Eq. (76)", "triad (76)")] == [6, 6]
    assert (eq76["common agree"], triad["common agree"], null["common agree"]) == (5, 5, 4)
    assert (null["points"], null["agree"], null["must change points"]) == (6, 4, 0)
    per_start = [table.loc[(NULL_MODEL, s), "common agree"] for s in ("hexagons", "stripes")]
    assert per_start == [2, 1] and table.loc[(NULL_MODEL, "random"), "common agree"] == 1


def test_the_strain_of_a_geodesic_lattice_against_lambda_c():
    import math

    from sandbox.patterns.synthetic import geodesic_points
    from sandbox.studies.hexagons import geodesic_start, ideal_dimples, strain

    radius, m = 20.0, 3
    dimples = 10 * m**2 + 2
    # the λc at which 92 cells of Eq. (71)'s hexagons, d = 2λc/√3, cover the sphere exactly
    spacing = math.sqrt(4 * math.pi * radius**2 / (math.sqrt(3) / 2 * dimples))
    wavelength = spacing * math.sqrt(3) / 2
    assert ideal_dimples(radius, wavelength) == pytest.approx(dimples, rel=1e-12)
    start = geodesic_start(radius, wavelength)
    assert (start["frequency"], start["dimples"]) == (m, len(geodesic_points(m)))
    assert start["strain"] == pytest.approx(0.0, abs=1e-12)
    assert strain(radius, wavelength, 4 * dimples) == pytest.approx(-0.5)  # spacing halved
    assert strain(radius, wavelength, dimples / 4) == pytest.approx(1.0)  # doubled
    assert math.isnan(strain(radius, wavelength, 0))
    # the phase study's starts with Table I's λc (issue 21: +2.4 %, +4.5 %, −1.5 %)
    for r, expected in ((80, 0.024), (100, 0.045), (120, -0.015)):
        coefficients = theory.table1(1 / r, MATERIAL["eta"], MATERIAL["nu"], MATERIAL["c1"], 0.0)
        lambda_c = float(theory.critical_wavelength(coefficients["gamma0"]))
        assert geodesic_start(r, lambda_c)["strain"] == pytest.approx(expected, abs=1.5e-3)


def test_the_strain_threshold_is_tested_only_where_the_runs_reach_b2():
    from sandbox.studies.phase import strain_separates

    nan = float("nan")
    table = pd.DataFrame(
        {
            "radius": [60, 80, 100, 120, 200],
            "strain": [-0.009, 0.024, 0.045, -0.015, -0.003],
            "edge_low": [nan, nan, nan, 3.3, 5.0],
            "tested": [False, True, True, True, True],
            "kept_to_normal_form_end": [True, True, True, False, False],
        }
    )
    split = strain_separates(table)
    assert split["radii gave way"].tolist() == [120, 200]
    assert split["radii kept"].tolist() == [80, 100]  # R = 60 cannot show the edge
    assert split["signed"] and split["size"]  # stretched and larger strains kept them
    assert split["chance"] == pytest.approx(1 / 3)  # 2 of the C(4, 2) = 6 assignments
