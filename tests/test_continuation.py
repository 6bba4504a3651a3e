"""Continuation of steady states (sandbox.steady.continuation), against exact and classical results.

- the trivial branch u = 0 on a sphere: J = L, so it loses stability exactly where L's
  symbol at the first degree crosses zero, a_c = max_l (−γ0 λ_l − γ2 λ_l²), λ_l = l(l+1)/R²,
  with 2l + 1 eigenvalues crossing together (the multiplicity is reported);
- the standard Swift–Hohenberg equation ∂t u = εu − (1 + Δ)²u + gu² − u³ as Eq. (43) on a
  box of one hexagon cell: the amplitude equations εA + 2gĀĀ − 15A³ = 0 put the hexagon
  fold at ε = −g²/15 (within 10 % at g = 0.3), the branch crosses the trivial one
  transcritically at ε = 0 (two modes of the triad cross there), hexagons are stable above
  the fold and the lower branch is unstable;
- deflation finds a steady state other than the known ones from a guess that Newton alone
  takes to a known one;
- the ``continuation`` section's checks, ``sandbox continue`` (file layout, --resume, exit
  codes) and ``sandbox run`` refusing a branch scene.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import netCDF4
import numpy as np
import pytest
from test_steady import LX, LY, hexagons  # one rectangular cell of hexagons, k = 1

import geometries
from geometries.fields import SurfaceScalarField
from sandbox.cli import main
from sandbox.config import SceneError, validate
from sandbox.models import SphereWrinklingPDE
from sandbox.steady import solve
from sandbox.steady.continuation import Family, trace
from sandbox.steady.deflation import distinct_solutions, invariants

G = 0.3


def sh_model(epsilon: float, g: float = G) -> SphereWrinklingPDE:
    return SphereWrinklingPDE(gamma0=-2.0, gamma2=1.0, a=1 - epsilon, b=-g, c=1.0)


@pytest.fixture(scope="module")
def hexagon_branch():
    """The hexagon branch of SH at g = 0.3 from ε = 0.03 down through its fold and back."""
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    start = SurfaceScalarField(grid, hexagons(grid, 0.1))
    guess = sh_model(0.03).solve(start, t_range=200, dt=0.5, solver="etdrk4", tracker=None)
    family = Family(sh_model, grid, "epsilon")
    return trace(family, guess.data, 0.03, -0.02, 0.005, max_points=30, eigenvalues=6)


@pytest.mark.slow
def test_hexagon_fold_is_at_the_amplitude_equations_value(hexagon_branch):
    folds = [s for s in hexagon_branch.special if s.kind == "fold"]
    assert len(folds) == 1
    expected = -(G**2) / 15  # ε R + 2 g R² − 15 R³ = 0 has a double root there
    assert abs(folds[0].parameter - expected) <= 0.1 * abs(expected)  # measured: 5.8 %
    fold = hexagon_branch.points[folds[0].index]
    assert abs(fold.tangent[1]) < 1e-3 * math.hypot(*[1.0, 1.0])  # dp/ds = 0 at the fold
    # the branch turns: p decreases before the fold and increases after it
    before = hexagon_branch.points[: folds[0].index]
    after = hexagon_branch.points[folds[0].index + 1 :]
    assert all(p.tangent[1] < 0 for p in before) and all(p.tangent[1] > 0 for p in after)


@pytest.mark.slow
def test_hexagons_are_stable_above_the_fold_and_the_lower_branch_unstable(hexagon_branch):
    fold = next(s for s in hexagon_branch.special if s.kind == "fold").index
    upper = hexagon_branch.points[:fold]
    # the located crossing of the trivial branch (u = 0 at ε = 0, its modes neutral) aside
    lower = [p for p in hexagon_branch.points[fold + 1 :] if p.kind == "regular"]
    assert all(p.unstable_modes == 0 for p in upper)
    assert len(lower) >= 3 and all(p.unstable_modes >= 1 for p in lower)
    assert all(p.stability.symmetry_modes == 2 for p in upper)  # the two translations
    assert all(p.residual < 1e-9 for p in hexagon_branch.points)


@pytest.mark.slow
def test_lower_hexagon_branch_crosses_the_trivial_one_at_zero(hexagon_branch):
    crossings = [s for s in hexagon_branch.special if s.kind == "branch"]
    assert len(crossings) == 1
    crossing = crossings[0]
    # at ε = 0 the flat state's triad modes are neutral: two more cross with the branch
    assert abs(crossing.parameter) < 2e-4  # measured −4.5e-9 (the fold is at −6e-3)
    assert crossing.multiplicity == 2 and crossing.exact
    assert hexagon_branch.points[crossing.index].amplitude < 0.01


def sphere_scene(tmp_path, **continuation) -> dict:
    section = {"key": "model.coefficients.a", "start": 1.02, "stop": 0.96, "step": 0.02}
    section.update(continuation)
    return {
        "geometry": {"kind": "sphere", "radius": 3.5},
        "grid": {"shape": [24, 12], "method": "spectral"},
        "model": {
            "equation": "eq43",
            "coefficients": {"gamma0": -2.0, "gamma2": 1.0, "b": -1.0, "c": 1.0},
        },
        "initial": {"kind": "expression", "expression": "0"},
        "continuation": section,
        "output": {"path": str(tmp_path / "branch.nc")},
    }


def exact_onset(radius: float, lmax: int) -> tuple[float, int]:
    """(a_c, l_c): the largest −γ0λ_l − γ2λ_l² over the degrees, γ0 = −2, γ2 = 1."""
    rates = [2 * (l * (l + 1) / radius**2) - (l * (l + 1) / radius**2) ** 2 for l in range(lmax)]
    degree = int(np.argmax(rates))
    return rates[degree], degree


@pytest.fixture(scope="module")
def sphere_branch(tmp_path_factory) -> Path:
    """The trivial branch of a small sphere in a across its onset (a_c, 7 modes), by
    ``sandbox continue``: the file."""
    import yaml

    folder = tmp_path_factory.mktemp("sphere_branch")
    scene = folder / "branch.yaml"
    scene.write_text(yaml.safe_dump(sphere_scene(folder, eigenvalues=10)))
    assert main(["continue", str(scene)]) == 0
    return folder / "branch.nc"


def test_trivial_branch_on_a_sphere_loses_stability_at_the_linear_degree(sphere_branch):
    a_c, degree = exact_onset(3.5, 12)
    assert degree == 3
    with netCDF4.Dataset(sphere_branch) as ds:
        kinds = ds["special_point"][:]
        located = np.flatnonzero(kinds == 2)  # flag 2: branch
        assert len(located) == 1
        i = int(located[0])
        assert abs(float(ds["parameter"][i]) - a_c) < 1e-8  # J = L is affine in a: exact
        assert int(ds["multiplicity_point"][i]) == 2 * degree + 1
        unstable = np.asarray(ds["unstable_modes_point"][:])
        parameter = np.asarray(ds["parameter"][:])
        assert np.all(unstable[parameter > a_c + 1e-6] == 0)
        assert np.all(unstable[parameter < a_c - 1e-6] == 2 * degree + 1)
        assert np.all(np.asarray(ds["u_point"][:]) == 0)  # the trivial branch stays flat
        assert ds.continuation_key == "model.coefficients.a"
        assert "left" in ds.ended


def test_report_tables_the_branch_and_plot_draws_its_diagram(sphere_branch, tmp_path, capsys):
    import pandas as pd
    from matplotlib.image import imread

    a_c, degree = exact_onset(3.5, 12)
    assert main(["report", str(sphere_branch), "-o", str(tmp_path)]) == 0
    page = capsys.readouterr().out
    assert f"Branch point at a = {a_c:.6g}" in page
    assert f"{2 * degree + 1} real eigenvalue(s) cross zero" in page
    assert "Unstable with 7 unstable mode(s) for a from" in page
    points = pd.read_csv(tmp_path / "branch.branch.csv")
    special = pd.read_csv(tmp_path / "branch.branch.special.csv")
    intervals = pd.read_csv(tmp_path / "branch.branch.stability.csv")
    assert list(special["kind"]) == ["branch"]
    assert special["a"].iloc[0] == pytest.approx(a_c, abs=1e-8)
    assert special["multiplicity"].iloc[0] == 2 * degree + 1
    assert points.loc[special["point"].iloc[0], "special"] == "branch"
    # stable above a_c, 7 unstable modes below (the located point itself is either)
    above, below = intervals.iloc[0], intervals.iloc[-1]
    assert (above["stability"], above["from"]) == ("stable", 1.02)
    assert above["to"] >= a_c - 1e-6
    assert (below["stability"], below["unstable_modes"]) == ("unstable", 7)
    assert below["to"] < a_c
    assert len(points) == below["last_point"] + 1
    # the diagram
    image = tmp_path / "diagram.png"
    assert main(["plot", str(sphere_branch), "-o", str(image)]) == 0
    assert imread(image).shape[0] > 100
    assert main(["plot", str(sphere_branch), "-o", str(image), "--overwrite", "--time", "1"]) == 2
    assert "a branch file has no time" in capsys.readouterr().err


def test_a_changed_branch_header_is_refused_by_report_and_plot(sphere_branch, tmp_path, capsys):
    import shutil

    changed = tmp_path / "changed.nc"
    shutil.copy(sphere_branch, changed)
    with netCDF4.Dataset(changed, "a") as ds:
        ds.grid = ds.grid.replace("3.5", "9.5")
    assert main(["report", str(changed)]) == 2
    assert "do not match their checksum" in capsys.readouterr().err
    assert main(["plot", str(changed)]) == 2
    assert "do not match their checksum" in capsys.readouterr().err
    assert not list(tmp_path.glob("changed.branch.*")) and not (tmp_path / "changed.png").exists()


def test_continue_resume_appends_to_the_branch_and_refuses_another_scene(tmp_path):
    import yaml

    scene = tmp_path / "branch.yaml"
    scene.write_text(yaml.safe_dump(sphere_scene(tmp_path, eigenvalues=0, max_points=3)))
    assert main(["continue", str(scene)]) == 0
    with netCDF4.Dataset(tmp_path / "branch.nc") as ds:
        first = np.asarray(ds["parameter"][:])
    assert len(first) == 3
    assert main(["continue", str(scene)]) == 2  # exists: --resume or --overwrite
    assert main(["continue", str(scene), "--resume"]) == 0  # nothing left to do
    with netCDF4.Dataset(tmp_path / "branch.nc") as ds:
        np.testing.assert_array_equal(np.asarray(ds["parameter"][:]), first)
        assert not hasattr(ds, "resumed")
    # another model is another branch: refused, the file kept
    other = sphere_scene(tmp_path, eigenvalues=0, max_points=5)
    other["model"]["coefficients"]["b"] = -0.5
    scene.write_text(yaml.safe_dump(other))
    assert main(["continue", str(scene), "--resume"]) == 2
    # a longer branch (further, more points, a smaller step) is the same branch: it goes on
    longer = sphere_scene(tmp_path, eigenvalues=0, max_points=5, step=0.01, stop=0.9)
    scene.write_text(yaml.safe_dump(longer))
    assert main(["continue", str(scene), "--resume"]) == 0
    with netCDF4.Dataset(tmp_path / "branch.nc") as ds:
        parameter = np.asarray(ds["parameter"][:])
        resumed = ds.resumed
    assert len(parameter) == 5
    np.testing.assert_array_equal(parameter[:3], first)
    assert "max_points=5" in resumed and "step=0.01" in resumed
    # where it is written is not which branch it is: -o names the same file
    longer["output"] = {"path": str(tmp_path / "elsewhere.nc")}
    scene.write_text(yaml.safe_dump(longer))
    target = str(tmp_path / "branch.nc")
    assert main(["continue", str(scene), "-o", target, "--resume"]) == 0
    assert not (tmp_path / "elsewhere.nc").exists()


def test_a_branch_is_identified_without_its_extent_its_output_and_null_keys():
    """What --resume compares: not how far or in what steps the branch goes, not where it
    is written, and a key the schema gained later with a null default (absent in older
    files) is the same setting; a model value is not."""
    from sandbox.steady.branch_file import _branch_identity

    old = (
        "model: {a: 1.0}\ncontinuation: {key: model.a, start: 1.0, stop: 2.0}\n"
        "output: {path: x.nc}\n"
    )
    new = (
        "model: {a: 1.0}\ncontinuation: {key: model.a, start: 1.0, stop: 3.0, max_points: 9,"
        " subspace: null}\noutput: {path: y.nc}\n"
    )
    assert _branch_identity(old) == _branch_identity(new)
    assert _branch_identity(old) != _branch_identity(new.replace("a: 1.0}", "a: 1.5}"))
    assert _branch_identity(old) != _branch_identity(new.replace("subspace: null", "subspace: x"))


def test_a_resume_starts_its_tangent_from_the_unit_secant(monkeypatch):
    """A resumed branch's first tangent is solved with the unit secant of its last two
    points as the border row and the sense, as a traced point's is with the previous unit
    tangent (the raw secant, of length ds, made that bordered system ill-conditioned: 517
    GMRES iterations at R = 60 h); it equals the tangent the trace had there."""
    import importlib

    module = importlib.import_module("sandbox.steady.continuation")
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    start = SurfaceScalarField(grid, hexagons(grid, 0.1))
    guess = sh_model(0.03).solve(start, t_range=200, dt=0.5, solver="etdrk4", tracker=None)
    family = Family(sh_model, grid, "epsilon")
    traced = trace(family, guess.data, 0.03, -0.02, 0.005, max_points=3, eigenvalues=0)
    rows = []
    original = module.tangent

    def tangent(family, u, p, previous):
        rows.append(previous)
        return original(family, u, p, previous)

    monkeypatch.setattr(module, "tangent", tangent)
    resumed = trace(
        family, guess.data, 0.03, -0.02, 0.005, max_points=4, eigenvalues=0,
        resume=[_copy(p) for p in traced.points],
    )  # fmt: skip
    system = family.system(traced.points[-1].parameter)
    row_u, row_p = rows[0]
    assert system.inner(row_u, row_u) / system.area + row_p**2 == pytest.approx(1.0, rel=1e-12)
    last, first = traced.points[-1].tangent, resumed.points[2].tangent
    cosine = system.inner(last[0], first[0]) / system.area + last[1] * first[1]
    assert cosine == pytest.approx(1.0, abs=1e-9)
    assert len(resumed.points) == 4


def _copy(point):
    import dataclasses

    return dataclasses.replace(point, u=point.u.copy())


def test_branch_files_store_eigenvectors_that_start_a_resume_warm(sphere_branch, tmp_path):
    """Each point's eigenvectors are stored (a real basis, float32); they are eigenvectors
    of J at that point to float32 precision, and the eigensolver started from them (as a
    resume is) finds the cold start's eigenvalues."""
    from sandbox.config import load_scene
    from sandbox.plan import make_plan
    from sandbox.steady.branch_file import family_of, read_eigenvectors, read_points
    from sandbox.steady.stability import stability

    points, _ = read_points(sphere_branch)
    with netCDF4.Dataset(sphere_branch) as ds:
        values = np.asarray(ds["eigenvalues_real_point"][-1])
        assert ds["eigenvectors_point"].dtype == np.float32
        assert ds["eigenvectors_point"].shape[:2] == (len(points), 10)
    basis = read_eigenvectors(sphere_branch)
    assert basis.shape == (10, *points[-1].u.shape)
    scene = load_scene(sphere_branch.parent / "branch.yaml", steady=True)
    plan = make_plan(scene)
    family = family_of(plan, "model.coefficients.a")
    last = points[-1]
    system = family.system(last.parameter)
    jacobian = system.jacobian(system.project(last.u))
    _, scale = system.linear_extent
    for value, vector in zip(values, basis, strict=True):
        residual = system.rms(jacobian(vector) - value * vector) / system.rms(vector)
        assert residual <= 1e-5 * scale
    field = SurfaceScalarField(plan.grid, last.u)
    cold = stability(family.model(last.parameter), field, 10, system=system)
    warm = stability(family.model(last.parameter), field, 10, system=system, start=basis)
    np.testing.assert_allclose(warm.eigenvalues.real, cold.eigenvalues.real, atol=1e-8 * scale)


