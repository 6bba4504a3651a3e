# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon branch up to b2 at R = 40 h on 288 x 144 (1.5x the study's 192 x 96),
# otherwise the scene experiments/bifurcation_R40_hex_up.yaml with continuation.stop = 16 (past the triad b2 = 9 rho kappa^2 = 15.9)
# (the branch was computed to 4.6 first, stable there, past the 192 x 96 grid's b2 = 4.168,
# then resumed with the stop raised to 8.6 and 16)
#   sandbox continue experiments/bifurcation_R40_refined_hex_up.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: [288, 144], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: file, path: out/bif34/R40_fine_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.884167
  stop: 16.0
  step: 0.1768
  max_step: 0.7072
  max_points: 30
  eigenvalues: 8
output: {path: out/bif34/R40_fine_hex_up.nc}
