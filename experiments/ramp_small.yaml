# A slow ramp of the excess stress on the sphere of experiments/hysteresis_small.yaml
# (R = 60 h): Sigma_e rises linearly from 0.4 (hexagons) to 3.5 (labyrinths, Eq. 76)
# over 20000 tau_h, then stays there up to t_end (protocol.ramp; README, "Protocols").
# The frames carry sigma_e(time); compare with the continuation's stages.
geometry: {kind: sphere, radius: 60}
grid: {shape: [256, 128], method: spectral}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188}     # kappa = h/R; sigma_e follows the ramp
initial: {kind: random, amplitude: 0.01, seed: 2}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 25000, save_every: 250}
trackers: {progress: true}
protocol:
  ramp: {key: model.material.sigma_e, from: 0.4, to: 3.5, duration: 20000}
output: {path: out/ramp_small.nc}
