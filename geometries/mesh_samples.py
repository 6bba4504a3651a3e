"""Triangulations of the sphere and the torus: sample surfaces for the ``mesh`` geometry.

The checks of :mod:`geometries.mesh` compare a mesh run with the spectral sphere and the
torus plugin on the same surface; these functions make such meshes (and the example
scene's, experiments/mesh_icosphere.yaml):

- :func:`icosphere`: the icosahedron, each triangle split into four ``subdivisions``
  times, every new vertex projected onto the sphere of ``radius``: 10·4^k + 2 vertices,
  20·4^k triangles, edges between 0.95 and 1.2 × their mean (the 12 fivefold vertices);
- :func:`torus_triangulation`: the torus Θ(θ1, θ2) = ((R1 + R2 cos θ2) cos θ1,
  (R1 + R2 cos θ2) sin θ1, R2 sin θ2) sampled on an n1 × n2 grid of the parameters
  (θ1 = 2πi/n1, θ2 = 2πj/n2), each parameter cell cut into two triangles;
- :func:`write_surface`: points and triangles to a file through meshio (its format from
  the suffix: .obj, .ply, .stl, .vtk, .msh, ...).

All triangles are oriented outward (counter-clockwise seen from outside).
"""

from __future__ import annotations

import os

import numpy as np

Array = np.ndarray

_PHI = (1 + 5**0.5) / 2
_ICOSAHEDRON_POINTS = np.array(
    [
        [-1, _PHI, 0],
        [1, _PHI, 0],
        [-1, -_PHI, 0],
        [1, -_PHI, 0],
        [0, -1, _PHI],
        [0, 1, _PHI],
        [0, -1, -_PHI],
        [0, 1, -_PHI],
        [_PHI, 0, -1],
        [_PHI, 0, 1],
        [-_PHI, 0, -1],
        [-_PHI, 0, 1],
    ],
    dtype=float,
)
_ICOSAHEDRON_TRIANGLES = np.array(
    [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ]
)  # fmt: skip


def icosphere(radius: float, subdivisions: int) -> tuple[Array, Array]:
    """(points (n, 3), triangles (m, 3)) of the subdivided icosahedron on the sphere of
    ``radius`` (module docstring)."""
    points = _ICOSAHEDRON_POINTS / np.linalg.norm(_ICOSAHEDRON_POINTS[0])
    triangles = _ICOSAHEDRON_TRIANGLES.copy()
    for _ in range(int(subdivisions)):
        edges = np.sort(
            np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]),
            axis=1,
        )
        unique, index = np.unique(edges, axis=0, return_inverse=True)
        middle = points[unique[:, 0]] + points[unique[:, 1]]
        middle /= np.linalg.norm(middle, axis=1, keepdims=True)
        new = len(points) + index.reshape(3, -1)  # the midpoints of edges 01, 12, 20
        a, b, c = triangles.T
        ab, bc, ca = new
        triangles = np.concatenate(
            [
                np.stack([a, ab, ca], axis=1),
                np.stack([ab, b, bc], axis=1),
                np.stack([ca, bc, c], axis=1),
                np.stack([ab, bc, ca], axis=1),
            ]
        )
        points = np.concatenate([points, middle])
    return float(radius) * points, triangles


def torus_triangulation(R1: float, R2: float, n1: int, n2: int) -> tuple[Array, Array]:
    """(points (n1·n2, 3), triangles (2·n1·n2, 3)) of the torus of radii R1 > R2 on the
    n1 × n2 parameter grid (module docstring); vertex i·n2 + j sits at (θ1_i, θ2_j)."""
    t1 = 2 * np.pi * np.arange(n1) / n1
    t2 = 2 * np.pi * np.arange(n2) / n2
    theta1, theta2 = np.meshgrid(t1, t2, indexing="ij")
    ring = R1 + R2 * np.cos(theta2)
    points = np.stack(
        [ring * np.cos(theta1), ring * np.sin(theta1), R2 * np.sin(theta2)], axis=-1
    ).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n1), np.arange(n2), indexing="ij")
    here = i * n2 + j
    along1 = ((i + 1) % n1) * n2 + j
    along2 = i * n2 + (j + 1) % n2
    both = ((i + 1) % n1) * n2 + (j + 1) % n2
    # a1 × a2 points outward on this torus: (here, along1, both) is counter-clockwise
    triangles = np.concatenate(
        [
            np.stack([here, along1, both], axis=-1).reshape(-1, 3),
            np.stack([here, both, along2], axis=-1).reshape(-1, 3),
        ]
    )
    return points, triangles


def write_surface(path: str | os.PathLike, points: Array, triangles: Array) -> None:
    """Write a triangulated surface with meshio (the format from the file's suffix)."""
    import meshio

    meshio.write(os.fspath(path), meshio.Mesh(np.asarray(points, float), [("triangle", triangles)]))
