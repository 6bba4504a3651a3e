# Study: wavelength against curvature on spheres (sandbox/studies/wavelength.py).
#   sandbox sweep experiments/wavelength_sphere_sweep.yaml --workers 2
#   sandbox report out/wavelength_sphere_sweep.nc
# Table I material (eta = 3Es/Ef = 0.329, nu = 0.5, Sigma_e = 1.0; kappa = h/R follows the
# radius) from small random data, 2 seeds per radius, until steady or t = 3000. The grid
# is the smallest that resolves lambda_c by the calibrated rule (grid.shape: auto). The
# report compares the degree of most power with the linear theory on the sphere and the
# wavelength with Eqs. (47b) and (57); docs/studies/wavelength.md is its output.
study: wavelength
base:
  geometry: {kind: sphere, radius: 40}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, sigma_e: 1.0}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 3000, save_every: 500}
  trackers: {steady_state: {tol: 1.0e-6}}
vary:
  geometry.radius: [20, 24, 30, 40, 50, 60, 80, 100, 140, 200]
repeat: 2
output: {path: out/wavelength_sphere_sweep.nc}
