# Issue 21 item 5, the study `bifurcation` at R = 60 h (Table I, kappa = 1/60,
# rho kappa^2 = 0.78593; Table I's a = 0 at Sigma_e = 3.041 = 3.869 rho kappa^2,
# beyond it the uniform mode grows and the normal form does not hold).
# The hexagon branch from the same stable start UP to where it loses stability (b2 of
# Eq. (76): 4 rho kappa^2 = 3.144; triad 9 rho kappa^2 = 7.073) or Sigma_e = 5.5 (7 rho
# kappa^2, past the hysteresis study's give-way at 3.93-4.72), 8 eigenvalues per point:
#   sandbox continue experiments/bifurcation_R60_hex_up.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: file, path: out/bif28/bifurcation_R60_hex_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.392963
  stop: 5.5
  step: 0.1572
  max_step: 0.6288
  max_points: 30
  eigenvalues: 8
output: {path: out/bif28/bifurcation_R60_hex_up.nc}
