# Reduced study: defects after a quench through onset (sandbox/studies/defects_quench.py),
# the ten-minute version of defects_quench_sweep.yaml (issue 22 item 4).
#   nice -n 10 sandbox sweep experiments/defects_quench_small_sweep.yaml --workers 1
#   sandbox report out/defects/defects_quench_small_sweep.nc -o docs/studies
# Eq. (43) with Table I (eta = 0.329, nu = 0.5, c1 = 0.0188) and additive noise
# (model.noise, strength 1e-3, its seed = the start's seed) on a sphere R = 36 h and a torus
# R1 = 36 h, R2 = 12 h (kappa = h/R_eff = 1/sqrt(pi R1 R2), the sphere of the same area).
# Each run ramps Sigma_e linearly from -0.2 rho kappa^2 through the onset 0 to
# +0.9 rho kappa^2 (below the labyrinths' edge rho kappa^2) (rho = 1/c1^2: one width of the hexagon range of Eq. 76 per tau_Q, so the
# ramp lasts 1.1 tau_Q and crosses onset at 0.2 tau_Q), then holds Sigma_e for 1500 tau_h.
# The spectral-tail guard is off (trackers.resolution: false): white noise fills the
# resolved spectrum by design, which the guard reads as under-resolution.
# Reduced against the full sweep: tau_Q = 100, 1000, 10000 (three values over two decades,
# not five), 3 seeds (not 5), 30 frames a run; the sphere has R/lambda_c = 4 and ~200
# dimples, the torus ~170. The fast quenches form their pattern after the ramp has ended.
study: defects_quench
base:
  geometry: {kind: sphere, radius: 36}
  grid: {shape: [180, 90], method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188}
    noise: {strength: 1.0e-3, seed: 0}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 1610, save_every: 53.67}
  trackers: {defects: true, resolution: false}
  protocol:
    ramp: {key: model.material.sigma_e, from: -0.4366, to: 1.965, duration: 110}
vary:
  geometry:
    - {kind: sphere, radius: 36}
    - {kind: torus, R1: 36, R2: 12}
  grid:
    - {shape: [180, 90], method: spectral, nodes: gauss_legendre}
    - {shape: [240, 60], method: spectral}
  model.material.kappa: [0.027778, 0.027145]
  protocol.ramp.from: [-0.4366, -0.4169]
  protocol.ramp.to: [1.965, 1.876]
  protocol.ramp.duration: [110, 1100, 11000]
  time.t_end: [1610, 2600, 12500]
  time.save_every: [53.67, 86.67, 416.7]
  model.noise.seed: [0, 1, 2]
  initial.seed: [0, 1, 2]
zip:
  - [geometry, grid, model.material.kappa, protocol.ramp.from, protocol.ramp.to]
  - [protocol.ramp.duration, time.t_end, time.save_every]
  - [model.noise.seed, initial.seed]
output: {path: out/defects/defects_quench_small_sweep.nc}
