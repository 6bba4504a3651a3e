# Issue 21 item 5, refinement check of the study `bifurcation` (experiments/bifurcation_spheres.yaml):
# the hexagon guess at R = 40 h on 384 x 192 (2x the study's 192 x 96),
# otherwise the scene experiments/bifurcation_R40_hex_guess.yaml
#   sandbox run experiments/bifurcation_R40_finest_hex_guess.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: [384, 192], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: hexagons, amplitude: 1.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 1000, save_every: 250}
trackers: {progress: false}
output: {path: out/bif34/R40_finest_guess.nc}
