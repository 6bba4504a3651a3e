# The guess of the R = 80 h hexagon branches (issue 21 item 5; see
# experiments/bifurcation_R60_hex_guess.yaml): Table I hexagons on a sphere of R = 80 h
# (kappa = 1/80, rho kappa^2 = 0.44208) at Sigma_e = 0.5 rho kappa^2 = 0.221042, from the
# geodesic dimple lattice, Gauss-Legendre rings (auto: 384 x 192), integrated to t = 4000:
#   sandbox run experiments/bifurcation_R80_hex_guess.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: hexagons, amplitude: 1.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 4000, save_every: 1000}
trackers: {progress: false}
output: {path: out/bif33/bifurcation_R80_hex_guess.nc}
