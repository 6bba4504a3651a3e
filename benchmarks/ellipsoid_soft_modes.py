"""Why Newton fails on the 100k ellipsoid's time-stepped states (issue 23): the
eigenvalues of J nearest 0 and how much of Newton's step each carries.

At frames of a run of experiments/ellipsoid_hexagons_100k.yaml (or of its continuation)
this assembles J(u) (:func:`sandbox.steady.sparse_jacobian.jacobian_matrix`), factors it
(SuperLU, COLAMD) and reports: the relative rate r = ‖F‖/‖u‖ (area norms), the size of
Newton's step δ = −J⁻¹F against ‖u‖ and the residual after the steps t δ, t = 1 … 1/64
(what the line search tries), J's W-symmetry defect (a gradient flow: WJ symmetric), and
the ``--k`` eigenvalues of J nearest 0 (ARPACK's shift-invert at 0 on the symmetric
W^{1/2} J W^{-1/2}, each inverse one LU solve) with, per eigenpair (λ, v), the share of F
along v, ⟨v, F⟩/‖F‖, the share of Newton's step, |⟨v, F⟩/λ| / ‖δ‖, and the part of v in
the span of the pattern's three rigid rotations (:func:`rotations`).

Measured (2 shared cores, load 1–3; the t = 7000 state of the benchmark's step 1 and the
frames of its continuation, ``sandbox run experiments/ellipsoid_hexagons_100k.yaml --set
initial.kind=file --set initial.path=<step 1's file> --set time.t_end=80000 --set
time.save_every=1000``, then on to t = 212720 from that run's last frame; t below counts
from the hand-off at t = 7000): LU 16–23 s CPU, 12 eigenvalues 4–6 s CPU each time.

- t = 0 (r = 9.7e-5, 76 disclinations): Newton's step 3.3 ‖u‖ (residual 6.0e-2 after the
  full step, 9.6e-5 after 1/64 of it); J's 12 eigenvalues nearest 0 lie in
  [−2.4e-5, +1.9e-5] (linear scale 0.038), 6 of them positive: many soft defect modes,
  none carrying more than 83 % of the step, none mostly a rotation (shares 0.13–0.71);
- t = 48000 and 56000 (r = 5.7e-6 and 4.8e-6, the flow's rate near its minimum, 42 and
  38 disclinations): 3 and 2 positive eigenvalues (+4.0e-5 … +2.2e-6: a saddle the flow
  then leaves, its rate growing to 1.1e-5 by t = 80000), and three eigenvalues −9.2e-8 /
  −1.0e-7, −4.4e-7 / −4.7e-7, −9.5e-7 / −1.1e-6 whose eigenvectors lie 93–97 % in the
  span of the pattern's rigid rotations: symmetries of a sphere that the triaxial surface
  breaks weakly. Newton's step is 3.5 and 3.8 ‖u‖, 94 % and 96 % of it along the softest
  of them: a rotation of the lattice far beyond the linear model;
- t = 200000 (r = 1.9e-6, 34 disclinations, the rate at a plateau before it grows
  again): one eigenvalue +3.4e-6 carrying 87 % of F, rotations −1.6e-8, −3.2e-7,
  −1.3e-6 (94–97 % rotations); Newton's step 15.7 ‖u‖, all of it along the softest.

A second ARPACK run of each (another random start) gave the rotations' eigenvalues to
0.4–25 % and the positive ones to 1–60 % (the counts and signs the same): the soft end of
this spectrum is resolved roughly, not to ARPACK's tolerance.

So the flow does not settle within reach: in 2e5 τ_h after the hand-off (about 11000
sbdf2 steps, 12.5 min wall) it passes saddles where its rate dips to 2e-6–5e-6 and
grows again, and at none of them is Newton's linear model valid along the rotations.

    python benchmarks/ellipsoid_soft_modes.py FILE[:FRAME] ... [--k 12]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
from _results import write_rows
from ellipsoid_hexagons_100k import STEADY


def rotations(grid, u: np.ndarray) -> np.ndarray:
    """The pattern's rotation directions g_k = V_k^α ∂_α u, k = x, y, z: V_k = e_k × x
    projected onto the ellipsoid's tangent plane (least squares on x_1, x_2), ∂_α by
    central differences (periodic in θ1), as Krylov coordinates √w g_k, shape (n, 3)."""
    geometry = grid.geometry
    a, b, c = geometry.a, geometry.b, geometry.c
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    x = np.array([a * np.sin(t2) * np.cos(t1), b * np.sin(t2) * np.sin(t1), c * np.cos(t2)])
    x1 = np.array([-a * np.sin(t2) * np.sin(t1), b * np.sin(t2) * np.cos(t1), 0 * t1])
    x2 = np.array([a * np.cos(t2) * np.cos(t1), b * np.cos(t2) * np.sin(t1), -c * np.sin(t2)])
    d1 = (np.roll(u, -1, 0) - np.roll(u, 1, 0)) / (2 * (t1[1, 0] - t1[0, 0]))
    d2 = np.gradient(u, t2[0, 1] - t2[0, 0], axis=1)
    g11, g12, g22 = (x1 * x1).sum(0), (x1 * x2).sum(0), (x2 * x2).sum(0)
    det = g11 * g22 - g12**2
    root = np.sqrt(np.asarray(grid.cell_volumes, dtype=float) * np.ones(u.shape)).ravel()
    columns = []
    for axis in np.eye(3):
        v = np.cross(axis[:, None, None] * np.ones_like(x), x, axis=0)
        r1, r2 = (v * x1).sum(0), (v * x2).sum(0)
        v1, v2 = (g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det
        columns.append(root * (v1 * d1 + v2 * d2).ravel())
    return np.array(columns).T


def soft_modes(path: str, frame: int, k: int) -> dict[str, float | int | str]:
    """The row of one frame (module docstring)."""
    import scipy.sparse.linalg as sla
    import xarray as xr

    from sandbox.config import load_scene
    from sandbox.plan import make_plan
    from sandbox.steady import sparse_jacobian
    from sandbox.steady.system import SteadySystem

    plan = make_plan(load_scene(str(STEADY), [f"initial.path={path}"], steady=True))
    with xr.open_dataset(path) as run:
        u = np.asarray(run["u"].isel(time=frame).values, dtype=float)
        t = float(run["time"].values[frame])
        disclinations = int(np.nan_to_num(run["n_disclinations"].values[frame], nan=-1))
    system = SteadySystem(plan.model, plan.grid)
    rate = system.rate(u)
    row: dict[str, float | int | str] = {"file": path, "frame": frame, "time": t}
    row["n_disclinations"] = disclinations
    row["relative_rate"] = system.residual(u, rate)
    cpu = time.process_time()
    matrix, _ = sparse_jacobian.jacobian_matrix(system, u)
    lu = sla.splu(matrix.tocsc(), permc_spec=sparse_jacobian.ORDERING)
    row["lu_cpu_s"] = time.process_time() - cpu
    w = system.weights.ravel()
    rw = np.sqrt(w)
    a, b = np.random.default_rng(1).standard_normal((2, system.size))
    skew = abs(a @ (w * (matrix @ b)) - b @ (w * (matrix @ a)))
    row["w_symmetry_defect"] = skew / (np.linalg.norm(rw * a) * np.linalg.norm(rw * (matrix @ b)))
    delta = -lu.solve(rate.ravel()).reshape(system.shape)
    row["newton_step_relative"] = system.norm(delta) / system.norm(u)
    for step in (1.0, 0.25, 1 / 16, 1 / 64):
        trial = u + step * delta
        row[f"residual_after_{step:g}"] = system.residual(trial, system.rate(trial))
    n = system.size
    symmetric = sla.LinearOperator((n, n), matvec=lambda x: rw * (matrix @ (x / rw)))
    inverse = sla.LinearOperator((n, n), matvec=lambda x: rw * lu.solve(x / rw))
    cpu = time.process_time()
    values, vectors = sla.eigsh(symmetric, k=k, sigma=0.0, which="LM", OPinv=inverse, tol=1e-8)
    row["eigen_cpu_s"] = time.process_time() - cpu
    order = np.argsort(-values)
    values, vectors = values[order], vectors[:, order]
    f, d = rw * rate.ravel(), rw * delta.ravel()
    along = vectors.T @ f
    row["eigenvalues"] = " ".join(f"{lam:.4g}" for lam in values)
    row["positive"] = int(np.sum(values > 0))
    row["share_of_f"] = " ".join(f"{c / np.linalg.norm(f):.3f}" for c in along)
    basis, _ = np.linalg.qr(rotations(plan.grid, u))
    row["rotation_share"] = " ".join(f"{np.linalg.norm(basis.T @ v):.3f}" for v in vectors.T)
    row["share_of_step"] = " ".join(
        f"{abs(c / lam) / np.linalg.norm(d):.3f}" for c, lam in zip(along, values, strict=True)
    )
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "frames",
        nargs="+",
        metavar="FILE[:FRAME]",
        help="result files of the 100k ellipsoid "
        "scene, each with a frame index (default -1, the last)",
    )
    parser.add_argument("--k", type=int, default=12, help="eigenvalues nearest 0")
    args = parser.parse_args(argv)
    rows = []
    for spec in args.frames:
        path, _, frame = spec.rpartition(":") if ":" in spec else (spec, "", "-1")
        rows.append(soft_modes(path, int(frame), args.k))
    for row in rows:
        for key, value in row.items():
            print(f"{key} = {value:.4g}" if isinstance(value, float) else f"{key} = {value}")
    write_rows(rows, "ellipsoid_soft_modes.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
