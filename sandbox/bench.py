"""Error-against-cost benchmarks of the sandbox's solvers and py-pde's built-in ones.

:func:`run_bench` runs, for each scene, each solver over a range of dt (adaptive
solvers over a range of tolerances), measures the error of the final state against a
converged reference and the wall time of the whole run, and writes

- ``bench.csv`` and ``bench.nc`` (xarray Dataset with dimension ``run``),
- ``bench_<scene>.png``: log–log error against wall time, one marker series per solver,
- ``summary.txt``: the references and, per scene, the speed ratio of the fastest of our
  solvers against the fastest py-pde solver that reach ``target_error``.

Scenes (``quick=True``: smaller grids, fewer dt, shorter horizons; see :func:`scene_config`):

``plane``
    Planar Swift–Hohenberg: the normal form (65) of the Fig. S1 coefficients, ∂tφ =
    −(1 + Δ)²φ + εφ − Bφ² − φ³ with ε = 1 − A = 0.213, B = 0.333, on a periodic square of
    16 wavelengths 2π (k_c = 1), 128² (8 points per wavelength), from band-limited random
    data of RMS 0.1 (seed 1) to t = 100 (about 20 growth times: hexagons and stripes
    compete). Our solvers run on the spectral grid, against ETDRK4 at a finer dt on that
    grid. py-pde's ``euler`` (at its linear stability limit and below), ``runge-kutta``
    (adaptive) and ``scipy`` BDF (with the 13-point sparsity pattern of I + Δ + Δ²) run on
    the ``method="fd"`` grid of the same shape, whose Jacobian is sparse, against a DOP853
    reference at rtol 1e-12 on that grid; ``euler`` and ``runge-kutta`` also run on the
    spectral grid (py-pde's solvers with our FFT operators), the only 128² grid on which
    they can reach the converged answer. ``sbdf2`` also runs on the fd grid, for a
    same-grid comparison. ``error_total`` is the error against ETDRK4 on the spectral
    grid of twice the resolution (spatial + temporal error): the error the issue's target
    is stated in. A resolution study (rows with ``study = "resolution"``) repeats runs at
    fixed dt or tolerance on coarser and finer grids and compares them with that fine
    reference.
``sphere_s1``
    Fig. S1: Eq. (43) on the sphere R = 80, lmax = 127 (256 × 128), same coefficients,
    from the pattern saturating at t = 1500 (reached from random data of amplitude 0.01,
    seed 1, by adaptive ETDRK2, rtol 1e-3, not timed), benched over 50 time units.
``torus_s2``
    Fig. S2: Eq. (34) on the torus R1 = 80, R2 = 16 (512 × 128, spectral), γ0 = −0.079,
    γ2 = 1/12, a = 0.016, c = 0.075, ν = 0.5, b = 0, from t = 2000 (prepared likewise),
    benched over 50 time units.

Column ``error`` is the area-weighted relative L2 error at t_end against the reference of
the same semi-discretisation (column ``reference``): "sandbox" = ETDRK4 at a finer dt in
the coefficients of the grid's basis, what our solvers integrate; "grid" = scipy DOP853
at rtol 1e-12 on the grid values, what py-pde's solvers integrate. The two can differ on
the spectral sphere: its F1 grid has twice as many values as there are harmonics
l ≤ lmax, and N(u) has degrees up to 3 lmax, so a rate that is not projected on the
harmonics moves the grid values out of the discrete space. ``error_total`` (against the
sandbox reference) shows any such difference.

Every measured run builds its own geometry, grid, operators and solver inside the timed
region (``setup_time`` is the part before the first step: grid, operator family and, for
our solvers, the basis in which L is cheap — on the torus the per-θ1-mode eigenvectors).
A run predicted (from the easier runs of its series) to exceed the per-run budget is not
started, and one that exceeds it is stopped (SIGALRM); both are recorded with
``notes = "skipped: ..."`` / ``"aborted: ..."`` and NaN numbers, failed runs with their
error message. No number in the table is estimated: each is measured once (best of two
in quick mode). OpenBLAS is limited to one thread during the runs (``blas=1``).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import json
import math
import os
import platform
import signal
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

SCENES = ("plane", "sphere_s1", "torus_s2")
"""Scene names of :func:`run_bench`."""
OUR_SOLVERS = ("etd1", "etdrk2", "etdrk2-adaptive", "etdrk4", "sbdf2", "stabilized")
"""The sandbox's solvers (``etdrk2-adaptive`` = ``etdrk2`` with ``adaptive=True``)."""
PYPDE_SOLVERS = ("euler", "runge-kutta", "scipy-bdf")
"""py-pde's built-in solvers (``runge-kutta`` adaptive; ``scipy-bdf`` = ``scipy`` BDF)."""
SOLVERS = OUR_SOLVERS + PYPDE_SOLVERS
ADAPTIVE = ("etdrk2-adaptive", "runge-kutta", "scipy-bdf")
TARGET_ERROR = 1e-4

Array = np.ndarray


class BenchInputError(ValueError):
    """A bad scene or solver name (the CLI turns it into exit status 2)."""


# --- scenes -------------------------------------------------------------------------------------
def fig_s1_coefficients() -> dict[str, float]:
    """Eq. (43) coefficients of Fig. S1: γ0, γ2, a, c as in the figure, b, Γ1, Γ2 from Table I
    (κ = 1/80, η = 0.329, ν = 0.5, c1 = 0.0188, Σe = 0.6)."""
    from sandbox import theory

    table = theory.table1(1 / 80, 0.329, 0.5, 0.0188, 0.6)
    return {
        "gamma0": -0.08,
        "gamma2": 1 / 12,
        "a": 0.0151,
        "b": float(table["b"]),
        "c": 0.0095,
        "Gamma1": float(table["Gamma1"]),
        "Gamma2": float(table["Gamma2"]),
    }


TORUS_S2 = {"gamma0": -0.079, "gamma2": 1 / 12, "a": 0.016, "c": 0.075, "nu": 0.5, "b": 0.0}
"""Eq. (34) coefficients of Fig. S2."""


