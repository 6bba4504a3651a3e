# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon guess at R = 60 h on 432 x 216 (1.5x the study's 288 x 144),
# otherwise the scene experiments/bifurcation_R60_hex_guess.yaml
#   sandbox run experiments/bifurcation_R60_refined_hex_guess.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: [432, 216], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: hexagons, amplitude: 1.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 4000, save_every: 1000}
trackers: {progress: false}
output: {path: out/bif34/R60_fine_guess.nc}
