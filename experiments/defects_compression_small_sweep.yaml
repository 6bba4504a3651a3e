# Reduced study: defects after slow compression (sandbox/studies/defects_compression.py),
# the reduced version of defects_compression_sweep.yaml (issue 22 item 3).
#   nice -n 10 sandbox sweep experiments/defects_compression_small_sweep.yaml --workers 2
#   sandbox report out/defects_rate/defects_compression_small_sweep.nc -o docs/studies
# Eq. (43) with Table I (eta = 0.329, nu = 0.5, c1 = 0.0188) on every surface; kappa = h/R
# on the spheres and h/R_eff (R_eff = sqrt(A/4 pi), the sphere of the same area) on the
# spheroid and the torus. Each run ramps Sigma_e linearly from the onset 0 to half the
# hexagon range, 0.5 rho kappa^2 (Eq. 76, rho = 1/c1^2), over a duration of 96 e-folds of
# the final linear growth rate sigma(k_c) = gamma0^2/(4 gamma2) - a, then holds Sigma_e for
# 72 e-folds (D24 = 24/sigma: ramp 4 D24, hold 3 D24, a frame every D24/4;
# out/defects_rate/design.py computes the numbers). The defects anneal slowly and keep
# falling with slower ramps (docs/guide/defects_noise.md, "Rate check"): with ramps of 24,
# 48, 96, 192, 384 e-folds and the same 72-e-fold hold the R = 63 h sphere keeps 69, 62, 52,
# 49, 43 disclinations (4 seeds); halving the ramp of 96 e-folds keeps 4 of the 6 surfaces
# within their spread (the other halvings 3, 3 and 2 of 6): the cheapest of the rates tried
# that does best; none keeps all 6.
# Reduced against the full sweep: spheres R = 36 ... 63 h (R/lambda_c = 4 ... 7,
# not 4 ... 20), one prolate spheroid (aspect 1.5) on a finite-volume grid
# below the calibrated resolution rule (240 x 120, resolution_check off: the rule asks for
# 576 x 288), one torus (R1/R2 = 3); no oblate spheroid, no second torus; 4 seeds.
# Its rate check is defects_compression_small_halfrate_sweep.yaml (twice the ramp, the same hold).
study: defects_compression
base:
  geometry: {kind: sphere, radius: 36}
  grid: {shape: [180, 90], method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 24990, save_every: 892.5}
  trackers: {defects: true}
  protocol:
    ramp: {key: model.material.sigma_e, from: 0.0, to: 1.092, duration: 14280}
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
  protocol.ramp.duration: [14280, 21640, 30640, 41200, 9000, 25560]
  time.t_end: [24990, 37870, 53620, 72100, 15750, 44730]
  time.save_every: [892.5, 1352.5, 1915, 2575, 562.5, 1597.5]
zip: [[geometry, grid, model.material.kappa, protocol.ramp.to, protocol.ramp.duration, time.t_end, time.save_every]]
repeat: 4
output: {path: out/defects_rate/defects_compression_small_sweep.nc}