@dataclasses.dataclass
class SceneConfig:
    """What one scene runs; see :func:`scene_config`."""

    name: str
    geometry: Callable[[], Any]
    model: Callable[[Any], Any]
    shape: tuple[int, int]
    t_end: float
    dts: tuple[float, ...]
    ref_dt: float
    tolerances: dict[str, tuple[float, ...]]
    euler_halvings: int
    initial: dict[str, Any]
    t_pre: float = 0.0
    fd_baselines: bool = False
    resolutions: tuple[int, ...] = ()
    fd_resolutions: tuple[int, ...] = ()
    fine_shape: tuple[int, int] | None = None
    grid_reference: bool = False
    """py-pde's solvers integrate grid values; where the grid has more values than the basis
    has coefficients (the F1 sphere grid: 2 n2² values, n2² coefficients) that can be
    another semi-discretisation, so it gets its own reference."""
    description: str = ""


def _plane_box(n: int) -> tuple[float, int]:
    """Side length (16 wavelengths 2π/k_c per 128 cells, k_c = 1) and the wavelengths."""
    wavelengths = max(1, round(16 * n / 128))
    return wavelengths * 2 * math.pi, wavelengths


def planar_sh_model():
    """Swift–Hohenberg in the normal form (65) of the Fig. S1 coefficients (A = 0.787,
    B = 0.333, i.e. ε = 1 − A = 0.213): ∂tφ = −(1 + Δ)²φ + (1 − A)φ − Bφ² − φ³."""
    from sandbox.models import NormalFormPDE

    model, _ = NormalFormPDE.from_coefficients(**fig_s1_coefficients())
    return model


def scene_config(name: str, quick: bool = False) -> SceneConfig:
    """The parameters of a scene (full or quick)."""
    import geometries
    from sandbox.models import SphereWrinklingPDE, SurfaceWrinklingPDE

    coefficients = fig_s1_coefficients()
    if name == "plane":
        n = 64 if quick else 128
        side, wavelengths = _plane_box(n)
        return SceneConfig(
            name="plane",
            geometry=lambda: geometries.Plane(side, side),
            model=lambda geometry: planar_sh_model(),
            shape=(n, n),
            t_end=10.0 if quick else 100.0,
            dts=(1.0, 0.5, 0.25) if quick else (2.0, 1.0, 0.5, 0.25, 0.125),
            ref_dt=1 / 32 if quick else 1 / 64,
            tolerances={
                "etdrk2-adaptive": (1e-3, 1e-4) if quick else (1e-3, 1e-4, 1e-5),
                # on the spectral grid stability, not the tolerance, sets the step
                "runge-kutta": (1e-4, 1e-6) if quick else (1e-3, 1e-5, 1e-7),
                "scipy-bdf": (1e-4,) if quick else (1e-3, 1e-4, 1e-5, 1e-6),
            },
            euler_halvings=3,
            initial={
                "kind": "band-limited random",
                "rms": 0.1,
                "seed": 1,
                "max_mode": math.floor(1.5 * wavelengths),
            },
            fd_baselines=True,
            resolutions=(32, 48, 64) if quick else (64, 96, 128, 192),
            fd_resolutions=(32, 48, 64) if quick else (64, 96, 128, 192, 256),
            fine_shape=(2 * n, 2 * n),
            description=(
                f"Swift-Hohenberg (Eq. 65, A = 0.787, B = 0.333), periodic {side:.4g}² box "
                f"({wavelengths} wavelengths 2π/k_c, {n // wavelengths} points each), {n}², "
                f"t = 0..{10 if quick else 100}"
            ),
        )
    if name == "sphere_s1":
        radius, shape = (20.0, (64, 32)) if quick else (80.0, (256, 128))
        return SceneConfig(
            name="sphere_s1",
            geometry=lambda: geometries.Sphere(radius),
            model=lambda geometry: SphereWrinklingPDE(**coefficients),
            shape=shape,
            t_end=10.0 if quick else 50.0,
            dts=(2.5, 1.25, 0.625) if quick else (10.0, 5.0, 2.5, 1.25),
            ref_dt=1 / 16 if quick else 1 / 8,
            tolerances={
                "etdrk2-adaptive": (1e-3, 1e-4) if quick else (1e-2, 1e-3, 1e-4, 1e-5),
                "runge-kutta": (1e-4,) if quick else (1e-3, 1e-4, 1e-5, 1e-6),
                "scipy-bdf": (),
            },
            euler_halvings=2 if quick else 4,
            initial={"kind": "random", "amplitude": 0.01, "seed": 1},
            t_pre=1500.0,
            grid_reference=True,
            description=(
                f"Eq. 43, Fig. S1, sphere R = {radius:g}, lmax = {shape[1] - 1} {shape}, "
                f"from t = 1500 (saturating pattern) over {10 if quick else 50} time units"
            ),
        )
    if name == "torus_s2":
        (r1, r2), shape = ((20.0, 4.0), (128, 32)) if quick else ((80.0, 16.0), (512, 128))
        return SceneConfig(
            name="torus_s2",
            geometry=lambda: geometries.Torus(r1, r2),
            model=lambda geometry: SurfaceWrinklingPDE(geometry, **TORUS_S2),
            shape=shape,
            t_end=10.0 if quick else 50.0,
            dts=(0.4, 0.2, 0.1) if quick else (5.0, 2.5, 1.25),
            ref_dt=1 / 64 if quick else 1 / 8,
            tolerances={
                "etdrk2-adaptive": (1e-3, 1e-4) if quick else (1e-2, 1e-3, 1e-4),
                "runge-kutta": (1e-4,) if quick else (1e-3, 1e-5),
                "scipy-bdf": (),
            },
            euler_halvings=1,
            initial={"kind": "random", "amplitude": 0.01, "seed": 1},
            t_pre=2000.0,
            description=(
                f"Eq. 34, Fig. S2, torus R1 = {r1:g}, R2 = {r2:g}, {shape} spectral, from "
                f"t = 2000 (saturating pattern) over {10 if quick else 50} time units"
            ),
        )
    raise BenchInputError(_unknown("scene", name, SCENES))


