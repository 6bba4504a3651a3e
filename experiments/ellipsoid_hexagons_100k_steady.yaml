# The second step of the issue 23 performance run (experiments/ellipsoid_hexagons_100k.yaml):
# Newton-Krylov (sandbox.steady.newton.solve) from the time-integrated state to the steady
# state of Eq. (34), ||F(u)|| / ||u|| <= --tol (area norms; F = du/dt, so the criterion is
# the relative rate of the time-stepping stop, 1e-4 there); the same surface, grid and
# model, the first step's last frame as the guess. Measured: still too slow here. With
# the linear part's inverse as preconditioner GMRES took 600 iterations per Newton step;
# with the sparse LU of the assembled J (sandbox.steady.sparse_jacobian) 1-20, but the
# guess (still coarsening) is outside Newton's basin: damped steps, then pseudo-time
# steps along the flow, and 5 LU builds of 80-88 s at load 6 (benchmarks/results/
# ellipsoid_hexagons_100k.csv).
#   nice -n 10 sandbox steady experiments/ellipsoid_hexagons_100k_steady.yaml \
#       -o out/ellipsoid31/ellipsoid_hexagons_100k_steady.nc --tol 1e-8 --eigenvalues 0
geometry: {kind: ellipsoid, a: 40, b: 50, c: 60}
grid: {shape: [448, 224], method: fd}
model:
  equation: eq34
  material: {kappa: 0.020052, eta: 0.329, nu: -0.5, c1: 0.0188, sigma_e: 0.3}
initial: {kind: file, path: out/ellipsoid31/ellipsoid_hexagons_100k.nc}
# a steady scene needs no time section; this one (what sandbox steady does not use) lets
# the file validate as a scene too (tests/test_config.py)
time: {t_end: 1.0, save_every: 1.0}
