# The plane of `sandbox bench` (scene "plane"): Swift–Hohenberg in the normal form (65) of
# the Fig. S1 coefficients (Eq. 66 of experiments/fig_s1_sphere_hexagons.yaml: A = 0.7865,
# B = 0.3334, so epsilon = 1 - A = 0.2135), dphi/dt = -(1 + Δ)²phi + (1 - A)phi - B phi² - phi³,
# on a periodic square of 16 wavelengths 2π/k_c (k_c = 1), 128² cells: 8 points each.
# The bench starts from band-limited random data of this amplitude (as RMS) and seed, the
# same function on every grid of its resolution study; its t_end (100), dt ladders and
# references are in sandbox/bench/scenes.py (`sandbox run` uses the sections below as they are).
geometry: {kind: plane, Lx: 100.53096491487338, Ly: 100.53096491487338}
grid: {shape: [128, 128], method: spectral}
model:
  equation: normal-form
  coefficients: {A: 0.7864583333333333, B: 0.33335393079020215}
initial: {kind: random, amplitude: 0.1, seed: 1}
solver: {name: etdrk4, dt: 0.5}
time: {t_end: 100, save_every: 5}
trackers: {progress: true}
output: {path: out/bench_plane.nc}
