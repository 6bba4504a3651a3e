"""The study ``bifurcation`` (sandbox/studies/bifurcation.py): edges read off branches of
steady states, the verdicts against time-stepping intervals, the study file's refusals,
and ``sandbox report STUDY.yaml`` end to end on branch files written by the branch
writer (synthetic points with known special points)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from sandbox.cli import main
from sandbox.studies import ReportError
from sandbox.studies.bifurcation import (
    approach,
    branch_edges,
    read_study,
    refinement,
    stable_stretches,
    verdict,
)

RADIUS = 20.0
C1 = 0.0188
RHO_KAPPA2 = (1 / RADIUS) ** 2 / C1**2


def _table(sigma, stable, special=None, unstable=None):
    """A branch table as sandbox.studies.branch.compute gives it, and its special table."""
    special = special or {}
    unstable = unstable or [0 if s else 2 for s in stable]
    table = pd.DataFrame(
        {
            "point": np.arange(len(sigma)),
            "sigma_e": sigma,
            "unstable_modes": unstable,
            "stability": ["stable" if s else "unstable" for s in stable],
            "special": [special.get(i, "") for i in range(len(sigma))],
        }
    )
    rows = [{"kind": k, "sigma_e": sigma[i], "point": i} for i, k in sorted(special.items())]
    return table, pd.DataFrame(rows, columns=["kind", "sigma_e", "point"])


def test_a_hexagon_branch_going_down_ends_at_its_fold():
    sigma = [0.5, 0.3, 0.1, -0.05, -0.04, 0.0]
    table, special = _table(sigma, [1, 1, 1, 0, 0, 0], {3: "fold"})
    edges = branch_edges(table, special, "hexagons")
    assert list(edges) == ["hexagon_lower"]
    assert edges["hexagon_lower"] == {"sigma_e": -0.05, "kind": "fold", "point": 3, "bound": ""}


def test_a_branch_point_above_the_fold_is_the_lower_edge_of_the_stable_stretch():
    sigma = [0.5, 0.3, 0.2, 0.1, -0.05, 0.0]
    table, special = _table(sigma, [1, 1, 0, 0, 0, 0], {2: "branch", 4: "fold"})
    edge = branch_edges(table, special, "hexagons")["hexagon_lower"]
    assert (edge["sigma_e"], edge["kind"], edge["point"]) == (0.2, "branch", 2)


def test_a_hexagon_branch_going_up_loses_stability_at_its_first_branch_point():
    sigma = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
    table, special = _table(sigma, [1, 1, 0, 0, 0, 0], {2: "branch", 4: "branch"})
    edge = branch_edges(table, special, "hexagons")["hexagon_upper"]
    assert (edge["sigma_e"], edge["kind"]) == (1.5, "branch")
    table, special = _table(sigma, [1] * 6)
    edge = branch_edges(table, special, "hexagons")["hexagon_upper"]
    assert math.isnan(edge["sigma_e"]) and edge["bound"] == "stable for all sigma_e in 0.5 … 3"


def test_the_ring_state_gains_stability_going_up_or_is_never_stable():
    sigma = [0.5, 1.0, 1.2, 1.5, 2.0]
    table, special = _table(sigma, [0, 0, 1, 1, 1], {2: "branch"})
    assert branch_edges(table, special, "stripes")["labyrinth_lower"]["sigma_e"] == 1.2
    table, special = _table(sigma, [0] * 5, unstable=[3, 2, 2, 1, 1])
    edge = branch_edges(table, special, "stripes")["labyrinth_lower"]
    assert math.isnan(edge["sigma_e"])
    assert edge["bound"] == "never stable for sigma_e in 0.5 … 2 (1–3 unstable modes)"


def test_a_ring_state_with_an_unstable_window_has_two_stable_stretches():
    """The R = 40 h ring state's shape: stable from a gain, unstable in a window, stable
    again; b1 is the gain that starts the stretch of highest Σe, and both stretches are
    listed."""
    sigma = [0.5, 1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 3.5]
    table, special = _table(
        sigma, [0, 0, 1, 1, 0, 0, 1, 1], {2: "branch", 4: "branch", 6: "branch"}
    )
    assert stable_stretches(table) == [(1.2, 1.5), (3.0, 3.5)]
    assert branch_edges(table, special, "stripes")["labyrinth_lower"]["sigma_e"] == 3.0
    down = table.iloc[::-1].reset_index(drop=True)  # a branch followed downwards
    assert stable_stretches(down) == [(3.0, 3.5), (1.2, 1.5)]
    assert stable_stretches(_table(sigma, [0] * 8)[0]) == []


@pytest.mark.parametrize(
    ("low", "high", "side", "expected"),
    [
        (-0.06, -0.05, +1, "agrees"),  # the interval holds the fold at -0.055
        (-0.08, -0.07, +1, "transient"),  # hexagons outlived their fold going down
        (-0.04, -0.03, +1, "left early"),  # they left while the branch is stable
        (1.7, 1.9, -1, "transient"),  # an upper edge: stable below the point
        (1.0, 1.2, -1, "left early"),
        (math.nan, 1.2, -1, ""),
        (-math.inf, -0.08, +1, "transient"),  # still hexagons at the sweep's last -0.08
        (-math.inf, -0.05, +1, "agrees"),  # the change lies somewhere below -0.05
    ],
)
def test_verdict_of_a_time_stepping_interval(low, high, side, expected):
    point = -0.055 if side > 0 else 1.5
    assert verdict(point, high, low, side) == expected  # either order of the ends


def _write_branch(folder: Path, name: str, sigma, stable, special, start: float) -> Path:
    """A branch file of a Table I sphere (R = 20 h) written by the branch writer, its
    points synthetic (u = 0, eigenvalues ±1e-3), special points at given indices."""
    from sandbox.config import load_scene
    from sandbox.plan import make_plan
    from sandbox.steady.branch_file import BranchWriter
    from sandbox.steady.continuation import BranchPoint, SpecialPoint
    from sandbox.steady.stability import Stability

    scene = {
        "geometry": {"kind": "sphere", "radius": RADIUS},
        "grid": {"shape": [128, 64], "method": "spectral", "nodes": "gauss_legendre"},
        "model": {
            "equation": "eq43",
            "material": {"eta": 0.329, "nu": 0.5, "c1": C1, "sigma_e": start},
        },
        "initial": {"kind": "expression", "expression": "0"},
        "continuation": {
            "key": "model.material.sigma_e",
            "start": start,
            "stop": start + 3 * (sigma[1] - sigma[0]),
            "step": 0.1,
            "eigenvalues": 2,
        },
        "output": {"path": str(folder / f"{name}.nc")},
    }
    source = folder / f"{name}.yaml"
    source.write_text(yaml.safe_dump(scene))
    plan = make_plan(load_scene(source, steady=True))
    path = folder / f"{name}.nc"
    writer = BranchWriter.create(path, plan, 2)
    shape = plan.grid.shape
    for i, (p, s) in enumerate(zip(sigma, stable, strict=True)):
        eigenvalues = np.array([-1e-3, -2e-3]) if s else np.array([1e-3, -1e-3])
        stability = Stability(
            eigenvalues=eigenvalues.astype(complex),
            residuals=np.zeros(2),
            eigenvectors=np.zeros((2, *shape), dtype=complex),
            symmetry=np.zeros(2, dtype=bool),
            unstable_modes=0 if s else 1,
        )
        point = BranchPoint(
            parameter=p,
            u=np.zeros(shape),
            tangent=(np.zeros(shape), 1.0),
            arclength=float(i),
            step=0.1,
            residual=1e-12,
            newton_iterations=2,
            krylov_iterations=[3, 7],
            amplitude=1.0 - 0.1 * i,
            energy=-1.0,
            stability=stability,
        )
        writer.append(point)
        if i in special:
            writer.special(SpecialPoint(special[i], p, i, 1, 0j))
    return path


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("bifurcation")
    down = _write_branch(
        folder, "hex_down", [0.5, 0.2, -0.03, -0.02], [1, 1, 0, 0], {2: "fold"}, 0.5
    )
    up = _write_branch(folder, "hex_up", [0.5, 1.0, 1.4, 2.0], [1, 1, 0, 0], {2: "branch"}, 0.5)
    rings = _write_branch(folder, "rings", [0.5, 0.9, 1.1], [0, 1, 1], {1: "branch"}, 0.5)
    hysteresis = pd.DataFrame(
        [
            # radius, edge, realisations, found, median, lowest, highest
            (RADIUS, "pattern_down_to", 3, 3, -0.05, -0.06, -0.04),  # beyond the fold
            (RADIUS, "hexagons_up_to", 3, 3, 1.5, 1.3, 1.6),  # holds 1.4
            (RADIUS, "labyrinths_down_to", 3, 1, 1.3, 1.2, 1.4),  # above 0.9: early
            (RADIUS, "B_u_star_measured", 3, 3, 0.9, 0.9, 0.9),
        ],
        columns=["radius", "edge", "realisations", "found", "median", "lowest", "highest"],
    )
    hysteresis.to_csv(folder / "spread.csv", index=False)
    phase = pd.DataFrame(
        [(RADIUS, "stripes", "hexagon_bistable", 0.5, 0.75, "labyrinths → hexagons")],
        columns=["radius", "start", "edge", "low", "high", "note"],
    )
    phase.to_csv(folder / "edges.csv", index=False)
    spec = {
        "study": "bifurcation",
        "branches": [
            {"path": str(down), "pattern": "hexagons"},
            {"path": str(up), "pattern": "hexagons"},
            {"path": str(rings), "pattern": "stripes"},
        ],
        "time_stepping": {
            "hysteresis": str(folder / "spread.csv"),
            "phase": str(folder / "edges.csv"),
        },
    }
    path = folder / "bifurcation_study.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_report_of_a_study_file_puts_each_edge_beside_theory_and_time_stepping(
    study, tmp_path, capsys
):
    from sandbox import theory

    assert main(["report", str(study), "-o", str(tmp_path)]) == 0
    page = capsys.readouterr().out
    table = pd.read_csv(tmp_path / "bifurcation_study.bifurcation.csv").set_index("edge")
    assert table.loc["hexagon_lower", "sigma_e"] == -0.03
    assert table.loc["hexagon_lower", "kind"] == "fold"
    assert table.loc["hexagon_upper", "sigma_e"] == 1.4
    assert table.loc["labyrinth_lower", "sigma_e"] == 0.9
    assert table.loc["hexagon_lower", "eq76"] == pytest.approx(-RHO_KAPPA2 / 20, rel=1e-12)
    assert table.loc["hexagon_lower", "triad76"] == pytest.approx(-9 * RHO_KAPPA2 / 80)
    assert table.loc["hexagon_upper", "eq76"] == pytest.approx(4 * RHO_KAPPA2)
    assert table.loc["labyrinth_lower", "triad76"] == pytest.approx(9 * RHO_KAPPA2 / 4)
    assert table.loc["hexagon_lower", "eq78_measured_Bu"] == pytest.approx(-4 * 0.81 / 45)
    a_zero = table.loc["hexagon_upper", "a_zero"]
    a = theory.table1(1 / RADIUS, 0.329, 0.5, C1, a_zero)["a"]
    assert abs(a) < 1e-10 and a_zero > 0
    assert set(table["compared_with"]) == {"branch"}  # every edge reached: none extrapolated
    verdicts = table["hysteresis_verdict"].to_dict()
    assert verdicts == {
        "hexagon_lower": "transient",
        "hexagon_upper": "agrees",
        "labyrinth_lower": "left early",
    }
    phase = table.loc["labyrinth_lower", ["phase_low", "phase_high"]].to_numpy(dtype=float)
    assert phase == pytest.approx([0.5 * RHO_KAPPA2, 0.75 * RHO_KAPPA2])
    assert table.loc["labyrinth_lower", "phase_verdict"] == "left early"  # 3.5 … 5.3 > 0.9
    assert "a fold at Σe = -0.03" in page
    assert "(a transient)" in page
    assert (tmp_path / "bifurcation_study.bifurcation.png").stat().st_size > 0
    branches = pd.read_csv(tmp_path / "bifurcation_study.bifurcation.branches.csv")
    assert branches["points"].tolist() == [4, 4, 3]
    assert branches["start_unstable_modes"].tolist() == [0, 0, 1]
    assert branches["start_pattern"].tolist() == ["flat"] * 3  # u = 0: no dimples
    assert branches["start_dimples"].tolist() == [0] * 3
    # GMRES counts of each correction as the writer stored them ([3, 7] per point)
    assert branches["krylov_per_newton"].tolist() == [5.0, 5.0, 5.0]
    assert branches["krylov_max"].tolist() == [7, 7, 7]
    # a second report without --overwrite is refused, nothing changed
    assert main(["report", str(study), "-o", str(tmp_path)]) == 2
    assert "pass --overwrite" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"study": "phase"}, "study: 'phase' is not valid"),
        ({"branches": []}, "branches: [] is not valid"),
        ({"branches": [{"path": "x.nc", "pattern": "labyrinths"}]}, "branches[0].pattern"),
        ({"time_stepping": {"hysteresis": "a.csv", "torus": "b.csv"}}, "time_stepping:"),
        ({"extra": 1}, "extra: unknown key"),
    ],
)
def test_a_bad_study_file_is_refused_naming_the_key(tmp_path, change, message, capsys):
    spec = {"study": "bifurcation", "branches": [{"path": "x.nc", "pattern": "hexagons"}]}
    spec.update(change)
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(spec))
    with pytest.raises(ReportError, match=message.replace("[", r"\[").replace("(", r"\(")):
        read_study(path)
    assert main(["report", str(path), "-o", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.glob("*.bifurcation.*"))


def test_one_branch_without_time_stepping_reports_and_a_missing_file_is_refused(
    study, tmp_path, capsys
):
    spec = yaml.safe_load(study.read_text())
    spec["branches"] = spec["branches"][:1]
    spec["time_stepping"] = {}
    path = tmp_path / "one.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert main(["report", str(path), "-o", str(tmp_path)]) == 0
    capsys.readouterr()
    missing = dict(spec, branches=[{"path": str(tmp_path / "none.nc"), "pattern": "hexagons"}])
    path.write_text(yaml.safe_dump(missing))
    assert main(["report", str(path), "-o", str(tmp_path / "other")]) == 2
    assert "none.nc" in capsys.readouterr().err


@pytest.mark.parametrize("study", ["bifurcation_spheres.yaml", "bifurcation_refinement.yaml"])
def test_the_shipped_study_files_name_branches_that_shipped_scenes_write(study):
    import glob

    spec = read_study(f"experiments/{study}")
    scenes = [yaml.safe_load(Path(f).read_text()) for f in glob.glob("experiments/*.yaml")]
    branches = {s["output"]["path"]: s for s in scenes if "continuation" in s and "output" in s}
    for entry in spec["branches"]:
        scene = branches[entry["path"]]  # a shipped branch scene writes it
        assert scene["continuation"]["key"] == "model.material.sigma_e"
        start = scene["initial"]
        # from a shipped guess: the geodesic lattice, or the rings without noise (the
        # axisymmetric state, steady by symmetry)
        guess = next(s for s in scenes if s.get("output", {}).get("path") == start["path"])
        assert guess["initial"]["kind"] == entry["pattern"]
        if entry["pattern"] == "stripes":  # initial.noise is 0.01 unless set
            assert guess["initial"]["noise"] == 0
        assert guess["grid"]["nodes"] == "gauss_legendre"


def test_approach_extrapolates_the_least_stable_eigenvalue_beyond_the_symmetry_modes():
    # three symmetry modes (~1e-7), a triplet rising from -6e-5 to -3e-5 over -0.01 in Σe
    rows = [[3e-7, 1e-7, -2e-7, lam, lam, lam, -9e-5, -9e-5] for lam in (-6e-5, -3e-5)]
    found = approach(np.array([-0.20, -0.21]), np.array(rows))
    assert found["multiplicity"] == 3 and found["eigenvalue"] == -3e-5
    assert found["sigma_e"] == pytest.approx(-0.22)  # -0.21 - 3e-5 * (-0.01) / 3e-5
    away = approach(np.array([-0.20, -0.21]), np.array(rows[::-1]))  # moving away
    assert math.isnan(away["sigma_e"]) and away["eigenvalue"] == -6e-5
    assert math.isnan(approach(np.array([0.1]), np.array(rows[:1]))["sigma_e"])
    slow = [[3e-7, 1e-7, -2e-7, lam, -9e-5] for lam in (-6e-5, -5.9e-5)]  # zero 59 steps on
    assert math.isnan(approach(np.array([0.5, 0.6]), np.array(slow))["sigma_e"])
    aliased = [[6e-6, 1e-6, -2e-6, lam, -9e-5] for lam in (-6e-5, -3e-5)]  # rotations ~6e-6
    assert approach(np.array([-0.20, -0.21]), np.array(aliased))["eigenvalue"] == -3e-5


def test_an_edge_on_several_grids_is_checked_against_the_finest():
    """The R = 40 h refinement as measured: the lower edge at −0.2166 on 192 × 96 but
    −0.371 on 288 × 144 and 384 × 192 (the coarse grid differs, the middle one agrees);
    b2 at 4.168 on 192 × 96, not reached to Σe = 16 on 288 × 144 (differs); an edge on
    one grid, and the finest grid's own row, get no verdict; where neither grid reaches
    an edge, the verdict says so (neither)."""
    rho_kappa2 = 1.768
    rows = [
        ("hexagon_lower", "192 × 96", -0.2166),
        ("hexagon_lower", "288 × 144", -0.371006),
        ("hexagon_lower", "384 × 192", -0.371006 + 1e-8),
        ("hexagon_upper", "192 × 96", 4.168),
        ("hexagon_upper", "288 × 144", math.nan),
        ("labyrinth_lower", "192 × 96", 3.356),
    ]
    table = pd.DataFrame(
        [
            {"radius": 40.0, "edge": e, "grid": g, "sigma_e": v, "rho_kappa2": rho_kappa2}
            for e, g, v in rows
        ]
    )
    checked = refinement(table)
    assert list(checked["refinement"]) == ["differs", "agrees", "", "differs", "", ""]
    assert list(checked["refined_on"][:2]) == ["384 × 192", "384 × 192"]
    assert checked["refined_on"][3] == "288 × 144"
    assert checked["refined_sigma_e"][0] == -0.371006 + 1e-8
    assert math.isnan(checked["refined_sigma_e"][3])
    both_missing = table.iloc[3:5].assign(sigma_e=math.nan)
    assert list(refinement(both_missing)["refinement"]) == ["neither", ""]


def test_the_page_says_where_the_finer_grid_puts_an_edge():
    """The refinement sentence gives the finer grid's Σe and the shift in ρκ² (R = 60 h's
    ring b1 as measured: 1.05976 on 288 × 144, 1.06064 on 432 × 216, 1.1e-3 ρκ² apart:
    just past the check's 1e-3), or its own words where it does not reach the edge."""
    from sandbox.studies.pages.bifurcation import _refinement

    rho_kappa2 = 0.78593
    rows = [
        ("288 × 144", 1.05976, ""),
        ("432 × 216", 1.06064, ""),
        ("192 × 96", 3.356, ""),
        ("384 × 192", math.nan, "never stable for sigma_e in 0.8842 … 4.321 (3–8 unstable modes)"),
    ]
    table = pd.DataFrame(
        [
            {
                "radius": r,
                "edge": "labyrinth_lower",
                "grid": g,
                "sigma_e": v,
                "bound": b,
                "rho_kappa2": rho_kappa2,
            }
            for r, (g, v, b) in zip((60.0, 60.0, 40.0, 40.0), rows, strict=True)
        ]
    )
    checked = refinement(table)
    assert list(checked["refinement"]) == ["differs", "", "differs", ""]
    close = _refinement(checked.iloc[0])
    assert "Σe = 1.06064, 0.0011 ρκ² away, more than the check's 0.001 ρκ²" in close
    lost = _refinement(checked.iloc[2])
    assert "does not reproduce it (never stable for sigma_e in 0.8842 … 4.321" in lost
    assert _refinement(checked.iloc[1]) == ""
    nearer = refinement(table.assign(sigma_e=[1.06060, 1.06064, 3.356, math.nan]))
    held = _refinement(nearer.iloc[0])
    found_there = refinement(table.assign(sigma_e=[math.nan, 1.06064, 3.356, math.nan]))
    assert _refinement(found_there.iloc[0]).startswith(" The finer 432 × 216 grid finds it at")
    assert held.startswith(" It holds on the finer 432 × 216 grid (Σe = 1.06064, 5.1e-05 ρκ² away")