def _unknown(kind: str, value: str, valid: Sequence[str]) -> str:
    return f"unknown {kind} {value!r}; valid {kind}s: {', '.join(valid)}"


def parse_names(text: str | Sequence[str] | None, valid: Sequence[str], kind: str) -> list[str]:
    """Comma-separated (or listed) names, each checked against ``valid``."""
    if text is None:
        return list(valid)
    items = text.split(",") if isinstance(text, str) else list(text)
    names = [item.strip() for item in items if item.strip()]
    if not names:
        raise BenchInputError(f"no {kind} given; valid {kind}s: {', '.join(valid)}")
    for name in names:
        if name not in valid:
            raise BenchInputError(_unknown(kind, name, valid))
    return names


# --- helpers ------------------------------------------------------------------------------------
def band_limited_random(
    shape: tuple[int, int], side: float, max_mode: int, rms: float, seed: int
) -> Array:
    """A real trigonometric polynomial with modes |n1|, |n2| ≤ max_mode, the same function
    on every grid of the periodic square: random coefficients (seeded), scaled to ``rms``,
    sampled at the cell centres (i + ½)·side/n."""
    rng = np.random.default_rng(seed)
    modes = np.arange(-max_mode, max_mode + 1)
    coefficients = rng.standard_normal((modes.size, modes.size)) + 1j * rng.standard_normal(
        (modes.size, modes.size)
    )

    def sample(n1: int, n2: int) -> Array:
        x1 = (np.arange(n1) + 0.5) * side / n1
        x2 = (np.arange(n2) + 0.5) * side / n2
        e1 = np.exp(2j * np.pi * np.outer(x1, modes) / side)
        e2 = np.exp(2j * np.pi * np.outer(x2, modes) / side)
        return np.real(e1 @ coefficients @ e2.T)

    exact = sample(2 * max_mode + 2, 2 * max_mode + 2)  # band-limited: exact mean square
    scale = rms / math.sqrt(float(np.mean(exact**2)))
    return scale * sample(*shape)


