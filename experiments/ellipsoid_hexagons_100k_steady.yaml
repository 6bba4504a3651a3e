# The second step of the issue 23 performance run (experiments/ellipsoid_hexagons_100k.yaml):
# Newton-Krylov (sandbox.steady.newton.solve) from the time-integrated state to the steady
# state of Eq. (34), ||F(u)|| / ||u|| <= --tol (area norms; F = du/dt, so the criterion is
# the relative rate of the time-stepping stop, 1e-4 there); the same surface, grid and
# model, the first step's last frame as the guess. Measured: no steady state in reach.
# With the sparse LU of the assembled J (sandbox.steady.sparse_jacobian) GMRES takes
# 1-145 iterations per step (600, the cap, with the linear part's inverse), and with
# --globalisation implicit_euler (solved implicit Euler steps) the residual falls from
# 9.6e-5 to 3.8e-6 in 27 steps (tau up to 6760, 8 LU builds of 16-47 s, peak RSS 4.5 GB),
# then grows with the flow, which leaves a saddle there: 559 s after step 1's 41 s, 600 s
# in all at load 1-2 (benchmarks/results/ellipsoid_hexagons_100k.csv). The flow passes
# near saddles for 2e5 tau_h and more, and J has three eigenvalues -1.6e-8 ... -1.3e-6
# (the lattice's near-rotations) that carry 94-100 % of Newton's step
# (benchmarks/ellipsoid_soft_modes.py).
#   nice -n 10 sandbox steady experiments/ellipsoid_hexagons_100k_steady.yaml \
#       -o out/ellipsoid31/ellipsoid_hexagons_100k_steady.nc --tol 1e-8 --eigenvalues 0 \
#       --globalisation implicit_euler
geometry: {kind: ellipsoid, a: 40, b: 50, c: 60}
grid: {shape: [448, 224], method: fd}
model:
  equation: eq34
  material: {kappa: 0.020052, eta: 0.329, nu: -0.5, c1: 0.0188, sigma_e: 0.3}
initial: {kind: file, path: out/ellipsoid31/ellipsoid_hexagons_100k.nc}
# a steady scene needs no time section; this one (what sandbox steady does not use) lets
# the file validate as a scene too (tests/test_config.py)
time: {t_end: 1.0, save_every: 1.0}
