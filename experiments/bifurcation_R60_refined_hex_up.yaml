# The R = 60 h hexagon branch up (experiments/bifurcation_R60_hex_up.yaml) on 1.5x its grid
# (432 x 216 against 288 x 144), from the refined guess: is it stable up to the coarse
# branch's end (Sigma_e = 6.094), past Eq. (76)'s b2 = 4 rho kappa^2 = 3.144?
#   sandbox run experiments/bifurcation_R60_refined_hex_guess.yaml
#   sandbox continue experiments/bifurcation_R60_refined_hex_up.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: [432, 216], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: file, path: out/bif34/R60_fine_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.392963
  stop: 5.5
  step: 0.1572
  max_step: 0.6288
  max_points: 30
  eigenvalues: 8
output: {path: out/bif40/R60_fine_hex_up.nc}
