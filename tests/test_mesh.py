"""The ``mesh`` geometry (issue 23 item 3): triangulated surfaces read with meshio, the
cotangent Laplace–Beltrami operator of robust-laplacian, libigl's principal curvatures,
Eq. (43) through the implicit Krylov path, checked against the spectral sphere and the
torus plugin on meshes made here (icospheres by subdivision, tori by a parametric
triangulation: geometries.mesh_samples) in tmp_path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.linalg
from conftest import run_cli
from scipy.special import sph_harm_y

import geometries
from geometries.fields import SurfaceScalarField
from geometries.mesh import Mesh, MeshError
from geometries.mesh_grid import MeshOperators
from geometries.mesh_samples import icosphere, torus_triangulation, write_surface
from sandbox.models.eq43 import SphereWrinklingPDE
from sandbox.solvers.krylov import KrylovSolve
from sandbox.solvers.linear import laplacian_basis

pytest.importorskip("robust_laplacian")
pytest.importorskip("igl")

LINEAR = {"gamma0": -0.08, "gamma2": 1 / 12, "a": 0.0151}
"""L = γ0Δ − γ2Δ² − a of the quickstart scene (b = c = Γ = 0: a linear run)."""


def sphere_mesh(tmp_path, radius=20.0, level=4, suffix="ply") -> Mesh:
    path = tmp_path / f"icosphere_{level}.{suffix}"
    write_surface(path, *icosphere(radius, level))
    return Mesh(path)


def torus_mesh(tmp_path, n1=96, n2=48, R1=20.0, R2=8.0) -> Mesh:
    path = tmp_path / f"torus_{n1}x{n2}.obj"
    write_surface(path, *torus_triangulation(R1, R2, n1, n2))
    return Mesh(path)


def spherical_angles(points, radius):
    x, y, z = points.T
    return np.arctan2(y, x) % (2 * np.pi), np.arccos(np.clip(z / radius, -1, 1))


# --- reading and checking ---------------------------------------------------------------------
@pytest.mark.parametrize("suffix", ["obj", "ply", "stl", "vtk", "msh"])
def test_every_format_gives_the_same_closed_surface(tmp_path, suffix):
    points, triangles = icosphere(5.0, 2)
    mesh = sphere_mesh(tmp_path, 5.0, 2, suffix)
    assert mesh.points.shape == points.shape  # STL's per-triangle corners merged again
    assert mesh.triangles.shape == triangles.shape
    assert mesh.euler_characteristic == 2
    exact_area = 0.5 * np.linalg.norm(
        np.cross(points[triangles[:, 1]] - points[triangles[:, 0]],
                 points[triangles[:, 2]] - points[triangles[:, 0]]), axis=1
    ).sum()  # fmt: skip
    assert mesh.area() == pytest.approx(exact_area, rel=1e-6)  # float32 formats


def test_the_files_vertex_order_is_kept(tmp_path):
    points, triangles = icosphere(5.0, 2)
    mesh = sphere_mesh(tmp_path, 5.0, 2, "obj")
    np.testing.assert_allclose(mesh.points, points, rtol=1e-6)
    np.testing.assert_array_equal(mesh.triangles, triangles)


def test_an_inward_surface_is_turned_outward(tmp_path):
    points, triangles = icosphere(10.0, 3)
    path = tmp_path / "inward.obj"
    write_surface(path, points, triangles[:, ::-1])
    mesh = Mesh(path)
    np.testing.assert_array_equal(mesh.triangles, triangles)
    H = mesh.curvature_invariants()["H"]
    assert np.all(H < 0)  # outward normal: a sphere has H = −1/R


def _broken(kind):
    points, triangles = icosphere(10.0, 2)
    if kind == "hole":
        return points, triangles[1:], "holes: 3 boundary edge(s)"
    if kind == "non-manifold":  # a fin of two triangles on one edge: 4 triangles share it
        a, b = triangles[0, :2]
        fin = len(points)
        points = np.vstack([points, points[a] + points[b]])
        extra = np.array([[a, b, fin], [b, a, fin]])
        return points, np.vstack([triangles, extra]), "1 non-manifold edge(s)"
    if kind == "orientation":
        triangles = triangles.copy()
        triangles[5] = triangles[5, ::-1]
        return points, triangles, "inconsistent orientation: 3 edge(s)"
    if kind == "degenerate":
        triangles = triangles.copy()
        triangles[0, 1] = triangles[0, 0]
        return points, triangles, "triangle 0 repeats a vertex"
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["hole", "non-manifold", "orientation", "degenerate"])
def test_a_broken_surface_is_refused_naming_file_and_problem(tmp_path, kind):
    points, triangles, problem = _broken(kind)
    path = tmp_path / f"{kind}.obj"
    write_surface(path, points, triangles)
    with pytest.raises(MeshError) as error:
        Mesh(path)
    assert str(path) in str(error.value) and problem in str(error.value)


def test_quadrilaterals_and_missing_files_are_refused(tmp_path):
    import meshio

    path = tmp_path / "quads.vtk"
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    meshio.write(path, meshio.Mesh(square, [("quad", np.array([[0, 1, 2, 3]]))]))
    with pytest.raises(MeshError, match=r"\['quad'\] are not triangles"):
        Mesh(path)
    with pytest.raises(MeshError, match="mesh file not found"):
        Mesh(tmp_path / "absent.obj")


# --- operators ---------------------------------------------------------------------------
def test_laplacian_is_symmetric_in_the_mass_and_conserves(tmp_path):
    grid = sphere_mesh(tmp_path, 20.0, 3).make_grid()
    ops = grid.operators
    weighted = scipy.sparse.diags(ops.cell_volumes()) @ ops.laplace_matrix()
    assert abs(weighted - weighted.T).max() < 1e-12 * abs(weighted).max()
    f = np.random.default_rng(0).normal(size=grid.shape)
    assert abs(np.sum(ops.cell_volumes() * ops.laplace(f))) < 1e-10 * np.sum(np.abs(f))
    assert grid.volume == pytest.approx(sphere_mesh(tmp_path, 20.0, 3).area(), rel=1e-12)
    assert np.all(ops.gradient_squared(f) >= 0)


def test_laplacian_and_gradient_of_a_height_function(tmp_path):
    """u = z on the sphere of radius R: Δu = −2z/R², (∇u)² = 1 − z²/R²; both first order
    in the edge length pointwise (geometries.mesh_grid)."""
    radius, errors = 20.0, []
    for level in (4, 5):
        grid = sphere_mesh(tmp_path, radius, level).make_grid()
        z = grid.points[:, 2]
        laplace_error = np.abs(grid.operators.laplace(z) + 2 * z / radius**2).max()
        gradient_error = np.abs(grid.operators.gradient_squared(z) - (1 - (z / radius) ** 2)).max()
        errors.append((laplace_error * radius**2 / 2, gradient_error))
        integral = np.sum(grid.cell_volumes * grid.operators.gradient_squared(z))
        assert integral == pytest.approx(8 * np.pi * radius**2 / 3, rel=2e-3)
    errors = np.array(errors)
    # measured: Δz 7.6e-2, 3.8e-2 (relative to max |Δz|); (∇z)² 5.2e-3, 2.6e-3
    assert np.all(errors[0] < [0.1, 8e-3])
    assert np.all(errors[0] / errors[1] > 1.8)
    barycentric = MeshOperators(grid.geometry, mass="barycentric")  # not consistent pointwise
    assert np.abs(barycentric.laplace(z) + 2 * z / radius**2).max() * radius**2 / 2 > 0.1


def _mesh_eigenvalues(grid, count):
    """The ``count`` eigenvalues of Δ nearest 0. ARPACK is asked for 16 more, from a fixed
    start vector: asked for exactly l ≤ 5's 36 it may miss a copy of the split l = 5 cluster
    and return an l = 6 value in its place (seen in a fresh environment: l = 5 off by 32 %)."""
    ops = grid.operators
    mass = scipy.sparse.diags(ops.cell_volumes()).tocsc()
    start = np.random.default_rng(0).standard_normal(mass.shape[0])
    values = scipy.sparse.linalg.eigsh(
        ops.stiffness.tocsc(), k=count + 16, M=mass, sigma=-1e-6, which="LM", v0=start
    )[0]
    return np.sort(-values)[::-1][:count]  # eigenvalues of Δ, from 0 down


def test_low_spherical_harmonics_are_eigenmodes_to_second_order(tmp_path):
    """Eigenvalues of Δ on icospheres against the spectral sphere's −l(l+1)/R², l ≤ 5."""
    radius, degrees = 20.0, np.repeat(np.arange(6), 2 * np.arange(6) + 1)
    spectral = geometries.Sphere(radius).make_grid((32, 16)).operators.laplacian_eigenbasis()
    exact = np.unique(np.round(spectral.laplacian_eigenvalues, 12))[::-1][:6]  # l = 0..5
    errors = []
    for level in (3, 4):
        mu = _mesh_eigenvalues(sphere_mesh(tmp_path, radius, level).make_grid(), 36)
        errors.append([np.abs(mu[degrees == l] / exact[l] - 1).max() for l in range(1, 6)])
    errors = np.array(errors)
    # measured for l = 1..5: 4e-7, 5.7e-3, 1.6e-2, 2.6e-2, 4.4e-2 (level 3, 642 vertices);
    # 3e-8, 1.4e-3, 4.1e-3, 6.6e-3, 1.1e-2 (level 4, 2562); level 5 (10242): 2e-9, 3.6e-4,
    # 1.0e-3, 1.7e-3, 2.8e-3
    assert np.all(errors[0] < [1e-5, 8e-3, 2.2e-2, 3.5e-2, 6e-2])
    assert np.all(errors[0, 1:] / errors[1, 1:] > 3.5)