def fourier_resample(u: Array, shape: tuple[int, int]) -> Array:
    """Trigonometric interpolation of cell-centred periodic samples onto a finer grid.

    Samples at x_i = (i + ½)L/n have DFT U_k = n c_k e^{iπk/n} for u = Σ c_k e^{2πikx/L};
    the Nyquist modes (ambiguous) are dropped. ``shape`` must be at least ``u.shape``.
    """
    n1, n2 = u.shape
    m1, m2 = shape
    if m1 < n1 or m2 < n2:
        raise ValueError(f"fourier_resample refines only: {u.shape} -> {shape}")
    k1 = np.fft.fftfreq(n1, 1 / n1)
    k2 = np.fft.fftfreq(n2, 1 / n2)
    c = np.fft.fft2(u) / (n1 * n2)
    c *= np.exp(-1j * np.pi * k1 / n1)[:, None] * np.exp(-1j * np.pi * k2 / n2)[None, :]
    if n1 % 2 == 0:
        c[n1 // 2, :] = 0
    if n2 % 2 == 0:
        c[:, n2 // 2] = 0
    out = np.zeros((m1, m2), dtype=complex)
    i1 = k1.astype(int) % m1
    i2 = k2.astype(int) % m2
    out[np.ix_(i1, i2)] = c
    k1m = np.fft.fftfreq(m1, 1 / m1)
    k2m = np.fft.fftfreq(m2, 1 / m2)
    out *= np.exp(1j * np.pi * k1m / m1)[:, None] * np.exp(1j * np.pi * k2m / m2)[None, :]
    return np.real(np.fft.ifft2(out)) * (m1 * m2)


def relative_error(u: Array, reference: Array, weights: Array) -> float:
    """Area-weighted relative L2 error ‖u − ref‖ / ‖ref‖ (inf where u is not finite)."""
    if not np.all(np.isfinite(u)):
        return math.inf
    difference = float(np.sum(weights * (u - reference) ** 2))
    return math.sqrt(difference / float(np.sum(weights * reference**2)))


def _openblas_libraries() -> list[Any]:
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "openblas" in line.lower()}
    except OSError:
        return []
    libraries = []
    for path in sorted(p for p in paths if p.startswith("/")):
        try:
            libraries.append(ctypes.CDLL(path))
        except OSError:
            continue
    return libraries


def blas_threads(n: int | None = None) -> list[int]:
    """OpenBLAS thread counts of the loaded libraries (numpy's, scipy's), set to n if given."""
    import numpy  # noqa: F401  (loads numpy's OpenBLAS)
    import scipy.linalg  # noqa: F401  (and scipy's)

    counts = []
    for library in _openblas_libraries():
        for prefix, suffix in (
            ("scipy_openblas_", "64_"),
            ("scipy_openblas_", ""),
            ("openblas_", ""),
        ):
            getter = getattr(library, f"{prefix}get_num_threads{suffix}", None)
            setter = getattr(library, f"{prefix}set_num_threads{suffix}", None)
            if getter is None or setter is None:
                continue
            if n is not None:
                setter(int(n))
            counts.append(int(getter()))
            break
    return counts


# --- one run -----------------------------------------------------------------------------------
@dataclasses.dataclass
class RunSpec:
    """One measured run."""

    solver: str
    grid_method: str
    shape: tuple[int, int]
    dt: float
    tolerance: float = math.nan
    study: str = "dt"
    backend: str = "numpy"


@dataclasses.dataclass
class Outcome:
    data: Array | None
    wall_time: float = math.nan
    setup_time: float = math.nan
    steps: float = math.nan
    t_final: float = math.nan
    notes: str = ""


def _jacobian_pattern(grid):
    """Sparsity of ∂(rate)/∂u on a finite-volume grid: I + Δ + Δ² (13-point stencil);
    the nonlinear terms (u², u³, (∇u)², uΔu, u²Δu) stay inside it."""
    laplace = grid.operators.laplace_matrix()
    import scipy.sparse

    pattern = scipy.sparse.identity(laplace.shape[0], format="csr") + laplace + laplace @ laplace
    pattern = pattern.tocsr()
    pattern.data[:] = 1.0
    return pattern


def _solve(scene: SceneConfig, spec: RunSpec, initial: Array) -> Outcome:
    """Build everything and run (timed by the caller)."""
    import pde

    import sandbox.solvers  # noqa: F401  (registers our solvers)
    from sandbox.solvers.linear import laplacian_basis

    start = time.perf_counter()
    geometry = scene.geometry()
    grid = geometry.make_grid(spec.shape, method=spec.grid_method)
    model = scene.model(geometry)
    state = pde.ScalarField(grid, initial.copy())
    kwargs: dict[str, Any] = {"tracker": None, "ret_info": True, "dt": spec.dt}
    if spec.solver in OUR_SOLVERS:
        laplacian_basis(grid)  # the basis in which L is cheap (cached for the solver)
        if spec.solver == "etdrk2-adaptive":
            kwargs.update(solver="etdrk2", adaptive=True, rtol=spec.tolerance)
        else:
            kwargs["solver"] = spec.solver
    else:
        grid.operators  # noqa: B018  (build the operator family)
        kwargs["backend"] = spec.backend
        if spec.solver == "euler":
            kwargs["solver"] = "euler"
        elif spec.solver == "runge-kutta":
            kwargs.update(solver="runge-kutta", adaptive=True, tolerance=spec.tolerance)
        elif spec.solver == "scipy-bdf":
            kwargs.update(
                solver="scipy",
                method="BDF",
                rtol=spec.tolerance,
                atol=spec.tolerance * 1e-2,
                jac_sparsity=_jacobian_pattern(grid),
            )
        elif spec.solver == "scipy-dop853":  # the fd reference
            kwargs.update(solver="scipy", method="DOP853", rtol=spec.tolerance, atol=1e-14)
        else:  # pragma: no cover - names are validated before
            raise BenchInputError(_unknown("solver", spec.solver, SOLVERS))
    setup = time.perf_counter() - start
    result, info = model.solve(state, t_range=scene.t_end, **kwargs)
    solver_info = info.get("solver", {})
    controller = info.get("controller", {})
    notes = []
    if solver_info.get("rejected"):
        notes.append(f"{solver_info['rejected']} rejected steps")
    t_final = float(controller.get("t_final", math.nan))
    if math.isfinite(t_final) and abs(t_final - scene.t_end) > 1e-9 * max(1.0, scene.t_end):
        notes.append(f"ended at t = {t_final:.6g}")
    return Outcome(
        data=np.array(result.data, dtype=float),
        setup_time=setup,
        steps=float(solver_info.get("steps", math.nan)),
        t_final=t_final,
        notes="; ".join(notes),
    )


class _OverBudget(BaseException):
    """Raised by the watchdog inside a run that exceeds its time budget."""


@contextlib.contextmanager
def _watchdog(seconds: float | None):
    """Interrupt the enclosed code after ``seconds`` (SIGALRM; main thread on POSIX only)."""
    usable = (
        seconds is not None
        and hasattr(signal, "setitimer")
        and threading.current_thread() is threading.main_thread()
    )
    if not usable:
        yield
        return

    def handler(signum, frame):
        raise _OverBudget

    previous = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def measure(
    scene: SceneConfig,
    spec: RunSpec,
    initial: Array,
    repeats: int = 1,
    budget_s: float | None = None,
) -> Outcome:
    """Run ``repeats`` times; the best wall time (perf_counter around everything).

    A run still going after ``budget_s`` is stopped and recorded without numbers."""
    best: Outcome | None = None
    for _ in range(repeats):
        start = time.perf_counter()
        try:
            with _watchdog(budget_s):
                outcome = _solve(scene, spec, initial)
        except _OverBudget:
            elapsed = time.perf_counter() - start
            return Outcome(
                data=None,
                notes=(
                    f"aborted: over budget (stopped after {elapsed:.0f} s, budget {budget_s:g} s)"
                ),
            )
        except Exception as error:  # a failed run is a result, recorded with its message
            message = " ".join(str(error).split())
            return Outcome(
                data=None,
                wall_time=time.perf_counter() - start,
                notes=f"failed: {type(error).__name__}: {message[:200]}",
            )
        outcome.wall_time = time.perf_counter() - start
        if best is None or outcome.wall_time < best.wall_time:
            best = outcome
    assert best is not None
    return best


# --- the scene runs -------------------------------------------------------------------------------
def _stability_dt(scene: SceneConfig, shape: tuple[int, int], method: str) -> float:
    """2/|λ_min| of the linear part L = γ0Δ − γ2Δ² − a on that grid (forward Euler's limit)."""
    geometry = scene.geometry()
    grid = geometry.make_grid(shape, method=method)
    model = scene.model(geometry)
    from sandbox.solvers.linear import DiagonalLaplacian, laplacian_basis

    basis = laplacian_basis(grid)
    if isinstance(basis, DiagonalLaplacian):
        mu_min = float(np.min(basis.eigenvalues.real))
    else:
        import scipy.sparse.linalg

        value = scipy.sparse.linalg.eigs(grid.operators.laplace_matrix(), k=1, which="LM")[0]
        mu_min = -abs(complex(value[0]))
    gamma0, gamma2, a = model.linear_coefficients
    lam = gamma0 * mu_min - gamma2 * mu_min**2 - a
    return 2 / abs(lam)


def _divides(t_end: float, dt: float) -> float:
    """The largest dt' ≤ dt that divides t_end."""
    return t_end / math.ceil(t_end / dt - 1e-9)


def _initial_data(scene: SceneConfig, shape: tuple[int, int], method: str, log) -> Array:
    """Initial state on a grid; scenes with t_pre > 0 are first evolved (not timed)."""
    import pde

    import sandbox.solvers  # noqa: F401

    geometry = scene.geometry()
    grid = geometry.make_grid(shape, method=method)
    spec = scene.initial
    if spec["kind"] == "band-limited random":
        side = geometry.axes_bounds[0][1]
        return band_limited_random(shape, side, spec["max_mode"], spec["rms"], spec["seed"])
    rng = np.random.default_rng(spec["seed"])
    data = spec["amplitude"] * rng.standard_normal(grid.shape)
    if scene.t_pre > 0:
        model = scene.model(geometry)
        start = time.perf_counter()
        state = pde.ScalarField(grid, data)
        state, info = model.solve(
            state,
            t_range=scene.t_pre,
            dt=1.0,
            solver="etdrk2",
            adaptive=True,
            rtol=1e-3,
            tracker=None,
            ret_info=True,
        )
        data = np.array(state.data)
        log(
            f"  [{scene.name}] preliminary etdrk2-adaptive (rtol 1e-3) to t = {scene.t_pre:g}: "
            f"{info['solver']['steps']} steps, {time.perf_counter() - start:.1f} s, "
            f"U = max − min = {np.ptp(data):.4g}"
        )
    return data


def _reference(
    scene: SceneConfig, method: str, kind: str, shape, initial: Array, log
) -> tuple[Array, float, str]:
    """A converged reference and the difference to one made with half the effort.

    ``kind`` "sandbox": ETDRK4 at ``ref_dt`` in the coefficients of the grid's basis (what
    our solvers integrate); "grid": scipy DOP853 at rtol 1e-12 on the grid values (what
    py-pde's solvers integrate; on finite-volume grids also what sbdf2 integrates)."""
    if kind == "sandbox":
        fine = RunSpec("etdrk4", method, shape, scene.ref_dt)
        coarse = RunSpec("etdrk4", method, shape, 2 * scene.ref_dt)
        text = f"etdrk4 dt={scene.ref_dt:g} on the {method} {shape[0]}x{shape[1]} grid"
    else:
        fine = RunSpec("scipy-dop853", method, shape, scene.ref_dt, tolerance=1e-12)
        coarse = RunSpec("scipy-dop853", method, shape, scene.ref_dt, tolerance=1e-10)
        text = (
            f"scipy DOP853 rtol=1e-12 atol=1e-14 on the grid values of the {method} "
            f"{shape[0]}x{shape[1]} grid"
        )
    results = [measure(scene, spec, initial) for spec in (fine, coarse)]
    for result in results:
        if result.data is None:
            raise RuntimeError(f"{scene.name}: the reference run failed: {result.notes}")
    weights = _weights(scene, shape, method)
    self_error = relative_error(results[1].data, results[0].data, weights)
    log(
        f"  [{scene.name}] reference: {text}, {results[0].wall_time:.1f} s; "
        f"difference to half the effort {self_error:.2e}"
    )
    return results[0].data, self_error, text


def _weights(scene: SceneConfig, shape, method) -> Array:
    return np.asarray(scene.geometry().make_grid(shape, method=method).cell_volumes)


def _specs(scene: SceneConfig, solvers: Sequence[str], quick: bool) -> list[list[RunSpec]]:
    """Series of runs (each ordered from cheap to expensive, for the budget check)."""
    series: list[list[RunSpec]] = []
    shape = scene.shape
    # py-pde's solvers run on the fd grid (py-pde's own kind of discretisation) and, where
    # that grid cannot reach the converged answer, on the spectral grid too
    baseline_methods = ("fd", "spectral") if scene.fd_baselines else ("spectral",)
    for solver in solvers:
        if solver in ("etd1", "etdrk2", "etdrk4", "sbdf2", "stabilized"):
            series.append([RunSpec(solver, "spectral", shape, dt) for dt in scene.dts])
            if solver == "sbdf2" and scene.fd_baselines:  # ours on the baselines' grid
                series.append([RunSpec(solver, "fd", shape, dt) for dt in scene.dts])
        elif solver == "etdrk2-adaptive":
            tolerances = scene.tolerances.get(solver, ())
            series.append([RunSpec(solver, "spectral", shape, 1.0, tol) for tol in tolerances])
        elif solver in ADAPTIVE:
            tolerances = scene.tolerances.get(solver, ())
            for method in baseline_methods:
                if solver == "scipy-bdf" and method == "spectral":
                    series.append([RunSpec(solver, method, shape, math.nan)])  # not run
                    continue
                series.append([RunSpec(solver, method, shape, 0.1, tol) for tol in tolerances])
        elif solver == "euler":
            for method in baseline_methods:
                dt0 = _divides(scene.t_end, 0.9 * _stability_dt(scene, shape, method))
                dts = [dt0 / 2**j for j in range(scene.euler_halvings + 1)]
                series.append([RunSpec(solver, method, shape, dt) for dt in dts])
            if not quick and scene.name == "plane":  # py-pde's numba backend, checked once
                dt0 = _divides(scene.t_end, 0.9 * _stability_dt(scene, shape, "fd"))
                series.append([RunSpec(solver, "fd", shape, dt0, backend="numba")])
    if scene.resolutions:  # the plane: resolution study at fixed dt / tolerance
        dt_fixed = min(scene.dts)
        for solver in solvers:
            if solver in ("etd1", "etdrk2", "etdrk4", "sbdf2", "stabilized"):
                runs = [
                    RunSpec(solver, "spectral", (n, n), dt_fixed, study="resolution")
                    for n in scene.resolutions
                ]
                series.append(runs)
            if solver in ("euler", "runge-kutta"):
                runs = []
                for n in scene.fd_resolutions:
                    if solver == "euler":
                        stable = 0.9 * _stability_dt(scene, (n, n), "fd")
                        dt = _divides(scene.t_end, min(dt_fixed, stable))
                        runs.append(RunSpec(solver, "fd", (n, n), dt, study="resolution"))
                    else:
                        runs.append(RunSpec(solver, "fd", (n, n), 0.1, 1e-6, study="resolution"))
                series.append(runs)
    return series


def _predicted(previous: list[tuple[RunSpec, float]], spec: RunSpec) -> float:
    """Wall time expected from the previous runs of the series."""
    if not previous:
        return 0.0
    last_spec, last_time = previous[-1]
    if spec.study == "resolution":
        cells = spec.shape[0] * spec.shape[1] / (last_spec.shape[0] * last_spec.shape[1])
        steps = last_spec.dt / spec.dt if spec.solver == "euler" else 1.0
        return last_time * cells * steps
    if spec.solver in ADAPTIVE:
        if len(previous) >= 2 and previous[-2][1] > 0:
            return last_time * max(1.0, last_time / previous[-2][1])
        return 2 * last_time
    return last_time * last_spec.dt / spec.dt


def _run_scene(
    scene: SceneConfig, solvers: Sequence[str], quick: bool, budget_s: float, log
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    repeats = 2 if quick else 1
    rows: list[dict[str, Any]] = []
    methods = {"spectral"} | ({"fd"} if scene.fd_baselines else set())
    log(f"[{scene.name}] {scene.description}")
    initial = {m: _initial_data(scene, scene.shape, m, log) for m in sorted(methods)}
    meta: dict[str, Any] = {"description": scene.description}
    wanted = set()
    for solver in solvers:
        if solver in OUR_SOLVERS:
            wanted.add(("spectral", "sandbox"))
            if solver == "sbdf2" and scene.fd_baselines:
                wanted.add(("fd", "grid"))
        else:
            wanted.add(("spectral", "sandbox"))
            if scene.fd_baselines:
                wanted.add(("fd", "grid"))
            if scene.grid_reference and not scene.fd_baselines:
                wanted.add(("spectral", "grid"))
    if scene.fine_shape is None:  # error_total: against the sandbox reference on this grid
        wanted.add(("spectral", "sandbox"))
    references: dict[tuple[str, str], Array] = {}
    for method, kind in sorted(wanted):
        data, self_error, text = _reference(scene, method, kind, scene.shape, initial[method], log)
        references[method, kind] = data
        meta[f"reference_{method}_{kind}"] = text
        meta[f"reference_{method}_{kind}_self_difference"] = self_error
    fine = None
    if scene.fine_shape is not None:
        fine_initial = _initial_data(scene, scene.fine_shape, "spectral", log)
        fine, self_error, text = _reference(
            scene, "spectral", "sandbox", scene.fine_shape, fine_initial, log
        )
        meta["reference_fine"] = text
        meta["reference_fine_self_difference"] = self_error
        fine_weights = _weights(scene, scene.fine_shape, "spectral")
    weights = {m: _weights(scene, scene.shape, m) for m in methods}
    # warm-up (not timed): one-off costs of a process (imports, numba kernels from the disk
    # cache, ducc0 plans) should not land on whichever run comes first
    for method in sorted(methods):
        warm = RunSpec(
            "etd1" if method == "spectral" else "sbdf2", method, scene.shape, scene.t_end
        )
        measure(scene, warm, initial[method])

    for series in _specs(scene, solvers, quick):
        done: list[tuple[RunSpec, float]] = []
        over_budget = False
        for spec in series:
            row = {
                "scene": scene.name,
                "solver": spec.solver,
                "family": "sandbox" if spec.solver in OUR_SOLVERS else "py-pde",
                "grid_method": spec.grid_method,
                "study": spec.study,
                "backend": spec.backend if spec.solver in PYPDE_SOLVERS else "sandbox",
                "shape": f"{spec.shape[0]}x{spec.shape[1]}",
                "n1": spec.shape[0],
                "n2": spec.shape[1],
                "dt": spec.dt,
                "tolerance": spec.tolerance,
                "adaptive": spec.solver in ADAPTIVE,
                "t_end": scene.t_end,
                "reference": "",
                "error": math.nan,
                "error_total": math.nan,
                "wall_time": math.nan,
                "setup_time": math.nan,
                "steps": math.nan,
                "notes": "",
            }
            rows.append(row)
            if spec.solver == "scipy-bdf" and spec.grid_method == "spectral":
                row["notes"] = "not run: the Jacobian is dense on a spectral grid"
                continue
            predicted = _predicted(done, spec)
            if over_budget or predicted > budget_s:
                row["notes"] = (
                    f"skipped: over budget (predicted {predicted:.0f} s > {budget_s:g} s per run)"
                    if not over_budget
                    else "skipped: over budget (an easier run of this series was)"
                )
                over_budget = True
                log(f"  {_label(row):34s} {row['notes']}")
                continue
            if spec.shape == scene.shape:
                init = initial[spec.grid_method]
            else:  # resolution study (the plane: the same band-limited function)
                init = _initial_data(scene, spec.shape, spec.grid_method, log)
            outcome = measure(scene, spec, init, repeats, budget_s)
            if outcome.notes.startswith("aborted"):
                over_budget = True
            done.append((spec, outcome.wall_time))
            row.update(
                wall_time=outcome.wall_time,
                setup_time=outcome.setup_time,
                steps=outcome.steps,
                notes=outcome.notes,
            )
            if spec.solver == "scipy-bdf":
                row["notes"] = "; ".join(
                    filter(None, ["steps = rhs evaluations (nfev)", row["notes"]])
                )
            if spec.backend == "numba" and spec.solver in PYPDE_SOLVERS:
                row["notes"] = "; ".join(
                    filter(
                        None, ["numba backend: wall time includes JIT compilation", row["notes"]]
                    )
                )
            if outcome.data is not None:
                if spec.study == "dt" or spec.shape == scene.shape:
                    key = _reference_key(spec, references)
                    row["reference"] = key[1]
                    row["error"] = relative_error(
                        outcome.data, references[key], weights[spec.grid_method]
                    )
                if fine is not None:
                    row["error_total"] = relative_error(
                        fourier_resample(outcome.data, scene.fine_shape), fine, fine_weights
                    )
                else:
                    row["error_total"] = relative_error(
                        outcome.data, references["spectral", "sandbox"], weights["spectral"]
                    )
                if spec.solver in ("etdrk2-adaptive", "runge-kutta") and outcome.steps > 0:
                    row["dt"] = scene.t_end / outcome.steps  # the mean accepted step
                if not math.isfinite(row["error"]) and spec.study == "dt":
                    row["notes"] = "; ".join(filter(None, [row["notes"], "not finite"]))
            log(
                f"  {_label(row):34s} dt={row['dt']:<9.4g} tol={row['tolerance']:<8.2g} "
                f"err={row['error']:<10.3e} total={row['error_total']:<10.3e} "
                f"wall={row['wall_time']:8.3f} s steps={row['steps']:<7.0f} {row['notes']}"
            )
    return rows, meta


def _reference_key(spec: RunSpec, references: dict) -> tuple[str, str]:
    """The reference of the same semi-discretisation as the run."""
    first, second = ("grid", "sandbox") if spec.solver in PYPDE_SOLVERS else ("sandbox", "grid")
    for kind in (first, second):
        if (spec.grid_method, kind) in references:
            return spec.grid_method, kind
    raise KeyError(f"no reference for {spec}")  # pragma: no cover - _run_scene makes them


def _label(row: dict[str, Any]) -> str:
    extra = [row["grid_method"]] if row["grid_method"] == "fd" else []
    if row["backend"] == "numba":
        extra.append("numba")
    if row["study"] == "resolution":
        extra.append(row["shape"])
    return row["solver"] + (f" ({', '.join(extra)})" if extra else "")


def speed_ratios(rows: Sequence[dict[str, Any]], target: float = TARGET_ERROR) -> dict[str, Any]:
    """Per scene and error column: the fastest run of ours and of py-pde with error ≤ target
    (rows of the dt study), their ratio py-pde / sandbox, and the same restricted to the
    fd grid (where the plane's py-pde solvers run)."""

    def fastest(scene, family, column, method=None):
        hits = [
            row
            for row in rows
            if row["scene"] == scene
            and row["family"] == family
            and row["study"] == "dt"
            and (method is None or row["grid_method"] == method)
            and row[column] <= target
            and math.isfinite(row["wall_time"])
        ]
        return min(hits, key=lambda row: row["wall_time"], default=None)

    def ratio(ours, theirs):
        return theirs["wall_time"] / ours["wall_time"] if ours and theirs else math.nan

    summary: dict[str, Any] = {}
    for scene in dict.fromkeys(row["scene"] for row in rows):
        entry: dict[str, Any] = {}
        for column in ("error", "error_total"):
            ours, theirs = fastest(scene, "sandbox", column), fastest(scene, "py-pde", column)
            part = {"sandbox": ours, "py-pde": theirs, "ratio": ratio(ours, theirs)}
            if any(r["scene"] == scene and r["grid_method"] == "fd" for r in rows):
                ours_fd = fastest(scene, "sandbox", column, "fd")
                part["sandbox_fd"] = ours_fd
                part["ratio_same_grid"] = ratio(ours_fd, theirs)
            entry[column] = part
        summary[scene] = entry
    return summary


def _describe(row: dict[str, Any] | None, column: str = "error") -> str:
    if row is None:
        return "none reached the target"
    setting = f"tol={row['tolerance']:g}" if row["adaptive"] else f"dt={row['dt']:.4g}"
    return (
        f"{_label(row)} {setting}: {column} {row[column]:.2e}, {row['wall_time']:.3f} s, "
        f"{row['grid_method']} grid"
    )


def _plot(rows: Sequence[dict[str, Any]], scene: str, path: Path, target: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene_rows = [r for r in rows if r["scene"] == scene and math.isfinite(r["wall_time"])]
    panels = [("dt", "error", "error vs. same-grid reference")]
    if any(math.isfinite(r["error_total"]) for r in scene_rows):
        panels.append(("all", "error_total", "total error vs. fine spectral reference"))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 4.8), squeeze=False)
    markers = "os^vD<>pPX*h"
    labels = list(dict.fromkeys(_label({**r, "study": "dt"}) for r in scene_rows))
    for ax, (study, column, title) in zip(axes[0], panels, strict=True):
        for index, label in enumerate(labels):
            for res in ("dt", "resolution") if study == "all" else ("dt",):
                points = [
                    (r["wall_time"], r[column])
                    for r in scene_rows
                    if _label({**r, "study": "dt"}) == label
                    and r["study"] == res
                    and math.isfinite(r[column])
                    and r[column] > 0
                ]
                if not points:
                    continue
                x, y = zip(*points, strict=True)  # in series order (dt or tolerance)
                ax.loglog(
                    x,
                    y,
                    marker=markers[index % len(markers)],
                    linestyle="-" if res == "dt" else ":",
                    color=f"C{index % 10}",
                    markerfacecolor="none" if res == "resolution" else f"C{index % 10}",
                    label=label + (" [resolution]" if res == "resolution" else ""),
                )
        ax.axhline(target, color="grey", linewidth=0.8, linestyle="--")
        ax.set_xlabel("wall time incl. setup [s]")
        ax.set_ylabel("relative L2 error at t_end")
        ax.set_title(f"{scene}: {title}", fontsize=10)
        ax.legend(fontsize=7)
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


@dataclasses.dataclass
class BenchResult:
    """What :func:`run_bench` wrote."""

    rows: list[dict[str, Any]]
    csv: Path
    netcdf: Path
    plots: list[Path]
    summary: Path
    ratios: dict[str, Any]


def run_bench(
    scenes: Sequence[str] | str | None = None,
    solvers: Sequence[str] | str | None = None,
    dts: Sequence[float] | None = None,
    out_dir: str | os.PathLike = "bench_out",
    quick: bool = False,
    *,
    budget_s: float | None = None,
    target_error: float = TARGET_ERROR,
    blas: int | None = 1,
    verbose: bool = True,
) -> BenchResult:
    """Benchmark solvers on scenes; write CSV, netCDF, plots and a summary to ``out_dir``.

    Args:
        scenes: names from :data:`SCENES` (list or comma-separated; None: all).
        solvers: names from :data:`SOLVERS` (None: all).
        dts: step sizes of the fixed-step solvers (None: each scene's own range).
        out_dir: output folder (created).
        quick: small grids, few dt, short horizons, best of two timings.
        budget_s: per-run time budget (default 5 s quick, 180 s full); runs predicted to
            exceed it are recorded as skipped.
        target_error: error threshold of the speed-ratio summary.
        blas: OpenBLAS threads during the runs (1: reproducible timings on a shared
            machine; None: leave as is). Restored afterwards.
        verbose: print each run as it completes.
    """
    scene_names = parse_names(scenes, SCENES, "scene")
    solver_names = parse_names(solvers, SOLVERS, "solver")
    if dts is not None:
        dts = tuple(float(dt) for dt in dts)
        if not dts or any(not (math.isfinite(dt) and dt > 0) for dt in dts):
            raise BenchInputError(f"dts must be positive numbers, not {list(dts)}")
    budget = float(budget_s) if budget_s is not None else (5.0 if quick else 180.0)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    def log(text: str) -> None:
        if verbose:
            print(text, flush=True)

    previous_threads = blas_threads()
    threads = blas_threads(blas) if blas is not None else previous_threads
    load_before = os.getloadavg()
    started = time.perf_counter()
    rows: list[dict[str, Any]] = []
    metadata: dict[str, Any] = {}
    try:
        for name in scene_names:
            scene = scene_config(name, quick)
            if dts is not None:
                scene.dts = tuple(sorted(dts, reverse=True))
                scene.ref_dt = min(scene.ref_dt, min(dts) / 4)
            scene_rows, meta = _run_scene(scene, solver_names, quick, budget, log)
            rows.extend(scene_rows)
            metadata[name] = meta
    finally:
        if blas is not None and previous_threads:
            blas_threads(previous_threads[0])
    elapsed = time.perf_counter() - started
    ratios = speed_ratios(rows, target_error)

    import pandas as pd
    import xarray as xr

    frame = pd.DataFrame(rows)
    csv_path = out / "bench.csv"
    frame.to_csv(csv_path, index=False)
    attrs = {
        "title": "sandbox bench: error against wall time",
        "quick": int(quick),
        "target_error": target_error,
        "per_run_budget_s": budget,
        "total_time_s": elapsed,
        "openblas_threads": json.dumps(threads),
        "load_average_before": json.dumps(load_before),
        "load_average_after": json.dumps(os.getloadavg()),
        "machine": f"{platform.machine()} {platform.processor()} {os.cpu_count()} cpus",
        "error": (
            "area-weighted relative L2 error at t_end against the reference of the same "
            "semi-discretisation (column reference: 'sandbox' = etdrk4 in the grid's basis, "
            "'grid' = scipy DOP853 rtol 1e-12 on the grid values)"
        ),
        "error_total": (
            "plane: against etdrk4 on the spectral grid of twice the resolution (Fourier "
            "interpolation); sphere, torus: against the etdrk4 reference on the same grid"
        ),
        "wall_time": "time.perf_counter around the whole run including its own setup",
        "dt": "fixed step; adaptive rows: t_end / accepted steps (scipy-bdf: initial step)",
        "references": json.dumps(metadata),
    }
    dataset = xr.Dataset(
        {
            column: (
                "run",
                frame[column].to_numpy(dtype=str if frame[column].dtype == object else None),
            )
            for column in frame.columns
        },
        coords={"run": np.arange(len(frame))},
        attrs=attrs,
    )
    nc_path = out / "bench.nc"
    dataset.to_netcdf(nc_path)
    plots = []
    for name in scene_names:
        path = out / f"bench_{name}.png"
        _plot(rows, name, path, target_error)
        plots.append(path)
    lines = [f"sandbox bench ({'quick' if quick else 'full'}), {elapsed:.1f} s in all"]
    lines.append(f"OpenBLAS threads {threads}; load average before {load_before}")
    for name in scene_names:
        meta = metadata[name]
        lines.append(f"\n[{name}] {meta['description']}")
        for key, value in meta.items():
            if key.startswith("reference"):
                lines.append(f"  {key}: {value if isinstance(value, str) else f'{value:.2e}'}")
        for column in ("error", "error_total"):
            entry = ratios.get(name, {}).get(column, {})
            lines.append(f"  by {column} <= {target_error:g}:")
            lines.append(f"    fastest sandbox: {_describe(entry.get('sandbox'), column)}")
            lines.append(f"    fastest py-pde:  {_describe(entry.get('py-pde'), column)}")
            lines.append(f"    speed ratio py-pde / sandbox: {entry.get('ratio', math.nan):.3g}")
            if "ratio_same_grid" in entry:
                lines.append(
                    f"    same (fd) grid: sandbox {_describe(entry.get('sandbox_fd'), column)}; "
                    f"ratio {entry['ratio_same_grid']:.3g}"
                )
    summary_path = out / "summary.txt"
    summary_path.write_text("\n".join(lines) + "\n")
    log("\n".join(lines))
    log(f"wrote {csv_path}, {nc_path}, {', '.join(map(str, plots))}, {summary_path}")
    return BenchResult(rows, csv_path, nc_path, plots, summary_path, ratios)


def main(args: Any) -> int:
    """The ``sandbox bench`` command: exit status 0, or 2 for bad names."""
    import sys

    try:
        run_bench(
            scenes=args.scenes,
            solvers=args.solvers,
            out_dir=args.out_dir,
            quick=args.quick,
            budget_s=getattr(args, "budget", None),
        )
    except BenchInputError as error:
        print(f"sandbox bench: {error}", file=sys.stderr)
        return 2
    return 0
