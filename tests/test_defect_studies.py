"""The defect studies (issue 22 items 3, 4): the power-law fits on synthetic data with
known exponents, the formation time of a growing amplitude, the reports of tiny real
sweeps and their refusals; a synthetic scar on a sphere, found from its field with its net
charge and length; a noisy run stopped and resumed gives the uninterrupted result bit for
bit."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from scipy import stats

import geometries
from sandbox.cli import main
from sandbox.patterns import synthetic
from sandbox.patterns.defects import analyse_defects, analyse_points
from sandbox.studies import ReportError
from sandbox.studies import defects_compression as compression
from sandbox.studies import defects_quench as quench
from sandbox.yamlio import dump_yaml, read_yaml


# ------------------------------------------------------------------------------ the fits
@pytest.mark.parametrize("exponent", [2.0, 1.0, -0.5, 0.5])
def test_power_law_fit_recovers_a_known_exponent_within_its_interval(exponent):
    """y = 3 x^α with 10 % log-normal scatter, 5 seeds at 6 sizes: α inside the 95 %
    interval, which is narrow (< 0.3 wide), and the scatter-free fit exact."""
    rng = np.random.default_rng(7)
    x = np.repeat(np.geomspace(4, 20, 6), 5)
    y = 3 * x**exponent * np.exp(rng.normal(scale=0.1, size=x.size))
    fit = compression.power_law_fit(x, y, "test")
    assert fit["low"] <= exponent <= fit["high"]
    assert fit["high"] - fit["low"] < 0.3
    assert fit["points"] == 30 and fit["sizes"] == 6
    reference = stats.linregress(np.log(x), np.log(y))  # scipy's least squares
    assert fit["exponent"] == pytest.approx(reference.slope, rel=1e-12)
    assert fit["stderr"] == pytest.approx(reference.stderr, rel=1e-10)
    exact = compression.power_law_fit(x, 3 * x**exponent, "test")
    assert exact["exponent"] == pytest.approx(exponent, abs=1e-12)
    assert exact["prefactor"] == pytest.approx(3.0, rel=1e-10)


def test_the_interval_covers_the_true_exponent_about_95_percent_of_the_time():
    rng = np.random.default_rng(11)
    x = np.repeat(np.geomspace(4, 20, 4), 4)
    inside = 0
    for _ in range(400):
        y = x**2 * np.exp(rng.normal(scale=0.2, size=x.size))
        fit = compression.power_law_fit(x, y, "test")
        inside += fit["low"] <= 2 <= fit["high"]
    assert 0.92 <= inside / 400 <= 0.98


def test_a_fit_with_too_few_sizes_is_refused_naming_the_study():
    with pytest.raises(ReportError, match=r"defects_compression.*3 or more distinct") as err:
        compression.power_law_fit([4, 4, 6, 6], [10, 11, 20, 21], "n_disclinations")
    assert "got 2" in str(err.value)
    with pytest.raises(ReportError, match="defects_quench"):
        compression.power_law_fit([1, 10, 100], [1, 0, -1], "density", study="defects_quench")


def _compression_table(rng, alpha_total=2.0, alpha_excess=1.0):
    rows = []
    for family, sizes in (("sphere", (4, 6, 9, 13, 20)), ("torus", (5, 8, 12))):
        for x in sizes:
            for _seed in range(4):
                rows.append(
                    {
                        "family": family,
                        "R_over_lambda_c": float(x),
                        "n_disclinations": 0.8 * x**alpha_total * math.exp(rng.normal(0, 0.05)),
                        "excess_defects": 1.5 * x**alpha_excess * math.exp(rng.normal(0, 0.05)),
                    }
                )
    return pd.DataFrame(rows)


def test_compression_fits_recover_the_quadratic_and_the_linear_law():
    fits = pd.DataFrame(compression.fits(_compression_table(np.random.default_rng(3))))
    assert set(fits["surfaces"]) == {"all surfaces", "spheres"}
    assert fits["law_inside"].all(), fits
    total = fits[(fits["count"] == "n_disclinations") & (fits["surfaces"] == "all surfaces")]
    assert total["exponent"].iloc[0] == pytest.approx(2.0, abs=0.05)
    assert total["points"].iloc[0] == 32 and total["sizes"].iloc[0] == 8
    # a law that does not hold is outside: counts ∝ x^1.5 against the quadratic law
    other = pd.DataFrame(compression.fits(_compression_table(np.random.default_rng(3), 1.5)))
    assert not other[other["count"] == "n_disclinations"]["law_inside"].any()


def _rate_table(counts: dict[str, list[float]], rate: float, drift: float = 0.0):
    rows = []
    for surface, values in counts.items():
        for seed, n in enumerate(values):
            rows.append(
                {
                    "surface": surface,
                    "seed": seed,
                    "ramp_rate": rate,
                    "n_disclinations": n,
                    "excess_defects": n - 12 if math.isfinite(n) else n,
                    "n_disclinations_drift": drift,
                }
            )
    return pd.DataFrame(rows)


def test_rate_check_compares_the_change_of_the_mean_with_the_reference_spread():
    """Means, sample deviations (ddof 1) and changes by hand; the verdict: |change| <
    spread with 4 seeds or more; 3 seeds: refused however small the change; a surface
    only in the rerun is left out."""
    old = _rate_table(
        {"a": [40, 44, 48, 52], "b": [60, 61, 60, 61], "c": [30, 30, 31], "d": [20, 22, 24, 26]},
        rate=2e-4,
        drift=-2.0,
    )
    new = _rate_table(
        {"a": [38, 42, 46, 50], "b": [58, 59, 58, 59], "c": [30, 30, 31], "e": [1, 2, 3, 4]},
        rate=1e-4,
        drift=0.5,
    )
    rows = compression.compare_rates(old, new).set_index("surface")
    assert list(rows.index) == ["a", "b", "c"]
    spread_a = math.sqrt(sum((v - 46) ** 2 for v in (40, 44, 48, 52)) / 3)  # 5.164
    assert rows.loc["a", "n_disclinations_mean"] == 46.0
    assert rows.loc["a", "n_disclinations_spread"] == pytest.approx(spread_a, rel=1e-12)
    assert rows.loc["a", "n_disclinations_change"] == -2.0
    assert rows.loc["a", "excess_defects_change"] == -2.0
    assert rows.loc["a", "rate_ratio"] == 0.5
    assert rows.loc["a", "seeds"] == 4 and rows.loc["a", "seeds_rerun"] == 4
    assert rows.loc["a", "n_disclinations_drift"] == -2.0
    assert rows.loc["a", "n_disclinations_drift_rerun"] == 0.5
    verdict = rows[compression.CHECK_VERDICT]
    assert verdict["a"]  # |−2| < 5.16
    assert rows.loc["b", "n_disclinations_change"] == -2.0 and not verdict["b"]  # spread 0.58
    assert rows.loc["c", "n_disclinations_change"] == 0.0
    assert not rows.loc["c", "enough seeds"] and not verdict["c"]  # 3 < MIN_SEEDS seeds
    assert rows.loc["a", "enough seeds"] and compression.MIN_SEEDS == 4
    # a run that ends without a lattice (NaN count) is no seed of the spread
    old.loc[0, "n_disclinations"] = math.nan
    rows = compression.compare_rates(old, new).set_index("surface")
    assert not rows.loc["a", "enough seeds"] and not rows.loc["a", compression.CHECK_VERDICT]
    assert rows.loc["a", "n_disclinations_mean"] == 48.0


def test_hold_drift_is_the_change_over_the_second_half_of_the_hold():
    time = np.arange(0.0, 1300.0, 100.0)  # ramp to 400, hold 400 ... 1200 (middle 800)
    count = np.array([0, 0, 0, 0, 90, 80, 70, 65, 60, 58, 56, 55, 54], dtype=float)
    lattice = np.array([0, 0, 0, 0] + [1] * 9)
    assert compression.hold_drift(time, count, lattice, 400.0) == 54 - 60
    assert math.isnan(compression.hold_drift(time, count, lattice, 1200.0))  # no hold
    flat_middle = lattice.copy()
    flat_middle[8] = 0
    assert math.isnan(compression.hold_drift(time, count, flat_middle, 400.0))


def test_count_at_age_takes_the_frame_nearest_the_lattice_age():
    """Frames every 100 from 0, t_f = 250: age 340 is t = 590, nearest frame 600 (count
    54); an age beyond the last frame by more than half a spacing, a frame that is no
    lattice, or no t_f give NaN."""
    time = np.arange(0.0, 1300.0, 100.0)
    count = np.array([0, 0, 0, 90, 80, 70, 54, 52, 50, 48, 46, 45, 44], dtype=float)
    lattice = np.array([0, 0, 0] + [1] * 10)
    assert compression.count_at_age(time, count, lattice, 250.0, 340.0) == 54.0
    assert compression.count_at_age(time, count, lattice, 250.0, 990.0) == 44.0  # t = 1240
    assert math.isnan(compression.count_at_age(time, count, lattice, 250.0, 1010.0))
    assert math.isnan(compression.count_at_age(time, count, lattice, 250.0, -150.0))  # t = 100
    assert math.isnan(compression.count_at_age(time, count, lattice, math.nan, 340.0))
    assert compression.formation is quench.formation  # one definition of t_f


def test_rate_check_at_the_same_age_compares_the_aged_count_with_the_final_one():
    """The rerun's count at the reference's lattice age against the reference's final
    count and spread: surface a moves by −1 there (inside its spread 5.16) though its final
    count moved by −8 (outside); b has only 3 seeds with an aged count: refused."""
    old = _rate_table({"a": [40, 44, 48, 52], "b": [60, 62, 64, 66]}, rate=2e-4)
    new = _rate_table({"a": [30, 36, 40, 46], "b": [60, 62, 64, 66]}, rate=1e-4)
    old["lattice_age_efolds"] = 140.0
    new["lattice_age_efolds"] = [224.0, 226.0, 222.0, 224.0] * 2
    new["n_disclinations_same_age"] = [42, 46, 46, 46, 61, 63, 65, math.nan]
    rows = compression.compare_rates(old, new).set_index("surface")
    assert rows.loc["a", "n_disclinations_change"] == -8.0
    assert not rows.loc["a", compression.CHECK_VERDICT]
    assert rows.loc["a", "n_disclinations_same_age_rerun"] == 45.0
    assert rows.loc["a", "n_disclinations_same_age_change"] == -1.0
    assert rows.loc["a", compression.AGE_VERDICT]
    assert rows.loc["a", "lattice_age_efolds"] == 140.0
    assert rows.loc["a", "lattice_age_efolds_rerun"] == 224.0
    assert rows.loc["b", "n_disclinations_same_age_seeds"] == 3
    assert rows.loc["b", compression.CHECK_VERDICT] and not rows.loc["b", compression.AGE_VERDICT]
    # without the aged counts (compute's tables) the check is the final counts' alone
    assert compression.AGE_VERDICT not in compression.compare_rates(old, old)


def test_rate_trend_recovers_a_known_exponent_and_a_flat_count():
    """Counts 300 F^−0.25 (5 % noise) over F = 24 ... 384 on one surface, 40 ± 2 (no trend)
    on another: β ≈ −0.25 with 0 outside, and 0 inside for the flat one."""
    rng = np.random.default_rng(5)
    rows = []
    for F in (24, 48, 96, 192, 384):
        for _ in range(4):
            decaying = 300 * F**-0.25 * math.exp(rng.normal(0, 0.05))
            rows.append({"surface": "s", "ramp_efolds": F, "n_disclinations": decaying})
            rows.append({"surface": "t", "ramp_efolds": F, "n_disclinations": rng.normal(40, 2)})
    trend = pd.DataFrame(compression.rate_trend(pd.DataFrame(rows))).set_index("surface")
    assert trend.loc["s", "exponent"] == pytest.approx(-0.25, abs=0.03)
    assert not trend.loc["s", "law_inside"] and trend.loc["t", "law_inside"]
    assert trend.loc["s", "efolds_low"] == 24 and trend.loc["s", "efolds_high"] == 384
    with pytest.raises(ReportError, match=r"defects_compression.*e-folds"):
        compression.rate_trend(pd.DataFrame(rows[:16]))  # two ramp lengths


def test_the_rate_scan_reports_each_halving_and_the_trend():
    """benchmarks/defects_rate_scan.py on a fabricated ladder F = 24, 48, 96 (one surface,
    4 seeds, counts 40 + seed at every frame and rate): every change 0, both verdicts True
    at each halving, β's interval holding 0."""
    import importlib.util

    path = Path(__file__).resolve().parent.parent / "benchmarks" / "defects_rate_scan.py"
    spec = importlib.util.spec_from_file_location("defects_rate_scan", path)
    scan = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(scan)
    rungs = {}
    for F in (24.0, 48.0, 96.0):
        time = np.linspace(0.0, 2 * F, 9)
        runs, rows = [], []
        for seed in range(4):
            n = np.full(9, 40.0 + seed)
            runs.append({"time": time, "counts": {"n_disclinations": n}, "lattice": np.ones(9)})
            rows.append(
                {
                    "surface": "s",
                    "ramp_rate": 1 / F,
                    "ramp_efolds": F,
                    "n_disclinations": n[-1],
                    "excess_defects": n[-1] - 12,
                    "n_disclinations_drift": 0.0,
                    "t_formation": F / 4,
                    "lattice_age": 2 * F - F / 4,
                    "lattice_age_efolds": 2 * F - F / 4,
                }
            )
        rungs[F] = (runs, pd.DataFrame(rows))
    check = scan.pairs(rungs)
    assert list(check["ramps"]) == ["24 → 48", "48 → 96"]
    assert (check["n_disclinations_change"] == 0).all()
    assert (check["n_disclinations_same_age_change"] == 0).all()
    assert check[compression.CHECK_VERDICT].all() and check[compression.AGE_VERDICT].all()
    page = scan.markdown(rungs)
    assert (
        "| 24 → 48 | s | 41.5 ± 1.3 → 41.5 (+0.0) | True | 42 / 84 | 41.5 (+0.0) | True |" in page
    )
    assert "| s | 24 … 96 | 12 | " in page and "| True |" in page.splitlines()[-1]


