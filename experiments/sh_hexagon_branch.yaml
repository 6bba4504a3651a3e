# The hexagon branch of the standard Swift-Hohenberg equation written as Eq. (43)
# (gamma0 = -2, gamma2 = 1, a = 1 - epsilon, b = -g, c = 1, Gamma = 0; NOTES.md) with
# g = 0.3, on one rectangular cell of hexagons (4*pi x 4*pi/sqrt(3), k = 1), followed by
# pseudo-arclength continuation in a: `sandbox continue experiments/sh_hexagon_branch.yaml`
# (about 15 s), then `sandbox plot` / `sandbox report` of the branch file.
# The amplitude equations put the hexagons' fold at epsilon = -g^2/15 = -0.006
# (a = 1.006); the branch continues through it onto the unstable lower branch, which
# meets the flat state at epsilon = 0 (a transcritical branch point, two eigenvalues).
geometry: {kind: plane, Lx: 12.566370614359172, Ly: 7.255197456936871}
grid: {shape: [32, 20], method: spectral}
model:
  equation: eq43
  coefficients: {gamma0: -2.0, gamma2: 1.0, a: 0.97, b: -0.3, c: 1.0}
initial:
  kind: expression
  expression: "0.1*(cos(x) + 2*cos(x/2)*cos(sqrt(3)*y/2))"
continuation:
  key: model.coefficients.a
  start: 0.97
  stop: 1.02
  step: 0.005
  max_points: 40
  eigenvalues: 6
output: {path: out/sh_hexagon_branch.nc}
