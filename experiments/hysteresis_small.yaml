# Hysteresis of the wrinkling pattern on a sphere of R = 60 h (kappa = h/R = 1/60): the
# excess stress Sigma_e goes up from the hexagon range through the bistable one into the
# labyrinth range and back down (protocol.continuation; README, "Protocols"). Table I
# (Eq. 76 with rho = 1/c1^2): hexagons below rho*kappa^2 = 0.79, bistable up to
# 4*rho*kappa^2 = 3.14, labyrinths above. Each stage starts from the final state of the
# one before and runs to its steady state (at most t_max): on the way up the hexagons
# should survive into the bistable range, on the way down the labyrinths.
geometry: {kind: sphere, radius: 60}
grid: {shape: [256, 128], method: spectral}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188}     # kappa = h/R; sigma_e set per stage
initial: {kind: random, amplitude: 0.01, seed: 2}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {save_every: 250}
trackers: {progress: true}
protocol:
  continuation:
    key: model.material.sigma_e
    values: [0.4, 1.0, 2.0, 3.5, 2.0, 1.0, 0.4]
    until: steady
    t_max: 5000
    tol: 2.0e-6
output: {path: out/hysteresis_small.nc}
