# The R = 80 h ring state on 576 x 288 at single values of Sigma_e, from its guess
# (experiments/bifurcation_R80_refined_stripes_guess.yaml): where the ring branch
# (bifurcation_R80_refined_stripes.yaml) has its least stable pair nearest zero, does the
# pair cross? Newton in the axisymmetric subspace, 8 eigenvalues of the full space:
#   sandbox steady experiments/bifurcation_R80_refined_ring_steady.yaml --subspace axisymmetric \
#     --eigenvalues 8 --set model.material.sigma_e=0.80 -o out/bif40/R80_fine_ring_0.80.nc
geometry: {kind: sphere, radius: 80}
grid: {shape: [576, 288], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.82}
initial: {kind: file, path: out/bif40/R80_fine_stripes_guess.nc}
output: {path: out/bif40/R80_fine_ring_steady.nc}
