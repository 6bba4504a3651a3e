"""How many grid points per pattern wavelength λc a scene needs: resolution ladders.

    python benchmarks/resolution_calibration.py [--quick] [--parts sphere,fd,torus,noise]
        [--radii 20,24,30,40,60,80,120] [--sigmas 0.3,0.6,1.2] [--ladder 1.2,1.6,...]
        [--fd-radii 24,40,80] [--fd-ppw 4,5,6,...] [--torus-scenes a.yaml,c.yaml]
        [--initial band|grid] [--seed 1] [--t-end 3000] [--reuse | --rerun] [-o NAME.csv]
    python benchmarks/resolution_calibration.py --parts report --reuse   # tables only

Every case is run from the same initial condition on a ladder of grids, to the same t_end,
and each final state is compared with the finest grid of the case (the reference):

    resolved         ⇔  |U − U_ref| ≤ 2 % U_ref  and  classify(u).pattern == pattern_ref
    resolved_interp  ⇔  the same with U_interp

U = max u − min u over the grid points. U_interp = max − min of the band-limited
interpolant of the same values on a fine grid fixed per case (``FINE`` = 24 points per
λc; spherical-harmonic or trigonometric interpolation, :func:`interpolated_amplitude`):
the grid U under-samples the dimples' extremes by up to ~3 % at 4–8 points per λc, which
is sampling, not solution error. Per run the CSV (one row per run) holds U, U_interp,
the class, the spectral tail (``sandbox.trackers.statistics.spectral_tail``: share of
∫u² in the top third of the resolved wavenumbers), the points per λc, l_c, lmax/l_c, κ,
κ·λc, Σe, t_end, U one chunk before t_end, the wall time and both verdicts.

Parts:

- ``sphere``: Eq. (43), Table I coefficients (κ = 1/R, η = 0.329, ν = 0.5, c1 = 0.0188,
  Σe), spectral grid (2 n2, n2), lmax = n2 − 1, n2 = round(f · l_c) for f in ``--ladder``
  (l_c = 2πR/λc, the degree of the critical mode; λc of Eq. 47b). The finest f is the
  reference. Points per λc along the equator: λc/(2πR/(2 n2)) = 2 n2/l_c.
- ``fd``: the same spheres with ``method="fd"`` (finite volumes, etdrk2 adaptive: the fd
  sphere has a θ1-mode eigenbasis), n2 = round(p · l_c/2) for p in ``--fd-ppw`` (points
  per λc), compared with the finest *spectral* grid of the case (run here if the sphere
  part did not). Its ``tail`` is the spherical-harmonic tail of the fd values on the same
  F1 points (the fd basis' own top modes sit at the poles; ``tail_fd_basis``).
- ``torus``: the Fig. S2 scenes (Eq. 34, R1 = 80, R2 = 16), model built as the scene
  does (``sandbox.config.load_scene`` → ``sandbox.plan.make_plan``), shapes
  ``--torus-shapes``, the finest the reference. Points per λc: λc over the coarsest grid
  spacing, max(ρ_max · 2π/n1, R2 · 2π/n2), ρ_max = R1 + R2 (outer equator along θ1).
- ``noise``: the reference grid of every case again from ``--noise-seeds`` and with
  ``--noise-rtols``: how far U and the class move under a change of the start or of the
  time error alone (the floor under the 2 % criterion).
- ``report``: the per-case summary of every ladder in the CSV (with ``--reuse``).

Initial condition (``--initial``): ``band`` (default) is one band-limited random function
per case, the same continuous function sampled on every grid of the ladder, so that the
grids differ only in resolution: on the sphere Σ a_lm Y_l^m over l ≤ L0 = ceil(1.5 l_c)
with seeded Gaussian a_lm, on the torus Σ c_k e^{i(k1θ1+k2θ2)} over |k_i| ≤ 1.5× the
number of λc around each circle; both scaled to an area-RMS of 0.01. ``grid`` is 0.01 ×
standard normal grid values (``initial.kind: random`` of the scenes): a different random
function on every grid shape, whose per-mode amplitude in the unstable band also falls as
the grid is refined (later onset on finer grids).

Time: etdrk2 adaptive (rtol 1e-3, dt0 = 1) everywhere, in chunks of ``--window`` (500).
With saturation on (default; ``--no-saturate`` turns it off) the reference grid of a case
runs until t ≥ t_end and U changed by < 2 % over the last chunk (at most ``--t-max``);
that t is the case's t_end for all its grids (3500 for Σe = 0.3 from R = 40 up, 3000
elsewhere). Each row records U one chunk before t_end (``U_prev``, ``dU_last_window``).

``--quick`` reproduces the known under-resolution of R = 24, Σe = 0.4: grid noise, seed 1,
t = 3000 on (96, 48), (128, 64), (192, 96): U ≈ 18 with tail ≈ 0.4 on the coarsest, U ≈ 6.1
on the other two (about 10 s; writes nothing).

Writes ``benchmarks/results/resolution_calibration.csv`` (rewritten after every run; with
``--reuse`` runs already in it, same key, are read instead of run; with ``--rerun`` they
are run again and replaced, the file's other rows kept) and prints, per case, the
smallest resolved grid (the coarsest grid from which every finer grid is resolved) and
the first unresolved one below it. One process, one thread (OPENBLAS/NUMBA/ducc0).

The CSV in the repository was made in steps on 2 shared cores (about 58 min of runs in
all): the sphere, fd and torus parts (22 min), the R ≤ 30 rungs at 6 l_c, fd R = 24 at
20 and 24 points per λc, the noise part (seeds 2, 3 and rtol 3e-4; 20 min), then
``--rerun`` of the Σe = 0.6 ladders, of Σe = 0.3, 1.2 for R ≤ 40, of the tori and of fd
R = 24, 40 (ppw ≤ 24, n2 ≤ 240) once U_interp existed. Rows without U_interp (Σe = 0.3,
1.2 at R ≥ 60; fd R = 80) are from before it and have the grid-U verdict only. fd R = 80
stops at 12 points per λc (n2 ≤ 340). Reproduce everything in one go (about 70 min):

    python benchmarks/resolution_calibration.py
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from _results import RESULTS, write_rows

ROOT = Path(__file__).resolve().parent.parent
NAME = "resolution_calibration.csv"
ETA, NU, C1 = 0.329, 0.5, 0.0188
AMPLITUDE = 0.01
U_TOLERANCE = 0.02
"""Relative U difference to the reference below which a grid counts as resolved."""
FINE = 24
"""Points per λc of the fine grid on which U_interp is evaluated."""
BAND = 1.5
"""The band-limited start holds the modes up to BAND × the critical degree / wavenumber."""

RADII = "20,24,30,40,60,80,120"
SIGMAS = "0.3,0.6,1.2"
LADDER = "1.2,1.6,2.0,2.2,2.4,2.6,2.8,3.0,3.3,3.6,4.0,5.0"
SMALL_R_LADDER = "6.0"
"""Extra, finer rungs for R ≤ --small-r (cheap there; the 5 l_c grid of R = 20 is still
0.4 % off in U_interp)."""
FD_RADII = "24,40,80"
FD_PPW = "4,5,6,7,8,10,12,14,16,20,24"
TORUS_SCENES = "experiments/fig_s2_torus_a.yaml,experiments/fig_s2_torus_c.yaml"
TORUS_SHAPES = "256x64,384x96,512x128,768x192"

KEY = ("part", "case", "method", "n1", "n2", "initial", "seed", "rtol")


def row_key(row: dict) -> tuple[str, ...]:
    """The identity of a run in the CSV (rtol 1e-3 where a row predates the column)."""
    return tuple(str(row.get(k) or (0.001 if k == "rtol" else "")) for k in KEY)


# --- cases ---------------------------------------------------------------------------------------
def sphere_coefficients(radius: float, sigma_e: float) -> dict[str, float]:
    """Table I coefficients of Eq. (43) for κ = 1/R (η, ν, c1 of PDMS as in the scenes)."""
    from sandbox import theory

    co = theory.table1(1 / radius, ETA, NU, C1, sigma_e)
    return {k: float(co[k]) for k in ("gamma0", "gamma2", "a", "b", "c", "Gamma1", "Gamma2")}


def sphere_scales(radius: float, sigma_e: float) -> tuple[float, float]:
    """(λc, l_c = 2πR/λc) of the sphere case."""
    from sandbox import theory

    co = sphere_coefficients(radius, sigma_e)
    lam = float(theory.critical_wavelength(co["gamma0"], co["gamma2"]))
    return lam, 2 * math.pi * radius / lam


# --- initial conditions --------------------------------------------------------------------------
def _sphere_band(grid, radius: float, l0: int, seed: int):
    """Σ_{l ≤ l0} a_lm Y_l^m (seeded, area-RMS AMPLITUDE) at the grid's cell centres."""
    import ducc0
    import numpy as np

    rng = np.random.default_rng(seed)
    # coefficients in a layout-independent order (l, then m), then placed m-major for ducc0
    alm = np.zeros((l0 + 1) * (l0 + 2) // 2, dtype=complex)
    index = {}
    i = 0
    for m in range(l0 + 1):
        for ell in range(m, l0 + 1):
            index[ell, m] = i
            i += 1
    mean_square = 0.0
    for ell in range(l0 + 1):
        for m in range(ell + 1):
            if m == 0:
                value = complex(rng.standard_normal(), 0.0)
                mean_square += value.real**2
            else:
                value = complex(*rng.standard_normal(2)) / math.sqrt(2)
                mean_square += 2 * abs(value) ** 2
            alm[index[ell, m]] = value
    alm *= AMPLITUDE / math.sqrt(mean_square / (4 * math.pi))  # ∫|Y|² dΩ = 1 on S²
    theta1, theta2 = grid.axes_coords
    n1, n2 = len(theta1), len(theta2)
    step1, step2 = 2 * math.pi / n1, math.pi / n2
    if not (
        np.allclose(theta1, (np.arange(n1) + 0.5) * step1)
        and np.allclose(theta2, (np.arange(n2) + 0.5) * step2)
    ):
        raise ValueError("band-limited start expects cell-centred (F1) sphere grids")
    maps = ducc0.sht.experimental.synthesis_2d(
        alm=alm[None],
        spin=0,
        lmax=l0,
        mmax=l0,
        geometry="F1",
        phi0=float(theta1[0]),
        ntheta=n2,
        nphi=n1,
        nthreads=1,
    )
    return np.ascontiguousarray(maps[0].T)


def _torus_band(grid, k1max: int, k2max: int, seed: int, volumes):
    """Σ c_k e^{i(k1 θ1 + k2 θ2)}, |k1| ≤ k1max, |k2| ≤ k2max, real, area-RMS AMPLITUDE."""
    import numpy as np

    rng = np.random.default_rng(seed)
    shape = (2 * k1max + 1, 2 * k2max + 1)
    c = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    theta1, theta2 = grid.axes_coords
    e1 = np.exp(1j * np.outer(theta1, np.arange(-k1max, k1max + 1)))
    e2 = np.exp(1j * np.outer(np.arange(-k2max, k2max + 1), theta2))
    values = (e1 @ c @ e2).real
    # scale with the exact mean square of the trig polynomial on the (θ1, θ2) square,
    # weighted by the torus' area element ρ(θ2) R2: grid-independent to quadrature error
    rms = math.sqrt(float(np.sum(volumes * values**2) / np.sum(volumes)))
    return values, rms


def initial_data(kind: str, grid, seed: int, band: dict):
    """Initial grid values: ``grid`` noise or the case's band-limited random function."""
    import numpy as np

    if kind == "grid":
        return AMPLITUDE * np.random.default_rng(seed).standard_normal(grid.shape)
    if band["surface"] == "sphere":
        return _sphere_band(grid, band["radius"], band["l0"], seed)
    # torus: the normalisation is fixed on the reference grid and shared by all shapes
    values, rms = _torus_band(grid, band["k1"], band["k2"], seed, grid.cell_volumes)
    return AMPLITUDE * values / band.setdefault("rms", rms)


# --- one run -------------------------------------------------------------------------------------
def integrate(model, state, t_end: float, window: float, rtol: float, saturate: bool, t_max: float):
    """etdrk2 adaptive in chunks of ``window``; with ``saturate`` go on past t_end until U
    moved by < U_TOLERANCE over the last chunk (or t_max). Returns (state, t, U_prev)."""
    import numpy as np

    t, u_prev = 0.0, math.nan
    while True:
        t_next = min(t + window, t_end) if not saturate or t < t_end else t + window
        u_prev = float(np.ptp(state.data))
        state = model.solve(
            state,
            t_range=(t, t_next),
            dt=1.0,
            solver="etdrk2",
            adaptive=True,
            rtol=rtol,
            tracker=None,
        )
        t = t_next
        if t >= t_end:
            u = float(np.ptp(state.data))
            settled = abs(u - u_prev) <= U_TOLERANCE * abs(u)
            if not saturate or settled or t >= t_max:
                return state, t, u_prev


def _classify(data, grid):
    try:  # the classifier's home since the patterns package
        from sandbox.patterns import classify
    except ImportError:  # pragma: no cover (older trees)
        from sandbox.trackers.classifier import classify
    return classify(data, grid)


def measure(state, grid) -> dict:
    """U, class, six-fold fraction and spectral tail of a final state."""
    import numpy as np

    from sandbox.trackers.statistics import spectral_tail

    data = state.data
    if not np.all(np.isfinite(data)):
        return {"U": math.nan, "pattern": "blowup", "six_fold": math.nan, "tail": math.nan}
    report = _classify(data, grid)
    return {
        "U": float(np.ptp(data)),
        "pattern": report.pattern,
        "six_fold": float(report.six_fold_fraction),
        "n_dimples": int(report.n_dimples),
        "tail": float(spectral_tail(state)),
    }


def interpolated_amplitude(data, spec: dict) -> float:
    """max − min of the band-limited interpolant of the grid values, on a fine grid fixed
    per case (``spec["fine"]``): U without the bias of sampling the dimples' extremes at
    a few points per λc (which lowers the grid U by up to a few % at 4–8 points per λc).

    Sphere (spectral and fd values alike): spherical-harmonic analysis on the F1 points
    (lmax = n2 − 1), synthesis on the fine F1 grid. Torus: trigonometric interpolation
    (zero-padded 2-D FFT); a uniform shift of the sample points does not change max − min.
    """
    import numpy as np

    data = np.asarray(data, dtype=float)
    if not np.all(np.isfinite(data)):
        return math.nan
    n1, n2 = data.shape
    f1, f2 = spec["fine"]
    if spec["geometry"] == "sphere":
        import ducc0

        lmax = min(n2 - 1, (n1 - 1) // 2)
        common = {"spin": 0, "lmax": lmax, "mmax": lmax, "geometry": "F1", "nthreads": 1}
        alm = ducc0.sht.experimental.analysis_2d(
            map=np.ascontiguousarray(data.T)[None], phi0=math.pi / n1, **common
        )
        fine = ducc0.sht.experimental.synthesis_2d(
            alm=alm, phi0=math.pi / f1, ntheta=f2, nphi=f1, **common
        )[0]
        return float(np.ptp(fine))
    c = np.fft.fft2(data)
    padded = np.zeros((f1, f2), dtype=complex)
    k1, k2 = (n1 - 1) // 2, (n2 - 1) // 2  # drop the Nyquist modes (even n)
    for s1 in (slice(0, k1 + 1), slice(-k1, None)):
        for s2 in (slice(0, k2 + 1), slice(-k2, None)):
            padded[s1, s2] = c[s1, s2]
    fine = np.fft.ifft2(padded).real * (f1 * f2) / (n1 * n2)
    return float(np.ptp(fine))


def run_one(spec: dict, args, cache: dict) -> dict:
    """Run (or read from the cache) one grid of a case; returns its CSV row."""
    import pde

    key = row_key({**spec, "initial": args.initial, "seed": args.seed, "rtol": args.rtol})
    if (
        key in cache
        and float(cache[key]["t_end"]) >= spec["t_end"] - 1e-9
        and (spec["t_end_fixed"] is None or abs(float(cache[key]["t_end"]) - spec["t_end"]) < 1e-9)
    ):
        row = dict(cache[key])
        print(f"  reused {spec['case']} {spec['method']} {spec['n1']}x{spec['n2']}", flush=True)
        return row
    start = time.perf_counter()
    grid = spec["make_grid"]()
    state = pde.ScalarField(grid, initial_data(args.initial, grid, args.seed, spec["band"]))
    model = spec["model"]
    saturate = spec["t_end_fixed"] is None and args.saturate
    state, t_end, u_prev = integrate(
        model, state, spec["t_end"], args.window, args.rtol, saturate, args.t_max
    )
    wall = time.perf_counter() - start
    stats = measure(state, grid)
    if spec["method"] == "fd" and spec["geometry"] == "sphere":
        # the fd sphere's own eigenbasis puts its top wavenumbers at the poles; its cell
        # centres are the F1 points of the spectral grid of the same shape, so the tail
        # of the same values in spherical harmonics (lmax = n2 − 1) is comparable
        import geometries
        from sandbox.trackers.statistics import spectral_tail

        same = geometries.Sphere(1 / spec["kappa"]).make_grid(grid.shape)
        stats["tail_fd_basis"] = stats["tail"]
        stats["tail"] = float(spectral_tail(pde.ScalarField(same, state.data)))
    if "fine" in spec:
        stats["U_interp"] = interpolated_amplitude(state.data, spec)
    row = {
        "part": spec["part"],
        "case": spec["case"],
        "geometry": spec["geometry"],
        "method": spec["method"],
        "shape": f"{spec['n1']}x{spec['n2']}",
        "n1": spec["n1"],
        "n2": spec["n2"],
        "lmax": spec.get("lmax", ""),
        "lmax_over_lc": spec.get("lmax", math.nan) / spec["l_c"] if spec.get("lmax") else "",
        "points_per_wavelength": spec["ppw"],
        "lambda_c": spec["lambda_c"],
        "l_c": spec["l_c"],
        "kappa": spec["kappa"],
        "kappa_lambda": spec["kappa"] * spec["lambda_c"],
        "sigma_e": spec.get("sigma_e", ""),
        "initial": args.initial,
        "seed": args.seed,
        "rtol": args.rtol,
        "t_end": t_end,
        "U_prev": u_prev,
        "U": stats["U"],
        "U_interp": stats.get("U_interp", ""),
        "fine_shape": "x".join(map(str, spec["fine"])) if "fine" in spec else "",
        "dU_last_window": abs(stats["U"] - u_prev) / stats["U"] if stats["U"] else math.nan,
        "pattern": stats["pattern"],
        "six_fold": stats["six_fold"],
        "n_dimples": stats.get("n_dimples", ""),
        "tail": stats["tail"],
        "tail_fd_basis": stats.get("tail_fd_basis", ""),
        "wall_s": wall,
    }
    print(
        f"  {spec['case']:>14} {spec['method']:>8} {row['shape']:>9}  ppw {spec['ppw']:5.2f}"
        f"  t {t_end:6g}  U {stats['U']:8.4f} (prev {u_prev:8.4f}, interp "
        f"{stats.get('U_interp', math.nan):8.4f})  {stats['pattern']:>10}"
        f"  tail {stats['tail']:9.2e}  {wall:6.1f} s",
        flush=True,
    )
    return row


def judge(rows: list[dict], reference: dict) -> None:
    """Set ``U_rel_err``, ``reference`` and ``resolved`` of ``rows`` against ``reference``."""
    u_ref = float(reference["U"])
    for row in rows:
        err = abs(float(row["U"]) - u_ref) / u_ref if math.isfinite(float(row["U"])) else math.inf
        row["reference_shape"] = f"{reference['method']}:{reference['shape']}"
        row["U_ref"] = u_ref
        row["U_rel_err"] = err
        row["reference"] = row is reference
        row["resolved"] = bool(err <= U_TOLERANCE and row["pattern"] == reference["pattern"])
        if str(row.get("U_interp", "")) not in ("", "nan") and str(
            reference.get("U_interp", "")
        ) not in ("", "nan"):
            ui, ui_ref = float(row["U_interp"]), float(reference["U_interp"])
            row["U_interp_rel_err"] = abs(ui - ui_ref) / ui_ref
            row["resolved_interp"] = bool(
                row["U_interp_rel_err"] <= U_TOLERANCE and row["pattern"] == reference["pattern"]
            )


# --- the parts -----------------------------------------------------------------------------------
def sphere_specs(radius, sigma_e, method, n2_list, args, t_end_fixed=None):
    import geometries
    from sandbox.models import SphereWrinklingPDE

    lam, lc = sphere_scales(radius, sigma_e)
    model = SphereWrinklingPDE(**sphere_coefficients(radius, sigma_e))
    band = {"surface": "sphere", "radius": radius, "l0": math.ceil(BAND * lc)}
    case = f"sphere_R{radius:g}_s{sigma_e:g}"
    fine_n2 = 2 * math.ceil(FINE * lc / 4)  # FINE points per λc along the equator
    specs = []
    for n2 in n2_list:
        specs.append(
            {
                "part": "sphere" if method == "spectral" else "fd",
                "case": case,
                "geometry": "sphere",
                "method": method,
                "n1": 2 * n2,
                "n2": n2,
                "lmax": n2 - 1 if method == "spectral" else None,
                "ppw": 2 * n2 / lc,
                "lambda_c": lam,
                "l_c": lc,
                "kappa": 1 / radius,
                "sigma_e": sigma_e,
                "model": model,
                "band": band,
                "fine": (2 * fine_n2, fine_n2),
                "t_end": args.t_end if t_end_fixed is None else t_end_fixed,
                "t_end_fixed": t_end_fixed,
                "make_grid": (
                    lambda n2=n2: geometries.Sphere(radius).make_grid((2 * n2, n2), method=method)
                ),
            }
        )
    return specs


def run_ladder(specs, args, cache, rows, reference_row=None):
    """Run a ladder finest first (its t_end fixes the others'); judge; store rows."""
    specs = sorted(specs, key=lambda s: -s["n1"] * s["n2"])
    out = []
    t_end = None
    for spec in specs:
        if reference_row is None and t_end is not None:
            spec["t_end"], spec["t_end_fixed"] = t_end, t_end
        row = run_one(spec, args, cache)
        if t_end is None:
            t_end = float(row["t_end"])
        out.append(row)
        rows[row_key(row)] = row
        save(rows, args)
    reference = reference_row if reference_row is not None else out[0]
    judge(out, reference)
    save(rows, args)
    return out, reference


def sphere_part(args, cache, rows, summary):
    for radius in parse(args.radii):
        for sigma_e in parse(args.sigmas):
            _, lc = sphere_scales(radius, sigma_e)
            factors = parse(args.ladder)
            if radius <= args.small_r:
                factors += parse(args.small_r_ladder)
            n2_list = sorted({max(4, round(f * lc)) for f in factors})
            if args.max_n2:
                n2_list = [n for n in n2_list if n <= args.max_n2] or n2_list[:1]
            specs = sphere_specs(radius, sigma_e, "spectral", n2_list, args)
            out, ref = run_ladder(specs, args, cache, rows)
            summary.append(summarise(out, ref))


def fd_part(args, cache, rows, summary):
    sigma_e = args.fd_sigma
    for radius in parse(args.fd_radii):
        _, lc = sphere_scales(radius, sigma_e)
        case = f"sphere_R{radius:g}_s{sigma_e:g}"
        spectral = [
            r
            for r in rows.values()
            if r["case"] == case
            and r["part"] == "sphere"
            and str(r["initial"]) == args.initial
            and str(r["seed"]) == str(args.seed)
        ]
        if not spectral:
            extra = parse(args.small_r_ladder) if radius <= args.small_r else []
            n2_ref = round(max(parse(args.ladder) + extra) * lc)
            specs = sphere_specs(radius, sigma_e, "spectral", [n2_ref], args)
            spectral, _ = run_ladder(specs, args, cache, rows)
        reference = max(spectral, key=lambda r: int(r["n2"]))
        t_end = float(reference["t_end"])
        n2_list = sorted({max(4, round(p * lc / 2)) for p in parse(args.fd_ppw)})
        if args.fd_max_n2:
            n2_list = [n for n in n2_list if n <= args.fd_max_n2]
        specs = sphere_specs(radius, sigma_e, "fd", n2_list, args, t_end_fixed=t_end)
        out, ref = run_ladder(specs, args, cache, rows, reference_row=reference)
        summary.append(summarise(out, ref))


def torus_specs(path: str, shapes, args) -> list[dict]:
    """Specs of the Fig. S2 scene ``path`` on ``shapes``; model as the scene builds it."""
    from sandbox import theory
    from sandbox.config import load_scene
    from sandbox.plan import make_plan

    scene = load_scene(ROOT / path)
    built = make_plan(scene)
    geometry, model = built.geometry, built.model
    coefficients = scene["model"]["coefficients"]
    lam = float(theory.critical_wavelength(coefficients["gamma0"], coefficients["gamma2"]))
    r1, r2 = geometry.R1, geometry.R2
    k1 = math.ceil(BAND * 2 * math.pi * (r1 + r2) / lam)
    k2 = math.ceil(BAND * 2 * math.pi * r2 / lam)
    band = {"surface": "torus", "k1": k1, "k2": k2}
    t_end = min(args.torus_t_end, float(scene["time"]["t_end"]))
    case = "torus_" + Path(path).stem.rsplit("_", 1)[-1]
    fine = (
        2 * math.ceil(FINE * 2 * math.pi * (r1 + r2) / lam / 2),
        2 * math.ceil(FINE * 2 * math.pi * r2 / lam / 2),
    )
    specs = []
    for n1, n2 in shapes:
        spacing = max((r1 + r2) * 2 * math.pi / n1, r2 * 2 * math.pi / n2)
        specs.append(
            {
                "part": "torus",
                "case": case,
                "geometry": "torus",
                "method": "spectral",
                "n1": n1,
                "n2": n2,
                "lmax": None,
                "ppw": lam / spacing,
                "lambda_c": lam,
                "l_c": 2 * math.pi * (r1 + r2) / lam,
                "kappa": 1 / r2,
                "model": model,
                "band": band,
                "fine": fine,
                "t_end": t_end,
                "t_end_fixed": t_end,
                "path": path,
                "make_grid": (lambda n1=n1, n2=n2: geometry.make_grid((n1, n2))),
            }
        )
    return specs


def torus_part(args, cache, rows, summary):
    shapes = [tuple(int(x) for x in s.split("x")) for s in args.torus_shapes.split(",")]
    for path in args.torus_scenes.split(","):
        out, ref = run_ladder(torus_specs(path, shapes, args), args, cache, rows)
        summary.append(summarise(out, ref))


def noise_part(args, cache, rows, noise):
    """The reference grid of every case again from other seeds: the spread of U and of
    the class that the initial condition alone makes (the noise floor of the criterion)."""
    references = [
        r
        for r in list(rows.values())
        if str(r.get("reference")) == "True"
        and r["part"] in ("sphere", "torus")
        and str(r["initial"]) == args.initial
        and str(r["seed"]) == str(args.seed)
        and (not args.noise_cases or r["case"] in args.noise_cases.split(","))
    ]
    scenes = {Path(p).stem.rsplit("_", 1)[-1]: p for p in args.torus_scenes.split(",")}
    seed = args.seed
    for ref in references:
        n1, n2, t_end = int(ref["n1"]), int(ref["n2"]), float(ref["t_end"])
        if ref["part"] == "sphere":
            radius, sigma_e = 1 / float(ref["kappa"]), float(ref["sigma_e"])
            specs = sphere_specs(round(radius, 6), sigma_e, "spectral", [n2], args, t_end)
        else:
            specs = torus_specs(scenes[ref["case"].split("_", 1)[1]], [(n1, n2)], args)
            specs[0]["t_end"] = specs[0]["t_end_fixed"] = t_end
        found = [ref]
        seeds = [(int(other), args.rtol) for other in parse(args.noise_seeds)]
        seeds += [(seed, rtol) for rtol in parse(args.noise_rtols)]
        rtol = args.rtol
        for other, args.rtol in seeds:
            args.seed = other
            spec = dict(specs[0], part="noise")
            row = run_one(spec, args, cache)
            row["reference_shape"] = f"{ref['method']}:{ref['shape']}"
            row["U_ref"] = float(ref["U"])
            row["U_rel_err"] = abs(float(row["U"]) - float(ref["U"])) / float(ref["U"])
            row["reference"] = False
            row["resolved"] = bool(
                row["U_rel_err"] <= U_TOLERANCE and row["pattern"] == ref["pattern"]
            )
            rows[row_key(row)] = row
            found.append(row)
            save(rows, args)
        args.seed, args.rtol = seed, rtol
        u = [float(r["U"]) for r in found]
        noise.append((ref["case"], ref["shape"], u, [r["pattern"] for r in found]))
        ref["noise_U"] = " ".join(f"{x:.4f}" for x in u)
        ref["noise_spread"] = (max(u) - min(u)) / (sum(u) / len(u))


def quick(args) -> int:
    """R = 24, Σe = 0.4, grid noise, seed 1, t = 3000 on (96,48), (128,64), (192,96)."""
    args.initial, args.seed, args.saturate = "grid", 1, False
    rows: dict = {}
    specs = sphere_specs(24.0, 0.4, "spectral", [48, 64, 96], args, t_end_fixed=3000.0)
    summary = []
    out, ref = run_ladder(specs, args, {}, rows)
    summary.append(summarise(out, ref))
    print_summary(summary)
    return 0


# --- bookkeeping ---------------------------------------------------------------------------------
def summarise(out: list[dict], reference: dict, verdict: str = "resolved") -> dict:
    """Coarsest grid from which every finer one is resolved (by ``verdict``: the column
    ``resolved`` or ``resolved_interp``), and the next coarser one."""
    ladder = sorted(out, key=lambda r: int(r["n1"]) * int(r["n2"]))
    first = None
    for i in range(len(ladder) - 1, -1, -1):
        if truthy(ladder[i].get(verdict)):
            first = i
        else:
            break
    below = ladder[first - 1] if first else None
    isolated = [r["shape"] for r in ladder[: (first or 0)] if truthy(r.get(verdict))]
    return {
        "case": reference["case"],
        "method": ladder[0]["method"],
        "reference": reference,
        "resolved": ladder[first] if first is not None else None,
        "below": below,
        "isolated": isolated,
        "verdict": verdict,
        "rows": ladder,
        "complete": all(str(r.get(verdict, "")) in ("True", "False") for r in ladder),
    }


def print_summary(summary: list[dict]) -> None:
    """Per case: the reference, the smallest resolved grid, the first unresolved below it;
    by the grid U and, where every row has it, by U_interp."""
    for verdict, u_key in (("resolved", "U"), ("resolved_interp", "U_interp")):
        lines = [
            s if s["verdict"] == verdict else summarise(s["rows"], s["reference"], verdict)
            for s in summary
        ]
        lines = [
            s
            for s in lines
            if (s["complete"] and s["resolved"] is not None) or verdict == "resolved"
        ]
        if not lines:
            continue
        print(
            f"\nby {u_key}: case          method   ref shape  {u_key + '_ref':<8} class      |"
            " min resolved: shape   ppw  lmax/lc   tail     | first unresolved: shape  ppw"
            f"   {u_key:<8} tail"
        )
        for s in lines:
            ref, res, below = s["reference"], s["resolved"], s["below"]
            line = (
                f"{s['case']:<17} {s['method']:<8} {ref['shape']:>9} "
                f"{float(ref[u_key]):8.3f} {ref['pattern']:<10} |"
            )
            if res is not None:
                lmax = res.get("lmax_over_lc")
                lmax = f"{float(lmax):6.2f}" if lmax not in ("", None) else "     -"
                line += (
                    f" {res['shape']:>9} {float(res['points_per_wavelength']):5.2f} "
                    f"{lmax} {float(res['tail']):9.2e} |"
                )
            else:
                line += " none |"
            if below is not None:
                line += (
                    f" {below['shape']:>9} {float(below['points_per_wavelength']):5.2f}"
                    f" {float(below[u_key]):8.3f} {float(below['tail']):9.2e}"
                    f" {below['pattern']}"
                )
            if s["isolated"]:
                line += f"  (isolated passes below: {', '.join(s['isolated'])})"
            print(line)


def truthy(value) -> bool:
    """A bool of a row, also as read back from the CSV ("True"/"False")."""
    return value is True or str(value) == "True"


def report_part(rows: dict, args, summary: list[dict]) -> None:
    """Summaries of every ladder in ``rows`` (judged as stored), for ``--parts report``."""
    groups: dict = {}
    for row in rows.values():
        if (
            row["part"] in ("sphere", "fd", "torus")
            and str(row["initial"]) == args.initial
            and str(row["seed"]) == str(args.seed)
            and "resolved" in row
        ):
            groups.setdefault((row["part"], row["case"]), []).append(row)
    references = {
        r["case"]: r
        for r in rows.values()
        if truthy(r.get("reference"))
        and r["part"] in ("sphere", "torus")
        and str(r["initial"]) == args.initial
        and str(r["seed"]) == str(args.seed)
    }
    order = {"sphere": 0, "fd": 1, "torus": 2}
    for (_part, case), out in sorted(
        groups.items(),
        key=lambda kv: (
            order[kv[0][0]],
            float(kv[1][0]["kappa"]) * -1,
            float(kv[1][0]["sigma_e"] or 0),
        ),
    ):
        summary.append(summarise(out, references[case]))


def parse(text: str) -> list[float]:
    return [float(x) for x in str(text).split(",") if x.strip()]


def load_cache(path: Path) -> dict:
    if not path.exists():
        return {}
    with path.open() as stream:
        return {row_key(r): r for r in csv.DictReader(stream)}


def output_path(args) -> Path:
    """``--output``: a file name under benchmarks/results/, or a path with a folder."""
    name = Path(args.output)
    return name if len(name.parts) > 1 else RESULTS / name


def save(rows: dict, args) -> None:
    if args.quick:
        return
    path = output_path(args)
    if path.parent == RESULTS:
        write_rows(list(rows.values()), path.name)
        return
    fields = list(dict.fromkeys(key for row in rows.values() for key in row))
    with path.open("w", newline="") as stream:
        writer = csv.DictWriter(stream, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows.values())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--parts",
        default="sphere,fd,torus,noise",
        help="sphere, fd, torus, noise (reference grids from other seeds and "
        "rtols), report (summaries of every ladder in the CSV; with --reuse)",
    )
    parser.add_argument("--quick", action="store_true", help="the R = 24 known case only")
    parser.add_argument("--radii", default=RADII)
    parser.add_argument("--sigmas", default=SIGMAS)
    parser.add_argument("--ladder", default=LADDER, help="n2 / l_c of the spectral grids")
    parser.add_argument(
        "--small-r",
        type=float,
        default=30.0,
        help="radii up to this get --small-r-ladder on top of --ladder",
    )
    parser.add_argument("--small-r-ladder", default=SMALL_R_LADDER)
    parser.add_argument("--max-n2", type=int, default=0, help="skip spectral n2 above this")
    parser.add_argument("--fd-radii", default=FD_RADII)
    parser.add_argument("--fd-sigma", type=float, default=0.6)
    parser.add_argument("--fd-ppw", default=FD_PPW, help="points per λc of the fd grids")
    parser.add_argument(
        "--fd-max-n2",
        type=int,
        default=340,
        help="skip fd n2 above this (the fd eigenbasis costs ~n2^4: 72 s at 333)",
    )
    parser.add_argument("--torus-scenes", default=TORUS_SCENES)
    parser.add_argument("--torus-shapes", default=TORUS_SHAPES)
    parser.add_argument("--torus-t-end", type=float, default=4000.0)
    parser.add_argument(
        "--noise-seeds", default="2,3", help="seeds of the noise part (reference grids again)"
    )
    parser.add_argument(
        "--noise-cases",
        default="",
        help="comma-separated case names for the noise part (default: all)",
    )
    parser.add_argument(
        "--noise-rtols", default="3e-4", help="rtols of the noise part (reference grid, same seed)"
    )
    parser.add_argument("--initial", choices=("band", "grid"), default="band")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--t-end", type=float, default=3000.0)
    parser.add_argument("--t-max", type=float, default=10000.0)
    parser.add_argument("--window", type=float, default=500.0)
    parser.add_argument("--rtol", type=float, default=1e-3)
    parser.add_argument("--no-saturate", dest="saturate", action="store_false")
    parser.add_argument("--reuse", action="store_true", help="read runs already in the CSV")
    parser.add_argument(
        "--rerun",
        action="store_true",
        help="keep the CSV's other rows but run the selected ones again",
    )
    parser.add_argument(
        "-o", "--output", default=NAME, help="file name under benchmarks/results/, or a path"
    )
    args = parser.parse_args(argv)

    import sandbox.solvers  # noqa: F401  (registers the solvers with py-pde)

    if args.quick:
        return quick(args)
    start = time.perf_counter()
    path = output_path(args)
    cache = load_cache(path) if args.reuse or args.rerun else {}
    rows: dict = dict(cache)
    if args.rerun:  # keep the other rows of the file, run these again
        cache = {}
    summary: list[dict] = []
    parts = args.parts.split(",")
    if "sphere" in parts:
        sphere_part(args, cache, rows, summary)
    if "fd" in parts:
        fd_part(args, cache, rows, summary)
    if "torus" in parts:
        torus_part(args, cache, rows, summary)
    if "report" in parts:
        report_part(rows, args, summary)
    noise: list = []
    if "noise" in parts:
        noise_part(args, cache, rows, noise)
    print_summary(summary)
    if noise:
        print(
            "\nspread on the reference grid (U of the reference, of seeds "
            f"{args.noise_seeds}, and of rtol {args.noise_rtols}):"
        )
        for case, shape, u, patterns in noise:
            spread = (max(u) - min(u)) / (sum(u) / len(u))
            print(
                f"  {case:<17} {shape:>9}  U {' '.join(f'{x:.4f}' for x in u)}"
                f"  spread {spread:.1%}  classes {','.join(patterns)}"
            )
    print(f"\ntotal wall time {time.perf_counter() - start:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
