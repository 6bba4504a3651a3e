# The meaning and valid values of every scene key, for the table of docs/guide/scenes.md.
# The keys and their defaults come from the code (docs/_hooks/sandbox_docs.py reads
# sandbox.config.SCHEMA and the sub-schemas); the build warns (and the strict build fails) when
# a key of the code is missing here or a key here is not one of the code. `default` overrides
# the code's default where the code resolves it later (e.g. from another key).
geometry.kind:
  meaning: "the surface: `plane`, `sphere`, `torus`, `surface_of_revolution`, or a plugin; its parameters are the other keys of `geometry` (table below)"
  valid: "`sandbox info` lists them"
grid.shape:
  default: "required (none with `geometry: {kind: mesh}`: the mesh is the grid)"
  meaning: "`[n_theta1, n_theta2]` cells, or `auto`: the smallest transform-friendly shape (even, factors 2, 3, 5; n_theta1 = 2 n_theta2 on surfaces with poles) with `grid.points_per_wavelength` on its coarsest spacing (`sandbox validate` prints it as `grid.shape: [n1, n2]`)"
  valid: "integers ≥ 4; the points per pattern wavelength λc of the calibrated rule ([Resolution](resolution.md)); even n_theta1 on spheres with fd"
grid.method:
  meaning: "`spectral` (SHT, FFT) or `fd` (finite volumes)"
  valid: "`spectral` needs a spectral basis (plane, sphere, torus, periodic profiles)"
grid.nodes:
  meaning: "θ2 points: `uniform` (cell centres) or `gauss_legendre` (spectral spheres: ducc0's Gauss–Legendre rings; cells are the rings, cell volumes the Gauss weights, so `integral` stays exact; analysis about a quarter of the uniform grid's cost, see [Solvers](solvers.md#threads-and-the-transform-floor))"
  valid: "`gauss_legendre` only with `method: spectral` on a sphere"
grid.resolution_check:
  meaning: "refuse grids below the calibrated rule (false: skip it, for deliberately coarse studies; the run-time tail guard still watches)"
  valid: bool
grid.points_per_wavelength:
  default: "1.5 × the rule"
  meaning: "with `grid.shape: auto`: points per λc to reach (the rule's edge × 1.5: a Table I sphere of R = 40 h reads U 1.4 % low at 1.25×, 0.1 % at 1.5×)"
  valid: "> 0; only with `auto`"
model.equation:
  meaning: "a registered model: `eq43` (Eq. 43), `eq34` (Eq. 34 with the surface's curvature), `normal-form` (Eq. 65), or a plugin"
  valid: "`sandbox info` lists each model's coefficients with defaults, units and ranges (tables below)"
model.coefficients:
  meaning: "the model's coefficients, by name (tables below)"
  valid: "finite numbers in the declared ranges; either this or `model.material`"
model.material:
  meaning: "instead of coefficients (eq43, eq34), the Table I inputs (table below): `eta` (3Es/Ef), `sigma_e` required; `kappa` (h/R on a sphere, required elsewhere), `nu` [0.5], `c1` [0.0188]"
  valid: "κ, η, c1 > 0; on a sphere κ = h/R"
model.noise:
  default: "— (off)"
  meaning: "additive space–time white noise ξ, ⟨ξξ⟩ = σ² δ_S δ(t − t′) ([Defects and noise](defects_noise.md))"
  valid: "a mapping; refused by `sandbox steady` and `sandbox continue`"
model.noise.strength:
  default: required
  meaning: "σ: a cell of area dA gets variance σ²·dt/dA per step"
  valid: "≥ 0"
model.noise.seed:
  meaning: "one seed, one noise path (drawn per step, so resumed runs draw the same numbers)"
  valid: "an integer ≥ 0"
initial.kind:
  meaning: "`random` (`amplitude` × standard normal, `seed`), `expression` (`expression` in the grid's axes, e.g. `0.1*cos(12*theta2)`), `file` (`path`: last frame of a result file of the same geometry and grid), `hexagons` (dimples of depth `amplitude` at the spacing 4π/(√3 k_c) of Eq. (71): the geodesic lattice on a sphere, the closed triad on a doubly periodic surface), `stripes` (`amplitude` · cos(k_c s), rings around the θ2 axis); both at the model's k_c, plus `noise` × standard normal (`seed`)"
  valid: "hexagons and stripes need γ0 < 0, hexagons a sphere or a doubly periodic surface; the state finite and within `solver.max_amplitude`"
initial.amplitude:
  meaning: "amplitude of the random state, or depth of the hexagons / stripes"
  valid: "≥ 0"
initial.seed:
  meaning: "seed of the random state and of the noise on known starts"
  valid: "an integer ≥ 0"
initial.noise:
  meaning: "standard normal noise added to `hexagons` and `stripes` starts"
  valid: "≥ 0"
