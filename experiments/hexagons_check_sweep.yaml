# Check of the hexagons study (experiments/hexagons_sphere_sweep.yaml): the same 12 runs
# (six radii, seeds 0 and 1, Sigma_e = rho kappa^2 / 2) on grids 1.5x finer in each
# direction than the study's automatic ones (192x96 ... 576x288) and for twice the time
# (t = 40000), so that the classes, amplitudes and lattices are shown not to be artefacts
# of the resolution or of the time horizon (the study's R = 20 h, seed 1 run ends "mixed").
# The random start is drawn on the finer grid, so a rerun is a new realisation of the
# same point.
#   sandbox sweep experiments/hexagons_check_sweep.yaml --workers 2
#   sandbox report out/hexagons_check_sweep.nc --reference out/hexagons_sphere_sweep.nc
study: hexagons
base:
  geometry: {kind: sphere, radius: 20}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 3.537}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 40000, save_every: 4000}
vary:
  geometry.radius: [20, 30, 40, 60, 80, 120]
  model.material.sigma_e: [3.537, 1.572, 0.8842, 0.393, 0.221, 0.09824]
  grid.shape: [[288, 144], [270, 136], [288, 144], [432, 216], [576, 288], [864, 432]]
zip: [[geometry.radius, model.material.sigma_e, grid.shape]]
repeat: 2
output: {path: out/hexagons_check_sweep.nc}
