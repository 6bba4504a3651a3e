# Issue 21 item 5, the study `bifurcation` at R = 40 h (Table I, kappa = 1/40,
# rho kappa^2 = 1.7683; Table I's a = 0 at Sigma_e = 3.333 = 1.885 rho kappa^2,
# beyond it the uniform mode grows and the normal form does not hold).
# The hexagon branch from the same stable start UP to where it loses stability (b2 of
# Eq. (76): 4 rho kappa^2 = 7.073; triad 9 rho kappa^2 = 15.92) or Sigma_e = 8.0 (past
# Eq. (76)'s b2), 8 eigenvalues per point:
#   sandbox continue experiments/bifurcation_R40_hex_up.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: file, path: out/bif28/bifurcation_R40_hex_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.884167
  stop: 8.0
  step: 0.1768
  max_step: 0.7072
  max_points: 30
  eigenvalues: 8
output: {path: out/bif28/bifurcation_R40_hex_up.nc}