@pytest.mark.parametrize("data", ["value", "slope", "level"])
def test_the_locator_stops_when_its_next_estimate_is_within_tol_of_the_last_trial(data):
    """The root s = 0.3 of a convex test function f(s) = (s − 0.3)(1 + 4s), located from a
    bracket [0, 1] by its values alone (Illinois' regula falsi), with its derivative
    (the cubic Hermite model, exact for this quadratic: the first trial is the root and
    the second estimate confirms it without a trial) or with its antiderivative (the
    quadratic through the ends' values and mean, exact as well). The located trial lies
    within tol of the root, the search stops there, before the bracket is tol wide (the
    trial that would only confirm it is saved), and a trial whose correction fails moves
    halfway to an end of the bracket."""
    from sandbox.steady.continuation import Sample, _locate_root

    def sample(s: float) -> Sample:
        value = (s - root) * (1.0 + 4.0 * s)
        slope = 8.0 * s + 1.0 - 4.0 * root if data == "slope" else None
        level = (4 / 3 * s**3 + (1 - 4 * root) * s**2 / 2 - root * s) if data == "level" else None
        return Sample(s, value, slope, level, point=s)

    root, tol = 0.3, 1e-6
    trials: list[float] = []

    def at(s: float):
        trials.append(s)
        if len(trials) == 1:
            return None  # a failed correction
        return sample(s)

    found = _locate_root(at, sample(0.0), sample(1.0), tol)
    assert abs(found - root) <= tol
    assert trials[1] == pytest.approx(0.5 * trials[0])  # halfway to the end s = 0
    below = [s for s in trials[1:] if sample(s).value < 0]
    above = [s for s in trials[1:] if sample(s).value > 0] + [1.0]
    assert min(above) - max(below) > tol  # stopped by the estimate, not by the width
    if data == "value":
        assert len(trials) <= 10
    else:  # exact models: the failed trial, its halfway retry, then the root
        assert trials[0] == pytest.approx(root, abs=1e-12)
        assert len(trials) <= 3