def test_torus_eigenvalues_match_the_torus_plugin(tmp_path):
    """The lowest 20 eigenvalues of Δ on a 96 × 48 torus mesh against the torus plugin's
    finite volumes on the 96 × 48 grid of the same points."""
    ops = geometries.Torus(20.0, 8.0).make_grid((96, 48), "fd").operators
    volumes = ops.cell_volumes().ravel()
    weak = scipy.sparse.diags(volumes) @ ops.laplace_matrix()
    plugin = scipy.sparse.linalg.eigsh(
        -0.5 * (weak + weak.T).tocsc(), k=20, M=scipy.sparse.diags(volumes).tocsc(),
        sigma=-1e-6, which="LM",
    )[0]  # fmt: skip
    exact = np.sort(-plugin)[::-1]
    mu = _mesh_eigenvalues(torus_mesh(tmp_path).make_grid(), 20)
    assert abs(mu[0]) < 1e-12 and abs(exact[0]) < 1e-12
    # measured: largest relative difference 1.7e-3 (the plugin's grid against its own
    # 192 x 96 refinement: 1.1e-3)
    assert np.abs(mu[1:] / exact[1:] - 1).max() < 4e-3
    # the linear growth rates of these modes, σ = γ0μ − γ2μ² − a: measured within 3.3e-6
    # (2.2e-4 of the largest |σ|)
    g0, g2, a = LINEAR["gamma0"], LINEAR["gamma2"], LINEAR["a"]
    sigma_mesh, sigma_plugin = (g0 * m - g2 * m**2 - a for m in (mu, exact))
    assert np.abs(sigma_mesh - sigma_plugin).max() < 1e-3 * np.abs(sigma_plugin).max()


