# A large sphere: R = 400 h with the Table I material of Fig. S1 (eta = 3Es/Ef = 0.329,
# Sigma_e = 0.6, kappa = h/R), from random data. grid.shape: auto applies the calibrated
# resolution rule (README, "Resolution"): 1920 x 960, lmax = 959. The Gauss-Legendre rings
# (grid.nodes) make the analysis of each step a quarter of the cost of the uniform rings'.
# sandbox run uses every core (solver.threads: auto); README, "Threads and the transform
# floor", has the wall time of this scene on 2 cores.
geometry: {kind: sphere, radius: 400}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, sigma_e: 0.6}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 5000, save_every: 250}
trackers: {progress: true}
output: {path: out/large_sphere_R400.nc}
