# Study: hexagons on the triaxial ellipsoid a : b : c = 1 : 1.25 : 1.5 (issue 23 item 4;
# sandbox/studies/ellipsoid.py): where the fivefold defects of the dimple lattice sit against
# the Gaussian curvature K, and where (at which Sigma_e, in which curvature region) the
# hexagons first give way as the excess stress goes up.
#   nice -n 10 sandbox sweep experiments/ellipsoid_defects_sweep.yaml --workers 3
#   sandbox report out/ellipsoid30/ellipsoid_defects_sweep.nc -o docs/studies
# Size: R/lambda_c = 10.0 with R = sqrt(A/4 pi) = 91.0 h (the sphere of the same area;
# A = 4 pi (1.2467 a)^2) and lambda_c = 9.09 h (Eq. 47b, Table I at kappa = h/R = 0.010989).
# Material: Table I (eta = 0.329, c1 = 0.0188), Sigma_e the control parameter, but
# nu = -0.5 as in experiments/ellipsoid_hexagons.yaml: Eq. (34) takes its quadratic
# couplings from the curvature tensors, and with nu = 0.5 the normal-form B at the largest
# principal curvature (c/a^2 = 1/48.7 h) is 0.56, for which the finite-volume rule asks
# 10.4 points per lambda_c (800 x 400 cells, 320k unknowns); nu = -0.5 gives B = 0.32,
# 7.2 points (576 x 288, 166k unknowns: what two shared cores allow for three seeds). The
# Sigma_e boundaries of Eq. (75) barely depend on nu (Table I's a2-tilde scales with it):
# at kappa = 1/91 h 0.345 / 1.379 (nu = -0.5) against 0.353 / 1.414 (nu = 0.5).
# Protocol: a continuation up in Sigma_e from random data (amplitude 1 h per cell: the
# grid-scale part decays in the first steps) at Sigma_e = 0.3, each stage until steady
# (area-RMS of du/dt below 1e-5 x the area-RMS of u) or t_max, stages k >= 1 kicked by
# 1e-3 h of seeded noise; three seeds. sbdf2 at dt = 20 (CG preconditioned with the
# axisymmetric average); the fixed points of SBDF2 are the steady states of Eq. (34),
# whatever dt. Refinement: experiments/ellipsoid_check_sweep.yaml.
study: ellipsoid
base:
  geometry: {kind: ellipsoid, a: 73, b: 91.25, c: 109.5}
  grid: {shape: [576, 288], method: fd}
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
  initial.seed: [0, 1, 2]
  protocol.continuation.kick.seed: [0, 1, 2]
zip:
  - [initial.seed, protocol.continuation.kick.seed]
output: {path: out/ellipsoid30/ellipsoid_defects_sweep.nc}
