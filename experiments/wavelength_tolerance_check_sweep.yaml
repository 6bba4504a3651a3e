# Check of the wavelength study (experiments/wavelength_sphere_sweep.yaml) at a tighter
# time step: radii R = 20 ... 100 h, seeds 0 and 1 (the radii of
# experiments/wavelength_check_sweep.yaml) on the study's own grids, until steady or
# t = 3000 as in the study, with the adaptive etdrk2 at rtol = 1e-4 (the study's 1e-3 / 10).
# A degree counts as confirmed only where it survives all three reruns (finer grid, longer,
# tighter time step; sandbox.studies.confirm):
#   sandbox sweep experiments/wavelength_tolerance_check_sweep.yaml --workers 2
#   python -c "from sandbox.studies.pages import write_report as w; w('out/wavelength_check_sweep.nc', 'docs/studies', reference='out/wavelength_sphere_sweep.nc', also=['out/wavelength_tolerance_check_sweep.nc'], overwrite=True)"
study: wavelength
base:
  geometry: {kind: sphere, radius: 40}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, sigma_e: 1.0}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
  time: {t_end: 3000, save_every: 500}
  trackers: {steady_state: {tol: 1.0e-6}}
vary:
  geometry.radius: [20, 24, 30, 40, 50, 60, 80, 100]
repeat: 2
output: {path: out/wavelength_tolerance_check_sweep.nc}