def test_the_eigenvalue_slope_is_the_derivative_of_the_eigenvalues_along_the_branch():
    """Hellmann–Feynman's dλ/ds = ⟨φ, J'[τ]φ⟩/⟨φ, φ⟩ at the middle of three points of the
    SH hexagon branch (g = 0.3, ds = 0.002) equals the central difference of each leading
    eigenvalue over the pseudo-arclength along the middle point's tangent (O(ds²): to
    1e-3 of the largest slope), the degenerate pair of the lattice included."""
    from sandbox.steady.continuation import _cosine, _crossing, eigenvalue_slope

    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    start = SurfaceScalarField(grid, hexagons(grid, 0.1))
    guess = sh_model(0.03).solve(start, t_range=200, dt=0.5, solver="etdrk4", tracker=None)
    family = Family(sh_model, grid, "epsilon")
    branch = trace(family, guess.data, 0.03, -0.02, 0.002, max_points=3, eigenvalues=6,
                   max_step=0.002)  # fmt: skip
    before, middle, after = branch.points
    system = family.system(middle.parameter)

    def s(point) -> float:
        return _cosine(
            system, middle.tangent, (point.u - middle.u, point.parameter - middle.parameter)
        )

    count = int(np.sum(~middle.stability.symmetry))
    slopes = [eigenvalue_slope(family, middle, i, middle.tangent) for i in range(count)]
    differences = [
        (_crossing(after, i).real - _crossing(before, i).real) / (s(after) - s(before))
        for i in range(count)
    ]
    assert count >= 3
    np.testing.assert_allclose(slopes, differences, atol=1e-3 * max(map(abs, differences)))
    # kept on the point: another reference tangent only changes the cosine
    assert sorted(middle.slopes) == list(range(count))
    again = eigenvalue_slope(family, middle, 0, before.tangent)
    assert again == middle.slopes[0] / _cosine(system, before.tangent, middle.tangent)


