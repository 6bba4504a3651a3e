# Check of the torus study (experiments/torus_regions_sweep.yaml) at a tighter time step:
# the values of a around the inner region's change (0.0165, 0.016; those of
# experiments/torus_regions_check_sweep.yaml) on the study's grid (512 x 128), until steady
# or t = 20000 as in the study, with the adaptive etdrk2 at rtol = 1e-4 (the study's
# 1e-3 / 10). A regional class counts as confirmed only where it survives all three reruns
# (finer grid, longer, tighter time step; sandbox.studies.confirm):
#   sandbox sweep experiments/torus_regions_tolerance_check_sweep.yaml --workers 2
#   python -c "from sandbox.studies.pages import write_report as w; w('out/torus_regions_check_sweep.nc', 'docs/studies', reference='out/torus_regions_sweep.nc', also=['out/torus_regions_tolerance_check_sweep.nc'], overwrite=True)"
study: torus
base: fig_s2_torus_b.yaml
set: {trackers.steady_state: {tol: 2.0e-6}, time.save_every: 2000, solver.rtol: 1.0e-4}
vary:
  model.coefficients.a: [0.0165, 0.016]
output: {path: out/torus_regions_tolerance_check_sweep.nc}
