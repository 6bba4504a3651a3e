# Study: hexagons on spheres against the planar solution (sandbox/studies/hexagons.py),
# the seed's Fig. S1 validation over R/h.
#   sandbox sweep experiments/hexagons_sphere_sweep.yaml --workers 2
#   sandbox report out/hexagons_sphere_sweep.nc
# Table I material (eta = 0.329, nu = 0.5, c1 = 0.0188), kappa = h/R, at Sigma_e = rho
# kappa^2 / 2 (inside the hexagon range of Eq. 76 and of the triad reduction) for each
# radius, 2 seeds, from small random data to t = 20000; the report compares U with the
# planar hexagon of the same coefficients (Eqs. 78, 79), the wavelength with lambda_c, and
# the dimple lattice with Euler's sum(6 - z) = 12.
study: hexagons
base:
  geometry: {kind: sphere, radius: 20}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 3.537}
  initial: {kind: random, amplitude: 0.01, seed: 0}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 20000, save_every: 2000}
vary:
  geometry.radius: [20, 30, 40, 60, 80, 120]
  model.material.sigma_e: [3.537, 1.572, 0.8842, 0.393, 0.221, 0.09824]
zip: [[geometry.radius, model.material.sigma_e]]
repeat: 2
output: {path: out/hexagons_sphere_sweep.nc}