initial.expression:
  meaning: "with `kind: expression`: the state as an expression in the grid's axes (whitelist parser, never evaluated as Python)"
  valid: "numbers, the axes, `pi`, `e`, `+ - * / **`, sin, cos, tan, exp, log, sqrt, abs, sinh, cosh, tanh, arcsin, arccos, arctan, atan2; ≤ 4000 characters"
initial.path:
  meaning: "with `kind: file`: a result file whose last frame is the start"
  valid: "a sandbox result file of the same geometry and grid points (verified)"
solver.name:
  meaning: "`etd1`, `etdrk2`, `etdrk4` (exponential; spectral grids and fd grids of surfaces of revolution), `sbdf2`, `stabilized` (any grid), or a plugin"
  valid: "`sandbox info` lists them"
solver.dt:
  meaning: "step (initial step when adaptive)"
  valid: "> 0; t_end/dt ≤ 10⁹ for fixed steps"
solver.adaptive:
  meaning: "embedded error control (etdrk2); the step is also kept at dt·σ ≤ 2, σ the stiffness of N at the pattern's scale ([Solvers](solvers.md))"
  valid: bool
solver.rtol:
  meaning: "relative tolerance of the adaptive step (py-pde's `tolerance=` in Python)"
  valid: "> 0"
solver.atol:
  meaning: "absolute tolerance of the adaptive step"
  valid: "> 0"
solver.dt_max:
  meaning: "largest adaptive step"
  valid: "> 0"
solver.max_amplitude:
  meaning: "max \\|u\\| before a run counts as blown up"
  valid: "> 0"
solver.stabilization:
  meaning: "shift S = s0 − s1Δ of the L/N split where N is stiff at dt ([Solvers](solvers.md))"
  valid: "`auto`, `off`, `[s0, s1]` ≥ 0"
solver.threads:
  meaning: "threads of the run: ducc0's transforms, scipy's FFTs, numba's kernels and the BLAS, one setting (`--threads N` overrides it; a sweep runs 1 per worker); results do not depend on it, bit for bit"
  valid: "a positive integer, or `auto` (every core this process may use)"
solver.preconditioner:
  meaning: "CG's preconditioner where the implicit solves of `sbdf2` / `stabilized` run by conjugate gradients (finite volumes of non-orthogonal metrics, meshes; [Solvers](solvers.md)): `axisymmetric` (the θ1 average of the operator, factored per θ1 mode), `factorised` (the sparse LU of p(Δ), reused for nearby polynomials), `amg` (pyamg's smoothed aggregation: the `amg` extra; far slower on these fourth-order operators)"
  valid: "`auto` (axisymmetric on (θ1, θ2) grids, factorised on meshes), `axisymmetric` (not on meshes), `factorised`, `amg`"
solver.accuracy:
  default: "`{tol: 0.001, action: warn}`"
  meaning: "the run's estimated time-discretisation error (relative RMS, [Solvers](solvers.md)) against `tol`"
  valid: "a mapping (null: the defaults)"
solver.accuracy.tol:
  meaning: "largest acceptable estimated time error"
  valid: "> 0"
solver.accuracy.action:
  meaning: "`warn` (a line on stderr naming dt and the remedy), `error` (exit 3, the file complete), `off` (not estimated)"
  valid: "`warn`, `error`, `off`"
time.t_end:
  default: required
  meaning: "end time (τ_h); with a continuation: stages × t_max (leave it out); with a ramp: [duration]"
  valid: "> 0"
time.save_every:
  default: "t_end/20"
  meaning: "interval between saved frames (at t0 + k·save_every, and t_end)"
  valid: "0 < save_every ≤ t_end; ≤ 10⁵ frames"
trackers.progress:
  meaning: "progress line with ETA (from the pace after set-up), energy, amplitude, ‖∂t u‖ on stderr, at every saved frame (times between two steps would each cost a step)"
  valid: bool
trackers.steady_state:
  meaning: "stop once the area-RMS of ∂t u < `tol`, or < `rtol` × the area-RMS of u (the state changes by less than the fraction rtol per τ: a small state growing or decaying faster than that near onset is not stopped)"
  valid: "a mapping, or null (off)"
trackers.steady_state.tol:
  meaning: "absolute threshold on the area-RMS of ∂t u"
  valid: "> 0"
trackers.steady_state.rtol:
  meaning: "relative threshold (against the area-RMS of u)"
  valid: "> 0 or null"
trackers.pattern:
  meaning: "classify every saved frame (flat, hexagons, labyrinths, mixed; [classifier](../classifier.md))"
  valid: bool
trackers.resolution:
  meaning: "the spectral-tail guard ([Resolution](resolution.md)): `{tol: 0.05, patience: 3}` (true), or false"
  valid: "bool or a mapping"
trackers.resolution.tol:
  meaning: "share of ∫u² dω in the top third of the resolved modes above which the guard warns"
  valid: "0 < tol < 1"
trackers.resolution.patience:
  meaning: "frames of a growing tail above `tol` before the run stops (exit 3)"
  valid: "an integer ≥ 0 (0: warn only)"
