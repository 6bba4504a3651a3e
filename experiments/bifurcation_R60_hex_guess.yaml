# The guess of the R = 60 h hexagon branches (issue 21 item 5; see
# experiments/bifurcation_R40_guess.yaml): Table I hexagons on a sphere of R = 60 h
# (rho kappa^2 = 0.78593) at Sigma_e = 0.5 rho kappa^2 = 0.392963, from the geodesic dimple lattice,
# Gauss-Legendre rings, integrated a short time (t = 4000: close enough for the corrector):
#   sandbox run experiments/bifurcation_R60_hex_guess.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: hexagons, amplitude: 1.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 4000, save_every: 1000}
trackers: {progress: false}
output: {path: out/bif28/bifurcation_R60_hex_guess.nc}
