# Study: the torus of Fig. S2 (sandbox/studies/torus.py): the pattern of the outer (K > 0)
# and the inner (K < 0) region against the coefficient a of Eq. (34).
#   sandbox sweep experiments/torus_regions_sweep.yaml --workers 2
#   sandbox report out/torus_regions_sweep.nc
# The seed's torus R1 = 80 h, R2 = 16 h with its printed coefficients (gamma0 = -0.079,
# c = 0.075, nu = 0.5) and a from 0.017 (its Fig. S2a, Sigma_e = 0.25: hexagons) over
# 0.016 (S2b, Sigma_e = 0.5: labyrinths first in the inner saddle region) to 0.007 (S2c,
# Sigma_e = 2.0: labyrinths everywhere), from small random data until steady or
# t = 20000; docs/studies/torus_regions_sweep.torus.md is its report.
study: torus
base: fig_s2_torus_b.yaml
set: {trackers.steady_state: {tol: 2.0e-6}, time.save_every: 2000}
vary:
  model.coefficients.a: [0.017, 0.0165, 0.016, 0.015, 0.013, 0.010, 0.007]
output: {path: out/torus_regions_sweep.nc}
