# Study: the phase diagram on spheres (sandbox/studies/phase.py), the seed's Fig. 3 analogue.
#   sandbox sweep experiments/phase_diagram_sphere_sweep.yaml --workers 2
#   sandbox report out/phase_diagram_sphere_sweep.nc
# Table I material (eta = 0.329, nu = 0.5, c1 = 0.0188), kappa = h/R for R = 20 ... 200 h
# (nine radii), and Sigma_e = r rho kappa^2 (rho = 1/c1^2) with r from -0.08, 0.25, 0.5,
# 0.75, 1.5, 1.9, 3.3, 5, 7, 10, 14: at each radius the r below the Sigma_e where Table I's
# a changes sign, and the first r beyond it (where a < 0 the uniform mode of Eq. (43)
# grows, outside the normal form). 72 (kappa, Sigma_e) points zipped along one dimension
# (sigma_e, with radius, t_end and save_every as its coordinates); three starts cross them
# (kind): small random data (amplitude 0.01), hexagons (the geodesic dimple lattice at
# lambda_c, depth 1 h) and stripes (rings at lambda_c, 1 h), both with 0.01 noise. Growth
# rates scale with Sigma_e ~ kappa^2, so the horizon grows with R (1e4 up to R = 80, then
# 1.2e4, 1.6e4, 2.4e4). Every run goes to its t_end: a steady-state stop ends stripe and
# hexagon starts at saddles before their instability has grown (benchmarks/phase_budget.py).
# The report compares the classes with Eq. (76), the un-expanded Eq. (75) and the
# resonant-triad boundaries, region by region.
study: phase
base:
  geometry: {kind: sphere, radius: 20}
  grid: {shape: auto, method: spectral, nodes: gauss_legendre}
  model:
    equation: eq43
    material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: -0.565867}
  initial: {kind: random, amplitude: 0.01, seed: 0, noise: 0.01}
  solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
  time: {t_end: 10000, save_every: 1000}
vary:
  model.material.sigma_e: [-0.565867, 1.76833, 3.53667, 5.305, -0.251496, 0.785926, 1.57185, 2.35778, 4.71556, -0.141467, 0.442084, 0.884167, 1.32625, 2.6525, 3.35983, -0.0905387, 0.282933, 0.565867, 0.8488, 1.6976, 2.15029, 3.73472, -0.0628741, 0.196482, 0.392963, 0.589445, 1.17889, 1.49326, 2.59356, 3.92963, -0.0353667, 0.110521, 0.221042, 0.331563, 0.663125, 0.839959, 1.45888, 2.21042, 3.09458, -0.0226347, 0.0707334, 0.141467, 0.2122, 0.4244, 0.537574, 0.93368, 1.41467, 1.98053, 2.82933, 3.96107, -0.0157185, 0.0491204, 0.0982408, 0.147361, 0.294722, 0.373315, 0.648389, 0.982408, 1.37537, 1.96482, 2.75074, -0.00565867, 0.0176833, 0.0353667, 0.05305, 0.1061, 0.134393, 0.23342, 0.353667, 0.495134, 0.707334, 0.990267]
  geometry.radius: [20, 20, 20, 20, 30, 30, 30, 30, 30, 40, 40, 40, 40, 40, 40, 50, 50, 50, 50, 50, 50, 50, 60, 60, 60, 60, 60, 60, 60, 60, 80, 80, 80, 80, 80, 80, 80, 80, 80, 100, 100, 100, 100, 100, 100, 100, 100, 100, 100, 100, 120, 120, 120, 120, 120, 120, 120, 120, 120, 120, 120, 200, 200, 200, 200, 200, 200, 200, 200, 200, 200, 200]
  time.t_end: [10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 10000, 12000, 12000, 12000, 12000, 12000, 12000, 12000, 12000, 12000, 12000, 12000, 16000, 16000, 16000, 16000, 16000, 16000, 16000, 16000, 16000, 16000, 16000, 24000, 24000, 24000, 24000, 24000, 24000, 24000, 24000, 24000, 24000, 24000]
  time.save_every: [1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1000, 1200, 1200, 1200, 1200, 1200, 1200, 1200, 1200, 1200, 1200, 1200, 1600, 1600, 1600, 1600, 1600, 1600, 1600, 1600, 1600, 1600, 1600, 2400, 2400, 2400, 2400, 2400, 2400, 2400, 2400, 2400, 2400, 2400]
  initial.kind: [random, hexagons, stripes]
  initial.amplitude: [0.01, 1.0, 1.0]
zip:
  - [model.material.sigma_e, geometry.radius, time.t_end, time.save_every]
  - [initial.kind, initial.amplitude]
output: {path: out/phase_diagram_sphere_sweep.nc}
