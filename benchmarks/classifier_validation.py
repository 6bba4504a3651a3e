"""Validation of the pattern classifier over the studies' range: its confusion matrix.

    python benchmarks/classifier_validation.py [--radii 20,24,40,80,200] [--seeds 2]
        [--no-torus] [--quick]

A labelled set of relaxed states of Eq. (43) (Table I spheres, η = 0.329, ν = 0.5,
c1 = 0.0188, κ = h/R, R/h = 20–200) and of Eq. (34) on the Fig. S2 torus (R1 = 80 h,
R2 = 16 h, the printed coefficients with a = 0.017, 0.016, 0.007), each classified by
:func:`sandbox.patterns.classify` (whole surface; on the torus also its outer K > 0 and
inner K < 0 halves) and judged by two measures that share nothing with it:

* **coherence** (orientation): the area fraction where (λ1 − λ2)/(λ1 + λ2) > 1/2, λ the
  eigenvalues of the structure tensor ∇u ⊗ ∇u (in R³, so that the poles are no special
  points) smoothed by the heat kernel over σ = λc/2 and projected on each cell's tangent
  plane: 1 for stripes, ≈ 0.7 for labyrinths
  (their junctions and ends are not coherent), ≈ 0 for hexagons, whose gradients point
  every way within a wavelength. (A first version, the area mean of the ratio at σ = λc,
  read curved labyrinths at 0.45–0.51, among the half-and-half domains at 0.43–0.59.)
* **isotropy** (shape of the extrema): the fraction of the pattern's minima (grid minima
  more than half a standard deviation below the mean, the lowest within 0.3 λc) whose
  quadratic fit within 0.3 λc in the tangent plane has a Hessian with eigenvalue ratio
  > 0.5; or of its maxima, if more of those are round: 1 for hexagons (the dimples of
  Eq. 71 are round), ≈ 0 for stripes (troughs and crests are flat along their length;
  perfect stripes, closed plateaus, have no extremum at all and read 0).

Each judge votes hexagons / labyrinths / mixed by its two thresholds (:data:`JUDGES`, set
from the known starts before the classifier's votes were looked at). Labels:

* **known starts**, relaxed for a short time in a phase where they are stable:
  ``hexagons`` (the geodesic dimple lattice of :func:`~sandbox.patterns.synthetic.sphere_hexagons`
  on spheres, the commensurate triad of Eq. 71 on the torus), ``stripes`` (zonal rings,
  :func:`~sandbox.patterns.synthetic.zonal_stripes`: label labyrinths), ``mixed`` (hexagons on
  one half — northern hemisphere, outer torus — stripes on the other; on the torus halves
  the label is that of the half), ``flat`` (random start below onset, Σe < 0). The label is
  the start's unless both judges agree on another class (the state relaxed away);
* **random starts** (0.01 × standard normal grid values, seeded), relaxed longer: labelled
  by the judges where they agree, ``ambiguous`` (left out of the matrix) where they do not.

Writes ``benchmarks/results/classifier_validation.csv`` (one row per state and region: the
classifier's measures and class; ``pattern_raw_area``, the class without the (N − Q)/N
correction for the defects the curvature requires; ``pattern_before``, without it and with
the Euler density per wavelength cell instead of per lattice cell: the classifier before
both; the judges' values and votes, the label, the run's wall time) and
``classifier_confusion.csv`` (label × class counts for the three decisions). One process,
one thread; about 6 minutes.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections import Counter

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np
from _results import write_rows

ETA, NU, C1 = 0.329, 0.5, 0.0188
LABELS = ("flat", "hexagons", "labyrinths", "mixed")
JUDGES = {"coherence": (0.2, 0.65), "isotropy": (0.3, 0.6)}
"""Judge → (low, high). coherence: < low hexagons, > high labyrinths; isotropy: > high
hexagons, < low labyrinths; between: mixed."""
FLAT = 0.1
"""Peak-to-peak amplitude below which both judges call a state flat (they measure shape,
which a decaying state below onset does not have)."""
TORUS = {"hexagons": 0.017, "mixed": 0.016, "labyrinths": 0.007}
"""a of the Fig. S2 torus scenes (a), (b), (c): Σe = 0.25, 0.5, 2.0 of the seed."""


# --- the two judges --------------------------------------------------------------------
def _frame(grid):
    """Cell positions (n, 3), unit tangents ê1, ê2 and normals (3, n1, n2) in R³."""
    geometry = grid.geometry
    t1, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    a = np.asarray(geometry.tangents(t1, t2), dtype=float)
    e = a / np.linalg.norm(a, axis=1, keepdims=True)
    normal = np.asarray(geometry.normal(t1, t2), dtype=float)
    cells = np.asarray(geometry.embedding(t1, t2), dtype=float)
    return cells, e, normal


def coherence(u: np.ndarray, grid, region: np.ndarray, sigma: float) -> float:
    """Area fraction of ``region`` where the structure tensor smoothed over ``sigma``, taken
    in each cell's tangent plane, is coherent: (λ1 − λ2)/(λ1 + λ2) > 1/2."""
    from geometries.fields import SurfaceScalarField

    _, e, normal = _frame(grid)
    gradient = SurfaceScalarField(grid, u).gradient(bc=None).data  # orthonormal frame
    g = gradient[0] * e[0] + gradient[1] * e[1]  # (3, n1, n2) in R³
    tensor = np.empty((3, 3, *u.shape))
    for i in range(3):
        for j in range(i, 3):
            smoothed = SurfaceScalarField(grid, g[i] * g[j]).smooth(sigma).data
            tensor[i, j] = tensor[j, i] = smoothed
    # the smoothed tensor in the tangent plane of each cell (the curvature turns the
    # gradients of neighbouring cells out of it): M_ab = t_a · T · t_b, t = (ê1, n × ê1)
    t = np.stack([e[0], np.cross(normal, e[0], axis=0)])
    m = np.einsum("aiqr,ijqr,bjqr->abqr", t, tensor, t)
    trace = m[0, 0] + m[1, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        c = np.nan_to_num(np.hypot(m[0, 0] - m[1, 1], 2 * m[0, 1]) / trace)
    w = np.broadcast_to(grid.cell_volumes, u.shape)[region]
    return float(np.sum(w * (c[region] > 0.5)) / np.sum(w))


def isotropy(u: np.ndarray, grid, region: np.ndarray, wavelength: float) -> float:
    """Fraction of round extrema in ``region``: of the minima, or of the maxima if more of
    those are round (dimples or bumps; no sign is picked from the distribution of u)."""
    from scipy.spatial import cKDTree

    from sandbox.patterns.surface import pad

    cells, e, normal = _frame(grid)
    points = cells.reshape(3, -1).T
    tree = cKDTree(points)
    w = np.broadcast_to(grid.cell_volumes, u.shape)
    mean = np.sum(w * u) / np.sum(w)
    std = math.sqrt(np.sum(w * (u - mean) ** 2) / np.sum(w))
    fractions = []
    for sign in (1, -1):  # minima of sign·u
        v = sign * u
        p = pad(v, grid, np.inf)
        n1, n2 = u.shape
        is_min = (v - sign * mean < -0.5 * std) & region
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                if (di, dj) != (0, 0):
                    is_min &= v < p[1 + di : n1 + 1 + di, 1 + dj : n2 + 1 + dj]
        flat_v = v.ravel()
        round_, total = 0, 0
        for i, j in zip(*np.nonzero(is_min), strict=True):
            k = i * n2 + j
            near = tree.query_ball_point(points[k], 0.3 * wavelength)
            if len(near) < 8 or np.min(flat_v[near]) < flat_v[k]:
                continue  # not resolved, or not the extremum of its neighbourhood
            d = points[near] - points[k]
            x, y = d @ e[0, :, i, j], d @ np.cross(normal[:, i, j], e[0, :, i, j])
            design = np.stack([np.ones_like(x), x, y, x * x / 2, x * y, y * y / 2], axis=1)
            c = np.linalg.lstsq(design, flat_v[near], rcond=None)[0]
            hessian = np.abs(np.linalg.eigvalsh(np.array([[c[3], c[4]], [c[4], c[5]]])))
            total += 1
            round_ += bool(hessian.min() > 0.5 * hessian.max())
        # no extremum at all (troughs and crests only, as in perfect stripes): none round
        fractions.append(round_ / total if total else 0.0)
    return max(fractions)


def vote(name: str, value: float) -> str:
    """One judge's class from its value (:data:`JUDGES`)."""
    low, high = JUDGES[name]
    if name == "coherence":
        return "hexagons" if value < low else "labyrinths" if value > high else "mixed"
    return "hexagons" if value > high else "labyrinths" if value < low else "mixed"


def label(start: str, votes: tuple[str, str], amplitude: float) -> str:
    """The label of a state: its start's class unless both judges agree on another;
    a random start's: the judges' common class, or ``ambiguous``."""
    if amplitude < FLAT:
        votes = ("flat", "flat")
    agreed = votes[0] if votes[0] == votes[1] else None
    if start == "random":
        return agreed or "ambiguous"
    known = {"stripes": "labyrinths"}.get(start, start)
    return agreed if agreed is not None and agreed != known else known


# --- the states -------------------------------------------------------------------------
def sphere_case(radius: float):
    """(geometry, grid, model(Σe), k_c) of a Table I sphere, grid from the resolution rule."""
    import geometries
    from sandbox import theory
    from sandbox.models import SphereWrinklingPDE
    from sandbox.resolution import AUTO_MARGIN, auto_shape, points_needed

    def model(sigma_e: float):
        table = theory.table1(1 / radius, ETA, NU, C1, sigma_e)
        keys = ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")
        return SphereWrinklingPDE(**{k: float(table[k]) for k in keys})

    sphere = geometries.Sphere(radius)
    probe = model(0.0)
    B = abs(float(probe.nonlinearity(probe.coefficients, sphere)))
    k_c = float(theory.critical_wavenumber(probe.coefficients.gamma0))
    shape = auto_shape(sphere, 2 * math.pi / k_c, AUTO_MARGIN * points_needed("spectral", B))
    return sphere, sphere.make_grid(shape), model, k_c


def torus_case():
    """(geometry, grid, model(a), k_c) of the Fig. S2 torus (Eq. 34, printed coefficients)."""
    import geometries
    from sandbox import theory
    from sandbox.models import SurfaceWrinklingPDE

    torus = geometries.Torus(80.0, 16.0)

    def model(a: float):
        return SurfaceWrinklingPDE(torus, gamma0=-0.079, gamma2=1 / 12, a=a, c=0.075, nu=0.5)

    return torus, torus.make_grid((512, 128)), model, float(theory.critical_wavenumber(-0.079))


def initial(start: str, grid, k_c: float, seed: int) -> np.ndarray:
    """The start's grid values (patterns of depth ~1 h; random: 0.01 × standard normal)."""
    from sandbox.patterns import synthetic

    if start == "random" or start == "flat":
        return 0.01 * np.random.default_rng(seed).standard_normal(grid.shape)
    poles = getattr(grid.geometry, "theta2_ends", None) == "poles"
    hexagons = (synthetic.sphere_hexagons if poles else synthetic.triad_hexagons)(grid, k_c)
    stripes = synthetic.zonal_stripes(grid, k_c)
    if start == "hexagons":
        return hexagons
    if start == "stripes":
        return stripes
    _, t2 = np.broadcast_arrays(*grid.coordinate_arrays)
    # hexagons on the northern hemisphere / the outer torus, stripes on the other half
    window = 0.5 * (1 + np.tanh(np.cos(t2) / 0.15))
    return window * hexagons + (1 - window) * stripes


def relax(model, grid, data: np.ndarray, t_end: float):
    """etdrk2 adaptive (rtol 1e-3) to t_end: the state and the wall time."""
    import sandbox.solvers  # noqa: F401 - registers the solvers
    from geometries.fields import SurfaceScalarField

    start = time.perf_counter()
    state = model.solve(
        SurfaceScalarField(grid, data),
        t_range=t_end,
        dt=1.0,
        solver="etdrk2",
        adaptive=True,
        rtol=1e-3,
        tracker=None,
    )
    return state.data, time.perf_counter() - start


def regions(grid) -> dict[str, np.ndarray]:
    """The whole surface, and on surfaces of both curvature signs their K > 0 / K < 0 parts."""
    whole = {"whole": np.ones(grid.shape, dtype=bool)}
    if getattr(grid.geometry, "theta2_ends", None) == "poles" or grid.geometry.flat:
        return whole
    K = grid.geometry.curvature_fields(grid)["K"].data
    return {**whole, "outer": K > 0, "inner": K < 0}


def region_start(start: str, region: str) -> str:
    """The known class of a start in a region (the mixed torus: outer hexagons, inner stripes)."""
    if start == "mixed" and region in ("outer", "inner"):
        return "hexagons" if region == "outer" else "stripes"
    return start


def judge_and_classify(u: np.ndarray, grid, k_c: float, start: str, base: dict) -> list[dict]:
    """Rows of one relaxed state: classifier, raw-area decision, judges, label per region."""
    from sandbox.patterns import classify
    from sandbox.patterns.classify import _decide
    from sandbox.patterns.thresholds import FLAT_AMPLITUDE

    rows = []
    wavelength = 2 * math.pi / k_c
    for name, region in regions(grid).items():
        report = classify(u, grid, mask=None if name == "whole" else region)
        # the decision without the (N − Q)/N correction, and without it and the lattice cell
        # of the Euler density (χ per wavelength cell (2/√3) λ²): the classifier before both
        wavelength_cell = 2 * report.wavelength**2 / math.sqrt(3)
        before = {
            "pattern_raw_area": report.euler_density,
            "pattern_before": report.euler_characteristic * wavelength_cell / report.area,
        }
        for key, euler in before.items():
            before[key] = _decide(
                report.amplitude, FLAT_AMPLITUDE, report.skewness, euler, report.hex_area_fraction
            )[0]
        values = {
            "coherence": coherence(u, grid, region, wavelength / 2),
            "isotropy": isotropy(u, grid, region, wavelength),
        }
        votes = (vote("coherence", values["coherence"]), vote("isotropy", values["isotropy"]))
        rows.append(
            {
                **base,
                "region": name,
                "start_class": region_start(start, name),
                "amplitude": report.amplitude,
                "skewness": report.skewness,
                "euler_density": report.euler_density,
                "hex_area_fraction": report.hex_area_fraction,
                "hex_area_relative": report.hex_area_relative,
                "six_fold_fraction": report.six_fold_fraction,
                "six_fold_relative": report.six_fold_relative,
                "n_dimples": report.n_dimples,
                "defect_charge": report.defect_charge,
                "required_charge": report.required_charge,
                "pattern": report.pattern,
                **before,
                "euler_characteristic": report.euler_characteristic,
                "wavelength": report.wavelength,
                "lambda_c": wavelength,
                **values,
                "vote_coherence": votes[0],
                "vote_isotropy": votes[1],
                "label": label(region_start(start, name), votes, report.amplitude),
            }
        )
    return rows


def plan(args) -> list[tuple]:
    """(case, parameter, start, seed, t_end) of every run."""
    runs = []
    for radius in args.radii:
        hexagon_sigma = 0.4 if radius <= 80 else 0.15
        case = f"sphere_R{radius:g}"
        runs += [
            (case, hexagon_sigma, "hexagons", 0, 1500),
            (case, 2.0, "stripes", 0, 1500),
            (case, 1.0, "mixed", 0, 500),
        ]
        for sigma_e in (hexagon_sigma, 2.0):
            runs += [(case, sigma_e, "random", seed, 3000) for seed in args.seeds]
        if radius == 80:
            runs.append((case, -0.3, "flat", 0, 1000))
    if args.torus:
        runs += [
            ("torus_80_16", TORUS["hexagons"], "hexagons", 0, 2000),
            ("torus_80_16", TORUS["labyrinths"], "stripes", 0, 2000),
            ("torus_80_16", TORUS["mixed"], "mixed", 0, 1000),
        ]
        runs += [
            ("torus_80_16", a, "random", seed, 6000) for a in TORUS.values() for seed in args.seeds
        ]
    return runs


def confusion(rows: list[dict], column: str) -> list[dict]:
    """Label × class counts (labels other than ``ambiguous``)."""
    counts = Counter((r["label"], r[column]) for r in rows if r["label"] != "ambiguous")
    return [
        {"decision": column, "label": lab, **{cls: counts[lab, cls] for cls in LABELS}}
        for lab in LABELS
    ]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radii", default="20,24,40,80,200")
    parser.add_argument("--seeds", type=int, default=2, help="random starts per parameter")
    parser.add_argument("--no-torus", dest="torus", action="store_false")
    parser.add_argument("--quick", action="store_true", help="R = 24 and 80 only, one seed")
    args = parser.parse_args(argv)
    args.radii = [float(r) for r in ("24,80" if args.quick else args.radii).split(",")]
    args.seeds = list(range(1 if args.quick else args.seeds))
    if args.quick:
        args.torus = False
    cases: dict[str, tuple] = {}
    rows: list[dict] = []
    for case, parameter, start, seed, t_end in plan(args):
        if case not in cases:
            cases[case] = (
                torus_case()
                if case.startswith("torus")
                else sphere_case(float(case.split("_R")[1]))
            )
        _, grid, model, k_c = cases[case]
        u, wall = relax(model(parameter), grid, initial(start, grid, k_c, seed), t_end)
        key = "a" if case.startswith("torus") else "sigma_e"
        base = {
            "case": case,
            "shape": f"{grid.shape[0]}x{grid.shape[1]}",
            key: parameter,
            "start": start,
            "seed": seed,
            "t_end": t_end,
            "wall_s": round(wall, 2),
        }
        new = judge_and_classify(u, grid, k_c, start, base)
        rows += new
        for r in new:
            print(
                f"{case} {key}={parameter:g} {start} seed {seed} {r['region']}: {r['pattern']}"
                f" (raw area {r['pattern_raw_area']}, before {r['pattern_before']}) label"
                f" {r['label']}; coherence"
                f" {r['coherence']:.2f} isotropy {r['isotropy']:.2f} [{wall:.1f} s]",
                flush=True,
            )
        write_rows(rows, "classifier_validation.csv")
    matrices = [
        m for c in ("pattern", "pattern_raw_area", "pattern_before") for m in confusion(rows, c)
    ]
    write_rows(matrices, "classifier_confusion.csv")
    for m in matrices:
        print(m)
    return 0


if __name__ == "__main__":
    sys.exit(main())
