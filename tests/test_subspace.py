"""The axisymmetric subspace of the steady-state solves (sandbox.steady.subspace).

The ring state of a small sphere (R = 6, 48 × 24, standard SH with a quadratic term:
γ0 = −2, γ2 = 1, a = 0.9, b = −1, c = 1) is an axisymmetric steady state that is unstable
to modes m ≠ 0 (its 4 leading eigenvalues > 0, in ± m pairs). Newton restricted to the
θ1-independent fields finds it exactly axisymmetric from a guess with an m = 3 part, where
full-space Newton from the same guess ends on a non-axisymmetric state; its stability is
the full space's.
"""

from __future__ import annotations

import warnings

import netCDF4
import numpy as np
import pytest
import yaml
from conftest import run_cli
from test_continuation import exact_onset, sphere_scene

from geometries.fields import SurfaceScalarField
from sandbox.cli import main
from sandbox.config import load_scene
from sandbox.plan import make_plan
from sandbox.steady.continuation import Family, switch_tangent, trace
from sandbox.steady.newton import solve
from sandbox.steady.stability import stability
from sandbox.steady.subspace import Subspace, SubspaceError, subspace_of
from sandbox.steady.system import SteadySystem

RING = {"gamma0": -2.0, "gamma2": 1.0, "a": 0.9, "b": -1.0, "c": 1.0}
RING_SCENE = {
    "geometry": {"kind": "sphere", "radius": 6.0},
    "grid": {"shape": [48, 24], "method": "spectral"},
    "model": {"equation": "eq43", "coefficients": RING},
    "initial": {"kind": "stripes", "noise": 0, "amplitude": 0.3},
}
PLANE_SCENE = {
    "geometry": {"kind": "plane", "Lx": 12.0, "Ly": 12.0},
    "grid": {"shape": [16, 16]},
    "model": {"equation": "eq43", "coefficients": RING},
    "initial": {"kind": "random", "amplitude": 0.1},
}


def _plan(tmp_path, scene: dict):
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    return make_plan(load_scene(str(path), [], steady=True))


@pytest.fixture(scope="module")
def ring_plan(tmp_path_factory):
    """The R = 6 sphere with the noise-free stripes (rings) as its initial state."""
    return _plan(tmp_path_factory.mktemp("ring"), RING_SCENE)


def theta1_dependence(u) -> float:
    """max over θ2 of the spread of u over θ1, relative to max |u|."""
    u = np.asarray(u, dtype=float)
    return float(np.ptp(u, axis=0).max() / np.abs(u).max())


def full_residual(system: SteadySystem, u) -> float:
    """‖F(u)‖/‖u‖ of the full, unrestricted F."""
    return system.norm(system.rate(u)) / system.norm(u)


def test_restrict_is_the_theta1_mean_and_an_orthogonal_projection(ring_plan):
    grid = ring_plan.grid
    phi, theta = grid.coordinate_arrays
    axisymmetric = np.cos(theta) + np.sin(theta) ** 2
    u = axisymmetric + np.cos(phi) * np.sin(theta) + np.sin(5 * phi) * np.cos(theta) ** 2
    space = subspace_of(grid, "axisymmetric")
    restricted = space.restrict(u)
    assert np.max(np.abs(restricted - axisymmetric)) < 1e-14  # exactly the m = 0 part
    assert np.ptp(restricted, axis=0).max() == 0.0  # independent of θ1 to the last bit
    assert np.array_equal(space.restrict(restricted), restricted)  # a projection
    system = SteadySystem(ring_plan.model, grid)
    other = np.sin(3 * phi + theta) * np.cos(theta)  # ⟨u − Πu, Πv⟩ = 0: area-orthogonal
    assert abs(system.inner(u - restricted, space.restrict(other))) < 1e-13
    assert space.departure(axisymmetric) < 1e-15 < space.departure(u)


