# Issue 21 item 5, first radius: the R = 80 h Table I hexagon branch in Sigma_e, from 0.1
# down through its fold (the hexagons' lower edge) and back along the unstable lower
# branch towards the flat state: `sandbox continue experiments/bifurcation_R80_branch.yaml`
# after the guess (experiments/bifurcation_R80_guess.yaml), then `sandbox report` /
# `sandbox plot` of out/bifurcation_R80_branch.nc. Predicted lower edge: -rho kappa^2/20 =
# -0.0221 (Eqs. 76/82), -9 rho kappa^2/80 = -0.0497 (triad); the hysteresis study's time
# stepping lost the pattern between -0.053 and -0.062 with stages of 20000, between -0.044
# and -0.053 with stages of 40000 (hysteresis_stage_check_R80_sweep.yaml). No eigenvalues
# (folds need none; 4 eigenvalues per point cost about 10 min each on 576 x 288): about
# 1 min per point on 2 cores.
geometry: {kind: sphere, radius: 80}
grid: {shape: [576, 288], method: spectral}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.1}
initial: {kind: file, path: out/bifurcation_R80_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.1
  stop: -0.15
  step: 0.02
  max_step: 0.04
  max_points: 16
  eigenvalues: 0
output: {path: out/bifurcation_R80_branch.nc}
