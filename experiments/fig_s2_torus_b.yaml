# Fig. S2(b) of the seed: torus R1 = 80 h, R2 = 16 h, Eq. (34) with the printed
# coefficients gamma0 = -0.079, c = 0.075, a = 0.016 (the curvature corrections of
# Eq. 33c are neglected, as in the seed's torus runs; NOTES.md).
geometry: {kind: torus, R1: 80, R2: 16}
grid: {shape: [512, 128], method: spectral}
model:
  equation: eq34
  coefficients: {gamma0: -0.079, gamma2: 0.0833333333333333, a: 0.016, c: 0.075, nu: 0.5}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-3}
time: {t_end: 20000, save_every: 500}
trackers: {progress: true, steady_state: {tol: 2.0e-6}}
output: {path: out/fig_s2_torus_b.nc}
