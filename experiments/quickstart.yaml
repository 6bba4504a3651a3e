# Quickstart: hexagonal wrinkles on a sphere of R = 40 h, well under a minute on 2 cores.
# Eq. (43) with the Table I coefficients of material parameters (kappa = h/R = 1/40,
# PDMS-like film: eta = 3 Es/Ef = 0.329, nu = 0.5, excess stress Sigma_e = 0.6).
geometry: {kind: sphere, radius: 40}
grid: {shape: [192, 96], method: spectral}
model:
  equation: eq43
  material: {kappa: 0.025, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.6}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 10000, save_every: 250}
trackers: {progress: true, steady_state: {tol: 1.0e-6}}
output: {path: out/quickstart.nc}