def test_only_runs_finished_ok_are_read(tmp_path):
    """A combined file of three runs whose files exist: the one a stopped sweep left
    pending (cut off before its end) and the failed one are no result, and the note says
    2 of 3 were not read; without a status variable every file counts and nothing is left
    out; with none finished the study named refuses. Both defect studies read their runs
    through this one function."""
    paths = []
    for name in ("a", "b", "c"):
        (tmp_path / f"{name}.nc").write_bytes(b"")
        paths.append(str(tmp_path / f"{name}.nc"))
    ds = xr.Dataset({"path": ("run", paths), "status": ("run", ["ok", "pending", "error"])})
    ds.to_netcdf(tmp_path / "sweep.nc")
    ds.drop_vars("status").to_netcdf(tmp_path / "unmarked.nc")
    ds.assign(status=("run", ["pending", "pending", "error"])).to_netcdf(tmp_path / "none.nc")
    with xr.open_dataset(tmp_path / "sweep.nc") as combined:
        files = compression.finished_files(combined)
        assert list(files.values()) == [tmp_path / "a.nc"]
        note = compression.left_out(combined, len(files))["runs left out"]
        assert note.startswith("2 of 3 not read") and "resumable" in note
    with xr.open_dataset(tmp_path / "unmarked.nc") as combined:
        assert len(compression.finished_files(combined)) == 3
        assert compression.left_out(combined, 3) == {}
    with xr.open_dataset(tmp_path / "none.nc") as combined:
        with pytest.raises(ReportError, match="defects_quench study: no run of the sweep finish"):
            compression.finished_files(combined, quench.STUDY)
    assert quench.finished_files is compression.finished_files


