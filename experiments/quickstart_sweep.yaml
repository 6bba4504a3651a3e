# A sweep of the quickstart sphere (`sandbox sweep experiments/quickstart_sweep.yaml`):
# excess stress Sigma_e x radius R (with its grid and kappa = h/R) x 2 seeds = 12 runs to
# t = 2000, combined into out/quickstart_sweep.nc with the dimensions sigma_e, radius and
# seed (the runs: out/quickstart_sweep/). Keys: sandbox/sweep/__init__.py.
# (A base scene without model.material.kappa needs no kappa here: it defaults to h/R.)
base: quickstart.yaml
set: {time.t_end: 2000}
vary:
  model.material.sigma_e: [0.2, 0.6, 1.0]
  geometry.radius: [40, 80]
  grid.shape: [[192, 96], [256, 128]]  # lmax 95 and 127, as quickstart and Fig. S1
  model.material.kappa: [0.025, 0.0125]
zip: [[geometry.radius, grid.shape, model.material.kappa]]
repeat: 2
output: {path: out/quickstart_sweep.nc}
