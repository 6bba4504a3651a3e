# Hexagons on a triangulated sphere read from a file (issue 23 item 3): geometry kind mesh, whose
# vertices are the grid (no grid section). mesh_icosphere.ply (128 kB, beside this file; the
# path is relative to the scene's folder) is the icosahedron subdivided 4 times on the sphere
# of R = 14 h: 2562 vertices, mean edge 1.06 h (8.6 points per pattern wavelength; the
# resolution rule asks 7.4 at B = 0.33). It was made by
#   python -c "from geometries.mesh_samples import icosphere, write_surface; write_surface('experiments/mesh_icosphere.ply', *icosphere(14.0, 4))"
# Any closed, oriented, manifold triangulation meshio reads (.obj, .ply, .stl, .vtk, .msh) can
# take its place. Eq. (43) with the DESIGN example's coefficients; Laplace-Beltrami operator
# from robust-laplacian (cotangent stiffness, Voronoi mass), the implicit solves of sbdf2 by CG
# with the factorised preconditioner (about one iteration a step); H and K from libigl's
# principal curvatures. Result: u(time, node) with the mesh topology (CF-UGRID-like), for
# xarray and `sandbox export --vtk out/mesh_icosphere.nc` (ParaView). SBDF2's steady states do
# not depend on dt; the time-error estimate (dominated by the decay of the random start) is off.
# Measured: 13.5 s wall (5 s CPU) at load 9 on 2 cores; max u - min u = 2.07 at t = 6000 with
# the area-RMS of du/dt at 4.2e-5 (the dimples still rearranging: the steady-state tol 1e-6 is
# not reached by t_end). The pattern classifier needs (theta1, theta2) rings: pattern is none.
geometry: {kind: mesh, path: mesh_icosphere.ply}
model:
  equation: eq43
  coefficients: {gamma0: -0.08, gamma2: 0.0833333, a: 0.0151, b: 8.8e-6, c: 0.0095,
                 Gamma1: 0.009375, Gamma2: 0.000117}
initial: {kind: random, amplitude: 0.01, seed: 1}
solver: {name: sbdf2, dt: 2.0, accuracy: {action: 'off'}}
time: {t_end: 6000, save_every: 500}
trackers: {progress: true, steady_state: {tol: 1.0e-6}}
output: {path: out/mesh_icosphere.nc}