def test_the_shipped_ramps_are_96_e_folds_of_the_final_growth_rate():
    """σ(k_c) = γ0²/(4γ2) − a of Table I at the ramp's final Σe times each ramp's
    duration in the full compression sweep: 96 e-folds (durations kept to 3 digits)."""
    shipped = read_yaml((SWEEPS / "defects_compression_sweep.yaml").read_text())
    vary = shipped["vary"]
    for k, geometry in enumerate(vary["geometry"]):
        material = shipped["base"]["model"]["material"] | {"kappa": vary["model.material.kappa"][k]}
        scene = {"geometry": geometry, "model": {"material": material}}
        sigma = compression.growth_rate_of(scene, vary["protocol.ramp.to"][k])
        assert sigma * vary["protocol.ramp.duration"][k] == pytest.approx(96, rel=5e-3)


def test_charge_against_K_counts_a_site_beyond_the_extreme_cell():
    """A torus-like run: cells with K from −2 to 1; one +1 site at K = 1.0004 (between the
    cell centres and the outer equator), one −1 site at K = −2.0001: both are binned, the
    net charge over the bins is the sites' 0 (not −1 or +1)."""
    K = np.linspace(-2.0, 1.0, 30).reshape(6, 5)
    run = {
        "family": "torus",
        "lattice": np.array([1]),
        "K_field": K,
        "R": 1.0,
        "cell_area": np.ones_like(K),
        "area": float(K.size),
        "sites_z": np.array([5, 7, 6, -1]),
        "sites_K": np.array([1.0004, -2.0001, 0.0, np.nan]),
    }
    table = compression.charge_against_K([run])
    assert len(table) == compression.K_BINS
    assert table["plus_sites"].sum() == 1 and table["minus_sites"].sum() == 1
    assert table["net_charge"].sum() == 0
    assert table["plus_sites"].iloc[-1] == 1 and table["minus_sites"].iloc[0] == 1