def locate_in_one_step(
    monkeypatch, eigenvalues, parameter, slope, with_slopes: bool = True
) -> list[tuple]:
    """What :func:`_step_points` adds between s = 0 and s = 2 of a synthetic branch, in
    order: p = ``parameter(s)``, dp/ds = ``slope(s)``, the spectrum ``eigenvalues(s)``
    (every step's correction exact; the eigenvalues' derivatives given to the locator,
    or, without ``with_slopes``, not); (kind, s, p, multiplicity) for each special point
    marked and ("regular", s, p, unstable modes) for each point kept, and the count of
    trial points."""
    from sandbox.steady import continuation as cont
    from sandbox.steady.stability import Stability

    def point(s: float, with_stability: bool = True) -> cont.BranchPoint:
        values = np.array(eigenvalues(s), dtype=complex)
        values = values[np.argsort(-values.real, kind="stable")]
        found = Stability(
            eigenvalues=values,
            residuals=np.zeros(len(values)),
            eigenvectors=np.zeros((len(values), 1)),
            symmetry=np.zeros(len(values), dtype=bool),
            scale=1.0,
        )
        found.unstable_modes = int(np.sum(found.counted()))
        return cont.BranchPoint(
            parameter=parameter(s),
            u=np.array([s]),
            tangent=(np.array([1.0]), slope(s)),
            arclength=s,
            step=s,
            residual=0.0,
            newton_iterations=1,
            krylov_iterations=[],
            amplitude=s,
            energy=0.0,
            stability=found if with_stability else None,
        )

    def describe(corrected, tangent, arclength, step, with_stability=True, near=None):
        trials.append(arclength)
        return point(arclength, with_stability)

    trials: list[float] = []

    marked = []

    def mark(found, kind, multiplicity, eigenvalue, exact):
        marked.append((kind, found.arclength, found.parameter, multiplicity))

    def keep(found):
        marked.append(("regular", found.arclength, found.parameter, found.unstable_modes))

    def eigenvalue_slope(family, found, index, reference):
        h = 1e-6  # the synthetic spectrum's derivative (the tangent is along s: cosine 1)
        ahead, behind = point(found.arclength + h), point(found.arclength - h)
        return (cont._crossing(ahead, index).real - cont._crossing(behind, index).real) / (2 * h)

    monkeypatch.setattr(cont, "_step", lambda family, a, s, tol, start=None: (s, None, 1.0))
    monkeypatch.setattr(cont, "_cosine", lambda system, first, second: 1.0)
    if with_slopes:
        monkeypatch.setattr(cont, "eigenvalue_slope", eigenvalue_slope)
    else:
        monkeypatch.setattr(cont, "eigenvalue_slope", lambda *args: None)
    family = SimpleNamespace(system=lambda p: None)
    a, c = point(0.0), point(2.0)
    cont._step_points(family, a, c, 2.0, 1e-10, 1e-6, 4, describe, mark, keep)
    return marked, len(trials)


