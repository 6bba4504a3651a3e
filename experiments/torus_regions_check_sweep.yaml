# Check of the torus study (experiments/torus_regions_sweep.yaml): the values of a around
# the inner region's change (0.0165, 0.016; at 0.016 the seed's Fig. S2(b) shows inner
# labyrinths, the study "mixed"), rerun on a grid 1.5x finer in each direction (768 x 192),
# for twice the time (t = 40000) and without the steady-state stop.
#   sandbox sweep experiments/torus_regions_check_sweep.yaml --workers 2
#   sandbox report out/torus_regions_check_sweep.nc --reference out/torus_regions_sweep.nc
study: torus
base: fig_s2_torus_b.yaml
set: {trackers.steady_state: null, grid.shape: [768, 192], time.t_end: 40000, time.save_every: 4000}
vary:
  model.coefficients.a: [0.0165, 0.016]
output: {path: out/torus_regions_check_sweep.nc}