def _quench_table(rng):
    rows = []
    for family in ("sphere", "torus"):
        for tau in np.geomspace(1e2, 1e4, 5):
            for _seed in range(5):
                rows.append(
                    {
                        "family": family,
                        "tau_Q": tau,
                        "t_formation": 1.0,
                        "formed_in_ramp": tau > 150,
                        "density_formation": 2 * tau**-0.5 * math.exp(rng.normal(0, 0.05)),
                        "density_relaxed": 0.7 * tau**-0.5 * math.exp(rng.normal(0, 0.05)),
                        "delay": 5 * tau**0.5 * math.exp(rng.normal(0, 0.05)),
                    }
                )
    return pd.DataFrame(rows)


def test_quench_fits_recover_the_mean_field_exponents():
    table = _quench_table(np.random.default_rng(5))
    fits = pd.DataFrame(quench.fits(table))
    assert len(fits) == 12  # three quantities on two surfaces, over both sets of runs
    assert fits["law_inside"].sum() >= 9  # 95 % intervals (two sets of runs share data)
    for row in fits.to_dict("records"):
        in_ramp = row["runs"] == "formed during the ramp"  # the fastest formed after it
        assert (row["points"], row["sizes"]) == ((20, 4) if in_ramp else (25, 5))
        assert row["exponent"] == pytest.approx(quench.MEAN_FIELD[row["quantity"]], abs=0.05)
    late = table.assign(formed_in_ramp=table["tau_Q"] > 2000)  # two τQ in the ramp: no fit
    rows = pd.DataFrame(quench.fits(late))
    assert rows[rows["runs"] == "formed during the ramp"]["reason"].str.contains("got 2").all()
    few = table[table["tau_Q"] > 2000]
    with pytest.raises(ReportError, match=r"defects_quench.*density_formation"):
        quench.fits(few)