@pytest.mark.parametrize("with_slopes", [True, False])
@pytest.mark.parametrize(
    ("rates", "expected"),
    [
        # rising count: one mode at s = 1/2, then two at s = 6/5
        ([(1.0, -0.5), (1.0, -1.2), (1.0, -1.2)], [(0.5, 1), (1.2, 2)]),
        # falling count: two modes at s = 4/5, then one at s = 3/2
        ([(-1.0, 1.5), (-1.0, 0.8), (-1.0, 0.8)], [(0.8, 2), (1.5, 1)]),
    ],
)
def test_every_crossing_of_a_step_is_located_in_arclength_order(
    monkeypatch, rates, expected, with_slopes
):
    """A synthetic branch p = s with eigenvalues α s + β (and −5): one step from s = 0 to
    s = 2 in which the unstable count changes by 3 at two places. Both crossings are
    located, each with its multiplicity, and marked in arclength order, whether the
    count rises or falls along the step."""

    def point(s: float) -> list[float]:
        return [alpha * s + beta for alpha, beta in rates] + [-5.0]

    marked, _ = locate_in_one_step(monkeypatch, point, lambda s: s, lambda s: 1.0, with_slopes)
    assert [m[0] for m in marked] == ["branch", "branch"]
    for (_, s, _, multiplicity), (s_expected, m_expected) in zip(marked, expected, strict=True):
        assert (s, multiplicity) == (pytest.approx(s_expected, abs=2e-6), m_expected)


def test_a_curved_eigenvalue_is_located_in_fewer_trials_with_its_derivative(monkeypatch):
    """A synthetic branch p = s whose leading eigenvalue λ(s) = (s − 0.7)(1 + s²) crosses
    zero at s = 0.7 in a step from 0 to 2. With λ' at the ends the locator's cubic is
    exact: one trial, whose estimate confirms it; by the chord alone (Illinois) more
    are needed. Both locate it to the tolerance."""

    def spectrum(s: float) -> list[float]:
        return [(s - 0.7) * (1 + s * s), -5.0]

    found = {}
    for with_slopes in (True, False):
        marked, trials = locate_in_one_step(
            monkeypatch, spectrum, lambda s: s, lambda s: 1.0, with_slopes
        )
        assert [(m[0], m[3]) for m in marked] == [("branch", 1)]
        assert marked[0][1] == pytest.approx(0.7, abs=2e-6)
        found[with_slopes] = trials
    assert found[True] == 1
    assert found[False] >= 4


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_two_crossings_inside_one_step_are_found_and_located(monkeypatch, sign):
    """A synthetic branch p = s whose eigenvalue beside zero, ±(s − 0.6)(s − 1.4) beside
    the fixed 2 (for −) and −5, has the same sign at both ends of a step from 0 to 2: the
    count is the same there, but the eigenvalue changes sign at 0.6 and back at 1.4 (a
    window of stability, or of instability, narrower than the step). Its cubic (exact for
    a quadratic) turns at s = 1, below zero: that point is probed and kept, and both
    crossings are located on either side of it, in arclength order."""
    fixed = [] if sign > 0 else [2.0]

    def spectrum(s: float) -> list[float]:
        return [*fixed, sign * (s - 0.6) * (s - 1.4), -5.0]

    marked, _ = locate_in_one_step(monkeypatch, spectrum, lambda s: s, lambda s: 1.0)
    window = len(fixed) + (0 if sign > 0 else 1)  # the count at the probe
    assert [m[0] for m in marked] == ["branch", "regular", "branch"]
    (_, first, _, m1), (_, probe, _, count), (_, second, _, m2) = marked
    assert (first, second) == (pytest.approx(0.6, abs=2e-6), pytest.approx(1.4, abs=2e-6))
    assert (probe, count, m1, m2) == (pytest.approx(1.0), window, 1, 1)


def test_a_located_point_leaves_its_crossing_modes_out_of_its_count():
    """At a located branch point the crossing pair sits at zero to the location's accuracy
    (+4.9e-11 at the R = 40 h ring state's gain of stability, above its residual): the
    count there leaves the pair out, and keeps the modes that are unstable beyond it, also
    where a multiplicity of 4 (a crossing beyond the computed spectrum) reaches them."""
    from sandbox.steady import continuation as cont
    from sandbox.steady.stability import Stability

    values = np.array([3e-5, 3e-5, 4.9e-11, 4.9e-11, 1e-12, -1e-5])
    found = Stability(
        eigenvalues=values.astype(complex),
        residuals=np.full(len(values), 1e-11),
        eigenvectors=np.zeros((len(values), 1)),
        symmetry=np.array([False, False, False, False, True, False]),
        scale=0.036,
    )
    found.unstable_modes = int(np.sum(found.counted()))
    assert found.unstable_modes == 4
    cont._count_without_crossing(found, 2)
    assert found.unstable_modes == 2
    # a crossing beyond the computed spectrum: the modes nearest zero are not its own
    found.unstable_modes = 4
    cont._count_without_crossing(found, 4)
    assert found.unstable_modes == 2


def test_a_window_the_first_probe_misses_is_found_by_a_second(monkeypatch):
    """λ(s) = (s − 0.05)(s − 0.25)(1 + 4s²): a narrow window near the step's start, as at
    R = 80 h on 576 × 288. The cubic through the step's ends turns at s = 0.684, where λ
    is +0.79 (the window missed); the cubic of the half 0 … 0.684 turns at s = 0.230,
    inside the window. Both crossings are located, the two probes kept, in order."""

    def spectrum(s: float) -> list[float]:
        return [(s - 0.05) * (s - 0.25) * (1 + 4 * s * s), -5.0]

    marked, _ = locate_in_one_step(monkeypatch, spectrum, lambda s: s, lambda s: 1.0)
    kinds = [m[0] for m in marked]
    assert kinds == ["branch", "regular", "branch", "regular"]
    (_, first, _, _), (_, inner, _, count), (_, second, _, _), (_, outer, _, _) = marked
    assert (first, second) == (pytest.approx(0.05, abs=2e-6), pytest.approx(0.25, abs=2e-6))
    assert inner == pytest.approx(0.230, abs=2e-3) and count == 0
    assert outer == pytest.approx(0.684, abs=2e-3)


