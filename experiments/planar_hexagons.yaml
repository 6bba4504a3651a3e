# The normal form, Eq. (65), on a periodic box commensurate with the hexagons of Eq. (71),
# started from the analytic hexagons. With A, B of Fig. S1 (Eq. 66: A = 0.7865,
# B = 0.3334) the relaxed peak-to-peak U = max - min, times u* = 1.4195, is to be compared
# with U_H of Eqs. (79), (72) (1.834). Lengths in units of 1/k_c: the box holds 3 x 3
# hexagon cells of 4*pi x 4*pi/sqrt(3) (18 dimples).
geometry: {kind: plane, Lx: 37.69911184307752, Ly: 21.765592370810613}
grid: {shape: [96, 96], method: spectral}
model:
  equation: normal-form
  coefficients: {A: 0.7865, B: 0.3334}
initial:
  kind: expression
  expression: "-0.287*(cos(x) + 2*cos(x/2)*cos(sqrt(3)*y/2))"
solver: {name: etdrk4, dt: 0.5}
time: {t_end: 400, save_every: 20}
trackers: {progress: true, steady_state: {tol: 1.0e-10}}
output: {path: out/planar_hexagons.nc}
