# The rate check of defects_compression_small_sweep.yaml (sandbox/studies/defects_compression.py,
# check): the same runs at half the ramp rate (every ramp duration doubled to 192 e-folds,
# t_end raised by as much: the same hold of 72 e-folds after the ramp, the same frames, the
# same final Sigma_e and seeds).
#   nice -n 10 sandbox sweep experiments/defects_compression_small_halfrate_sweep.yaml --workers 2
#   sandbox report out/defects_rate/defects_compression_small_halfrate_sweep.nc \
#       --reference out/defects_rate/defects_compression_small_sweep.nc -o docs/studies
study: defects_compression
base:
  geometry: {kind: sphere, radius: 36}
  grid: {shape: [180, 90], method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 39270, save_every: 892.5}
  trackers: {defects: true}
  protocol:
    ramp: {key: model.material.sigma_e, from: 0.0, to: 1.092, duration: 28560}
vary:
  geometry:
    - {kind: sphere, radius: 36}
    - {kind: sphere, radius: 45}
    - {kind: sphere, radius: 54}
    - {kind: sphere, radius: 63}
    - {kind: surface_of_revolution, r: "a*sin(theta2)", z: "c*cos(theta2)", constants: {a: 24, c: 36}}
    - {kind: torus, R1: 48, R2: 16}
  grid:
    - {shape: [180, 90], method: spectral, nodes: gauss_legendre}
    - {shape: [216, 108], method: spectral, nodes: gauss_legendre}
    - {shape: [256, 128], method: spectral, nodes: gauss_legendre}
    - {shape: [300, 150], method: spectral, nodes: gauss_legendre}
    - {shape: [240, 120], method: fd, resolution_check: false}
    - {shape: [320, 80], method: spectral}
  model.material.kappa: [0.027778, 0.022222, 0.018519, 0.015873, 0.03591, 0.020358]
  protocol.ramp.to: [1.092, 0.6986, 0.4851, 0.3564, 1.824, 0.5863]
  protocol.ramp.duration: [28560, 43280, 61280, 82400, 18000, 51120]
  time.t_end: [39270, 59510, 84260, 113300, 24750, 70290]
  time.save_every: [892.5, 1352.5, 1915, 2575, 562.5, 1597.5]
zip: [[geometry, grid, model.material.kappa, protocol.ramp.to, protocol.ramp.duration, time.t_end, time.save_every]]
repeat: 4
output: {path: out/defects_rate/defects_compression_small_halfrate_sweep.nc}
