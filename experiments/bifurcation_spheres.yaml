# Study: the seed's phase boundaries on spheres as bifurcation points (issue 21 item 5;
# sandbox/studies/bifurcation.py). Table I material (eta 0.329, nu 0.5, c1 0.0188) on
# spheres of R = 40, 60 and 80 h, Gauss-Legendre rings (the Davidson eigensolver), 8 leading
# eigenvalues per point. Per radius: the guess (the geodesic dimple lattice at
# Sigma_e = 0.5 rho kappa^2, integrated to t = 1000 at R = 40 h, 4000 at 60 and 80 h), whose
# Newton-converged state has 0 unstable modes, starts the hexagon branch down through its
# fold (_hex_down) and up (_hex_up); the axisymmetric ring state (_stripes) from
# Sigma_e = 0.5 rho kappa^2 up:
#   sandbox run experiments/bifurcation_R40_hex_guess.yaml
#   sandbox continue experiments/bifurcation_R40_hex_down.yaml   # and _hex_up, _stripes
#   (the same for R60 and R80; the R80 files are under out/bif33/, its ring state under
#   out/bif34/; the R60 hexagon branch down was recomputed with every crossing located)
#   sandbox report experiments/bifurcation_spheres.yaml -o docs/studies
# The refinement branches: experiments/bifurcation_R40_refined_hex_*.yaml (288 x 144),
# bifurcation_R40_finest_hex_*.yaml (384 x 192; _up under out/bif37/), bifurcation_R60_refined_hex_*.yaml (432 x 216),
# bifurcation_R80_refined_hex_*.yaml (576 x 288; _up under out/bif38/).
# The ring branches and the R = 60 h hexagons up on finer grids: the study
# experiments/bifurcation_refinement.yaml (its own page).
# The report puts every edge beside Eqs. (76)/(75), the triad, Eq. (78) with the hysteresis
# study's Bu*, Table I's a = 0, and the time-stepping studies' edges (their reports' tables).
# The ring branch is computed in the axisymmetric subspace (continuation.subspace), its
# stability in the full space:
#   sandbox continue experiments/bifurcation_R40_stripes.yaml   # and R60, R80
# Branches stopped before their ends are resumable (sandbox continue ... --resume, with a
# larger max_points where needed).
study: bifurcation
branches:
  - {path: out/bif28/bifurcation_R40_hex_down.nc, pattern: hexagons}
  - {path: out/bif28/bifurcation_R40_hex_up.nc, pattern: hexagons}
  - {path: out/bif28/bifurcation_R60_hex_down.nc, pattern: hexagons}
  - {path: out/bif28/bifurcation_R60_hex_up.nc, pattern: hexagons}
  - {path: out/bif33/bifurcation_R80_hex_down.nc, pattern: hexagons}
  - {path: out/bif33/bifurcation_R80_hex_up.nc, pattern: hexagons}
  - {path: out/bif33/bifurcation_R40_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif33/bifurcation_R60_stripes_axisym.nc, pattern: stripes}
  - {path: out/bif34/bifurcation_R80_stripes_axisym.nc, pattern: stripes}
  # refinement: the lower edges again on 1.5x (and at R = 40 h 2x) the grid, b2 at
  # R = 40 h on 1.5x and 2x, at R = 80 h on 1.5x
  - {path: out/bif34/R40_fine_hex_down.nc, pattern: hexagons}
  - {path: out/bif34/R40_finest_hex_down.nc, pattern: hexagons}
  - {path: out/bif34/R40_fine_hex_up.nc, pattern: hexagons}
  - {path: out/bif37/R40_finest_hex_up.nc, pattern: hexagons}
  - {path: out/bif34/R60_fine_hex_down.nc, pattern: hexagons}
  - {path: out/bif37/R80_fine_hex_down.nc, pattern: hexagons}
  - {path: out/bif38/R80_fine_hex_up.nc, pattern: hexagons}
time_stepping:
  hysteresis: docs/studies/hysteresis_realisations_sweep.hysteresis.spread.csv
  phase: docs/studies/phase_diagram_sphere_sweep.phase.edges.csv