@pytest.mark.parametrize(
    ("dip", "probed"),
    [(lambda s: (s - 1) ** 2 + 1, False), (lambda s: (s - 1) ** 2 + 0.2, True)],
    ids=["clear of zero", "within a quarter of its ends"],
)
def test_a_step_is_probed_only_where_an_eigenvalue_turns_towards_zero(monkeypatch, dip, probed):
    """An eigenvalue that dips inside a step but stays positive: at its least half its
    ends' value (2 → 1 → 2), the step costs no trial; within a quarter of it (1.2 → 0.2 →
    1.2), one probe, kept as a regular point, and nothing is marked."""
    marked, trials = locate_in_one_step(
        monkeypatch, lambda s: [dip(s), -5.0], lambda s: s, lambda s: 1.0
    )
    assert marked == ([("regular", pytest.approx(1.0), pytest.approx(1.0), 1)] if probed else [])
    assert trials == int(probed)


def test_a_fold_beyond_the_computed_spectrum_adds_no_branch_point(monkeypatch):
    """A fold (p = 1 − (s − 1)², at s = 1) in a step where every computed eigenvalue is
    unstable at both ends and at the fold (the R = 60 h hexagons' unstable branch, 8 of
    8): the fold's own mode lies beyond the computed spectrum, the count does not change,
    and the fold alone is marked, in two trials (the quadratic of dp/ds is exact), with
    no search for a branch point (one ran to the step's start before: 12 trials)."""
    marked, trials = locate_in_one_step(
        monkeypatch,
        lambda s: [3.0, 2.0, 1.0 + 0.1 * s, 0.5 + 0.05 * s],
        lambda s: 1 - (s - 1) ** 2,
        lambda s: -2 * (s - 1),
    )
    assert [(m[0], m[1]) for m in marked] == [("fold", pytest.approx(1.0))]
    assert trials <= 2


def test_a_fold_and_branch_points_in_one_step_are_located_apart(monkeypatch):
    """A synthetic branch p(s) = 1 − (s − 1)² with eigenvalues s − 1/2 (twice), s − 1 (the
    fold's own mode) and −5: one step from s = 0 (stable) to s = 2 (3 unstable) holds a
    branch point of two modes at s = 1/2 (p = 3/4, where the stable stretch ends) and the
    fold at s = 1 (p = 1). Both are located and marked in arclength order; the fold's own
    mode, which turns unstable at the fold, is not taken for a third branch point."""
    marked, _ = locate_in_one_step(
        monkeypatch,
        lambda s: [s - 0.5, s - 0.5, s - 1.0, -5.0],
        lambda s: 1 - (s - 1) ** 2,
        lambda s: -2 * (s - 1),
    )
    assert [m[0] for m in marked] == ["branch", "fold"]
    (_, s_branch, p_branch, multiplicity), (_, s_fold, p_fold, _) = marked
    assert (s_branch, p_branch, multiplicity) == (pytest.approx(0.5), pytest.approx(0.75), 2)
    assert (s_fold, p_fold) == (pytest.approx(1.0), pytest.approx(1.0))


@pytest.mark.slow
def test_continue_exits_3_when_newton_finds_no_state_at_the_start(tmp_path, capsys):
    import yaml

    raw = sphere_scene(tmp_path, eigenvalues=0)
    raw["initial"] = {"kind": "random", "amplitude": 5.0, "seed": 3}  # far from any state
    scene = tmp_path / "branch.yaml"
    scene.write_text(yaml.safe_dump(raw))
    assert main(["continue", str(scene)]) == 3
    error = capsys.readouterr().err
    assert "Newton found no steady state at a = 1.02" in error
    assert "(Newton " in error or "(pseudo-transient" in error or "(the " in error  # why


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"key": "model.equation"}, "continuation.key: 'model.equation' is not valid"),
        ({"key": "model.coefficients.zeta"}, "unknown key"),
        ({"start": "high"}, "continuation.start: 'high' must be a finite number"),
        ({"stop": 1.02}, "continuation.stop: 1.02 equals start"),
        ({"step": -0.1}, "continuation.step: -0.1 must be > 0"),
        ({"max_points": 10**6}, "continuation.max_points: 1000000 must be an integer"),
        ({"eigenvalues": 2.5}, "continuation.eigenvalues: 2.5 must be an integer"),
        ({"direction": "up"}, "continuation.direction: 'up' must be one of"),
        ({"direction": "increasing"}, "leaves [start, stop] at once"),
        ({"max_step": 0.001}, "continuation.max_step: 0.001 is smaller than step"),
        ({"tol": 0.5}, "continuation.tol: 0.5 must be < 0.01"),
    ],
)
def test_continuation_section_problems_name_the_key_and_the_remedy(tmp_path, change, message):
    raw = sphere_scene(tmp_path)
    raw["continuation"].update(change)
    with pytest.raises(SceneError) as err:
        validate(raw, "scene.yaml", steady=True)
    assert message in str(err.value)


def test_continuation_start_sets_the_model_and_conflicts_are_named(tmp_path):
    raw = sphere_scene(tmp_path)
    scene = validate(raw, "scene.yaml", steady=True)
    assert scene["model"]["coefficients"]["a"] == 1.02
    assert scene.checked.branch.direction == -1
    raw["model"]["coefficients"]["a"] = 0.5
    with pytest.raises(SceneError, match=r"differs from continuation.start 1\.02"):
        validate(raw, "scene.yaml", steady=True)


