# Issue 21 item 5, the study `bifurcation` at R = 80 h (Table I, kappa = 1/80,
# rho kappa^2 = 0.44208). The hexagon branch from its Newton-converged start at
# Sigma_e = 0.5 rho kappa^2 = 0.221042 (the guess of experiments/bifurcation_R80_hex_guess.yaml)
# DOWN through its fold or the branch point where it first loses stability (the hexagons' lower edge; Eq. (76) -rho kappa^2/20 = -0.0221, triad -9 rho kappa^2/80 = -0.0497; the hysteresis study's edge -0.053 ... -0.062), 8 eigenvalues per point:
#   sandbox run experiments/bifurcation_R80_hex_guess.yaml
#   sandbox continue experiments/bifurcation_R80_hex_down.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: file, path: out/bif33/bifurcation_R80_hex_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.221042
  stop: -0.2
  step: 0.0884
  max_step: 0.1768
  max_points: 30
  eigenvalues: 8
output: {path: out/bif33/bifurcation_R80_hex_down.nc}
