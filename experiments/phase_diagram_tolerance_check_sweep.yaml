# Check of the phase-diagram study (experiments/phase_diagram_sphere_sweep.yaml) at a tighter
# time step: the points of experiments/phase_diagram_check_sweep.yaml (where the classes
# disagree with Eq. 76) from the same three starts, on the study's own grids and to its own
# t_end, with the adaptive etdrk2 at rtol = 1e-4 (the study's 1e-3 / 10). The check sweep
# changes the grid and the horizon; this one the time step alone: at R = 80 h,
# Sigma_e = 0.5 rho kappa^2 a stripes start stays labyrinths at rtol = 1e-3 but becomes
# hexagons at rtol = 1e-5 (issue 21), which no finer grid or longer run can show. A class
# counts as confirmed only where it survives all three (sandbox.studies.confirm):
#   sandbox sweep experiments/phase_diagram_tolerance_check_sweep.yaml --workers 2
#   python -c "from sandbox.studies.pages import write_report as w; w('out/phase_diagram_check_sweep.nc', 'docs/studies', reference='out/phase_diagram_sphere_sweep.nc', also=['out/phase_diagram_tolerance_check_sweep.nc'], overwrite=True)"
# (or alone: sandbox report out/phase_diagram_tolerance_check_sweep.nc --reference
# out/phase_diagram_sphere_sweep.nc). etdrk2's error per step goes as dt^3, so rtol / 10
# takes about 10^(1/3) = 2.2 times the steps of the study's runs at these points.
# The points (R/h, Sigma_e / rho kappa^2): (20, 0.25), (30, 0.75), (50, 0.75), (80, -0.08),
# (80, 0.5), (80, 5), (100, 0.25), (100, 7), (120, 0.25).
study: phase
base:
  geometry: {kind: sphere, radius: 20}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 1.76833}
  initial: {kind: random, amplitude: 0.01, seed: 0, noise: 0.01}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
  time: {t_end: 10000, save_every: 1000}
vary:
  model.material.sigma_e: [1.76833, 2.35778, 0.8488, -0.0353667, 0.221042, 2.21042, 0.0707334, 1.98053, 0.0491204]
  geometry.radius: [20, 30, 50, 80, 80, 80, 100, 100, 120]
  time.t_end: [10000, 10000, 10000, 10000, 10000, 10000, 12000, 12000, 16000]
  time.save_every: [1000, 1000, 1000, 1000, 1000, 1000, 1200, 1200, 1600]
  initial.kind: [random, hexagons, stripes]
  initial.amplitude: [0.01, 1.0, 1.0]
zip:
  - [model.material.sigma_e, geometry.radius, time.t_end, time.save_every]
  - [initial.kind, initial.amplitude]
output: {path: out/phase_diagram_tolerance_check_sweep.nc}
