# Check of the ellipsoid study (experiments/ellipsoid_defects_sweep.yaml) at a tighter time
# step: seed 0 on the study's own grid (576 x 288) and to its own t_max, with sbdf2 at
# dt = 10 (the study's dt = 20 halved: a fixed step counts as tighter at <= dt/2,
# sandbox.studies.tighter_time_step; SBDF2's error per unit time goes as dt^2, a quarter).
# experiments/ellipsoid_check_sweep.yaml changes the grid, experiments/
# ellipsoid_longer_check_sweep.yaml the horizon; a conclusion counts as confirmed only where
# it survives all three (sandbox.studies.confirm). The stages stop at Sigma_e = 1.3, where
# the last third (high K) leaves hexagons in every run of the study: the stages above it
# (1.8, 2.5: labyrinths everywhere in every run) enter no conclusion that is checked.
#   nice -n 10 sandbox sweep experiments/ellipsoid_tolerance_check_sweep.yaml --workers 1
#   python -c "from sandbox.studies.pages import write_report as w; w('out/ellipsoid30/ellipsoid_check_sweep.nc', 'docs/studies', reference='out/ellipsoid30/ellipsoid_defects_sweep.nc', also=['out/ellipsoid31/ellipsoid_tolerance_check_sweep.nc', 'out/ellipsoid31/ellipsoid_longer_check_sweep.nc'], overwrite=True)"
study: ellipsoid
base:
  geometry: {kind: ellipsoid, a: 73, b: 91.25, c: 109.5}
  grid: {shape: [576, 288], method: fd}
  model:
    equation: eq34
    material: {kappa: 0.010989, eta: 0.329, nu: -0.5, c1: 0.0188}
  initial: {kind: random, amplitude: 1.0, seed: 0}
  solver: {name: sbdf2, dt: 10.0, accuracy: {action: 'off'}}
  time: {save_every: 2000}
  trackers: {defects: true}
  protocol:
    continuation:
      key: model.material.sigma_e
      values: [0.3, 0.6, 0.9, 1.3]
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
output: {path: out/ellipsoid31/ellipsoid_tolerance_check_sweep.nc}
