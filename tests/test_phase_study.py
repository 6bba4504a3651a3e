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