def test_formation_time_of_an_exponential_growth():
    """U = 0.01 e^{t/100} crosses 1 at t = 100 ln 100, between frames 50 apart."""
    t = np.arange(0, 1001, 50.0)
    U = 0.01 * np.exp(t / 100)
    t_f, k = quench.formation(t, U, 1.0)
    assert t_f == pytest.approx(100 * math.log(100), rel=1e-12)
    assert t[k - 1] < t_f <= t[k]
    assert quench.formation(t, U, 1e9) == (pytest.approx(math.nan, nan_ok=True), -1)


def test_surfaces_are_named_by_family_and_aspect():
    prolate = {"kind": "surface_of_revolution", "r": "a*sin(theta2)", "z": "c*cos(theta2)"}
    assert compression.surface_of({**prolate, "constants": {"a": 20, "c": 40}}) == {
        "family": "prolate",
        "aspect": 2.0,
        "surface": "prolate a=20 c=40",
    }
    oblate = compression.surface_of({**prolate, "constants": {"a": 30, "c": 20}})
    assert oblate["family"] == "oblate" and oblate["aspect"] == 1.5
    torus = compression.surface_of({"kind": "torus", "R1": 80, "R2": 16})
    assert torus["family"] == "torus" and torus["aspect"] == 5.0


# ------------------------------------------------------------------------- a synthetic scar
def test_a_scar_on_a_sphere_is_found_from_its_field_with_its_charge_and_length():
    """The icosadeltahedral lattice of a sphere of R = 24 h (92 dimples, 12 five-fold
    sites) with the dimple beside one five-fold site removed: that site, the vacancy's
    seven-fold neighbour and a second five-fold form a 5–7–5 scar of net charge +1 (the
    charge of the disclination it replaces) and length 3; the other 11 five-folds stay
    alone; Σ(6 − z) = 12 still. Found from the field u on the grid, through the dimple
    finder and the classifier."""
    radius = 24.0
    grid = geometries.Sphere(radius).make_grid((192, 96), "spectral")
    points = synthetic.geodesic_points(3)
    theta = np.stack(
        [np.mod(np.arctan2(points[:, 1], points[:, 0]), 2 * np.pi), np.arccos(points[:, 2])], -1
    )
    perfect = analyse_points(theta, grid)
    vertex = perfect.sites[0]
    neighbour = np.argsort(np.linalg.norm(points - points[vertex], axis=1))[1]
    scarred = np.delete(points, neighbour, axis=0)
    spacing = radius * float(np.min(np.linalg.norm(points[1:] - points[0], axis=1)))
    u = synthetic.dimple_lattice(grid, radius * scarred, spacing)
    analysis = analyse_defects(u, grid)
    assert analysis.lattice, analysis.reason
    assert analysis.n_dimples == len(scarred) == 91
    assert analysis.defect_charge == 12
    scars = [c for c in analysis.clusters if c.kind == "scar"]
    assert len(scars) == 1 and analysis.n_scars == 1
    scar = scars[0]
    assert scar.charge == 1 and scar.size == 3
    assert sorted(analysis.z[scar.members].tolist()) == [5, 5, 7]
    assert scar.dislocations == 1
    assert 0.5 * spacing < scar.extent < 2.5 * spacing  # two lattice steps end to end
    lone = [c for c in analysis.clusters if c.kind == "disclination"]
    assert len(lone) == 11 and all(c.charge == 1 for c in lone)
    assert analysis.excess_defects == 2  # the one 5–7 pair beyond the 12 required


