# Fig. S1 of the seed: hexagonal wrinkles on a sphere of radius R = 80 h.
# gamma0, a, c as printed; b, Gamma1, Gamma2 from Table I with kappa = 1/80, nu = 0.5
# (sandbox.theory.table1(1/80, 0.329, 0.5, 0.0188, 0.6)).
geometry: {kind: sphere, radius: 80}
grid: {shape: [256, 128], method: spectral}          # lmax = 127
model:
  equation: eq43
  coefficients: {gamma0: -0.08, gamma2: 0.0833333333333333, a: 0.0151, b: 8.7890625e-06,
                 c: 0.0095, Gamma1: 0.009375, Gamma2: 0.00011718750000000001}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 20000, save_every: 1000}
trackers: {progress: true, steady_state: {tol: 2.0e-6}}
output: {path: out/fig_s1_sphere_hexagons.nc}
