# The R = 40 h ring branch (experiments/bifurcation_R40_stripes.yaml) on 1.5x its grid
# (288 x 144): does its lower stability limit b1 (Sigma_e = 3.356 on 192 x 96, past
# Table I's a = 0 at 3.333) hold? In the axisymmetric subspace, stability in the full space.
#   sandbox run experiments/bifurcation_R40_refined_stripes_guess.yaml
#   sandbox continue experiments/bifurcation_R40_refined_stripes.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: [288, 144], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: file, path: out/bif40/R40_fine_stripes_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.884167
  stop: 3.833
  step: 0.1768
  max_step: 0.7072
  max_points: 30
  eigenvalues: 8
  subspace: axisymmetric   # the ring state is unstable to m != 0: Newton in the m = 0 part
output: {path: out/bif40/R40_fine_stripes_axisym.nc}