# --- curvature ----------------------------------------------------------------------------
def test_curvature_on_icospheres_second_order(tmp_path):
    radius, errors = 20.0, []
    for level in (4, 5):
        invariants = sphere_mesh(tmp_path, radius, level).curvature_invariants()
        errors.append(
            (
                np.abs(invariants["H"] * radius + 1).max(),
                np.abs(invariants["K"] * radius**2 - 1).max(),
            )
        )
    errors = np.array(errors)
    # measured: H 5.9e-3, 1.5e-3; K 1.2e-2, 3.0e-3 (relative, 2562 and 10242 vertices)
    assert np.all(errors[0] < [8e-3, 1.5e-2])
    assert np.all(errors[0] / errors[1] > 3.5)


def test_curvature_on_a_torus_against_the_plugin(tmp_path):
    torus = geometries.Torus(20.0, 8.0)
    errors = []
    for n1, n2 in ((96, 48), (192, 96)):
        mesh = torus_mesh(tmp_path, n1, n2)
        x, y, z = mesh.points.T
        theta2 = np.arctan2(z, np.hypot(x, y) - 20.0)
        exact = torus.curvature_invariants(np.zeros_like(theta2), theta2)
        found = mesh.curvature_invariants()
        errors.append([np.abs(found[k] - exact[k]).max() / np.abs(exact[k]).max() for k in "HK"])
        b = mesh.curvature_tensors()["b_upper"]
        trace = np.trace(b, axis1=1, axis2=2)
        np.testing.assert_allclose(trace, 2 * found["H"], atol=1e-12)  # b^α_α = 2H
    errors = np.array(errors)
    # measured: H 1.3e-2, 3.3e-3; K 2.5e-2, 6.2e-3 (relative to max |H|, max |K|)
    assert np.all(errors[0] < [2e-2, 4e-2])
    assert np.all(errors[0] / errors[1] > 3.5)


