# Issue 21 item 5, the study `bifurcation` at R = 80 h (Table I, kappa = 1/80,
# rho kappa^2 = 0.44209; Table I's a = 0 at Sigma_e = 2.941 = 6.65 rho kappa^2,
# beyond it the uniform mode grows and the normal form does not hold).
# The guess of experiments/bifurcation_R80_stripes.yaml: the axisymmetric ring state
# (rings around the theta2 axis at k_c, depth 1 h, no noise) at Sigma_e = 0.5 rho kappa^2,
# integrated a short time (an axisymmetric start stays axisymmetric; Newton from the raw
# rings needs many pseudo-time steps):
#   sandbox run experiments/bifurcation_R80_stripes_guess.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: stripes, amplitude: 1.0, noise: 0.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 1000, save_every: 250}
trackers: {progress: false}
output: {path: out/bif34/bifurcation_R80_stripes_guess.nc}
