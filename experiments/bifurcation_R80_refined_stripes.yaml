# The R = 80 h ring branch (experiments/bifurcation_R80_stripes.yaml) on 1.5x its grid
# (576 x 288): is it still never stable (2-8 unstable modes over Sigma_e 0.221 ... 2.227 on
# 384 x 192)? In the axisymmetric subspace, stability in the full space.
#   sandbox run experiments/bifurcation_R80_refined_stripes_guess.yaml
#   sandbox continue experiments/bifurcation_R80_refined_stripes.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: [576, 288], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: file, path: out/bif40/R80_fine_stripes_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.221042
  stop: 2.0
  step: 0.0884
  max_step: 0.3536
  max_points: 30
  eigenvalues: 8
  subspace: axisymmetric   # the ring state is unstable to m != 0: Newton in the m = 0 part
output: {path: out/bif40/R80_fine_stripes_axisym.nc}
