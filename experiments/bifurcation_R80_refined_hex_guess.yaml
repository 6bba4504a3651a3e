# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon guess at R = 80 h on 576 x 288 (1.5x the study's 384 x 192, the grid of the
# issue's R = 80 h example), otherwise the scene experiments/bifurcation_R80_hex_guess.yaml
#   sandbox run experiments/bifurcation_R80_refined_hex_guess.yaml
geometry: {kind: sphere, radius: 80}
grid: {shape: [576, 288], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {kappa: 0.0125, eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.221042}
initial: {kind: hexagons, amplitude: 1.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 4000, save_every: 1000}
trackers: {progress: false}
output: {path: out/bif37/R80_fine_guess.nc}
