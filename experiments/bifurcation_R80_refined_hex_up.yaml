# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon branch up from Sigma_e = 0.5 rho kappa^2 at R = 80 h on 576 x 288 (1.5x the
# study's 384 x 192), through the branch point at Sigma_e = 1.947 that 384 x 192 gives (b2;
# Eq. (76) 4 rho kappa^2 = 1.768); otherwise the scene experiments/bifurcation_R80_hex_up.yaml
# with continuation.stop = 2.3 and max_points = 12
#   sandbox run experiments/bifurcation_R80_refined_hex_guess.yaml
#   sandbox continue experiments/bifurcation_R80_refined_hex_up.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: [576, 288], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: file, path: out/bif37/R80_fine_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.221042
  stop: 2.3
  step: 0.0884
  max_step: 0.7072
  max_points: 12
  eigenvalues: 8
output: {path: out/bif38/R80_fine_hex_up.nc}
