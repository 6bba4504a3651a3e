# The guess of experiments/bifurcation_R80_branch.yaml: Table I hexagons on a sphere of
# R = 80 h (576 x 288) at Sigma_e = 0.1, from the geodesic lattice, integrated to t = 2000
# (about 20 s): `sandbox run experiments/bifurcation_R80_guess.yaml`.
geometry: {kind: sphere, radius: 80}
grid: {shape: [576, 288], method: spectral}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.1}
initial: {kind: hexagons, amplitude: 0.5}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 2000, save_every: 500}
trackers: {progress: false}
output: {path: out/bifurcation_R80_guess.nc}
