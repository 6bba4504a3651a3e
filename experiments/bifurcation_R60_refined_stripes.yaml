# The R = 60 h ring branch (experiments/bifurcation_R60_stripes.yaml) on 1.5x its grid
# (432 x 216): does its lower stability limit b1 (Sigma_e = 1.06 on 288 x 144) hold? In
# the axisymmetric subspace, stability in the full space.
#   sandbox run experiments/bifurcation_R60_refined_stripes_guess.yaml
#   sandbox continue experiments/bifurcation_R60_refined_stripes.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: [432, 216], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: file, path: out/bif40/R60_fine_stripes_guess.nc}
continuation:
  key: model.material.sigma_e
  start: 0.392963
  stop: 3.497
  step: 0.1572
  max_step: 0.6288
  max_points: 30
  eigenvalues: 8
  subspace: axisymmetric   # the ring state is unstable to m != 0: Newton in the m = 0 part
output: {path: out/bif40/R60_fine_stripes_axisym.nc}
