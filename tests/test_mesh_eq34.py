"""Eq. (34) on the ``mesh`` geometry (issue 23 item 3): the curvature tensors b^{αβ},
c^{αβ} in an orthonormal frame per vertex and the anisotropic divergences assembled on
the triangles (geometries.mesh_grid), checked on icospheres against Eq. (43) (the
reduction of seed NOTES: b = −g/R, c = g/R², H = −1/R) and the spectral sphere, and on a
torus mesh against the torus plugin's Eq. (34)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.linalg
from scipy.special import sph_harm_y

import geometries
from geometries.fields import SurfaceScalarField
from geometries.mesh import Mesh
from geometries.mesh_samples import icosphere, torus_triangulation, write_surface
from sandbox.models.eq34 import SurfaceWrinklingPDE
from sandbox.models.eq43 import SphereWrinklingPDE

pytest.importorskip("robust_laplacian")
pytest.importorskip("igl")

NU = 0.5
TENSORS = ("metric", "curvature", "third_form")
GROWTH = {"gamma0": 0.05, "gamma2": 1 / 12, "a": 0.01, "b": 0.0, "c": 0.0, "nu": NU}
"""γ0 > 0: the growth rates of the lowest modes are the largest (no wrinkling band)."""
U0 = 2.0
"""The constant state the growth rates are taken about: at u = 0 Eq. (34)'s curvature terms
(all of them at least quadratic in u) leave no trace in the Jacobian."""


def sphere_mesh(tmp_path, radius=20.0, level=4) -> Mesh:
    path = tmp_path / f"icosphere_{level}.obj"
    write_surface(path, *icosphere(radius, level))
    return Mesh(path)


def torus_mesh(tmp_path, n1, n2, R1=20.0, R2=8.0) -> Mesh:
    path = tmp_path / f"torus_{n1}x{n2}.obj"
    write_surface(path, *torus_triangulation(R1, R2, n1, n2))
    return Mesh(path)


def mass_norm(grid, f):
    return float(np.sqrt(np.sum(grid.cell_volumes * f * f)))


# --- the tensors and the operators ------------------------------------------------------------
def test_frames_are_orthonormal_tangent_and_the_sphere_tensors_are_the_reduction(tmp_path):
    radius = 20.0
    grid = sphere_mesh(tmp_path, radius, 4).make_grid()
    ops = grid.operators
    e = ops.frames
    np.testing.assert_allclose(
        np.einsum("nai,nbi->nab", e, e), np.broadcast_to(np.eye(2), (len(e), 2, 2)), atol=1e-12
    )
    normals = grid.points / radius
    # ⟂ the area-weighted normal, which is 5.9e-3 off the sphere's at the fivefold vertices
    assert np.abs(np.einsum("nai,ni->na", e, normals)).max() < 1e-2
    np.testing.assert_array_equal(ops.tensor("metric")[:, :, 0], np.eye(2))
    b, c = ops.tensor("curvature"), ops.tensor("third_form")
    identity = np.eye(2)[:, :, None]
    # measured: max |b R + δ| = 5.9e-3, max |c R² − δ| = 1.2e-2 (the curvature estimator's
    # error in κ1, κ2 and in their directions; 2562 vertices)
    assert np.abs(b * radius + identity).max() < 8e-3
    assert np.abs(c * radius**2 - identity).max() < 1.5e-2
    np.testing.assert_allclose(b, b.transpose(1, 0, 2), atol=1e-15)
    with pytest.raises(ValueError, match="unknown tensor 'torsion'"):
        ops.tensor("torsion")


def test_the_metric_divergence_is_the_cotangent_laplacian(tmp_path):
    grid = sphere_mesh(tmp_path, 20.0, 3).make_grid()
    ops = grid.operators
    difference = ops.divergence_form_matrix("metric") - ops.laplace_matrix()
    assert abs(difference).max() < 1e-12 * abs(ops.laplace_matrix()).max()
    u = np.random.default_rng(0).normal(size=grid.shape)
    np.testing.assert_allclose(ops.quadratic_form(u, "metric"), ops.gradient_squared(u))


@pytest.mark.parametrize("tensor", TENSORS)
def test_anisotropic_divergences_are_symmetric_in_the_mass_and_conserve(tmp_path, tensor):
    """diag(M) ∇·(w T∇·) is symmetric for any weight w and tensor T, ∫∇·(w T∇u) dω = 0,
    and the matrix is what divergence_form_sum applies."""
    grid = torus_mesh(tmp_path, 24, 12).make_grid()
    ops, rng = grid.operators, np.random.default_rng(1)
    weight = 1 + rng.random(grid.shape)
    matrix = ops.divergence_form_matrix(tensor, weight)
    weak = scipy.sparse.diags(grid.cell_volumes) @ matrix
    assert abs(weak - weak.T).max() < 1e-13 * abs(weak).max()
    u = rng.normal(size=grid.shape)
    applied = ops.divergence_form_sum(u, {tensor: weight})
    np.testing.assert_allclose(applied, matrix @ u, atol=1e-13 * np.abs(applied).max())
    assert abs(np.sum(grid.cell_volumes * applied)) < 1e-12 * np.sum(
        grid.cell_volumes * abs(applied)
    )
    other = "third_form" if tensor != "third_form" else "curvature"  # one sum of two
    both = ops.divergence_form_sum(u, {tensor: weight, other: 2.0})
    expected = applied + ops.divergence_form(u, other, 2.0)
    np.testing.assert_allclose(both, expected, atol=1e-12 * np.abs(both).max())


def test_quadratic_forms_of_a_height_function_on_the_torus(tmp_path):
    """b^{αβ}∂_αz∂_βz on the torus Θ = ((R1 + R2 cos θ2) cos θ1, ..., R2 sin θ2): ∇z is along
    a2, b(a2/|a2|, a2/|a2|) = −1/R2 (seed sign), so q_b = −|∇z|²/R2 and q_c = |∇z|²/R2²."""
    R1, R2, errors = 20.0, 8.0, []
    for n1, n2 in ((48, 24), (96, 48)):
        grid = torus_mesh(tmp_path, n1, n2, R1, R2).make_grid()
        ops = grid.operators
        z = grid.points[:, 2]
        theta2 = np.arctan2(z, np.hypot(grid.points[:, 0], grid.points[:, 1]) - R1)
        gradient_squared = np.cos(theta2) ** 2
        found = ops.quadratic_form(z, "curvature"), ops.quadratic_form(z, "third_form")
        exact = -gradient_squared / R2, gradient_squared / R2**2
        errors.append(
            [np.abs(f - x).max() / np.abs(x).max() for f, x in zip(found, exact, strict=True)]
        )
    errors = np.array(errors)
    # measured: q_b 3.2e-2, 8.2e-3; q_c 1.0e-1, 2.5e-2 (relative to their max; 192 × 96:
    # 2.1e-3, 6.3e-3); (∇z)² 1.7e-2, 4.4e-3
    assert np.all(errors[0] < [4e-2, 0.13])
    assert np.all(errors[0] / errors[1] > 3.5)  # second order


# --- Eq. (34) = Eq. (43) on the sphere ----------------------------------------------------------
def _sphere_rates(points, radius, gamma1, gamma2):
    """u = 2(xz + y²/2 − 0.3x)/R² + 1/2 on the sphere and Eq. (43)'s Γ terms of it, exact:
    ∇u = P∇f, Δu = tr Hf − n·Hf n − (2/R) n·∇f for the polynomial f."""
    x, y, z = (points / radius).T
    u = 2 * (x * z + 0.5 * y * y - 0.3 * x) + 0.5
    grad = np.stack([2 * (z - 0.3), 2 * y, 2 * x], axis=1) / radius
    hessian = np.array([[0, 0, 2], [0, 2, 0], [2, 0, 0]]) / radius**2
    n = points / radius
    along = np.sum(grad * n, axis=1)
    laplace = np.trace(hessian) - np.einsum("ni,ij,nj->n", n, hessian, n) - 2 / radius * along
    squared = np.sum(grad * grad, axis=1) - along**2
    rate = gamma1 * (squared + 2 * u * laplace) + gamma2 * (u * squared + u * u * laplace)
    return u, rate


def test_eq34_on_icospheres_is_eq43_to_first_order(tmp_path):
    """N of Eq. (34) on icospheres against Eq. (43) with Γ1 = (1+ν)/(2R), Γ2 = (1+ν)/(2R²),
    in the area-weighted L² norm; the designed order is one (the lumped mass's pointwise
    consistency on the icospheres' irregular rings, which Eq. (43)'s own Δu shares)."""
    radius = 20.0
    gamma1, gamma2 = (1 + NU) / (2 * radius), (1 + NU) / (2 * radius**2)
    eq43 = SphereWrinklingPDE(
        gamma0=-0.08, gamma2=1 / 12, a=0.0151, b=0.0, c=0.0, Gamma1=gamma1, Gamma2=gamma2
    )
    table = []
    for level in (3, 4, 5):
        mesh = sphere_mesh(tmp_path, radius, level)
        grid = mesh.make_grid()
        eq34 = SurfaceWrinklingPDE(mesh, gamma0=-0.08, gamma2=1 / 12, a=0.0151, c=0.0, nu=NU)
        u, exact = _sphere_rates(grid.points, radius, gamma1, gamma2)
        n34, n43 = eq34.nonlinear_rate(u, grid), eq43.nonlinear_rate(u, grid)
        size = mass_norm(grid, exact)
        table.append(
            [mass_norm(grid, n34 - n43) / size, mass_norm(grid, n34 - exact) / size,
             mass_norm(grid, n43 - exact) / size]
        )  # fmt: skip
    table = np.array(table)
    # measured (642, 2562, 10242 vertices): Eq. 34 − Eq. 43: 2.3e-2, 8.3e-3, 3.6e-3;
    # Eq. 34 − exact: 2.5e-2, 9.9e-3, 4.5e-3; Eq. 43 − exact: 1.8e-2, 6.8e-3, 2.9e-3.
    # Pointwise both keep an O(1) error at the 12 fivefold vertices (max |N − exact| /
    # max |N|: Eq. 34 8.2e-2, Eq. 43 3.6e-2 at every level; 3.6e-2 for both elsewhere)
    assert np.all(table[0] < [3e-2, 3.5e-2, 2.5e-2])
    assert np.all(table[:-1, :2] / table[1:, :2] > 1.8)


def _mesh_jacobian(mesh, grid, model):
    """J = L + N'(U0) of Eq. (34) at the constant state U0 as a sparse matrix: at a constant
    u only the divergences ∇·(w_T(U0) T∇v) of N' remain (sandbox.models.eq34), with
    w_metric = νU0(RU0/2 − 2H), w_curvature = (ν − 1)U0, w_third = (1 − ν)U0²/2."""
    ops = grid.operators
    invariants = mesh.curvature_invariants()
    laplace = ops.laplace_matrix()
    p = GROWTH
    jacobian = p["gamma0"] * laplace - p["gamma2"] * (laplace @ laplace)
    jacobian = jacobian - p["a"] * scipy.sparse.identity(grid.shape[0])
    weights = {
        "metric": NU * U0 * (0.5 * invariants["R"] * U0 - 2 * invariants["H"]),
        "curvature": (NU - 1) * U0,
        "third_form": 0.5 * (1 - NU) * U0**2,
    }
    for tensor, weight in weights.items():
        jacobian = jacobian + ops.divergence_form_matrix(tensor, weight)
    v = np.random.default_rng(3).normal(size=grid.shape)  # the model's own N'(U0)v
    state = np.full(grid.shape, U0)
    applied = model.linear_rate(v, grid) + model.nonlinear_jvp(state, v, grid)
    assert np.abs(applied - jacobian @ v).max() < 1e-12 * np.abs(applied).max()
    return jacobian.tocsr()


def _largest_growth_rates(jacobian, volumes, count):
    """The ``count`` largest eigenvalues of J, self-adjoint in the weights ``volumes``."""
    mass = scipy.sparse.diags(volumes)
    weak = mass @ jacobian
    assert abs(weak - weak.T).max() < 1e-12 * abs(weak).max()
    start = np.random.default_rng(0).standard_normal(len(volumes))
    values = scipy.sparse.linalg.eigsh(
        (0.5 * (weak + weak.T)).tocsc(), k=count + 12, M=mass.tocsc(), sigma=0.0, which="LM",
        v0=start,
    )[0]  # fmt: skip
    return np.sort(values)[::-1][:count]


def test_eq34_growth_rates_on_icospheres_match_the_sphere(tmp_path):
    """Growth rates of perturbations of u = U0 under Eq. (34) on icospheres against the
    sphere's exact ones, which Eq. (43) gives (and the spectral sphere's Eq. 34, checked on
    Y_3^1): σ_l = −(γ0 + 2Γ1U0 + Γ2U0²)λ_l − γ2λ_l² − a, λ_l = l(l+1)/R²."""
    radius = 20.0
    gamma1, gamma2 = (1 + NU) / (2 * radius), (1 + NU) / (2 * radius**2)
    degrees = np.repeat(np.arange(6), 2 * np.arange(6) + 1)
    lam = degrees * (degrees + 1) / radius**2
    p = GROWTH
    exact = -(p["gamma0"] + 2 * gamma1 * U0 + gamma2 * U0**2) * lam - p["gamma2"] * lam**2 - p["a"]
    sphere = geometries.Sphere(radius)
    spectral = sphere.make_grid((32, 16))
    theta1, theta2 = spectral.coordinate_arrays
    mode = np.broadcast_to(np.real(sph_harm_y(3, 1, theta2, theta1)), spectral.shape).copy()
    on_sphere = SurfaceWrinklingPDE(sphere, **p)
    applied = on_sphere.linear_rate(mode, spectral) + on_sphere.nonlinear_jvp(
        np.full(spectral.shape, U0), mode, spectral
    )
    sigma3 = exact[degrees == 3][0]
    assert np.abs(applied - sigma3 * mode).max() < 1e-10 * np.abs(sigma3 * mode).max()
    errors = []
    for level in (3, 4):
        mesh = sphere_mesh(tmp_path, radius, level)
        grid = mesh.make_grid()
        jacobian = _mesh_jacobian(mesh, grid, SurfaceWrinklingPDE(mesh, **p))
        sigma = _largest_growth_rates(jacobian, grid.cell_volumes, 36)
        errors.append(
            [np.abs(sigma[degrees == l] / exact[degrees == l] - 1).max() for l in range(6)]
        )
    errors = np.array(errors)
    # measured for l = 0..5: 7e-14, 1.4e-3, 2.2e-3, 8.7e-4, 6.2e-3, 1.9e-2 (642 vertices);
    # 9e-14, 3.6e-4, 5.6e-4, 2.1e-4, 1.6e-3, 4.9e-3 (2562); 10242: 8.9e-5 ... 1.2e-3
    assert errors[0, 0] < 1e-10 and np.all(errors[1, 1:] < 7e-3)
    assert np.all(errors[0, 1:] / errors[1, 1:] > 3.5)  # second order


def _probed(apply, pattern):
    """The sparse matrix of the linear map ``apply`` whose nonzeros lie in ``pattern``: one
    application per colour of columns that share no row (a greedy colouring)."""
    pattern = scipy.sparse.csc_matrix(pattern, dtype=float)
    pattern.data[:] = 1
    n = pattern.shape[1]
    overlap = (pattern.T @ pattern).tocsr()
    colour = np.full(n, -1)
    for k in range(n):
        taken = set(colour[overlap.indices[overlap.indptr[k] : overlap.indptr[k + 1]]].tolist())
        colour[k] = next(c for c in range(n) if c not in taken)
    rows, columns, values = [], [], []
    for c in range(colour.max() + 1):
        members = np.flatnonzero(colour == c)
        probe = np.zeros(n)
        probe[members] = 1
        image = apply(probe)
        for k in members:
            r = pattern.indices[pattern.indptr[k] : pattern.indptr[k + 1]]
            rows.append(r)
            columns.append(np.full(len(r), k))
            values.append(image[r])
    entries = (np.concatenate(values), (np.concatenate(rows), np.concatenate(columns)))
    return scipy.sparse.csr_matrix(entries, shape=(n, n))


def _plugin_growth_rates(torus, shape, count):
    """The torus plugin's Eq. (34) (finite volumes) linearised about U0: its largest
    growth rates, from the Jacobian the model applies (probed into a sparse matrix)."""
    grid = torus.make_grid(shape, "fd")
    ops = grid.operators
    model = SurfaceWrinklingPDE(torus, **GROWTH)
    state = np.full(grid.shape, U0)

    def apply(v):
        v = v.reshape(grid.shape)
        return (model.linear_rate(v, grid) + model.nonlinear_jvp(state, v, grid)).ravel()

    laplace = ops.laplace_matrix()
    pattern = abs(laplace @ laplace) + sum(abs(ops.divergence_form_matrix(t)) for t in TENSORS)
    jacobian = _probed(apply, pattern)
    v = np.random.default_rng(4).normal(size=jacobian.shape[0])
    assert np.abs(jacobian @ v - apply(v)).max() < 1e-12 * np.abs(apply(v)).max()
    volumes = np.broadcast_to(ops.cell_volumes(), grid.shape).ravel()
    return _largest_growth_rates(jacobian, volumes, count)


def test_eq34_growth_rates_on_a_torus_mesh_match_the_torus_plugin(tmp_path):
    """The 20 largest growth rates about u = U0 of Eq. (34) on torus meshes (R1 = 20, R2 = 8)
    against the torus plugin's Eq. (34) on its 96 × 48 grid: the curvature tensors are
    anisotropic there (κ1 = −cos θ2/(R1 + R2 cos θ2), κ2 = −1/R2)."""
    torus = geometries.Torus(20.0, 8.0)
    plugin = _plugin_growth_rates(torus, (96, 48), 20)
    errors = []
    for n1, n2 in ((48, 24), (96, 48)):
        mesh = torus_mesh(tmp_path, n1, n2)
        grid = mesh.make_grid()
        jacobian = _mesh_jacobian(mesh, grid, SurfaceWrinklingPDE(mesh, **GROWTH))
        sigma = _largest_growth_rates(jacobian, grid.cell_volumes, 20)
        assert sigma[0] == pytest.approx(plugin[0], rel=1e-10)  # the constant: −a
        errors.append(np.abs(sigma - plugin).max() / np.abs(plugin).max())
    # measured: 2.9e-2 (48 × 24 vertices), 8.5e-3 (96 × 48) of max |σ| against the plugin's
    # 96 × 48 grid (192 × 96 vertices: 3.0e-3; the plugin's 192 × 96 grid moves its rates
    # by 8e-4 of max |σ|); relative to the spread of σ − σ0: 5.9e-2, 1.6e-2, 4.5e-3
    assert errors[1] < 1.2e-2
    assert errors[0] / errors[1] > 3.0


# --- runs --------------------------------------------------------------------------------------
def test_an_eq34_run_on_a_mesh_lowers_the_energy(tmp_path):
    mesh = sphere_mesh(tmp_path, 20.0, 3)
    grid = mesh.make_grid()
    model = SurfaceWrinklingPDE(mesh, gamma0=-0.08, gamma2=1 / 12, a=0.0151, c=0.0095, nu=NU)
    state = SurfaceScalarField(grid, 0.1 * np.random.default_rng(5).normal(size=grid.shape))
    energies = [model.energy(state)]
    for _ in range(3):
        state = model.solve(state, t_range=2.0, dt=0.5, solver="sbdf2", tracker=None)
        energies.append(model.energy(state))
    assert np.all(np.diff(energies) < 0)
    assert model.nonlinearity(model.coefficients, mesh) > 0  # the couplings of max |κ|
    low, high = model.nonlinear_stiffness(state.data, grid)
    assert np.isfinite(low) and np.isfinite(high)


def test_local_coefficients_are_refused_on_a_mesh(tmp_path):
    mesh = sphere_mesh(tmp_path, 7.0, 2)
    material = dict.fromkeys(
        ("gamma_bar", "a_tilde", "a2_tilde", "sigma_e", "c_tilde", "Es_over_Ef"), 0.1
    )
    with pytest.raises(ValueError, match="has no parametrisation"):
        SurfaceWrinklingPDE.with_local_coefficients(mesh, NU, **material)
