# The rate check of defects_compression_sweep.yaml (sandbox/studies/defects_compression.py,
# check): the same 48 runs at half the ramp rate (every ramp doubled to 192 e-folds, t_end
# raised by as much: the same hold of 72 e-folds after the ramp, the same frames, the same
# final Sigma_e and seeds), as defects_compression_small_halfrate_sweep.yaml is for the
# reduced sweep.
#   sandbox sweep experiments/defects_compression_halfrate_sweep.yaml --workers 2
#   sandbox report out/defects/defects_compression_halfrate_sweep.nc \
#       --reference out/defects/defects_compression_sweep.nc
study: defects_compression
base:
  geometry: {kind: sphere, radius: 36}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 39270, save_every: 1785}
  trackers: {defects: true}
  protocol:
    ramp: {key: model.material.sigma_e, from: 0.0, to: 1.092, duration: 28560}
vary:
  geometry:
    - {kind: sphere, radius: 36}
    - {kind: sphere, radius: 54}
    - {kind: sphere, radius: 72}
    - {kind: sphere, radius: 99}
    - {kind: sphere, radius: 135}
    - {kind: sphere, radius: 180}
    - {kind: surface_of_revolution, r: "a*sin(theta2)", z: "c*cos(theta2)", constants: {a: 36, c: 54}}
    - {kind: surface_of_revolution, r: "a*sin(theta2)", z: "c*cos(theta2)", constants: {a: 36, c: 72}}
    - {kind: surface_of_revolution, r: "a*sin(theta2)", z: "c*cos(theta2)", constants: {a: 45, c: 30}}
    - {kind: surface_of_revolution, r: "a*sin(theta2)", z: "c*cos(theta2)", constants: {a: 50, c: 25}}
    - {kind: torus, R1: 48, R2: 16}
    - {kind: torus, R1: 80, R2: 16}
  grid:
    - {shape: auto, method: spectral, nodes: gauss_legendre}
    - {shape: auto, method: spectral, nodes: gauss_legendre}
    - {shape: auto, method: spectral, nodes: gauss_legendre}
    - {shape: auto, method: spectral, nodes: gauss_legendre}
    - {shape: auto, method: spectral, nodes: gauss_legendre}
    - {shape: auto, method: spectral, nodes: gauss_legendre}
    - {shape: [360, 180], method: fd, resolution_check: false}
    - {shape: [360, 216], method: fd, resolution_check: false}
    - {shape: [450, 180], method: fd, resolution_check: false}
    - {shape: [500, 160], method: fd, resolution_check: false}
    - {shape: auto, method: spectral}
    - {shape: auto, method: spectral}
  model.material.kappa: [0.027778, 0.018519, 0.013889, 0.010101, 0.007407, 0.005556, 0.02394, 0.021247, 0.025051, 0.024076, 0.020358, 0.01577]
  protocol.ramp.to: [1.092, 0.4851, 0.2729, 0.1443, 0.07762, 0.04366, 0.8108, 0.6386, 0.8877, 0.82, 0.5863, 0.3518]
  protocol.ramp.duration: [28560, 61280, 107200, 200000, 370400, 656800, 37600, 47120, 34560, 37200, 51120, 84000]
  time.t_end: [39270, 84260, 147400, 275000, 509300, 903100, 51700, 64790, 47520, 51150, 70290, 115500]
  time.save_every: [1785, 3830, 6700, 12500, 23150, 41050, 2350, 2945, 2160, 2325, 3195, 5250]
zip: [[geometry, grid, model.material.kappa, protocol.ramp.to, protocol.ramp.duration, time.t_end, time.save_every]]
repeat: 4
output: {path: out/defects/defects_compression_halfrate_sweep.nc}
