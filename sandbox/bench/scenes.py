"""The bench's scenes: a scene file of ``experiments/`` and what only the bench adds to it.

Each scene is read by :func:`sandbox.config.load_scene` (quick mode: with ``--set``-style
overrides for a smaller surface and grid) and built by :func:`sandbox.plan.make_plan`,
like any other run. What the bench adds stays here as a small table (:data:`TABLE`): its
time window, the dt ladder of the fixed-step solvers, the reference step, the tolerances of
the adaptive ones, and which studies and references it makes.

``plane`` (``experiments/bench_plane.yaml``)
    Planar Swift–Hohenberg: the normal form (65) of the Fig. S1 coefficients, ∂tφ =
    −(1 + Δ)²φ + εφ − Bφ² − φ³ with ε = 1 − A = 0.2135, B = 0.3334, on a periodic square of
    16 wavelengths 2π (k_c = 1), 128² (8 points per wavelength), from band-limited random
    data of RMS 0.1 (seed 1; the same function on every grid) to t = 100 (about 20 growth
    times: hexagons and stripes compete). py-pde's solvers also run on the ``fd`` grid of the
    same shape, and a resolution study repeats runs on coarser and finer grids.
``sphere_s1`` (``experiments/fig_s1_sphere_hexagons.yaml``)
    Fig. S1: Eq. (43) on the sphere R = 80, lmax = 127 (256 × 128), from the pattern
    saturating at t = 1500 (reached from the scene's random data with the scene's own
    solver, adaptive ETDRK2 at rtol 1e-3, not timed), benched over 50 time units.
``torus_s2`` (``experiments/fig_s2_torus_b.yaml``)
    Fig. S2(b): Eq. (34) on the torus R1 = 80, R2 = 16 (512 × 128, spectral), a = 0.016,
    from t = 2000 (prepared likewise), benched over 50 time units.

``sphere_r400`` (``experiments/large_sphere_R400.yaml``), ``torus_1024``
(``experiments/large_torus_1024x256.yaml``)
    The large scenes: a sphere of R = 400 h with Fig. S1's coefficients (1920 × 960,
    lmax = 959, Gauss–Legendre rings) and the Fig. S2(b) torus twice its size
    (1024 × 256), from t = 2000, benched over 20 time units, our solvers and py-pde's
    euler only (its adaptive solvers take hours there). Not in the default set; each run
    in a fresh process, whose peak resident set size the row reports.

Quick mode: plane 64² (8 wavelengths), sphere R = 20 (64 × 32), torus R1 = 20, R2 = 4
(128 × 32); 10 time units each, fewer dt (the large scenes: 480 × 240 and 256 × 64, 4
time units).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sandbox.config import Scene, load_scene
from sandbox.plan import Plan, make_plan

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
"""The scene files (the repository's ``experiments/`` folder)."""

Log = Callable[[str], None]


class BenchInputError(ValueError):
    """A bad scene or solver name (the CLI turns it into exit status 2)."""


def unknown(kind: str, value: str, valid: Sequence[str]) -> str:
    """The message for a name that is not one of ``valid``."""
    return f"unknown {kind} {value!r}; valid {kind}s: {', '.join(valid)}"


def parse_names(text: str | Sequence[str] | None, valid: Sequence[str], kind: str) -> list[str]:
    """Comma-separated (or listed) names, each checked against ``valid`` (None: all)."""
    if text is None:
        return list(valid)
    items = text.split(",") if isinstance(text, str) else list(text)
    names = [item.strip() for item in items if item.strip()]
    if not names:
        raise BenchInputError(f"no {kind} given; valid {kind}s: {', '.join(valid)}")
    for name in names:
        if name not in valid:
            raise BenchInputError(unknown(kind, name, valid))
    return names


# --- the table ------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Settings:
    """What the bench runs of a scene in one mode (full or quick)."""

    t_end: float
    """Length of the benched time window."""
    dts: tuple[float, ...]
    """Steps of the fixed-step solvers, largest first."""
    ref_dt: float
    """Step of the ETDRK4 reference (and twice it for its self-check)."""
    tolerances: dict[str, tuple[float, ...]]
    """Tolerances of the adaptive solvers: ``"sandbox"`` (ours), ``"runge-kutta"``,
    ``"scipy-bdf"``."""
    euler_halvings: int
    """py-pde's euler: at 0.9 × its stability limit and this many halvings of it."""
    overrides: tuple[str, ...] = ()
    """``key.sub=value`` changes of the scene file (``sandbox run --set``)."""
    resolutions: tuple[int, ...] = ()
    """Resolution study (square grids n²) of our fixed-step solvers, spectral."""
    fd_resolutions: tuple[int, ...] = ()
    """Resolution study of py-pde's euler and runge-kutta on the fd grid."""


@dataclasses.dataclass(frozen=True)
class Entry:
    """A bench scene: its file, its two modes and what it studies."""

    file: str
    full: Settings
    quick: Settings
    description: str
    """Template filled with the geometry's parameters, the model's coefficients, ``shape``,
    ``n``, ``lmax``, ``t_end``, ``t_pre``, ``wavelengths``, ``points``."""
    t_pre: float = 0.0
    """Evolve the scene's initial data this long with the scene's solver first (not timed)."""
    band_limited: bool = False
    """Initial data: a trigonometric polynomial of the scene's amplitude (RMS) and seed, the
    same function on every grid (for the resolution study and the fine reference)."""
    fd_baselines: bool = False
    """py-pde's solvers run on the ``fd`` grid too, against their own reference there."""
    grid_reference: bool = False
    """py-pde's solvers integrate grid values; where the grid has more values than the
    basis has coefficients (the F1 sphere grid: 2 n2² values, n2² coefficients) that can be
    another semi-discretisation, so it gets its own reference."""
    fine_reference: bool = False
    """``error_total`` against ETDRK4 on the spectral grid of twice the resolution."""
    default: bool = True
    """Whether the bench runs the scene when no scenes are named (the large ones: no)."""
    isolated: bool = False
    """Each run in a fresh process, whose peak resident set size its row reports."""


def _plane_side(wavelengths: int) -> str:
    return repr(wavelengths * 2 * math.pi)


TABLE: dict[str, Entry] = {
    "plane": Entry(
        file="bench_plane.yaml",
        full=Settings(
            t_end=100.0,
            dts=(2.0, 1.0, 0.5, 0.25, 0.125),
            ref_dt=1 / 64,
            # on the spectral grid stability, not the tolerance, sets runge-kutta's step
            tolerances={
                "sandbox": (1e-3, 1e-4, 1e-5),
                "runge-kutta": (1e-3, 1e-5, 1e-7),
                "scipy-bdf": (1e-3, 1e-4, 1e-5, 1e-6),
            },
            euler_halvings=3,
            resolutions=(64, 96, 128, 192),
            fd_resolutions=(64, 96, 128, 192, 256),
        ),
        quick=Settings(
            t_end=5.0,
            dts=(1.0, 0.5, 0.25),
            ref_dt=1 / 32,
            tolerances={"sandbox": (1e-3, 1e-4), "runge-kutta": (1e-4, 1e-6), "scipy-bdf": (1e-4,)},
            euler_halvings=2,
            overrides=(
                "grid.shape=[64, 64]",
                f"geometry.Lx={_plane_side(8)}",
                f"geometry.Ly={_plane_side(8)}",
            ),
            resolutions=(32, 48, 64),
            fd_resolutions=(32, 48, 64),
        ),
        description=(
            "Swift-Hohenberg (Eq. 65, A = {A:.4g}, B = {B:.4g}), periodic {Lx:.4g}² box "
            "({wavelengths} wavelengths 2π/k_c, {points} points each), {n}², t = 0..{t_end:g}"
        ),
        band_limited=True,
        fd_baselines=True,
        fine_reference=True,
    ),
    "sphere_s1": Entry(
        file="fig_s1_sphere_hexagons.yaml",
        full=Settings(
            t_end=50.0,
            dts=(10.0, 5.0, 2.5, 1.25),
            ref_dt=1 / 8,
            tolerances={
                "sandbox": (1e-2, 1e-3, 1e-4, 1e-5),
                "runge-kutta": (1e-3, 1e-4, 1e-5, 1e-6),
                "scipy-bdf": (),
            },
            euler_halvings=4,
        ),
        quick=Settings(
            t_end=10.0,
            dts=(2.5, 1.25, 0.625),
            ref_dt=1 / 16,
            tolerances={"sandbox": (1e-3, 1e-4), "runge-kutta": (1e-4,), "scipy-bdf": ()},
            euler_halvings=2,
            overrides=("geometry.radius=20.0", "grid.shape=[64, 32]"),
        ),
        description=(
            "Eq. 43, Fig. S1, sphere R = {radius:g}, lmax = {lmax} {shape}, from t = {t_pre:g} "
            "(saturating pattern) over {t_end:g} time units"
        ),
        t_pre=1500.0,
        grid_reference=True,
    ),
    "torus_s2": Entry(
        file="fig_s2_torus_b.yaml",
        full=Settings(
            t_end=50.0,
            dts=(5.0, 2.5, 1.25),
            ref_dt=1 / 8,
            tolerances={
                "sandbox": (1e-2, 1e-3, 1e-4),
                "runge-kutta": (1e-3, 1e-5),
                "scipy-bdf": (),
            },
            euler_halvings=1,
        ),
        quick=Settings(
            t_end=10.0,
            dts=(0.4, 0.2, 0.1),
            ref_dt=1 / 64,
            tolerances={"sandbox": (1e-3, 1e-4), "runge-kutta": (1e-4,), "scipy-bdf": ()},
            euler_halvings=1,
            # a small, strongly curved torus for speed: the solvers' error against their
            # reference is what is measured, not the physics the resolution rule guards
            overrides=(
                "geometry.R1=20.0",
                "geometry.R2=4.0",
                "grid.shape=[128, 32]",
                "grid.resolution_check=false",
            ),
        ),
        description=(
            "Eq. 34, Fig. S2, torus R1 = {R1:g}, R2 = {R2:g}, {shape} spectral, from "
            "t = {t_pre:g} (saturating pattern) over {t_end:g} time units"
        ),
        t_pre=2000.0,
    ),
    "sphere_r400": Entry(
        file="large_sphere_R400.yaml",
        full=Settings(
            t_end=20.0,
            dts=(4.0, 2.0, 1.0),
            ref_dt=1 / 4,
            tolerances={"sandbox": (1e-3, 1e-4), "runge-kutta": (), "scipy-bdf": ()},
            euler_halvings=0,
        ),
        quick=Settings(
            t_end=4.0,
            dts=(2.0, 1.0),
            ref_dt=1 / 4,
            tolerances={"sandbox": (1e-3,), "runge-kutta": (), "scipy-bdf": ()},
            euler_halvings=0,
            overrides=("grid.shape=[480, 240]", "grid.resolution_check=false"),
        ),
        description=(
            "Eq. 43 with Fig. S1 coefficients, sphere R = {radius:g}, lmax = {lmax} {shape} "
            "on Gauss-Legendre rings, from t = {t_pre:g} (saturating pattern) over "
            "{t_end:g} time units"
        ),
        t_pre=2000.0,
        default=False,
        isolated=True,
    ),
    "torus_1024": Entry(
        file="large_torus_1024x256.yaml",
        full=Settings(
            t_end=20.0,
            dts=(2.0, 1.0, 0.5),
            ref_dt=1 / 8,
            tolerances={"sandbox": (1e-3, 1e-4), "runge-kutta": (), "scipy-bdf": ()},
            euler_halvings=0,
        ),
        quick=Settings(
            t_end=4.0,
            dts=(1.0, 0.5),
            ref_dt=1 / 8,
            tolerances={"sandbox": (1e-3,), "runge-kutta": (), "scipy-bdf": ()},
            euler_halvings=0,
            overrides=("grid.shape=[256, 64]", "grid.resolution_check=false"),
        ),
        description=(
            "Eq. 34, Fig. S2(b) scaled twice, torus R1 = {R1:g}, R2 = {R2:g}, {shape} "
            "spectral, from t = {t_pre:g} (saturating pattern) over {t_end:g} time units"
        ),
        t_pre=2000.0,
        default=False,
        isolated=True,
    ),
}
"""The bench's scenes by name."""

ALL_SCENES = tuple(TABLE)
"""Every scene name :func:`sandbox.bench.run_bench` takes."""
SCENES = tuple(name for name, entry in TABLE.items() if entry.default)
"""The scenes :func:`sandbox.bench.run_bench` runs when none are named; the large ones
(each run in a fresh process, minutes per run) only when named."""


# --- a loaded scene -------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class BenchScene:
    """A scene file as the bench runs it: the validated scene and the bench's settings."""

    name: str
    entry: Entry
    settings: Settings
    scene: Scene

    @property
    def shape(self) -> tuple[int, int]:
        """The scene's grid."""
        n1, n2 = self.scene.grid.shape
        return int(n1), int(n2)

    @property
    def fine_shape(self) -> tuple[int, int] | None:
        """The grid of the fine reference (twice the resolution), if the scene has one."""
        n1, n2 = self.shape
        return (2 * n1, 2 * n2) if self.entry.fine_reference else None

    @property
    def t_end(self) -> float:
        """Length of the benched time window."""
        return self.settings.t_end

    @property
    def description(self) -> str:
        """One line: what is benched (summary, netCDF attributes)."""
        n1, n2 = self.shape
        fields: dict[str, Any] = {
            "kind": self.scene.geometry.kind,
            **self.scene.geometry.parameters,
            **(self.scene.model.coefficients or {}),
            "shape": self.shape,
            "n": n1,
            "lmax": n2 - 1,
            "t_end": self.t_end,
            "t_pre": self.entry.t_pre,
        }
        if self.entry.band_limited:
            wavelengths = self._wavelengths()
            fields.update(wavelengths=wavelengths, points=n1 // wavelengths)
        return self.entry.description.format(**fields)

    def build(self, shape: tuple[int, int], method: str) -> Plan:
        """The plan of the scene on a grid of any shape and method
        (:func:`sandbox.plan.make_plan`; the resolution study goes below the points per
        wavelength that validation asks of a scene to run, on purpose: its resolution
        check is off)."""
        config = copy.deepcopy(self.scene.config)
        grid = {"shape": list(shape), "method": method, "resolution_check": False}
        config["grid"] = {**config["grid"], **grid}
        return make_plan(Scene(config, self.scene.source))

    def weights(self, shape: tuple[int, int], method: str) -> np.ndarray:
        """The cell volumes (areas) of a grid: the weights of the L2 errors."""
        return np.asarray(self.build(shape, method).grid.cell_volumes)

    def initial(self, shape: tuple[int, int], method: str, log: Log) -> np.ndarray:
        """Initial data on a grid: band-limited (plane) or the scene's own, evolved to
        ``t_pre`` with the scene's own solver (not timed)."""
        if self.entry.band_limited:
            side, initial = self.scene.geometry.parameters["Lx"], self.scene.initial
            max_mode = math.floor(1.5 * self._wavelengths())
            return band_limited_random(shape, side, max_mode, initial.amplitude, initial.seed)
        built = self.build(shape, method)
        if self.entry.t_pre <= 0:
            return np.array(built.state.data)
        solver = built.solver
        start = time.perf_counter()
        state, info = built.model.solve(
            built.state,
            t_range=self.entry.t_pre,
            dt=solver.dt,
            solver=solver.name,
            tracker=None,
            ret_info=True,
            **solver.solver_kwargs(),
        )
        data = np.array(state.data)
        how = (
            f"{solver.name}-adaptive (rtol {solver.rtol:g})"
            if solver.adaptive
            else f"{solver.name} (dt {solver.dt:g})"
        )
        log(
            f"  [{self.name}] preliminary {how} to t = {self.entry.t_pre:g}: "
            f"{info['solver']['steps']} steps, {time.perf_counter() - start:.1f} s, "
            f"U = max − min = {np.ptp(data):.4g}"
        )
        return data

    def _wavelengths(self) -> int:
        """Pattern wavelengths 2π/k_c (k_c = 1) across the periodic square."""
        return max(1, round(self.scene.geometry.parameters["Lx"] / (2 * math.pi)))


def load(name: str, quick: bool = False) -> BenchScene:
    """The scene ``name`` of :data:`TABLE` in full or quick mode (SceneError if its file
    does not validate)."""
    if name not in TABLE:
        raise BenchInputError(unknown("scene", name, ALL_SCENES))
    entry = TABLE[name]
    settings = entry.quick if quick else entry.full
    scene = load_scene(EXPERIMENTS / entry.file, list(settings.overrides))
    return BenchScene(name, entry, settings, scene)


def scene_coefficients(name: str) -> dict[str, float]:
    """The model coefficients of a bench scene's file, as validated (full size)."""
    return dict(load_scene(EXPERIMENTS / TABLE[name].file).model.coefficients)


def fig_s1_coefficients() -> dict[str, float]:
    """Eq. (43) coefficients of Fig. S1 (experiments/fig_s1_sphere_hexagons.yaml: γ0, γ2, a,
    c as in the figure; b, Γ1, Γ2 from Table I with κ = 1/80, η = 0.329, ν = 0.5)."""
    return scene_coefficients("sphere_s1")


# --- band-limited initial data --------------------------------------------------------------------
def band_limited_random(
    shape: tuple[int, int], side: float, max_mode: int, rms: float, seed: int
) -> np.ndarray:
    """A real trigonometric polynomial with modes |n1|, |n2| ≤ max_mode, the same function
    on every grid of the periodic square: random coefficients (seeded), scaled to ``rms``,
    sampled at the cell centres (i + ½)·side/n."""
    rng = np.random.default_rng(seed)
    modes = np.arange(-max_mode, max_mode + 1)
    coefficients = rng.standard_normal((modes.size, modes.size)) + 1j * rng.standard_normal(
        (modes.size, modes.size)
    )

    def sample(n1: int, n2: int) -> np.ndarray:
        x1 = (np.arange(n1) + 0.5) * side / n1
        x2 = (np.arange(n2) + 0.5) * side / n2
        e1 = np.exp(2j * np.pi * np.outer(x1, modes) / side)
        e2 = np.exp(2j * np.pi * np.outer(x2, modes) / side)
        return np.real(e1 @ coefficients @ e2.T)

    exact = sample(2 * max_mode + 2, 2 * max_mode + 2)  # band-limited: exact mean square
    scale = rms / math.sqrt(float(np.mean(exact**2)))
    return scale * sample(*shape)