# --------------------------------------------------------------------- a noisy --resume
NOISY = {
    "geometry": {"kind": "sphere", "radius": 12},
    "grid": {"shape": [48, 24], "method": "fd", "resolution_check": False},
    "model": {
        "equation": "eq43",
        "material": {"eta": 0.329, "sigma_e": 1.0},
        "noise": {"strength": 0.01, "seed": 4},
    },
    "initial": {"kind": "random", "amplitude": 0.01, "seed": 2},
    "solver": {"name": "etdrk2", "dt": 0.5},
    "time": {"t_end": 20, "save_every": 2},
    "trackers": {"progress": False, "resolution": False},
    "output": {"path": "out/noisy.nc"},
}


def _stopped_and_resumed(folder: Path, scene: dict, name: str) -> tuple[np.ndarray, ...]:
    """(times, u of the run straight to t_end, u of the run stopped at t = 8 and resumed
    with ``--resume``)."""
    path = folder / f"{name}.yaml"
    path.write_text(dump_yaml(scene))
    assert main(["run", str(path), "-o", f"{name}_straight.nc"]) == 0
    assert main(["run", str(path), "-o", f"{name}_resumed.nc", "--set", "time.t_end=8"]) == 0
    with xr.open_dataset(folder / f"{name}_resumed.nc") as ds:
        assert float(ds["time"][-1]) == 8
    assert main(["run", str(path), "-o", f"{name}_resumed.nc", "--resume"]) == 0
    with (
        xr.open_dataset(folder / f"{name}_straight.nc") as a,
        xr.open_dataset(folder / f"{name}_resumed.nc") as b,
    ):
        np.testing.assert_array_equal(a["time"].values, b["time"].values)
        return a["time"].values, a["u"].values, b["u"].values


def test_a_noisy_run_stopped_and_resumed_is_the_uninterrupted_one(tmp_path, monkeypatch, capsys):
    """model.noise draws its increments from (seed, step): a run stopped at t = 8 and
    resumed to t = 20 (``--resume``) has the frames up to 8 bit for bit and the later
    ones to round-off, exactly as far as the same run without noise does (the solver
    carries its basis coefficients between frames of an unbroken run, a resumed one
    starts from the stored grid values: a transform's round trip, ~1e-16, not a noise
    draw); the noise itself matters (another seed moves u by ~1e-2)."""
    monkeypatch.chdir(tmp_path)
    t, straight, resumed = _stopped_and_resumed(tmp_path, NOISY, "noisy")
    quiet = copy.deepcopy(NOISY)
    del quiet["model"]["noise"]
    _, straight_quiet, resumed_quiet = _stopped_and_resumed(tmp_path, quiet, "quiet")
    other = copy.deepcopy(NOISY)
    other["model"]["noise"]["seed"] = 5
    (tmp_path / "other.yaml").write_text(dump_yaml(other))
    assert main(["run", str(tmp_path / "other.yaml"), "-o", "other.nc"]) == 0
    capsys.readouterr()
    before = t <= 8
    np.testing.assert_array_equal(straight[before], resumed[before])
    noisy_gap = float(np.max(np.abs(straight - resumed)))
    quiet_gap = float(np.max(np.abs(straight_quiet - resumed_quiet)))
    scale = float(np.max(np.abs(straight)))
    assert noisy_gap <= 1e-13 * scale
    assert noisy_gap <= 10 * quiet_gap + 1e-15 * scale  # no more than the resume's own
    with xr.open_dataset(tmp_path / "other.nc") as c:
        assert np.max(np.abs(c["u"].values[-1] - straight[-1])) > 1e-4


# ------------------------------------------------------------------ tiny real sweeps
def _sweep(folder: Path, name: str, body: dict) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(dump_yaml({**body, "output": {"path": str(folder / f"{name}.nc")}}))
    return path


