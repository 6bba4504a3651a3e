# Quickstart: hexagonal wrinkles on a small sphere (R = 30 h), about a minute on 2 cores.
# Eq. (43) with Table I coefficients from material parameters (kappa = h/R = 1/30).
geometry: {kind: sphere, radius: 30}
grid: {shape: [128, 64], method: spectral}
model:
  equation: eq43
  material: {kappa: 0.0333333333333333, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.6}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 1500, save_every: 50}
trackers: {progress: true, steady_state: {tol: 1.0e-6}}
output: {path: out/quickstart.nc}
