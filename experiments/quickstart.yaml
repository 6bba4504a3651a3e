# Quickstart: hexagonal wrinkles on a sphere of R = 40 h, well under a minute on 2 cores.
# Eq. (43) with the Table I coefficients of material parameters (kappa = h/R = 1/40,
# PDMS-like film: eta = 3 Es/Ef = 0.329, nu = 0.5, excess stress Sigma_e = 0.6).
geometry: {kind: sphere, radius: 40}
grid: {shape: [192, 96], method: spectral}
model:
  equation: eq43
  material: {kappa: 0.025, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.6}
initial: {kind: random, amplitude: 0.01, seed: 1}
# rtol 1e-3 is a demonstration's tolerance: the time error of this run is about 1 % (a fine
# etdrk4 reference: 1.0 % at t = 4000; the run's own estimate, time_error_estimate, 1.8 %),
# so its accuracy check is set to 5 % here; the default tol is 1e-3 (solver.accuracy).
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3, accuracy: {tol: 0.05}}
time: {t_end: 10000, save_every: 250}
trackers: {progress: true, steady_state: {tol: 1.0e-6}}
output: {path: out/quickstart.nc}
