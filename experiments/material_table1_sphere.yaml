# A scene from material parameters through Table I: PDMS-like film on a sphere of
# R = 60 h with excess stress Sigma_e = 1.2 (between rho*kappa^2 and 4*rho*kappa^2).
geometry: {kind: sphere, radius: 60}
grid: {shape: [256, 128], method: spectral}
model:
  equation: eq43
  material: {kappa: 0.0166666666666667, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 1.2}
initial: {kind: random, amplitude: 0.01, seed: 2}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 3000, save_every: 100}
trackers: {progress: true, steady_state: {tol: 2.0e-6}}
output: {path: out/material_table1_sphere.nc}
