# Check of the wavelength study (experiments/wavelength_sphere_sweep.yaml): radii R = 20 ...
# 100 h, seeds 0 and 1, on grids 1.5x finer in each direction than the study's automatic
# ones and for twice the time (until steady or t = 6000), so that the degree of most power
# and the verdict on the curvature shift are shown not to be artefacts of the resolution
# or of the time horizon (R = 140 and 200 h, where no shift can be resolved, are left out:
# they are most of the cost). The random start is drawn on the finer grid, so a rerun is a
# new realisation of the same point.
#   sandbox sweep experiments/wavelength_check_sweep.yaml --workers 2
#   sandbox report out/wavelength_check_sweep.nc --reference out/wavelength_sphere_sweep.nc
study: wavelength
base:
  geometry: {kind: sphere, radius: 40}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, sigma_e: 1.0}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 6000, save_every: 1000}
  trackers: {steady_state: {tol: 1.0e-6}}
vary:
  geometry.radius: [20, 24, 30, 40, 50, 60, 80, 100]
  grid.shape: [[288, 144], [288, 144], [270, 136], [288, 144], [360, 180], [432, 216], [576, 288], [720, 360]]
zip: [[geometry.radius, grid.shape]]
repeat: 2
output: {path: out/wavelength_check_sweep.nc}
