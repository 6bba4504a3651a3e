# A large torus: Fig. S2(b) (Eq. 34 with the printed coefficients gamma0 = -0.079, c = 0.075,
# a = 0.016, nu = 0.5) on a torus twice its size, R1 = 160 h, R2 = 32 h, on 1024 x 256
# points: the points per pattern wavelength of the seed's 512 x 128 grid, above the
# calibrated rule (README, "Resolution"). sandbox run uses every core (solver.threads:
# auto); README, "Threads and the transform floor", has its per-step cost and scaling.
geometry: {kind: torus, R1: 160, R2: 32}
grid: {shape: [1024, 256], method: spectral}
model:
  equation: eq34
  coefficients: {gamma0: -0.079, gamma2: 0.0833333333333333, a: 0.016, c: 0.075, nu: 0.5}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 20000, save_every: 500}
trackers: {progress: true, steady_state: {tol: 2.0e-6}}
output: {path: out/large_torus_1024x256.nc}
