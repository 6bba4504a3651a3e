# The issue 23 performance run: hexagons on the triaxial ellipsoid a : b : c = 1 : 1.25 : 1.5
# with about 100k unknowns (448 x 224 = 100,352 finite volumes), from random data to the
# steady state in two steps: this scene time-integrates until the lattice has formed (a
# loose stop: area-RMS du/dt < 1e-4 x area-RMS u, checked every 500 time units; the 100k
# run to t = 16000 at rtol 1e-5, HEAD 32dba62, classified hexagons from t = 6000 on, at
# a relative rate of about 1e-4 there), then experiments/ellipsoid_hexagons_100k_steady.yaml polishes its
# last frame by Newton-Krylov to ||F(u)|| / ||u|| <= 1e-8 (sandbox steady). Table I
# material as experiments/ellipsoid_defects_sweep.yaml (eta = 0.329, nu = -0.5,
# c1 = 0.0188) at Sigma_e = 0.3, kappa = h/R with R = sqrt(A/4 pi) = 49.9 h
# (R/lambda_c = 5.5: on this smaller surface the largest principal curvature
# c/a^2 = 1/26.7 h gives B = 0.59, for which the resolution rule asks 10.68 points per
# lambda_c; 448 x 224 cells give 10.74). sbdf2 at dt = 20.
#   nice -n 10 sandbox run experiments/ellipsoid_hexagons_100k.yaml
#   nice -n 10 sandbox steady experiments/ellipsoid_hexagons_100k_steady.yaml \
#       -o out/ellipsoid31/ellipsoid_hexagons_100k_steady.nc --tol 1e-8 --eigenvalues 0
# Both, timed (wall and CPU, the load average), the state checked and its leading
# eigenvalues: benchmarks/ellipsoid_hexagons_100k.py -> benchmarks/results/
# ellipsoid_hexagons_100k.csv (the run to t = 16000: ellipsoid_hexagons_100k.txt).
# Measured at load 6-8.5 on 2 cores: step 1 stops at t = 7000 (hexagons) in 239 s wall,
# 70 s CPU; Newton then makes one step in the remaining 361 s (600 GMRES iterations,
# residual 9.7e-5 -> 9.2e-5): the 10-minute target to steady is not met.
geometry: {kind: ellipsoid, a: 40, b: 50, c: 60}
grid: {shape: [448, 224], method: fd}
model:
  equation: eq34
  material: {kappa: 0.020052, eta: 0.329, nu: -0.5, c1: 0.0188, sigma_e: 0.3}
initial: {kind: random, amplitude: 1.0, seed: 0}
solver: {name: sbdf2, dt: 20.0, accuracy: {action: 'off'}}
time: {t_end: 16000, save_every: 500}
trackers: {progress: true, defects: true, steady_state: {tol: 1.0e-12, rtol: 1.0e-4}}
output: {path: out/ellipsoid31/ellipsoid_hexagons_100k.nc}