def test_restricted_newton_finds_the_ring_state_where_full_newton_leaves_it(ring_plan):
    phi, theta = ring_plan.grid.coordinate_arrays
    guess = ring_plan.state.data + 0.1 * np.cos(3 * phi) * np.sin(theta) ** 3
    start = SurfaceScalarField(ring_plan.grid, guess)
    with pytest.warns(UserWarning, match=r"'axisymmetric': the initial state is not in it"):
        ring = solve(ring_plan.model, start, subspace="axisymmetric")
    u = np.asarray(ring.u.data)
    assert theta1_dependence(u) == 0.0
    assert ring.residual <= 1e-10
    assert full_residual(ring.system, u) <= 1e-10  # a zero of the full F, not only of Π F
    assert 1.2 < np.abs(u).max() < 1.3  # the rings, not the flat state
    assert ring.symmetries == [] and ring.subspace == "axisymmetric"
    # full-space Newton from the same guess ends on another steady state, off X₀
    other = solve(ring_plan.model, start)
    assert other.residual <= 1e-10
    assert theta1_dependence(other.u.data) > 0.5
    assert "L_z" in other.symmetries
    # the ring state's stability is the full space's: non-axisymmetric unstable modes
    found = stability(ring_plan.model, ring.u, 4, system=ring.system)
    assert found.unstable_modes == 4 and not found.complete
    assert all(theta1_dependence(np.real(v)) > 0.5 for v in found.eigenvectors)


def test_restricted_iterates_stay_axisymmetric_from_an_axisymmetric_guess(ring_plan):
    assert theta1_dependence(ring_plan.state.data) < 1e-14
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an axisymmetric guess: no warning
        ring = solve(ring_plan.model, ring_plan.state, subspace="axisymmetric")
    assert theta1_dependence(ring.u.data) <= 1e-12
    assert ring.residual <= 1e-10


def test_unknown_subspaces_and_surfaces_without_the_rotation_are_refused(ring_plan, tmp_path):
    with pytest.raises(SubspaceError, match=r"'helical' is not a subspace; valid: \['axisym"):
        solve(ring_plan.model, ring_plan.state, subspace="helical")
    plane = _plan(tmp_path, PLANE_SCENE)
    with pytest.raises(SubspaceError, match=r"geometry 'plane' has none"):
        solve(plane.model, plane.state, subspace="axisymmetric")
    with pytest.raises(SubspaceError, match=r"geometry 'plane' has none"):
        Family(lambda p: plane.model, plane.grid, subspace="axisymmetric")
    assert subspace_of(ring_plan.grid, None) is None
    assert subspace_of(ring_plan.grid, "axisymmetric") == Subspace("axisymmetric")


@pytest.mark.slow  # 10 s on 2 loaded cores: the eigenvalues of 3 unstable ring states
def test_a_branch_in_the_subspace_has_axisymmetric_points_and_full_space_stability(ring_plan):
    from sandbox.steady.branch_file import family_of

    ring = solve(ring_plan.model, ring_plan.state, subspace="axisymmetric")
    family = family_of(ring_plan, "model.coefficients.a", "axisymmetric")
    branch = trace(family, ring.u.data, 0.9, 0.8, 0.02, max_points=3, eigenvalues=4, direction=-1)
    assert len(branch.points) == 3
    for point in branch.points:
        assert theta1_dependence(point.u) == 0.0
        assert theta1_dependence(point.tangent[0]) == 0.0
        assert point.residual <= 1e-10
        assert full_residual(family.system(point.parameter), point.u) <= 1e-10
        # counted in the full space: the m ≠ 0 modes are unstable (X₀ alone has none)
        assert point.unstable_modes == 4
    # a critical eigenvector with no m = 0 part cannot switch within the subspace
    with pytest.raises(ValueError, match="has no part in the subspace 'axisymmetric'"):
        switch_tangent(family, branch.points[-1])


@pytest.fixture(scope="module")
def axisymmetric_branch(tmp_path_factory):
    """The trivial branch of test_continuation's small sphere across its onset, in the
    axisymmetric subspace, by ``sandbox continue``."""
    folder = tmp_path_factory.mktemp("axisymmetric_branch")
    scene = folder / "branch.yaml"
    scene.write_text(yaml.safe_dump(sphere_scene(folder, eigenvalues=10, subspace="axisymmetric")))
    assert main(["continue", str(scene)]) == 0
    return folder / "branch.nc"


