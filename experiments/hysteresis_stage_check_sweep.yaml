# Check of the hysteresis study's near-onset edge at R = 60 h against the stage length:
# the R = 60 h continuation of experiments/hysteresis_sphere_sweep.yaml (432 x 216) with
# stages of t_max = 40000, twice the study's. With 10000 the pattern survived down to
# -0.11 ... -0.134, with 20000 to -0.094 ... -0.11: a pattern just beyond its stability
# limit decays slowly, so an edge found in a fixed time lies beyond the limit and moves
# towards it as the stages lengthen, until they are long enough. (R = 80 h kept every
# edge from 10000 to 20000.)
#   sandbox sweep experiments/hysteresis_stage_check_sweep.yaml --workers 1
#   sandbox report out/hysteresis_stage_check_sweep.nc --reference out/hysteresis_sphere_sweep.nc
study: hysteresis
base:
  geometry: {kind: sphere, radius: 60}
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
      values: [0.2358, 0.4716, 0.7859, 1.179, 1.572, 2.358, 3.144, 3.93, 4.716, 5.501, 6.287, 7.073, 7.859, 7.073, 6.287, 5.501, 4.716, 3.93, 3.144, 2.358, 1.572, 1.179, 0.7859, 0.4716, 0.2358, 0.1572, 0.07859, 0.0393, 0.0, -0.01572, -0.03144, -0.04716, -0.06287, -0.07859, -0.09431, -0.11, -0.1336, -0.1572, -0.1965, -0.2358, -0.1572, -0.07859, -0.04716, -0.01572, 0.01572, 0.07859, 0.2358]
      until: time
      t_max: 40000
vary:
  geometry.radius: [60]
  grid.shape: [[432, 216]]
zip: [[geometry.radius, grid.shape]]
output: {path: out/hysteresis_stage_check_sweep.nc}
