# Issue 21 item 5, the study `bifurcation` at R = 80 h (Table I, kappa = 1/80,
# rho kappa^2 = 0.44209; Table I's a = 0 at Sigma_e = 2.941 = 6.65 rho kappa^2,
# beyond it the uniform mode grows and the normal form does not hold).
# The stripe-like branch: the axisymmetric ring state (rings around the theta2 axis at
# k_c) is a steady state by symmetry; from its guess (experiments/bifurcation_R80_stripes_guess.yaml)
# at Sigma_e = 0.5 rho kappa^2 the branch goes UP through its stability limit (b1 of
# Eq. (76): rho kappa^2 = 0.4421; triad 9 rho kappa^2/4 = 0.9947) to Sigma_e = 2.0
# (4.5 rho kappa^2), 8 eigenvalues per point:
#   sandbox run experiments/bifurcation_R80_stripes_guess.yaml
# The branch is followed among the axisymmetric states (continuation.subspace); each
# point's eigenvalues are the full space's, where the ring state's m != 0 modes live.
#   sandbox continue experiments/bifurcation_R80_stripes.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: auto, method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: file, path: out/bif34/bifurcation_R80_stripes_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.221042
  stop: 2.0
  step: 0.0884
  max_step: 0.3536
  max_points: 30
  eigenvalues: 8
  subspace: axisymmetric   # the ring state is unstable to m != 0: Newton in the m = 0 part
output: {path: out/bif34/bifurcation_R80_stripes_axisym.nc}