TINY_BASE = {
    "geometry": {"kind": "sphere", "radius": 20},
    "grid": {"shape": "auto", "method": "spectral"},
    "model": {"equation": "eq43", "material": {"eta": 0.329, "nu": 0.5, "c1": 0.0188}},
    "initial": {"kind": "random", "amplitude": 0.01, "seed": 0},
    "solver": {"name": "etdrk2", "dt": 1.0, "adaptive": True, "rtol": 1e-3},
    "time": {"t_end": 1200, "save_every": 100},
    "trackers": {"defects": True},
    "protocol": {
        "ramp": {"key": "model.material.sigma_e", "from": 0.0, "to": 3.5, "duration": 800}
    },
}


SWEEPS = Path(__file__).resolve().parent.parent / "experiments"


@pytest.mark.slow
def test_compression_report_of_a_tiny_sweep_and_its_refusals(tmp_path, capsys):
    """Three spheres (R/λc ≈ 4, 5, 6) and the torus of the reduced sweep
    (experiments/defects_compression_small_sweep.yaml), one seed: the report writes the
    page, the fits, the charge-against-K and orientation tables and the figure; the rate
    check of the sweep against itself changes nothing; with two sizes' run files gone the
    fit is refused, exit 2, naming the study."""
    shipped = read_yaml((SWEEPS / "defects_compression_small_sweep.yaml").read_text())
    keep = [0, 1, 2, 5]  # spheres R = 36, 45, 54 h, torus R1 = 48 h, R2 = 16 h
    body = {key: value for key, value in shipped.items() if key not in ("output", "repeat")}
    body["vary"] = {key: [values[k] for k in keep] for key, values in shipped["vary"].items()}
    sweep = _sweep(tmp_path, "tiny", body)
    assert main(["sweep", str(sweep), "--workers", "1"]) == 0
    out = tmp_path / "report"
    assert main(["report", str(tmp_path / "tiny.nc"), "-o", str(out)]) == 0
    page = (out / "tiny.defects_compression.md").read_text()
    assert "R/λc" in page and "95 %" in page and "quadratic (PRL) law" in page
    table = pd.read_csv(out / "tiny.defects_compression.csv")
    assert len(table) == 4 and set(table["family"]) == {"sphere", "torus"}
    spheres = table[table["lattice"] & (table["family"] == "sphere")]
    assert len(spheres) and (spheres["n_disclinations"] >= 12).all()
    fits = pd.read_csv(out / "tiny.defects_compression.fits.csv")
    assert {"exponent", "low", "high", "law_inside"} <= set(fits.columns)
    assert (fits["low"] <= fits["exponent"]).all() and (fits["exponent"] <= fits["high"]).all()
    charge = pd.read_csv(out / "tiny.defects_compression.charge_K.csv")
    for family, group in charge.groupby("family"):  # Σ over bins: 6χ per lattice run
        runs = int(group["runs"].iloc[0])
        assert group["net_charge"].sum() == (12 * runs if family == "sphere" else 0)
        assert group["continuum_charge"].sum() == pytest.approx(group["net_charge"].sum(), abs=0.5)
    assert (out / "tiny.defects_compression.png").stat().st_size > 20_000
    # the rate check's plumbing: the sweep against itself changes nothing at rate × 1
    again = tmp_path / "self"
    assert (
        main(
            [
                "report",
                str(tmp_path / "tiny.nc"),
                "--reference",
                str(tmp_path / "tiny.nc"),
                "-o",
                str(again),
            ]
        )
        == 0
    )
    check = pd.read_csv(again / "tiny.defects_compression.check.csv")
    assert len(check) == 4 and (check["rate_ratio"] == 1).all()
    assert (check["n_disclinations_change"].dropna() == 0).all()
    # at its own lattice age a run's count is its final count
    assert (check["n_disclinations_same_age_change"].dropna() == 0).all()
    assert (check["lattice_age_efolds"] == check["lattice_age_efolds_rerun"]).all()
    assert "Rate check" in (again / "tiny.defects_compression.md").read_text()
    capsys.readouterr()
    # one sphere's run file removed: two sphere sizes and a torus are 3 sizes still; two
    # removed leave 2 sizes: refused
    files = sorted((tmp_path / "tiny").glob("*radius-[45][45]*.nc"))
    assert len(files) == 2
    for file in files:
        file.unlink()
    status = main(["report", str(tmp_path / "tiny.nc"), "-o", str(tmp_path / "again")])
    err = capsys.readouterr().err
    assert status == 2 and "defects_compression" in err and "3 or more distinct" in err
    assert "Traceback" not in err and not (tmp_path / "again").exists()


