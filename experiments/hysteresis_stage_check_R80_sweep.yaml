# Check of the hysteresis study's edges at R = 80 h against the stage length: the R = 80 h
# continuation of experiments/hysteresis_sphere_sweep.yaml (576 x 288) with stages of
# t_max = 40000, twice the study's (experiments/hysteresis_stage_check_sweep.yaml does the
# same at R = 60 h, where every edge held). A pattern just beyond its stability limit
# decays slowly, so an edge found in a fixed time can lie beyond the limit. Result (2870 s):
# the hexagon and labyrinth edges hold; the pattern's lower edge moves from -0.053...-0.062
# to -0.044...-0.053, towards the fold at -0.0322 of experiments/bifurcation_R80_branch.yaml.
#   sandbox sweep experiments/hysteresis_stage_check_R80_sweep.yaml --workers 1
#   sandbox report out/hysteresis_stage_check_R80_sweep.nc --reference out/hysteresis_sphere_sweep.nc
study: hysteresis
base:
  geometry: {kind: sphere, radius: 80}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {save_every: 1000}
  trackers: {pattern: true}
  protocol:
    continuation:
      key: model.material.sigma_e
      values: [0.1326, 0.2653, 0.4421, 0.6631, 0.8842, 1.326, 1.768, 2.21, 2.653, 3.095, 3.537, 3.979, 4.421, 3.979, 3.537, 3.095, 2.653, 2.21, 1.768, 1.326, 0.8842, 0.6631, 0.4421, 0.2653, 0.1326, 0.08842, 0.04421, 0.0221, 0.0, -0.008842, -0.01768, -0.02653, -0.03537, -0.04421, -0.05305, -0.06189, -0.07515, -0.08842, -0.1105, -0.1326, -0.08842, -0.04421, -0.02653, -0.008842, 0.008842, 0.04421, 0.1326]
      until: time
      t_max: 40000
vary:
  geometry.radius: [80]
  grid.shape: [[576, 288]]
zip: [[geometry.radius, grid.shape]]
output: {path: out/hysteresis_stage_check_R80_sweep.nc}