# --- the implicit path -----------------------------------------------------------------------
def test_krylov_on_a_mesh_solves_as_a_direct_solve(tmp_path):
    grid = sphere_mesh(tmp_path, 20.0, 3).make_grid()
    basis = laplacian_basis(grid)
    assert basis.krylov is not None and basis.krylov.kind == "factorised"
    matrix = grid.operators.laplace_matrix()
    polynomial = (3.0 + 2 * 0.0151, 0.16, 2 / 12)
    c = np.random.default_rng(2).normal(size=grid.shape)
    operator = polynomial[0] * scipy.sparse.identity(grid.shape[0]) + polynomial[1] * matrix
    operator = operator + polynomial[2] * (matrix @ matrix)
    expected = scipy.sparse.linalg.spsolve(operator.tocsc(), c)
    solved = basis.solve(polynomial, c)
    assert np.abs(solved - expected).max() < 1e-6 * np.abs(expected).max()
    assert basis.krylov.last_iterations == 1  # the factor of this very polynomial
    nearby = (polynomial[0] * 1.05, *polynomial[1:])  # stabilized moves p0 by 5 %
    basis.solve(nearby, c)
    assert 1 <= basis.krylov.last_iterations <= 10  # the cached factor preconditions it
    with pytest.raises(ValueError, match="preconditioner='axisymmetric' needs a grid of"):
        KrylovSolve(matrix, grid.shape, grid.cell_volumes, 10.0, preconditioner="axisymmetric")


def _growth_rate(model, state, t_end):
    """Rate of ‖u‖ over the surface from a linear sbdf2 run (least squares of log ‖u‖)."""
    times, norms = [], []
    grid = state.grid
    for t in np.linspace(0, t_end, 6)[1:]:
        state = model.solve(state, t_range=(t - t_end / 5, t), dt=0.5, solver="sbdf2", tracker=None)
        times.append(t)
        norms.append(np.sqrt(np.sum(grid.cell_volumes * state.data**2)))
    return np.polyfit(times, np.log(norms), 1)[0]