def test_run_refuses_a_branch_scene_and_steady_needs_no_time(tmp_path, capsys):
    import yaml

    scene = tmp_path / "branch.yaml"
    scene.write_text(yaml.safe_dump(sphere_scene(tmp_path)))
    assert main(["run", str(scene)]) == 2
    assert "sandbox continue" in capsys.readouterr().err
    raw = sphere_scene(tmp_path)
    del raw["continuation"]
    raw["model"]["coefficients"]["a"] = 1.1
    validate(raw, "scene.yaml", steady=True)  # no time.t_end needed for a steady state
    with pytest.raises(SceneError, match=r"time\.t_end: required"):
        validate(raw, "scene.yaml")


def test_deflation_finds_a_state_newton_alone_does_not():
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    model = sh_model(0.1)
    guess = SurfaceScalarField(grid, hexagons(grid, 0.3))
    known = solve(model, guess)  # plain Newton: the (up-)hexagons
    flat = SurfaceScalarField(grid, np.zeros(grid.shape))
    found = distinct_solutions(model, [guess], known=[known.u, flat], max_iterations=60)
    assert len(found) == 1
    other = found[0]
    assert other.residual <= 1e-10
    for state in (known.u, flat):
        assert not np.allclose(invariants(model, other.u), invariants(model, state), rtol=1e-3)


def test_validate_describes_a_branch_scene(capsys):
    scene = Path(__file__).resolve().parents[1] / "experiments" / "sh_hexagon_branch.yaml"
    assert main(["validate", str(scene)]) == 0
    out = capsys.readouterr().out
    assert "a branch (sandbox continue) in model.coefficients.a from 0.97 to 1.02" in out
    assert "at most 40 points, 6 eigenvalues per point" in out
    assert "t_end" not in out and "frames" not in out


@pytest.mark.slow
def test_the_shipped_hexagon_branch_folds_at_the_amplitude_equations_value(tmp_path, capsys):
    import pandas as pd

    scene = Path(__file__).resolve().parents[1] / "experiments" / "sh_hexagon_branch.yaml"
    output = tmp_path / "sh.nc"
    assert main(["continue", str(scene), "-o", str(output)]) == 0
    assert main(["report", str(output)]) == 0
    special = pd.read_csv(tmp_path / "sh.branch.special.csv")
    fold = special[special["kind"] == "fold"]["a"].to_numpy()
    assert len(fold) == 1
    assert abs((1 - fold[0]) / (-(G**2) / 15) - 1) < 0.1  # epsilon = 1 - a
    crossing = special[special["kind"] == "branch"]
    assert len(crossing) == 1 and abs(crossing["a"].iloc[0] - 1) < 1e-3
    assert crossing["multiplicity"].iloc[0] == 2
    assert "Fold at a = " in capsys.readouterr().out


def _stability_change(g: float, start: np.ndarray, first: float, last: float, step: float):
    """SH's branch (u² coefficient g) from the state ``start(grid)`` at ε = first."""
    grid = geometries.Plane(LX, LY).make_grid((32, 20))
    family = Family(lambda epsilon: sh_model(epsilon, g), grid, "epsilon")
    branch = trace(family, start(grid), first, last, step, max_points=40, eigenvalues=8)
    return branch


@pytest.mark.slow
def test_stripes_and_hexagons_exchange_stability_at_the_amplitude_equations_values():
    """Amplitude equations of SH with u² coefficient g (cubic self 3, cross 6, quadratic
    2g; Cross & Hohenberg 1993): stripes are stable above ε_R = 4g²/3, hexagons unstable
    above ε_B = 16g²/3, both to the mixed modes of the hexagon cell (two eigenvalues:
    the stripe's two oblique modes, the hexagon's two amplitude differences). At g = 0.05
    the continuation finds ε_R −1.7 % and ε_B +2.2 % off (at g = 0.1: −6.6 %, +10.5 %):
    the reduction holds to O(g²) relative."""
    g = 0.05
    eps_r, eps_b = 4 * g**2 / 3, 16 * g**2 / 3

    def stripes(grid):
        x, _ = grid.coordinate_arrays
        return 2 * math.sqrt(2 * eps_r / 3) * np.cos(x)  # u = 2A cos x, 3A² = ε at 2ε_R

    def hexagon_start(grid):
        amplitude = (2 * g + math.sqrt(4 * g**2 + 90 * eps_b)) / 30  # at ε = 1.5 ε_B
        return hexagons(grid, 2 * amplitude)

    for start, threshold, unstable_above in ((stripes, eps_r, 0), (hexagon_start, eps_b, 2)):
        first, last = (2, 0.5) if start is stripes else (1.5, 0.5)
        step = 0.15 if start is stripes else 0.05
        branch = _stability_change(g, start, first * threshold, last * threshold, step * threshold)
        (change,) = [s for s in branch.special if s.kind == "branch"]
        assert abs(change.parameter / threshold - 1) < 0.05
        assert change.multiplicity == 2 and change.exact
        for point in branch.points:  # 2 unstable modes on one side, none on the other
            if abs(point.parameter - change.parameter) > 1e-9:
                above = point.parameter > change.parameter
                assert point.unstable_modes == (unstable_above if above else 2 - unstable_above)


