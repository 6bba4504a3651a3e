# Study: defects after a quench through onset (sandbox/studies/defects_quench.py), issue 22
# item 4, after Stoop & Dunkel, Soft Matter 14, 2329 (2018): Kibble-Zurek scaling.
#   sandbox sweep experiments/defects_quench_sweep.yaml --workers 2
#   sandbox report out/defects/defects_quench_sweep.nc
# Eq. (43) with Table I (eta = 0.329, nu = 0.5, c1 = 0.0188) and additive noise
# (model.noise, strength 1e-3, its seed = the start's seed) on a sphere R = 36 h and a torus
# R1 = 36 h, R2 = 12 h (kappa = h/R_eff = 1/sqrt(pi R1 R2), the sphere of the same area).
# Each run ramps Sigma_e linearly from -0.2 rho kappa^2 through the onset 0 to
# +0.9 rho kappa^2 (below the labyrinths' edge rho kappa^2; rho = 1/c1^2: one width of the
# hexagon range of Eq. 76 per tau_Q, so the ramp lasts 1.1 tau_Q and crosses onset at
# 0.2 tau_Q), then holds Sigma_e for 1500 tau_h; 40 frames a run, each analysed for defects,
# but frames at most 312.5 tau_h apart (tau_Q >= 3.16 10^4: 116 and 357 frames): the
# formation time is interpolated between frames and the density read at the first lattice
# frame after it, and 40 frames of tau_Q = 10^5 (2787.5 apart) put the formation 750-800 tau_h
# late and read the density up to 2800 tau_h after it (0.119 instead of 0.187 per lambda_c^2).
# tau_Q = 100, 316, 1000, 3162, 10^4, 3.16 10^4, 10^5 (three decades: the patterns of
# tau_Q >= 1000 form during the ramp, those of 100 after it), 5 seeds: 70 runs.
# The spectral-tail guard is off (trackers.resolution: false): white noise fills the
# resolved spectrum by design, which the guard reads as under-resolution.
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
  protocol.ramp.duration: [110, 347.9, 1100, 3479, 11000, 34790, 110000]
  time.t_end: [1610, 1847.9, 2600, 4979, 12500, 36290, 111500]
  time.save_every: [40.25, 46.2, 65, 124.5, 312.5, 312.5, 312.5]
  model.noise.seed: [0, 1, 2, 3, 4]
  initial.seed: [0, 1, 2, 3, 4]
zip:
  - [geometry, grid, model.material.kappa, protocol.ramp.from, protocol.ramp.to]
  - [protocol.ramp.duration, time.t_end, time.save_every]
  - [model.noise.seed, initial.seed]
output: {path: out/defects/defects_quench_sweep.nc}
