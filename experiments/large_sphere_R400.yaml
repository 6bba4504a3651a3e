# A large sphere: R = 400 h with the coefficients of Fig. S1 (gamma0, a, c as printed; b,
# Gamma1, Gamma2 from Table I at kappa = 1/80: the normal form of Fig. S1, epsilon = 0.213,
# B = 0.333), from random data to hexagons at t = 5000. The Table I material of R = 400
# itself (eta = 0.329, Sigma_e = 0.6, kappa = 1/400) lies far above the labyrinth boundary
# 4 rho kappa^2 = 0.071 of Eq. (76) and does give labyrinths; its hexagon region
# (Sigma_e < rho kappa^2 = 0.018) grows by one e-fold in about 10^4 time units.
# grid.shape: auto applies the calibrated resolution rule (README, "Resolution"):
# 1920 x 960, lmax = 959. The Gauss-Legendre rings (grid.nodes) make the analysis of each
# step a quarter of the cost of the uniform rings'. sandbox run uses every core
# (solver.threads: auto); README, "Threads and the transform floor", has its wall time.
geometry: {kind: sphere, radius: 400}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  coefficients: {gamma0: -0.08, gamma2: 0.0833333333333333, a: 0.0151, b: 8.7890625e-06,
                 c: 0.0095, Gamma1: 0.009375, Gamma2: 0.00011718750000000001}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 5000, save_every: 250}
trackers: {progress: true}
output: {path: out/large_sphere_R400.nc}
