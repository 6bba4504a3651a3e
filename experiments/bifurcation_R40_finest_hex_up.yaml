# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon branch up at R = 40 h on 384 x 192 (2x the study's 192 x 96): does it stay
# stable past the 192 x 96 grid's b2 = 4.168, as on 288 x 144? Otherwise the scene
# experiments/bifurcation_R40_hex_up.yaml with continuation.stop = 8.6
#   sandbox continue experiments/bifurcation_R40_finest_hex_up.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: [384, 192], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: file, path: out/bif34/R40_finest_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.884167
  stop: 8.6
  step: 0.1768
  max_step: 0.7072
  max_points: 30
  eigenvalues: 8
output: {path: out/bif37/R40_finest_hex_up.nc}