@pytest.mark.slow
def test_quench_report_of_a_tiny_sweep(tmp_path, capsys):
    """A sphere of R = 20 h quenched at four τQ with noise: τQ, the formation time after
    the crossing, the delay and the densities are in the table; the fits have intervals.
    With one run left pending (a stopped sweep) the report reads the three others."""
    ramp = {"key": "model.material.sigma_e", "from": -1.0, "to": 4.5, "duration": 110}
    base = copy.deepcopy(TINY_BASE)
    base["model"]["noise"] = {"strength": 1e-3, "seed": 0}
    base["trackers"]["resolution"] = False
    base["protocol"]["ramp"] = ramp
    base["time"] = {"t_end": 700, "save_every": 20}
    body = {
        "study": "defects_quench",
        "base": base,
        "vary": {
            "protocol.ramp.duration": [110, 200, 330, 1100],
            "time.t_end": [700, 790, 900, 1700],
            "time.save_every": [20, 25, 30, 50],
        },
        "zip": [["protocol.ramp.duration", "time.t_end", "time.save_every"]],
    }
    sweep = _sweep(tmp_path, "tinyq", body)
    assert main(["sweep", str(sweep), "--workers", "1"]) == 0
    out = tmp_path / "report"
    assert main(["report", str(tmp_path / "tinyq.nc"), "-o", str(out)]) == 0
    table = pd.read_csv(out / "tinyq.defects_quench.csv")
    rho_kappa2 = (1 / 20) ** 2 / 0.0188**2
    expected = sorted(rho_kappa2 / (5.5 / d) for d in (110, 200, 330, 1100))
    np.testing.assert_allclose(sorted(table["tau_Q"]), expected, rtol=1e-9)
    np.testing.assert_allclose(table["t_cross"], table["tau_Q"] * 1.0 / rho_kappa2, rtol=1e-9)
    formed = table[np.isfinite(table["t_formation"])]
    assert len(formed) == 4
    assert (formed["t_formation"] > formed["t_cross"]).all()
    np.testing.assert_allclose(formed["delay"], formed["t_formation"] - formed["t_cross"])
    fits = pd.read_csv(out / "tinyq.defects_quench.fits.csv")
    assert set(fits["quantity"]) == set(quench.MEAN_FIELD)
    fitted = fits[fits["reason"].isna()]
    assert set(fitted["runs"]) >= {"all formed"}
    assert (fitted["low"] <= fitted["exponent"]).all() and (
        fitted["exponent"] <= fitted["high"]
    ).all()
    page = (out / "tinyq.defects_quench.md").read_text()
    assert "mean-field value" in page and "τQ" in page
    again = tmp_path / "self"  # the check's plumbing: the sweep against itself
    reference = ["--reference", str(tmp_path / "tinyq.nc"), "-o", str(again)]
    assert main(["report", str(tmp_path / "tinyq.nc"), *reference]) == 0
    check = pd.read_csv(again / "tinyq.defects_quench.check.csv")
    assert len(check) == 4
    np.testing.assert_array_equal(check["delay_mean"], check["delay_mean_rerun"])
    # the fastest quench left pending (a sweep stopped while it ran: its file ends before
    # t_end): it is not read, the page says so, and the fixed relaxation T is the longest
    # that the three finished runs cover
    with xr.open_dataset(tmp_path / "tinyq.nc") as combined:
        cut = combined.load()
    durations = cut["duration"].broadcast_like(cut["status"]).values
    status = cut["status"].values.astype(object)
    status[np.unravel_index(np.argmin(durations), durations.shape)] = "pending"
    cut["status"] = (cut["status"].dims, status.astype(str))
    cut.to_netcdf(tmp_path / "cut.nc")
    assert main(["report", str(tmp_path / "cut.nc"), "-o", str(tmp_path / "cut_report")]) == 0
    kept = pd.read_csv(tmp_path / "cut_report" / "cut.defects_quench.csv")
    assert len(kept) == 3 and table["tau_Q"].min() not in set(kept["tau_Q"])
    np.testing.assert_allclose(
        kept["relaxation"], (kept["t_end"] - kept["t_formation"]).min(), rtol=1e-12
    )
    page = (tmp_path / "cut_report" / "cut.defects_quench.md").read_text()
    assert page.count("1 of 4 not read: not finished ok") == 2  # the findings and the notes
    capsys.readouterr()
