# Wrinkles on a triaxial ellipsoid, a : b : c = 1 : 1.25 : 1.5 (a = 20 h): a surface whose
# metric is not orthogonal (a_12 != 0) and whose curvature varies in both directions
# (issue 23). Eq. (34) with the surface's curvature tensors b^{ab}, c^{ab}, H and R, on finite
# volumes with cross fluxes (geometries/operators/finite_volume.py, "General metrics").
# Fig. S1's gamma0, a, c; b from Table I at kappa ~ 1/25; nu = -0.5 lowers the curvature
# coupling (normal-form B = 0.68 instead of 1.92 at nu = 0.5), so that the finite-volume
# resolution rule (11.9 points per wavelength) allows 256 x 128 cells and the scene stays
# small: about 2 minutes of CPU (sbdf2, its solves by CG preconditioned with the axisymmetric
# average: sandbox/solvers/krylov.py). A short demonstration, not a converged steady state:
# the wrinkles grow from noise and are still growing at t = 1000 (max u - min u = 1.69).
# Measured: 4.5 min wall, 2.0 min CPU on the shared 2-core machine at load 8. The time-error estimate
# is off: at dt = 2 it is dominated by the decay of the grid-scale start noise (5 here;
# the same scene on the sphere R = 25 h, fd, gives 0.33 by t = 300), not by the pattern's
# dynamics (growth rate 0.004, 0.008 per step).
geometry: {kind: ellipsoid, a: 20, b: 25, c: 30}
grid: {shape: [256, 128], method: fd}
model:
  equation: eq34
  coefficients: {gamma0: -0.08, gamma2: 0.0833333333333333, a: 0.0151, b: 0.0003,
                 c: 0.0095, nu: -0.5}
initial: {kind: random, amplitude: 0.1, seed: 1}
solver: {name: sbdf2, dt: 2.0, accuracy: {action: 'off'}}
time: {t_end: 1000, save_every: 100}
trackers: {progress: true, steady_state: {tol: 1.0e-6}}
output: {path: out/ellipsoid_hexagons.nc}