trackers.defects:
  meaning: "store the lattice's defects per frame ([Defects and noise](defects_noise.md))"
  valid: bool
output.path:
  default: "out/<scene name>.nc"
  meaning: "result file (`sandbox run -o` overrides it)"
  valid: "a writable path; an existing file needs `--resume` or `--overwrite`"
protocol.continuation:
  meaning: "step a control key through values, each stage from the previous stage's final state ([Protocols](protocols.md)); not with `ramp`"
  valid: "a mapping"
protocol.continuation.key:
  meaning: "the stepped key: a number the model is built from, `model.material.<name>` (Table I: `kappa`, `eta`, `nu`, `c1`, `sigma_e`; the coefficients follow through `sandbox.theory`) or `model.coefficients.<name>`, of the route the scene's model uses; left out where `values` maps keys"
  valid: "its model section must validate at every value (with the resolution check); the scene may leave the key out (the protocol sets its first value) but not give another"
protocol.continuation.values:
  meaning: "the value per stage: a list, `{linspace: [a, b, n]}`, `{logspace: …}` (as in sweeps; values may repeat: up, then down), or a mapping of keys to such lists, stepped together"
  valid: "finite numbers; lists of equal length"
protocol.continuation.until:
  meaning: "end of a stage: `steady` (area-RMS of ∂t u < `tol`, or < `rtol` × area-RMS of u, checked at the frames, at most `t_max`) or `time` (each stage runs `t_max`)"
  valid: "`steady`, `time`; `time` excludes `trackers.steady_state`"
protocol.continuation.t_max:
  meaning: "longest stage (τ_h)"
  valid: "> 0; `time.t_end` is then stages × t_max (leave it out), `time.save_every` defaults to t_max/20"
protocol.continuation.tol:
  default: "`trackers.steady_state.tol`, else 1e-7"
  meaning: "steady-state threshold of `until: steady`"
  valid: "> 0"
protocol.continuation.rtol:
  default: "`trackers.steady_state.rtol`, else null"
  meaning: "relative threshold of `until: steady`: the stage ends once the area-RMS of ∂t u < rtol × that of u"
  valid: "> 0"
protocol.continuation.kick:
  default: "— (off)"
  meaning: "every stage k ≥ 1 starts from the final state of stage k − 1 plus `amplitude` × standard normal noise, drawn from `numpy.random.default_rng([seed, k])`: lets the flat state return where it is unstable"
  valid: "a mapping"
protocol.continuation.kick.amplitude:
  default: required
  meaning: "the kick's amplitude (h)"
  valid: "> 0, ≤ 0.1"
protocol.continuation.kick.seed:
  meaning: "seed of the kicks"
  valid: "an integer ≥ 0"
protocol.ramp:
  meaning: "move one key linearly in time ([Protocols](protocols.md)); not with `continuation`"
  valid: "a mapping; a solver that steps N(u, t): `etd1`, `etdrk2`, `etdrk4`, `sbdf2`"
protocol.ramp.key:
  meaning: "the ramped key (as for a continuation)"
  valid: "γ2 must stay fixed (it multiplies Δ²)"
protocol.ramp.from:
  meaning: "p(0)"
  valid: "a finite number"
protocol.ramp.to:
  meaning: "p(duration); p(t) = from + (to − from) t/duration, then p = to"
  valid: "a finite number"
protocol.ramp.duration:
  meaning: "the ramp's duration (τ_h)"
  valid: "> 0; `time.t_end` [duration] ≥ duration"
continuation.key:
  meaning: "a branch of steady states ([Steady states](steady.md)): the scene key continued in, as protocol keys (`model.material.sigma_e`, `model.coefficients.a`, …); the model section takes `start` as its value"
  valid: "a numeric model key"
continuation.start:
  meaning: "the branch starts at the steady state nearest `initial` at p = start"
  valid: "a finite number ≠ stop; the model valid there"
continuation.stop:
  meaning: "the branch ends where p leaves [start, stop]"
  valid: "a finite number; the model valid there"
continuation.step:
  meaning: "the first pseudo-arclength step ds"
  valid: "> 0"
continuation.max_points:
  meaning: "most points, special points included"
  valid: "2 … 10000"
continuation.direction:
  default: "towards stop"
  meaning: "`increasing` / `decreasing`: the sign of dp/ds at the start"
  valid: "into [start, stop]"
continuation.max_step:
  default: "4 × step"
  meaning: "largest ds"
  valid: "≥ step"
continuation.eigenvalues:
  meaning: "leading eigenvalues per point (0: no stability, no bifurcation detection)"
  valid: "0 … 200"
continuation.tol:
  meaning: "Newton's ‖F‖/‖u‖"
  valid: "> 0, < 0.01"
continuation.subspace:
  meaning: "`axisymmetric`: the branch among the θ1-independent states (Newton updates, tangent and predicted/corrected states restricted to the θ1 mean); eigenvalues and unstable counts stay the full space's"
  valid: "null, or `axisymmetric` on a sphere, torus or surface of revolution"