@pytest.mark.slow  # 22-89 s each in the quick tier beside a niced sweep (load 14, 2 cores)
@pytest.mark.parametrize("degree", [2, 4, 6])
def test_growth_rates_of_spherical_harmonics_match_the_spectral_sphere(tmp_path, degree):
    radius = 20.0
    model = SphereWrinklingPDE(**LINEAR)
    mesh_grid = sphere_mesh(tmp_path, radius, 5).make_grid()
    spectral = geometries.Sphere(radius).make_grid((32, 16))
    rates = []
    for grid, (theta1, theta2) in (
        (mesh_grid, spherical_angles(mesh_grid.points, radius)),
        (spectral, spectral.coordinate_arrays),
    ):
        values = np.real(sph_harm_y(degree, 1, theta2, theta1))
        state = SurfaceScalarField(grid, np.broadcast_to(values, grid.shape).copy())
        rates.append(_growth_rate(model, state, 50.0))
    mu = -degree * (degree + 1) / radius**2
    exact = LINEAR["gamma0"] * mu - LINEAR["gamma2"] * mu**2 - LINEAR["a"]
    assert rates[1] == pytest.approx(exact, rel=5e-4)  # spectral: SBDF2's time error only
    # measured on 10242 vertices: relative differences 3e-5 (l = 2), 5.0e-4 (4), 3.0e-3 (6),
    # what the eigenvalue errors (3.6e-4, 1.7e-3, about 4e-3) give through dσ/dμ = γ0 − 2γ2μ
    assert rates[0] == pytest.approx(rates[1], rel=5e-3)


def test_an_eq43_run_on_a_mesh_lowers_the_energy_with_few_cg_iterations(tmp_path):
    grid = sphere_mesh(tmp_path, 20.0, 3).make_grid()
    model = SphereWrinklingPDE(
        gamma0=-0.08, gamma2=1 / 12, a=0.0151, b=8.8e-6, c=0.0095, Gamma1=0.009, Gamma2=1e-4
    )
    state = SurfaceScalarField(grid, 0.01 * np.random.default_rng(1).normal(size=grid.shape))
    energies = [model.energy(state)]
    for _ in range(4):
        state, info = model.solve(
            state, t_range=50, dt=1.0, solver="stabilized", tracker=None, ret_info=True
        )
        energies.append(model.energy(state))
        iterations = info["solver"]["krylov_iterations"] / info["solver"]["steps"]
        assert 1 <= iterations <= 6
    assert np.all(np.diff(energies) <= 0)


@pytest.mark.slow
def test_a_steady_hexagon_state_on_an_icosphere_matches_the_spectral_sphere(tmp_path):
    """Eq. (43) with the DESIGN coefficients (B = 0.33) on R = 20 h from the same smooth
    start (harmonics of l = l_c ± 2, seeded) to t = 6000: the icosphere of 10242 vertices
    (12 points per λc) against the spectral sphere 128 x 64. SBDF2's steady states do not
    depend on dt (u = u_n = u_{n-1} solves Lu + N(u) = 0), so dt = 5. Measured: amplitude
    2.2120 against 2.1794 (+1.5 %), ‖∂t u‖ 5.0e-5 and 4.7e-5; about 15 s and 6 s. (On the
    next icosphere, 40962 vertices: 2.1788, −0.02 %, in 48 s.)"""
    from sandbox.patterns import classify

    radius = 20.0
    model = SphereWrinklingPDE(
        gamma0=-0.08, gamma2=1 / 12, a=0.0151, b=8.8e-6, c=0.0095, Gamma1=0.009375, Gamma2=1.17e-4
    )
    critical = round(radius * np.sqrt(0.08 / (2 / 12)))  # l_c = k_c R = 14
    rng = np.random.default_rng(3)
    modes = [
        (l, m, rng.normal() + 1j * rng.normal())
        for l in range(critical - 2, critical + 3)
        for m in range(-l, l + 1)
    ]

    def start(theta1, theta2):
        return sum(np.real(c * sph_harm_y(l, m, theta2, theta1)) for l, m, c in modes)

    mesh_grid = sphere_mesh(tmp_path, radius, 5).make_grid()
    spectral = geometries.Sphere(radius).make_grid((128, 64))
    results = []
    for grid, angles in (
        (mesh_grid, spherical_angles(mesh_grid.points, radius)),
        (spectral, spectral.coordinate_arrays),
    ):
        values = np.broadcast_to(start(*angles), grid.shape)
        state = SurfaceScalarField(grid, 0.01 * values / np.abs(values).max())
        final = model.solve(state, t_range=6000, dt=5.0, solver="sbdf2", tracker=None)
        rate = model.evolution_rate(final).data
        rms = np.sqrt(np.sum(grid.cell_volumes * rate**2) / grid.volume)
        results.append((np.ptp(final.data), rms, final))
    (mesh_amplitude, mesh_rate, _), (amplitude, rate, final) = results
    assert classify(final.data, spectral).pattern == "hexagons"
    assert max(mesh_rate, rate) < 1e-4  # both near their steady state
    assert mesh_amplitude == pytest.approx(amplitude, rel=0.02)


