# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon branch down through its fold at R = 60 h on 432 x 216 (1.5x the study's 288 x 144),
# otherwise the scene experiments/bifurcation_R60_hex_down.yaml with continuation.max_points = 16
#   sandbox continue experiments/bifurcation_R60_refined_hex_down.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: [432, 216], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: file, path: out/bif34/R60_fine_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.392963
  stop: -0.1965
  step: 0.1572
  max_step: 0.3144
  max_points: 16
  eigenvalues: 8
output: {path: out/bif34/R60_fine_hex_down.nc}
