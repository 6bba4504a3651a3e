# The guess of experiments/bifurcation_R40_branch.yaml (issue 21 item 5): Table I hexagons
# on a sphere of R = 40 h (kappa = 1/40, rho kappa^2 = 1.7685) at Sigma_e = 0.5 rho kappa^2
# = 0.884 (inside the hexagon band), from the geodesic dimple lattice, Gauss-Legendre rings
# (Davidson eigenvalues), integrated a short time:
#   sandbox run experiments/bifurcation_R40_hex_guess.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: hexagons, amplitude: 1.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 1000, save_every: 250}
trackers: {progress: false}
output: {path: out/bif28/bifurcation_R40_hex_guess.nc}