# --- scenes: sandbox validate | run | export --------------------------------------------------
SCENE = """\
geometry: {{kind: mesh, path: {path}}}
model:
  equation: eq43
  coefficients: {{gamma0: -0.08, gamma2: 0.0833333, a: 0.0151, b: 8.8e-6, c: 0.0095,
                 Gamma1: 0.009375, Gamma2: 0.000117}}
initial: {{kind: random, amplitude: 0.01, seed: 1}}
solver: {{name: sbdf2, dt: 0.5}}
time: {{t_end: 4, save_every: 2}}
trackers: {{progress: false}}
output: {{path: out.nc}}
{extra}"""


def write_scene(folder, mesh_name: str, extra: str = "") -> Path:
    scene = folder / "scene.yaml"
    scene.write_text(SCENE.format(path=mesh_name, extra=extra))
    return scene


@pytest.mark.slow
def test_a_mesh_scene_runs_to_a_ugrid_file_that_xarray_opens_and_paraview_reads(tmp_path):
    import meshio
    import xarray as xr

    folder = tmp_path / "scenes"
    folder.mkdir()
    points, triangles = icosphere(7.0, 3)  # 642 vertices, mean edge 1.06 h: 8.6 points per λc
    write_surface(folder / "sphere.obj", points, triangles)
    write_scene(folder, "sphere.obj")  # the path is relative to the scene's folder
    run = run_cli("run", str(folder / "scene.yaml"), "-o", str(tmp_path / "out.nc"), cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "CG iterations per step" in run.stdout + run.stderr
    with xr.open_dataset(tmp_path / "out.nc") as ds:
        assert ds["u"].dims == ("time", "node") and ds.sizes["node"] == len(points)
        assert ds["mesh"].attrs["cf_role"] == "mesh_topology"
        assert ds["mesh"].attrs["face_node_connectivity"] == "mesh_face_nodes"
        np.testing.assert_allclose(ds["mesh_node_x"].values, points[:, 0], rtol=1e-6)
        np.testing.assert_array_equal(ds["mesh_face_nodes"].values, triangles)
        assert float(ds["node_area"].sum()) == pytest.approx(4 * np.pi * 49, rel=1e-2)
        assert np.all(ds["H"].values < 0) and ds["u"].sizes["time"] == 3
    export = run_cli("export", "--vtk", str(tmp_path / "out.nc"), "-o", "vtk", cwd=tmp_path)
    assert export.returncode == 0, export.stderr
    frame = meshio.read(tmp_path / "vtk" / "out_0002.vtu")
    assert frame.cells[0].type == "triangle" and len(frame.cells[0].data) == len(triangles)
    normals = frame.point_data["Normals"]
    assert np.all(np.einsum("ij,ij->i", normals, frame.points) > 0)  # outward


def _holed(folder):
    points, triangles = icosphere(7.0, 3)
    write_surface(folder / "holed.obj", points, triangles[1:])
    return "holed.obj", "", "the surface has holes: 3 boundary edge(s)"


def _coarse(folder):
    write_surface(folder / "coarse.obj", *icosphere(20.0, 3))  # mean edge 3 h
    return "coarse.obj", "", "the mesh is too coarse for the pattern: its mean edge length"


def _with_grid(folder):
    write_surface(folder / "sphere.obj", *icosphere(7.0, 3))
    return "sphere.obj", "grid: {shape: [64, 32]}\n", "is its own grid (the 642 vertices of"


def _missing(folder):
    return "absent.obj", "", "mesh file not found"


@pytest.mark.parametrize("case", [_holed, _coarse, _with_grid, _missing], ids=lambda c: c.__name__)
def test_a_bad_mesh_scene_exits_2_naming_file_and_problem_and_keeps_the_output(tmp_path, case):
    name, extra, problem = case(tmp_path)
    scene = write_scene(tmp_path, name, extra)
    kept = tmp_path / "out.nc"
    kept.write_bytes(b"an earlier result")
    result = run_cli("run", str(scene), "--overwrite", cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert problem in result.stderr and "Traceback" not in result.stderr
    assert str(tmp_path / name) in result.stderr or "grid:" in result.stderr
    assert kept.read_bytes() == b"an earlier result"


def test_a_mesh_run_stores_its_cg_iterations_per_frame(tmp_path):
    import xarray as xr

    from sandbox.experiment import run_scene
    from sandbox.plan import check_scene
    from sandbox.yamlio import read_yaml

    write_surface(tmp_path / "sphere.obj", *icosphere(7.0, 3))
    scene_path = write_scene(tmp_path, "sphere.obj")
    scene = check_scene(read_yaml(scene_path.read_text()), str(scene_path))
    summary = run_scene(scene, str(tmp_path / "out.nc"))
    with xr.open_dataset(tmp_path / "out.nc") as ds:
        stored = ds["krylov_iterations_per_step"].values
    assert np.isnan(stored[0]) and np.all(stored[1:] >= 1)  # the start: no step before
    assert summary["krylov_iterations_per_step"] == pytest.approx(np.mean(stored[1:]), rel=0.2)


def test_a_mesh_result_is_read_back_plotted_and_resumed(tmp_path):
    from sandbox.analysis import grid_of, open_result
    from sandbox.experiment import run_scene
    from sandbox.plan import check_scene
    from sandbox.plotting import plot_result
    from sandbox.yamlio import read_yaml

    write_surface(tmp_path / "sphere.obj", *icosphere(7.0, 3))
    scene_path = write_scene(tmp_path, "sphere.obj")
    raw = read_yaml(scene_path.read_text())
    out = str(tmp_path / "out.nc")
    run_scene(check_scene(raw, str(scene_path)), out)
    with open_result(out) as ds:
        grid = grid_of(ds)  # the mesh rebuilt from the file's header, checked against H, K
        assert grid == check_scene(raw, str(scene_path)).checked.geometry.make_grid()
    assert plot_result(out, tmp_path / "out.png").stat().st_size > 10_000
    raw["time"]["t_end"] = 6
    summary = run_scene(check_scene(raw, str(scene_path)), out, resume=True)
    with open_result(out) as ds:
        assert summary["t"] == 6 and list(ds["time"].values) == [0, 2, 4, 6]


# --- solver.preconditioner ---------------------------------------------------------------------
def test_the_preconditioner_choices_are_krylovs():
    from sandbox.solvers.krylov import PRECONDITIONERS
    from sandbox.solvers.options import PRECONDITIONER_CHOICES

    assert PRECONDITIONER_CHOICES == ("auto", *PRECONDITIONERS)


def test_the_preconditioner_is_chosen_by_the_solver_option(tmp_path):
    pytest.importorskip("pyamg")
    from sandbox.solvers import registered

    grid = sphere_mesh(tmp_path, 7.0, 3).make_grid()
    state = SurfaceScalarField(grid, 0.01 * np.random.default_rng(0).normal(size=grid.shape))
    model = SphereWrinklingPDE(**LINEAR)
    kinds = []
    for name in ("amg", "auto", "factorised"):
        solver = registered()["sbdf2"](model, preconditioner=name)
        stepper = solver.make_stepper(state, 0.5)
        stepper(state, 0.0, 1.0)
        kinds.append((laplacian_basis(grid).krylov.kind, solver.info["krylov_iterations"] > 0))
    assert kinds == [("amg", True), ("factorised", True), ("factorised", True)]
    with pytest.raises(ValueError, match="preconditioner='multigrid' is not valid"):
        registered()["sbdf2"](model, preconditioner="multigrid")


@pytest.mark.parametrize(
    ("value", "problem"),
    [
        ("axisymmetric", "solver.preconditioner: 'axisymmetric' needs a grid of θ1 rings"),
        ("multigrid", "solver.preconditioner: 'multigrid' is not valid; choose one of"),
    ],
)
def test_a_preconditioner_a_mesh_cannot_take_is_refused(tmp_path, value, problem):
    from sandbox.plan import check_scene
    from sandbox.scene import SceneError
    from sandbox.yamlio import read_yaml

    write_surface(tmp_path / "sphere.obj", *icosphere(7.0, 3))
    scene = write_scene(tmp_path, "sphere.obj")
    raw = read_yaml(scene.read_text())
    raw["solver"]["preconditioner"] = value
    with pytest.raises(SceneError, match=problem):
        check_scene(raw, str(scene))


def test_an_eq34_mesh_scene_runs(tmp_path):
    """Eq. (34) on a mesh (tests/test_mesh_eq34.py checks its operators): the scene is
    accepted and runs to a result file with energy and the CG iterations per frame."""
    import xarray as xr

    from sandbox.experiment import run_scene
    from sandbox.plan import check_scene
    from sandbox.yamlio import read_yaml

    write_surface(tmp_path / "sphere.obj", *icosphere(7.0, 3))
    scene_path = write_scene(tmp_path, "sphere.obj")
    raw = read_yaml(scene_path.read_text())
    raw["model"] = {  # γ0 > 0: no pattern wavelength, so this coarse mesh may take it
        "equation": "eq34",
        "coefficients": {"gamma0": 0.05, "gamma2": 1 / 12, "a": 0.01, "c": 0.0095, "nu": 0.5},
    }
    raw["initial"]["amplitude"] = 0.5  # the curvature couplings (≥ quadratic in u) count
    scene = check_scene(raw, str(scene_path))
    run_scene(scene, str(tmp_path / "out.nc"))
    with xr.open_dataset(tmp_path / "out.nc") as ds:
        assert ds["u"].dims == ("time", "node") and ds.sizes["node"] == 642
        assert np.all(np.diff(ds["energy"].values) < 0)
        assert np.all(ds["krylov_iterations_per_step"].values[1:] >= 1)


# --- expressions in x, y, z ------------------------------------------------------------------
def test_expressions_on_a_mesh_take_the_vertex_coordinates(tmp_path):
    grid = sphere_mesh(tmp_path, 7.0, 2).make_grid()
    x, y, z = grid.points.T
    field = SurfaceScalarField.from_expression(grid, "0.1*z/r + x*y/r**2", consts={"r": 7.0})
    np.testing.assert_allclose(field.data, 0.1 * z / 7 + x * y / 49, rtol=1e-12, atol=1e-15)
    with pytest.raises(ValueError, match="theta1"):
        SurfaceScalarField.from_expression(grid, "cos(theta1)")


def test_an_expression_start_on_a_mesh_scene(tmp_path):
    from sandbox.plan import check_scene, initial_state
    from sandbox.scene import SceneError
    from sandbox.yamlio import read_yaml

    write_surface(tmp_path / "sphere.obj", *icosphere(7.0, 3))
    scene_path = write_scene(tmp_path, "sphere.obj")
    raw = read_yaml(scene_path.read_text())
    raw["initial"] = {"kind": "expression", "expression": "0.01*(x*z - y)/7"}
    scene = check_scene(raw, str(scene_path))
    grid = Mesh(tmp_path / "sphere.obj").make_grid()
    state = initial_state(scene.config["initial"], grid)
    x, y, z = grid.points.T
    np.testing.assert_allclose(state.data, 0.01 * (x * z - y) / 7, rtol=1e-12, atol=1e-15)
    raw["initial"]["expression"] = "cos(theta1)"  # a mesh has no θ1
    with pytest.raises(SceneError) as error:
        check_scene(raw, str(scene_path))
    (problem,) = error.value.problems
    assert problem.startswith("initial.expression: unknown name 'theta1' at position 4; ")
    assert "allowed are the variables x, y, z," in problem
    raw["initial"] = {"kind": "hexagons", "amplitude": 0.1}
    with pytest.raises(SceneError, match="an expression in x, y, z"):
        check_scene(raw, str(scene_path))
