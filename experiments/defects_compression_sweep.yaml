# Study: defects after slow compression (sandbox/studies/defects_compression.py), issue 22
# item 3, after Lopez Jimenez, Stoop, Lagrange, Dunkel & Reis, PRL 116, 104301 (2016).
#   sandbox sweep experiments/defects_compression_sweep.yaml --workers 2
#   sandbox report out/defects/defects_compression_sweep.nc
#   (rate check: defects_compression_halfrate_sweep.yaml, twice every ramp with the same
#   hold, reported with --reference out/defects/defects_compression_sweep.nc)
# Eq. (43) with Table I (eta = 0.329, nu = 0.5, c1 = 0.0188) on every surface; kappa = h/R
# on the spheres and h/R_eff (R_eff = sqrt(A/4 pi), the sphere of the same area) on the
# spheroids and tori. Each run ramps Sigma_e linearly from the onset 0 to half the hexagon
# range, 0.5 rho kappa^2 (Eq. 76, rho = 1/c1^2), over 96 e-folds of the final linear growth
# rate sigma(k_c) = gamma0^2/(4 gamma2) - a, then holds Sigma_e for 72 e-folds
# (D24 = 24/sigma: ramp 4 D24, hold 3 D24, a frame every D24/2, 14 frames a run, each
# analysed for defects; out/defects_rate/design.py computes the numbers): the protocol of
# defects_compression_small_sweep.yaml, whose rate check keeps 4 of 6 surfaces within their
# spread (the defects anneal slowly; slower ramps leave fewer of them at every rate tried).
# Surfaces: spheres R = 36, 54, 72, 99, 135, 180 h (R/lambda_c = 4, 6, 8, 11, 15, 20);
# prolate spheroids a = 36 h with c = 54 h, 72 h (aspect 1.5, 2) and oblate ones c = 30 h
# with a = 45 h, c = 25 h with a = 50 h (1.5, 2), on finite-volume grids of 0.63 h along
# the equator (resolution_check off: the calibrated fd rule asks for about 1.6x more points
# each way); tori R1/R2 = 3 (48, 16) and 5 (80, 16); 4 seeds each: 48 runs.
# Estimated cost (docs/guide/defects_noise.md, from timed runs): the four finite-volume
# spheroids and the largest spheres dominate.
study: defects_compression
base:
  geometry: {kind: sphere, radius: 36}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 24990, save_every: 1785}
  trackers: {defects: true}
  protocol:
    ramp: {key: model.material.sigma_e, from: 0.0, to: 1.092, duration: 14280}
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
  protocol.ramp.duration: [14280, 30640, 53600, 100000, 185200, 328400, 18800, 23560, 17280, 18600, 25560, 42000]
  time.t_end: [24990, 53620, 93800, 175000, 324100, 574700, 32900, 41230, 30240, 32550, 44730, 73500]
  time.save_every: [1785, 3830, 6700, 12500, 23150, 41050, 2350, 2945, 2160, 2325, 3195, 5250]
zip: [[geometry, grid, model.material.kappa, protocol.ramp.to, protocol.ramp.duration, time.t_end, time.save_every]]
repeat: 4
output: {path: out/defects/defects_compression_sweep.nc}
