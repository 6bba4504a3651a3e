# Check of the phase-diagram study (experiments/phase_diagram_sphere_sweep.yaml): points
# where the classes disagree with Eq. (76), rerun from the same three starts on grids 1.5x
# finer in each direction and for twice the time, so that a disagreement is shown not to
# be a resolution or time-horizon artefact.
#   sandbox sweep experiments/phase_diagram_check_sweep.yaml --workers 2
#   sandbox report out/phase_diagram_check_sweep.nc --reference out/phase_diagram_sphere_sweep.nc
# The points (R/h, Sigma_e / rho kappa^2): (20, 0.25), (30, 0.75), (50, 0.75), (80, -0.08), (80, 0.5), (80, 5), (100, 0.25), (100, 7), (120, 0.25):
# hexagons "mixed" at R = 20; random "mixed" and stripes kept below rho kappa^2 (30 ... 120);
# hexagons kept below -rho kappa^2/20 and stripes below onset (80); hexagons kept above
# 4 rho kappa^2 (80, 100). The R = 200 disagreements (random starts still coarsening at
# t = 24000) are not rerun: 1440 x 720 to t = 48000 costs about 10 min per run here.
study: phase
base:
  geometry: {kind: sphere, radius: 20}
  grid: {shape: [288, 144], method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 1.76833}
  initial: {kind: random, amplitude: 0.01, seed: 0, noise: 0.01}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 20000, save_every: 2000}
vary:
  model.material.sigma_e: [1.76833, 2.35778, 0.8488, -0.0353667, 0.221042, 2.21042, 0.0707334, 1.98053, 0.0491204]
  geometry.radius: [20, 30, 50, 80, 80, 80, 100, 100, 120]
  grid.shape: [[288, 144], [272, 136], [360, 180], [576, 288], [576, 288], [576, 288], [720, 360], [720, 360], [864, 432]]
  time.t_end: [20000, 20000, 20000, 20000, 20000, 20000, 24000, 24000, 32000]
  time.save_every: [2000, 2000, 2000, 2000, 2000, 2000, 2400, 2400, 3200]
  initial.kind: [random, hexagons, stripes]
  initial.amplitude: [0.01, 1.0, 1.0]
zip:
  - [model.material.sigma_e, geometry.radius, grid.shape, time.t_end, time.save_every]
  - [initial.kind, initial.amplitude]
output: {path: out/phase_diagram_check_sweep.nc}