def test_the_trivial_branch_in_the_subspace_counts_its_2l_plus_1_modes(axisymmetric_branch):
    """In X₀ only the m = 0 mode of the onset degree crosses; the full-space count of the
    branch points is 2l + 1 all the same."""
    a_c, degree = exact_onset(3.5, 12)
    with netCDF4.Dataset(axisymmetric_branch) as ds:
        located = np.flatnonzero(ds["special_point"][:] == 2)
        assert len(located) == 1
        i = int(located[0])
        assert abs(float(ds["parameter"][i]) - a_c) < 1e-8
        assert int(ds["multiplicity_point"][i]) == 2 * degree + 1
        parameter = np.asarray(ds["parameter"][:])
        unstable = np.asarray(ds["unstable_modes_point"][:])
        assert np.all(unstable[parameter < a_c - 1e-6] == 2 * degree + 1)
        assert yaml.safe_load(ds.config)["continuation"]["subspace"] == "axisymmetric"


@pytest.mark.parametrize(
    ("geometry", "subspace", "message"),
    [
        (
            {"kind": "sphere", "radius": 3.5},
            "helical",
            "continuation.subspace: 'helical' is not a subspace; valid: ['axisymmetric']",
        ),
        (
            {"kind": "sphere", "radius": 3.5},
            3,
            "continuation.subspace: 3 is not a subspace; valid: ['axisymmetric']",
        ),
        (
            {"kind": "ellipsoid", "a": 4.0, "b": 3.5, "c": 3.0},
            "axisymmetric",
            "continuation.subspace: 'axisymmetric' needs a surface with the rotation",
        ),
    ],
)
def test_continuation_subspace_bad_inputs_exit_2(tmp_path, capsys, geometry, subspace, message):
    scene = sphere_scene(tmp_path, subspace=subspace)
    scene["geometry"] = geometry
    path = tmp_path / "branch.yaml"
    path.write_text(yaml.safe_dump(scene))
    assert main(["continue", str(path)]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "branch.nc").exists()


def test_the_torus_and_a_surface_of_revolution_have_the_subspace(tmp_path):
    for method, geometry in (
        ("spectral", {"kind": "torus", "R1": 6.0, "R2": 2.0}),
        (
            "fd",
            {
                "kind": "surface_of_revolution",
                "r": "a*sin(theta2)",
                "z": "c*cos(theta2)",
                "constants": {"a": 4.0, "c": 6.0},
            },
        ),
    ):
        grid = {"shape": [48, 32], "method": method, "resolution_check": False}
        scene = {**PLANE_SCENE, "geometry": geometry, "grid": grid}
        plan = _plan(tmp_path, scene)
        space = subspace_of(plan.grid, "axisymmetric")
        restricted = space.restrict(plan.state.data)
        assert np.ptp(restricted, axis=0).max() == 0.0
        assert space.departure(plan.state.data) > 0.1


def test_steady_subspace_flag(tmp_path, capsys):
    path = tmp_path / "plane.yaml"
    path.write_text(yaml.safe_dump(PLANE_SCENE))
    output = tmp_path / "plane_steady.nc"
    assert main(["steady", str(path), "--subspace", "axisymmetric", "-o", str(output)]) == 2
    assert "--subspace: 'axisymmetric' needs a surface with the rotation" in capsys.readouterr().err
    assert not output.exists()
    done = run_cli("steady", str(path), "--subspace", "helical")
    assert done.returncode == 2 and "invalid choice: 'helical'" in done.stderr
    sphere = tmp_path / "ring.yaml"
    sphere.write_text(yaml.safe_dump(RING_SCENE))
    output = tmp_path / "ring_steady.nc"
    command = ["steady", str(sphere), "--subspace", "axisymmetric", "-o", str(output)]
    assert main([*command, "--eigenvalues", "0"]) == 0
    with netCDF4.Dataset(output) as ds:
        assert ds.subspace == "axisymmetric"
        assert theta1_dependence(ds["u"][0]) == 0.0
        assert 1.2 < np.abs(ds["u"][0]).max() < 1.3
        assert float(ds["residual"][-1]) <= 1e-10


def test_validate_describes_the_subspace(tmp_path, capsys):
    path = tmp_path / "branch.yaml"
    path.write_text(yaml.safe_dump(sphere_scene(tmp_path, subspace="axisymmetric")))
    assert main(["validate", str(path)]) == 0
    assert "8 eigenvalues per point, in the axisymmetric subspace" in capsys.readouterr().out
