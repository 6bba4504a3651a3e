# Refinement of experiments/ellipsoid_defects_sweep.yaml (sandbox/studies/ellipsoid.py,
# check): seed 0 on a finer grid, 720 x 360 cells (9.0 points per lambda_c against the
# rule's 7.2; 259k unknowns), everything else the same. White noise per cell on another
# grid is another realisation: the check compares the study's conclusions (the K of the
# defects against the surface's, the Sigma_e and the region where hexagons give way), not
# the defects' positions.
#   nice -n 10 sandbox sweep experiments/ellipsoid_check_sweep.yaml
#   sandbox report out/ellipsoid30/ellipsoid_check_sweep.nc \
#       --reference out/ellipsoid30/ellipsoid_defects_sweep.nc -o docs/studies
# The page of all three reruns (this one, experiments/ellipsoid_tolerance_check_sweep.yaml
# and experiments/ellipsoid_longer_check_sweep.yaml; each conclusion confirmed on its own):
#   python -c "from sandbox.studies.pages import write_report as w; w('out/ellipsoid30/ellipsoid_check_sweep.nc', 'docs/studies', reference='out/ellipsoid30/ellipsoid_defects_sweep.nc', also=['out/ellipsoid31/ellipsoid_tolerance_check_sweep.nc', 'out/ellipsoid31/ellipsoid_longer_check_sweep.nc'], overwrite=True)"
study: ellipsoid
base:
  geometry: {kind: ellipsoid, a: 73, b: 91.25, c: 109.5}
  grid: {shape: [720, 360], method: fd}
  model:
    equation: eq34
    material: {kappa: 0.010989, eta: 0.329, nu: -0.5, c1: 0.0188}
  initial: {kind: random, amplitude: 1.0, seed: 0}
  solver: {name: sbdf2, dt: 20.0, accuracy: {action: 'off'}}
  time: {save_every: 2000}
  trackers: {defects: true}
  protocol:
    continuation:
      key: model.material.sigma_e
      values: [0.3, 0.6, 0.9, 1.3, 1.8, 2.5]
      until: steady
      t_max: 16000
      tol: 1.0e-12
      rtol: 1.0e-5
      kick: {amplitude: 1.0e-3, seed: 0}
vary:
  initial.seed: [0]
  protocol.continuation.kick.seed: [0]
zip:
  - [initial.seed, protocol.continuation.kick.seed]
output: {path: out/ellipsoid30/ellipsoid_check_sweep.nc}
