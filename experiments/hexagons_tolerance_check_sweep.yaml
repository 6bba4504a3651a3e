# Check of the hexagons study (experiments/hexagons_sphere_sweep.yaml) at a tighter time
# step: the same 12 runs (six radii, seeds 0 and 1, Sigma_e = rho kappa^2 / 2) on the
# study's own grids and to its t_end = 20000, with the adaptive etdrk2 at rtol = 1e-4 (the
# study's 1e-3 / 10); experiments/hexagons_check_sweep.yaml changes the grid and the time.
# A class counts as confirmed only where it survives all three (sandbox.studies.confirm):
#   sandbox sweep experiments/hexagons_tolerance_check_sweep.yaml --workers 2
#   python -c "from sandbox.studies.pages import write_report as w; w('out/hexagons_check_sweep.nc', 'docs/studies', reference='out/hexagons_sphere_sweep.nc', also=['out/hexagons_tolerance_check_sweep.nc'], overwrite=True)"
study: hexagons
base:
  geometry: {kind: sphere, radius: 20}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 3.537}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
  time: {t_end: 20000, save_every: 2000}
vary:
  geometry.radius: [20, 30, 40, 60, 80, 120]
  model.material.sigma_e: [3.537, 1.572, 0.8842, 0.393, 0.221, 0.09824]
zip: [[geometry.radius, model.material.sigma_e]]
repeat: 2
output: {path: out/hexagons_tolerance_check_sweep.nc}
