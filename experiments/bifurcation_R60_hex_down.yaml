# Issue 21 item 5, the study `bifurcation` at R = 60 h (Table I, kappa = 1/60,
# rho kappa^2 = 0.78593; Table I's a = 0 at Sigma_e = 3.041 = 3.869 rho kappa^2,
# beyond it the uniform mode grows and the normal form does not hold).
# The hexagon branch from its stable start (the Newton-converged guess of
# experiments/bifurcation_R60_hex_guess.yaml, 0 unstable modes at Sigma_e = 0.5 rho kappa^2)
# DOWN through its fold (the hexagons' lower edge; Eq. (76) -rho kappa^2/20 = -0.0393,
# Eq. (78) -4(Bu*)^2/45, triad -9 rho kappa^2/80 = -0.08842) and back along the
# unstable lower branch, 8 eigenvalues per point:
#   sandbox run experiments/bifurcation_R60_hex_guess.yaml
#   (the stable start alone, with its eigenvalues: sandbox steady
#   experiments/bifurcation_R60_hex_guess.yaml --eigenvalues 8 --set initial.kind=file
#   --set initial.path=out/bif28/bifurcation_R60_hex_guess.nc)
#   sandbox continue experiments/bifurcation_R60_hex_down.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: file, path: out/bif28/bifurcation_R60_hex_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.392963
  stop: -0.1965
  step: 0.1572
  max_step: 0.3144
  max_points: 12
  eigenvalues: 8
output: {path: out/bif28/bifurcation_R60_hex_down.nc}
