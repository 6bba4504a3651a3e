# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon branch down through its fold at R = 40 h on 288 x 144 (1.5x the study's 192 x 96),
# otherwise the scene experiments/bifurcation_R40_hex_down.yaml
#   sandbox continue experiments/bifurcation_R40_refined_hex_down.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: [288, 144], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: file, path: out/bif34/R40_fine_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.884167
  stop: -0.4421
  step: 0.1768
  max_step: 0.3536
  max_points: 24
  eigenvalues: 8
output: {path: out/bif34/R40_fine_hex_down.nc}
