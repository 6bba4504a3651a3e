# The ring state's guess of experiments/bifurcation_R40_stripes_guess.yaml on 1.5x its grid
# (288 x 144 against 192 x 96): the refinement of the ring branch's stability limit b1
# (issue 21 item 5; bifurcation_R40_refined_stripes.yaml continues it).
#   sandbox run experiments/bifurcation_R40_refined_stripes_guess.yaml
geometry: {kind: sphere, radius: 40}
grid: {shape: [288, 144], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.884167}
initial: {kind: stripes, amplitude: 1.0, noise: 0.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 1000, save_every: 250}
trackers: {progress: false}
output: {path: out/bif40/R40_fine_stripes_guess.nc}
