"""Defects of a dimple lattice on a surface: triangulation, disclinations, dislocations, scars.

**Triangulation.** The dimples' sub-grid positions (:func:`.dimples.find_dimples`) are
joined by the Delaunay triangulation of the surface points of :mod:`.triangulation`
(which :mod:`.lattice` uses as well).

**Coordination and charge.** z_i is the number of neighbours of dimple i; its topological
charge is q_i = 6 − z_i. Euler's formula for a triangulation of a closed surface gives
(Gauss–Bonnet) Σ_i q_i = 6χ: 12 on a sphere, 0 on a torus and a periodic plane. Every
analysed frame is checked against it; a triangulation that fails it is no lattice.

**Defects.** A *disclination* is a dimple with z ≠ 6 (charge q = 6 − z: +1 five-fold,
−1 seven-fold). Disclinations that are neighbours in the triangulation form *clusters*
(connected components of the defect sites): a single site is an isolated disclination, a
bound 5–7 pair (charges +1, −1, adjacent) an isolated *dislocation*, and a cluster of
three or more sites a *scar* (a chain of alternating charges, as the grain-boundary scars
of spherical crystals, Bausch et al., Science 299, 1716 (2003)), with its net charge
Σq and its length (the number of its sites; ``extent``: the largest distance between two
of them on the surface, as a chord in R³). ``n_dislocations`` counts every bound 5–7 pair,
those inside scars included: a maximum matching of adjacent five- and seven-fold sites.
``excess_defects`` = Σ|q_i| − |6χ|: the charge beyond the minimum the topology requires
(0 for the icosadeltahedral lattices of a sphere; each dislocation adds 2).

**Curvature.** Each defect site carries the Gaussian curvature K there; each cluster of
two or more sites its orientation: the principal axis of its sites in the tangent plane at
its centre, and the angle (0°–90°) between that axis and the surface gradient
∇K = a^{αβ} ∂_β K a_α at the centre (NaN where ∇K vanishes: sphere, plane).

**No lattice.** :func:`analyse_defects` analyses a frame only where the classifier
(:func:`.classify.classify`) calls it "hexagons"; flat, labyrinth and mixed frames (and
fewer than 4 dimples) give :attr:`DefectAnalysis.lattice` False, the reason, and −1 / NaN
for every lattice quantity (:meth:`DefectAnalysis.scalars`), never numbers that would be
read as a lattice's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .triangulation import Triangulation, euler_characteristic, triangulate

if TYPE_CHECKING:
    import pde

    from geometries.grid import SurfaceGrid

    from .report import PatternReport

__all__ = [
    "SCALARS",
    "Cluster",
    "DefectAnalysis",
    "Triangulation",
    "analyse_defects",
    "analyse_mesh_points",
    "analyse_points",
    "defect_clusters",
    "euler_characteristic",
    "triangulate",
]

SCALARS: tuple[str, ...] = (
    "n_dimples",
    "n_disclinations",
    "n_dislocations",
    "n_scars",
    "defect_charge",
    "excess_defects",
)
"""The per-frame numbers of the analysis (:meth:`DefectAnalysis.scalars`)."""


# --- clusters of defects -------------------------------------------------------------------------
@dataclass(frozen=True)
class Cluster:
    """Neighbouring disclinations (a connected component of the defect sites).

    ``kind``: "disclination" (one site), "dislocation" (a bound 5–7 pair), "pair" (two
    sites of another kind, e.g. 5–5), "scar" (three or more sites); ``charge``: Σ(6 − z);
    ``extent``: largest chord between two sites (units of length; 0 for one site);
    ``angle``: between the cluster's principal axis and ∇K at its centre, in degrees
    (0: along ∇K, 90: across it; NaN for one site or where ∇K vanishes)."""

    members: np.ndarray
    charge: int
    kind: str
    dislocations: int
    extent: float = 0.0
    centre: tuple[float, float] = (math.nan, math.nan)
    angle: float = math.nan

    @property
    def size(self) -> int:
        """The number of its sites (a scar's length)."""
        return len(self.members)


def defect_clusters(z: np.ndarray, edges: np.ndarray) -> tuple[np.ndarray, list[np.ndarray], int]:
    """Connected components of the sites with z ≠ 6 along the triangulation's edges.

    Returns the component label of every site (−1 for six-fold sites), the members of
    each component (labels 0, 1, … in order of their smallest member) and the number of
    bound 5–7 pairs: a maximum matching of adjacent five- and seven-fold sites
    (``scipy.sparse.csgraph.maximum_bipartite_matching``)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, maximum_bipartite_matching

    z = np.asarray(z, dtype=int)
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    n = len(z)
    defect = z != 6
    labels = np.full(n, -1, dtype=int)
    sites = np.flatnonzero(defect)
    if not len(sites):
        return labels, [], 0
    index = np.full(n, -1, dtype=int)
    index[sites] = np.arange(len(sites))
    both = defect[edges[:, 0]] & defect[edges[:, 1]] & (edges[:, 0] != edges[:, 1])
    e = index[edges[both]]
    graph = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(len(sites),) * 2)
    _, component = connected_components(graph, directed=False)
    # relabel in order of the smallest member, so labels do not depend on scipy's order
    order = {c: k for k, c in enumerate(dict.fromkeys(component.tolist()))}
    site_labels = np.array([order[c] for c in component], dtype=int)
    labels[sites] = site_labels
    grouped = np.argsort(site_labels, kind="stable")
    members = np.split(sites[grouped], np.cumsum(np.bincount(site_labels))[:-1])
    # bound 5–7 pairs: five-fold rows, seven-fold columns
    fives, sevens = np.flatnonzero(z == 5), np.flatnonzero(z == 7)
    if not len(fives) or not len(sevens):
        return labels, members, 0
    row = np.full(n, -1, dtype=int)
    col = np.full(n, -1, dtype=int)
    row[fives], col[sevens] = np.arange(len(fives)), np.arange(len(sevens))
    a, b = edges[:, 0], edges[:, 1]
    pairs = [
        (row[a], col[b], (z[a] == 5) & (z[b] == 7)),
        (row[b], col[a], (z[b] == 5) & (z[a] == 7)),
    ]
    r = np.concatenate([p[0][p[2]] for p in pairs])
    c = np.concatenate([p[1][p[2]] for p in pairs])
    if not len(r):
        return labels, members, 0
    biadjacency = coo_matrix((np.ones(len(r)), (r, c)), shape=(len(fives), len(sevens))).tocsr()
    matched = maximum_bipartite_matching(biadjacency, perm_type="column")
    return labels, members, int(np.sum(matched >= 0))


# --- the analysis -------------------------------------------------------------------------------
@dataclass
class DefectAnalysis:
    """The defects of one lattice (or the verdict "no lattice": :attr:`lattice` False).

    Per dimple: ``theta`` (θ1, θ2), ``positions`` (R³), ``z``, ``cluster`` (the cluster of a
    defect site, −1 for six-fold); per defect site (z ≠ 6, in index order): ``sites``,
    ``K`` there; ``clusters``: the :class:`Cluster` list. Counts in the module docstring."""

    lattice: bool
    reason: str
    n_dimples: int = 0
    expected_charge: int = 0
    defect_charge: int = -1
    n_disclinations: int = -1
    n_dislocations: int = -1
    n_scars: int = -1
    excess_defects: int = -1
    theta: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)), repr=False)
    positions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)), repr=False)
    z: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    cluster: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    sites: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int), repr=False)
    K: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    clusters: list[Cluster] = field(default_factory=list, repr=False)

    def scalars(self) -> dict[str, int]:
        """The per-frame numbers of :data:`SCALARS` (−1 for each lattice quantity where
        there is no lattice; ``n_dimples`` is the count found either way)."""
        return {name: int(getattr(self, name)) for name in SCALARS}

    @property
    def coordination_counts(self) -> dict[int, int]:
        """How many dimples have each coordination number."""
        values, counts = np.unique(self.z, return_counts=True)
        return {int(v): int(c) for v, c in zip(values, counts, strict=True)}


def _no_lattice(reason: str, theta: np.ndarray, chi: int) -> DefectAnalysis:
    return DefectAnalysis(False, reason, n_dimples=len(theta), expected_charge=6 * chi, theta=theta)


def analyse_points(theta: np.ndarray, grid: SurfaceGrid) -> DefectAnalysis:
    """The defects of the lattice of points ``theta`` (θ1, θ2), shape (n, 2), on the
    grid's surface: triangulation, coordination z, disclinations (q = 6 − z), bound 5–7
    pairs, scars, K at each defect and each cluster's angle to ∇K; the charge check
    Σ(6 − z) = 6χ (a triangulation that fails it is reported as no lattice)."""
    theta = np.asarray(theta, dtype=float).reshape(-1, 2)
    chi = euler_characteristic(grid)
    if len(theta) < 4:
        return _no_lattice(f"{len(theta)} dimple(s): too few to triangulate", theta, chi)
    geometry = grid.geometry
    positions = np.asarray(geometry.embedding(theta[:, 0], theta[:, 1]), dtype=float).T
    return _analysed(
        triangulate(theta, grid), theta, positions, _ParametrisedPoints(geometry, theta)
    )


def analyse_mesh_points(vertices: np.ndarray, positions: np.ndarray, grid: Any) -> DefectAnalysis:
    """:func:`analyse_points` for dimples at the ``vertices`` of a mesh grid (positions
    (n, 3) in R³), triangulated by :func:`.on_mesh.triangulate`; K, the normals and ∇K
    are the mesh's at the vertices (θ is NaN: a mesh has no coordinates)."""
    from .on_mesh import triangulate as triangulate_on_mesh

    vertices = np.asarray(vertices, dtype=int)
    positions = np.asarray(positions, dtype=float).reshape(-1, 3)
    theta = np.full((len(vertices), 2), np.nan)
    chi = euler_characteristic(grid)
    if len(vertices) < 4:
        return _no_lattice(f"{len(vertices)} dimple(s): too few to triangulate", theta, chi)
    tri = triangulate_on_mesh(vertices, positions, grid)
    return _analysed(tri, theta, positions, _MeshPoints(grid, vertices))


class _ParametrisedPoints:
    """K, the normal and ∇K at points (θ1, θ2) of a parametrised surface."""

    def __init__(self, geometry: Any, theta: np.ndarray):
        self.geometry, self.theta = geometry, theta
        self.K = _curvature(geometry, theta)

    def normal_and_gradient(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        t1, t2 = (float(c) for c in self.theta[k])
        a = np.asarray(self.geometry.tangents(np.array(t1), np.array(t2)), dtype=float)
        a = a.reshape(2, 3)
        normal = np.cross(a[0], a[1])
        return normal / (np.linalg.norm(normal) or 1.0), _gradient_K(self.geometry, t1, t2)


class _MeshPoints:
    """K (libigl's), the vertex normal and ∇K (the mesh's gradient of K) at mesh vertices."""

    def __init__(self, grid: Any, vertices: np.ndarray):
        self.grid, self.vertices = grid, vertices
        self._K = np.asarray(grid.geometry.curvature_invariants()["K"], dtype=float)
        self.K = self._K[vertices]

    def normal_and_gradient(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        operators = self.grid.operators
        v = self.vertices[k]
        e1, e2 = operators.frames[v]
        g1, g2 = operators.covariant_gradient(self._K)[:, v]
        return np.cross(e1, e2), g1 * e1 + g2 * e2


def _analysed(
    tri: Triangulation, theta: np.ndarray, positions: np.ndarray, points: Any
) -> DefectAnalysis:
    """The :class:`DefectAnalysis` of the dimples' triangulation ``tri`` (checked against
    Σ(6 − z) = 6χ); ``points`` gives K, the normal and ∇K at the dimples."""
    chi = tri.euler_characteristic
    if not tri.valid:
        return _no_lattice(
            f"the triangulation fails Σ(6 − z) = 6χ = {6 * chi} (got {tri.charge})", theta, chi
        )
    labels, members, dislocations = defect_clusters(tri.z, tri.edges)
    q = 6 - tri.z
    sites = np.flatnonzero(q != 0)
    K = points.K[sites] if len(sites) else np.zeros(0)
    clusters = [_cluster(m, q, tri.z, tri.edges, theta, positions, points) for m in members]
    return DefectAnalysis(
        True,
        f"{len(theta)} dimples triangulated; Σ(6 − z) = {tri.charge} = 6χ",
        n_dimples=len(theta),
        expected_charge=6 * chi,
        defect_charge=tri.charge,
        n_disclinations=len(sites),
        n_dislocations=dislocations,
        n_scars=sum(c.kind == "scar" for c in clusters),
        excess_defects=int(np.sum(np.abs(q))) - abs(6 * chi),
        theta=theta,
        positions=positions,
        z=tri.z,
        cluster=labels,
        sites=sites,
        K=K,
        clusters=clusters,
    )


def analyse_defects(
    u: np.ndarray | pde.ScalarField,
    grid: SurfaceGrid | None = None,
    *,
    report: PatternReport | None = None,
) -> DefectAnalysis:
    """The defects of the dimple lattice of a frame u (module docstring).

    ``report``: the frame's :func:`~.classify.classify` report over the whole surface,
    where the caller has it (the result writer classifies every frame anyway); else it
    is computed. Only a frame classified "hexagons" is analysed, from the report's
    sub-grid dimple positions; any other gives "no lattice"."""
    from .classify import classify

    if grid is None:
        grid = u.grid
    if report is None:
        report = classify(u, grid)
    theta = np.asarray(report.dimple_theta, dtype=float).reshape(-1, 2)
    if report.pattern != "hexagons":
        chi = euler_characteristic(grid)
        return _no_lattice(f"no lattice: the pattern is {report.pattern!r}", theta, chi)
    if len(grid.shape) == 1 and hasattr(grid, "triangles"):  # a mesh: its vertices
        return analyse_mesh_points(report.dimple_vertices, report.dimple_positions, grid)
    return analyse_points(theta, grid)


def _curvature(geometry: Any, theta: np.ndarray) -> np.ndarray:
    """K at the points (0 on flat surfaces)."""
    if getattr(geometry, "flat", False):
        return np.zeros(len(theta))
    K = geometry.gaussian_curvature(theta[:, 0], theta[:, 1])
    return np.broadcast_to(np.asarray(K, dtype=float), (len(theta),)).copy()


def _gradient_K(geometry: Any, t1: float, t2: float) -> np.ndarray:
    """∇K = a^{αβ} ∂_β K a_α in R³ at (θ1, θ2) (central differences of K; 0 if flat)."""
    if getattr(geometry, "flat", False):
        return np.zeros(3)
    h = 1e-5
    arg = np.array([t1, t1, t1 + h, t1 - h]), np.array([t2 + h, t2 - h, t2, t2])
    K = np.asarray(geometry.gaussian_curvature(*arg), dtype=float)
    K = np.broadcast_to(K, (4,))
    dK = np.array([(K[2] - K[3]) / (2 * h), (K[0] - K[1]) / (2 * h)])
    a = np.asarray(geometry.tangents(np.array(t1), np.array(t2)), dtype=float).reshape(2, 3)
    inverse = np.asarray(geometry.inverse_metric(np.array(t1), np.array(t2)), dtype=float)
    return (inverse.reshape(2, 2) @ dK) @ a


def _cluster(
    members: np.ndarray,
    q: np.ndarray,
    z: np.ndarray,
    edges: np.ndarray,
    theta: np.ndarray,
    positions: np.ndarray,
    points: Any,
) -> Cluster:
    """One :class:`Cluster`: its kind, charge, extent, centre and angle to ∇K (``points``:
    K, the normal and ∇K at the dimples)."""
    charge = int(np.sum(q[members]))
    size = len(members)
    inside = np.isin(edges, members).all(axis=1)
    fives, sevens = set(members[z[members] == 5].tolist()), set(members[z[members] == 7].tolist())
    pairs = {(int(a), int(b)) for a, b in edges[inside]}
    bound = sum(1 for a, b in pairs if (a in fives and b in sevens) or (a in sevens and b in fives))
    if size == 1:
        kind = "disclination"
    elif size == 2:
        kind = "dislocation" if bound == 1 else "pair"
    else:
        kind = "scar"
    p = positions[members]
    centre_point = p.mean(axis=0)
    middle = members[int(np.argmin(np.linalg.norm(p - centre_point, axis=1)))]
    centre = (float(theta[middle, 0]), float(theta[middle, 1]))
    if size == 1:
        return Cluster(members, charge, kind, min(bound, 1), 0.0, centre)
    extent = float(max(np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1).ravel()))
    normal, gradient = points.normal_and_gradient(middle)
    d = p - centre_point
    d -= np.outer(d @ normal, normal)  # into the tangent plane at the centre
    axis = np.linalg.svd(d, full_matrices=False)[2][0]
    gradient = gradient - (gradient @ normal) * normal
    magnitude = float(np.linalg.norm(gradient))
    scale = float(np.max(np.abs(points.K[members]))) or 1.0
    angle = math.nan
    if magnitude > 1e-9 * scale / max(extent, 1e-300):
        cosine = min(1.0, abs(float(axis @ gradient)) / magnitude)
        angle = math.degrees(math.acos(cosine))
    matched = bound if kind != "scar" else _matched(members, z, edges)
    return Cluster(members, charge, kind, matched, extent, centre, angle)


def _matched(members: np.ndarray, z: np.ndarray, edges: np.ndarray) -> int:
    """Bound 5–7 pairs inside one cluster (maximum matching)."""
    local = np.full(len(z), 6, dtype=int)
    local[members] = z[members]
    inside = np.isin(edges, members).all(axis=1)
    return defect_clusters(local, edges[inside])[2]
