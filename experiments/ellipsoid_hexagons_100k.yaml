# The issue 23 performance run: hexagons on the triaxial ellipsoid a : b : c = 1 : 1.25 : 1.5
# with about 100k unknowns (448 x 224 = 100,352 finite volumes), from random data to the
# steady state (RMS du/dt < 1e-5 x RMS u) or t = 16000. Table I material as
# experiments/ellipsoid_defects_sweep.yaml (eta = 0.329, nu = -0.5, c1 = 0.0188) at
# Sigma_e = 0.3, kappa = h/R with R = sqrt(A/4 pi) = 49.9 h (R/lambda_c = 5.5: on this
# smaller surface the largest principal curvature c/a^2 = 1/26.7 h gives B = 0.59, for which
# the resolution rule asks 10.68 points per lambda_c; 448 x 224 cells give 10.74).
# sbdf2 at dt = 20.
#   time nice -n 10 sandbox run experiments/ellipsoid_hexagons_100k.yaml
# benchmarks/results/ellipsoid_hexagons_100k.txt: its wall and CPU time and the load.
geometry: {kind: ellipsoid, a: 40, b: 50, c: 60}
grid: {shape: [448, 224], method: fd}
model:
  equation: eq34
  material: {kappa: 0.020052, eta: 0.329, nu: -0.5, c1: 0.0188, sigma_e: 0.3}
initial: {kind: random, amplitude: 1.0, seed: 0}
solver: {name: sbdf2, dt: 20.0, accuracy: {action: 'off'}}
time: {t_end: 16000, save_every: 2000}
trackers: {progress: true, defects: true, steady_state: {tol: 1.0e-12, rtol: 1.0e-5}}
output: {path: out/ellipsoid30/ellipsoid_hexagons_100k.nc}
