# Issue 21 item 5, the study `bifurcation` at R = 80 h (Table I, kappa = 1/80,
# rho kappa^2 = 0.44208). The hexagon branch from its Newton-converged start at
# Sigma_e = 0.5 rho kappa^2 = 0.221042 (the guess of experiments/bifurcation_R80_hex_guess.yaml)
# UP to where it loses stability (b2 of Eq. (76): 4 rho kappa^2 = 1.768; triad 9 rho kappa^2 = 3.979; the phase study keeps hexagons at R = 80 h to 10 rho kappa^2) or Sigma_e = 4.5, 8 eigenvalues per point:
#   sandbox run experiments/bifurcation_R80_hex_guess.yaml
#   sandbox continue experiments/bifurcation_R80_hex_up.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: file, path: out/bif33/bifurcation_R80_hex_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.221042
  stop: 4.5
  step: 0.0884
  max_step: 0.7072
  max_points: 30
  eigenvalues: 8
output: {path: out/bif33/bifurcation_R80_hex_up.nc}
