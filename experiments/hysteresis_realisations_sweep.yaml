# Study: hysteresis on spheres (sandbox/studies/hysteresis.py) over realisations: the
# continuations of experiments/hysteresis_sphere_sweep.yaml (R = 60, 80 h, the same 47
# stages of t_max = 20000 on 432 x 216 and 576 x 288, rtol = 1e-3) from three random starts
# (initial.seed 0, 1, 2: three lattice histories), each stage k >= 1 kicked by 1e-3 h of
# seeded noise (protocol.continuation.kick, seed = the start's seed), so that a flat state
# is not a noise-free u ~ 1e-59 that nothing grows from in a stage and the pattern can
# return going up. The report gives each branch edge over the realisations as min / median
# / max (sandbox.studies.hysteresis.spread; tables "spread"). Six continuations of about the
# study's cost each: many hours on two cores (tests/test_studies.py runs a tiny version).
#   sandbox sweep experiments/hysteresis_realisations_sweep.yaml --workers 2
#   sandbox report out/hysteresis_realisations_sweep.nc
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
      kick: {amplitude: 1.0e-3, seed: 0}
vary:
  geometry.radius: [60, 80]
  grid.shape: [[432, 216], [576, 288]]
  protocol.continuation.values:
    - [0.2358, 0.4716, 0.7859, 1.179, 1.572, 2.358, 3.144, 3.93, 4.716, 5.501, 6.287, 7.073, 7.859, 7.073, 6.287, 5.501, 4.716, 3.93, 3.144, 2.358, 1.572, 1.179, 0.7859, 0.4716, 0.2358, 0.1572, 0.07859, 0.0393, 0.0, -0.01572, -0.03144, -0.04716, -0.06287, -0.07859, -0.09431, -0.11, -0.1336, -0.1572, -0.1965, -0.2358, -0.1572, -0.07859, -0.04716, -0.01572, 0.01572, 0.07859, 0.2358]
    - [0.1326, 0.2653, 0.4421, 0.6631, 0.8842, 1.326, 1.768, 2.21, 2.653, 3.095, 3.537, 3.979, 4.421, 3.979, 3.537, 3.095, 2.653, 2.21, 1.768, 1.326, 0.8842, 0.6631, 0.4421, 0.2653, 0.1326, 0.08842, 0.04421, 0.0221, 0.0, -0.008842, -0.01768, -0.02653, -0.03537, -0.04421, -0.05305, -0.06189, -0.07515, -0.08842, -0.1105, -0.1326, -0.08842, -0.04421, -0.02653, -0.008842, 0.008842, 0.04421, 0.1326]
  initial.seed: [0, 1, 2]
  protocol.continuation.kick.seed: [0, 1, 2]
zip:
  - [geometry.radius, grid.shape, protocol.continuation.values]
  - [initial.seed, protocol.continuation.kick.seed]
output: {path: out/hysteresis_realisations_sweep.nc}
