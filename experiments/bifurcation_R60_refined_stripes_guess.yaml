# The ring state's guess of experiments/bifurcation_R60_stripes_guess.yaml on 1.5x its grid
# (432 x 216 against 288 x 144): the refinement of the ring branch's stability limit b1
# (issue 21 item 5; bifurcation_R60_refined_stripes.yaml continues it).
#   sandbox run experiments/bifurcation_R60_refined_stripes_guess.yaml
geometry: {kind: sphere, radius: 60}
grid: {shape: [432, 216], method: spectral, nodes: gauss_legendre}
model:
  equation: eq43
  material: {eta: 0.329, nu: 0.5, c1: 0.0188, sigma_e: 0.392963}
initial: {kind: stripes, amplitude: 1.0, noise: 0.0}
solver: {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
time: {t_end: 1000, save_every: 250}
trackers: {progress: false}
output: {path: out/bif40/R60_fine_stripes_guess.nc}
