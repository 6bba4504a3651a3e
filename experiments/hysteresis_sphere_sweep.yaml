# Study: hysteresis on spheres (sandbox/studies/hysteresis.py), the seed's Fig. 4.
#   sandbox sweep experiments/hysteresis_sphere_sweep.yaml --workers 2
#   sandbox report out/hysteresis_sphere_sweep.nc
# Two radii, R = 60 h and 80 h (kappa = h/R), on grids 1.5x the automatic shape in each
# direction (432 x 216, 576 x 288) with stages of t_max = 20000, Table I material
# (eta = 0.329, nu = 0.5, c1 = 0.0188), each one quasi-static continuation of Sigma_e
# (protocol.continuation): up from 0.3 rho kappa^2 to 10 rho kappa^2 and back to 0.3
# (through the bistable band of Eq. 76, rho kappa^2 to 4 rho kappa^2, and of the triad
# projection, 9/4 to 9 rho kappa^2), on down through onset to -0.3 rho kappa^2 (hexagons
# should survive to -delta Sigma_e = -rho kappa^2/20, Eq. 82; -9 rho kappa^2/80 by the
# triad) and back up to 0.3 rho kappa^2. The values are those multiples of rho kappa^2
# ([0.3, 0.6, 1, 1.5, 2, 3, 4, 5, 6, 7, 8, 9, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1.5, 1, 0.6, 0.3,
# 0.2, 0.1, 0.05, 0, -0.02, -0.04, -0.06, -0.08, -0.1, -0.12, -0.14, -0.17, -0.2, -0.25,
# -0.3, -0.2, -0.1, -0.06, -0.02, 0.02, 0.1, 0.3]), to 4 digits. Each stage runs for t_max
# (until: time: near onset every rate is small, so an absolute steady-state threshold
# would end stages before they have moved).
# The grid and the stage length are where the edges stop moving:
# - the R = 80 hexagons broke up going up at 1.77-2.21 on the automatic grid with stages of
#   3000, 5000 and 10000, and on these grids with 5000; with 10000 and more they survive
#   to the end of the range;
# - the R = 60 pattern survived down to -0.11 ... -0.134 with stages of 10000, and to
#   -0.094 ... -0.11 with 20000 and 40000 (hysteresis_stage_check_sweep.yaml): a pattern
#   just beyond its stability limit decays slowly, so an edge found in too short a time
#   lies beyond the limit;
# - grids 1.5x finer again (hysteresis_check_sweep.yaml) keep every edge.
# docs/studies/hysteresis_sphere_sweep.hysteresis.md is the report.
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
      t_max: 20000
vary:
  geometry.radius: [60, 80]
  grid.shape: [[432, 216], [576, 288]]
  protocol.continuation.values:
    - [0.2358, 0.4716, 0.7859, 1.179, 1.572, 2.358, 3.144, 3.93, 4.716, 5.501, 6.287, 7.073, 7.859, 7.073, 6.287, 5.501, 4.716, 3.93, 3.144, 2.358, 1.572, 1.179, 0.7859, 0.4716, 0.2358, 0.1572, 0.07859, 0.0393, 0.0, -0.01572, -0.03144, -0.04716, -0.06287, -0.07859, -0.09431, -0.11, -0.1336, -0.1572, -0.1965, -0.2358, -0.1572, -0.07859, -0.04716, -0.01572, 0.01572, 0.07859, 0.2358]
    - [0.1326, 0.2653, 0.4421, 0.6631, 0.8842, 1.326, 1.768, 2.21, 2.653, 3.095, 3.537, 3.979, 4.421, 3.979, 3.537, 3.095, 2.653, 2.21, 1.768, 1.326, 0.8842, 0.6631, 0.4421, 0.2653, 0.1326, 0.08842, 0.04421, 0.0221, 0.0, -0.008842, -0.01768, -0.02653, -0.03537, -0.04421, -0.05305, -0.06189, -0.07515, -0.08842, -0.1105, -0.1326, -0.08842, -0.04421, -0.02653, -0.008842, 0.008842, 0.04421, 0.1326]
zip: [[geometry.radius, grid.shape, protocol.continuation.values]]
output: {path: out/hysteresis_sphere_sweep.nc}