@pytest.mark.slow
def test_table1_sphere_loses_stability_at_the_linear_onset_in_sigma_e(tmp_path, capsys):
    """R = 20 h, Table I: the flat state's branch in Σe meets the degree of the linear
    theory (the largest −γ0λ_l − γ2λ_l² against a(Σe), λ_l = l(l+1)/R²: l = 15 at
    Σe = −0.11296) with its 2l + 1 = 31 eigenvalues together, counted at the located point;
    past it the next degree turns unstable within the same step (36 unstable of the 36
    computed at the step's end): located too, at its own onset, its multiplicity a lower
    bound (5 of its 2l' + 1 computed). The page puts the seed's edges beside the branch."""
    import yaml

    from sandbox import theory

    radius, material = 20.0, {"kappa": 0.05, "eta": 0.329, "nu": 0.5, "c1": 0.0188}
    t0, t1 = (theory.table1(**material, sigma_e=s) for s in (0.0, 1.0))
    lam = np.arange(60) * (np.arange(60) + 1) / radius**2
    rates = -t0["gamma0"] * lam - t0["gamma2"] * lam**2
    degree = int(np.argmax(rates))
    onset = (rates[degree] - t0["a"]) / (t1["a"] - t0["a"])
    assert degree == 15 and abs(onset + 0.11296) < 1e-4
    raw = {
        "geometry": {"kind": "sphere", "radius": radius},
        "grid": {"shape": [64, 32], "method": "spectral", "resolution_check": False},
        "model": {"equation": "eq43", "material": {**material, "sigma_e": -0.2}},
        "initial": {"kind": "expression", "expression": "0"},
        "continuation": {
            "key": "model.material.sigma_e",
            "start": -0.2,
            "stop": -0.05,
            "step": 0.08,
            "eigenvalues": 36,
        },
        "output": {"path": str(tmp_path / "flat.nc")},
    }
    scene = tmp_path / "flat.yaml"
    scene.write_text(yaml.safe_dump(raw))
    assert main(["continue", str(scene)]) == 0
    following = int(np.argsort(rates)[-2])
    second = (rates[following] - t0["a"]) / (t1["a"] - t0["a"])
    with netCDF4.Dataset(tmp_path / "flat.nc") as ds:
        i, j = np.flatnonzero(ds["special_point"][:] == 2)
        assert abs(float(ds["parameter"][i]) - onset) < 1e-8  # J = L is affine in Σe
        assert int(ds["multiplicity_point"][i]) == 2 * degree + 1
        assert int(ds["multiplicity_exact_point"][i]) == 1
        assert abs(float(ds["parameter"][j]) - second) < 1e-8
        assert int(ds["multiplicity_point"][j]) == 36 - (2 * degree + 1)
        assert int(ds["multiplicity_exact_point"][j]) == 0
    assert main(["report", str(tmp_path / "flat.nc")]) == 0
    page = capsys.readouterr().out
    assert "31 real eigenvalue(s) cross zero" in page
    rho_kappa2 = material["kappa"] ** 2 / material["c1"] ** 2
    assert f"predicted Eq. (76) {-rho_kappa2 / 20:.4g} (-0.05 ρκ²)" in page


@pytest.mark.slow
def test_a_branch_starts_from_a_guess_outside_the_correctors_basin():
    """A random start coarsening at t = 60 on an R = 8 sphere (SH, ε = 0.1, g = 1): the
    fixed-parameter corrector cannot start the branch from it, Newton with pseudo-time
    steps (sandbox.steady.newton) can; the branch then goes on as usual."""
    grid = geometries.Sphere(8.0).make_grid((64, 32))
    model = sh_model(0.1, 1.0)
    rng = np.random.default_rng(0)
    start = SurfaceScalarField(grid, 0.01 * rng.standard_normal(grid.shape))
    guess = model.solve(start, t_range=60, dt=0.5, solver="etdrk4", tracker=None)
    family = Family(lambda epsilon: sh_model(epsilon, 1.0), grid, "epsilon")
    branch = trace(family, guess.data, 0.1, 0.0, 0.01, max_points=3, eigenvalues=0, tol=1e-8)
    assert len(branch.points) == 3
    first = branch.points[0]
    assert first.parameter == 0.1 and first.residual <= 1e-8
    assert np.max(np.abs(first.u)) > 0.5  # the pattern, not the flat state


def test_a_crossing_cluster_cut_by_the_computed_spectrum_counts_itself_as_a_lower_bound():
    """The R = 60 h hexagons' second branch point (Σe = −0.102465, 8 eigenvalues): 3
    unstable, 3 symmetry modes, and the crossing pair at −8e-8 last in the spectrum, while
    the step's count rose by 5 (to the 8 of 8 computed at the fold). The pair may be cut
    by the spectrum's end: multiplicity 2, not exact (the other crossings lie beyond the
    computed spectrum), not the change of 5; with a stable eigenvalue after it, 2, exact."""
    from types import SimpleNamespace

    from sandbox.steady.continuation import _multiplicity

    def located(values, symmetry):
        found = SimpleNamespace(
            eigenvalues=np.array(values, dtype=complex),
            symmetry=np.array(symmetry, dtype=bool),
            scale=1.0,
            complete=True,
        )
        return SimpleNamespace(stability=found)

    low = SimpleNamespace(stability=SimpleNamespace(complete=True))
    high = SimpleNamespace(stability=SimpleNamespace(complete=False))  # 8 of 8 unstable
    values = [1.24e-5] * 3 + [0.0] * 3 + [-7.96e-8, -8.52e-8]
    cut = located(values, [False] * 3 + [True] * 3 + [False] * 2)
    crossing = complex(-7.96e-8)
    assert _multiplicity("branch", cut, crossing, (0, 5), (low, high)) == (2, False)
    whole = located([*values, -2.2e-5], [False] * 3 + [True] * 3 + [False] * 3)
    assert _multiplicity("branch", whole, crossing, (0, 5), (low, high)) == (2, True)


@pytest.mark.slow
def test_a_branch_filled_by_a_located_point_says_max_points_was_reached(tmp_path):
    """max_points = 3 on the small sphere's trivial branch: a = 1.02, 1.00 and the
    branch point located before 0.98 fill it; the file says why the branch ended (it
    said nothing, as if the run had been cut off)."""
    import yaml

    scene = tmp_path / "branch.yaml"
    scene.write_text(yaml.safe_dump(sphere_scene(tmp_path, eigenvalues=10, max_points=3)))
    assert main(["continue", str(scene)]) == 0
    with netCDF4.Dataset(tmp_path / "branch.nc") as ds:
        assert list(ds["special_point"][:]) == [0, 0, 2]
        assert ds.ended == "max_points = 3 reached"
