# Study: the grid refinement of the branches experiments/bifurcation_spheres.yaml has on
# one grid (issue 21 item 5): the ring (stripe-like) state's stability limit b1 at
# R = 40 h (192 x 96, 288 x 144, 384 x 192), 60 h (288 x 144, 432 x 216) and 80 h
# (384 x 192, 576 x 288), and the R = 60 h hexagons up to b2 (288 x 144, 432 x 216). Table I material, 8 eigenvalues of
# the full space per point; the ring branches in the axisymmetric subspace. Per branch
# the guess (the noise-free ring state, or the geodesic dimple lattice) at
# Sigma_e = 0.5 rho kappa^2, then its continuation:
#   sandbox run experiments/bifurcation_R40_stripes_guess.yaml
#   sandbox continue experiments/bifurcation_R40_stripes.yaml
#   (the same for _refined_stripes and _finest_stripes; for R60 and R80 _stripes and
#   _refined_stripes; R60 _hex_guess / _hex_up and _refined_hex_guess / _refined_hex_up)
#   sandbox report experiments/bifurcation_refinement.yaml -o docs/studies
# Each scene's header says which grid it refines.
study: bifurcation
branches:
  - {path: out/bif33/bifurcation_R40_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif40/R40_fine_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif40/R40_finest_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif33/bifurcation_R60_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif40/R60_fine_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif34/bifurcation_R80_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif40/R80_fine_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif28/bifurcation_R60_hex_up.nc, pattern: hexagons}
  - {path: out/bif40/R60_fine_hex_up.nc, pattern: hexagons}
time_stepping:
  hysteresis: docs/studies/hysteresis_realisations_sweep.hysteresis.spread.csv
  phase: docs/studies/phase_diagram_sphere_sweep.phase.edges.csv
