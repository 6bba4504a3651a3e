"""A movie of a run (``sandbox plot RESULT --movie OUT.gif``): every saved frame of u on
the surface in 3-D and on its map, in one colour scale for the whole run.

The pictures are :mod:`sandbox.plotting`'s (:func:`~sandbox.plotting.plot_surface`,
:func:`~sandbox.plotting.plot_map`: the film lit by a light source, the map north-up with
its physical aspect, units from the file). An animated GIF is written with pillow (the
``movie`` extra; matplotlib's PillowWriter), an MP4 with ffmpeg where it is installed
(matplotlib's FFMpegWriter); both are imported only here, when a movie is asked for.
"""

from __future__ import annotations

import importlib.util
import time as clock
from pathlib import Path
from typing import Any

import numpy as np

from .plotting import PlotError

FORMATS: dict[str, str] = {".gif": "pillow", ".mp4": "ffmpeg"}
"""The movie's extension and the matplotlib writer that makes it."""

FPS = 8
"""Frames per second of a movie."""


def ffmpeg_available() -> bool:
    """Whether matplotlib finds an ffmpeg program here (needed for ``.mp4``)."""
    from matplotlib import animation

    return bool(animation.writers.is_available("ffmpeg"))


def movie_problem(output: str | Path, overwrite: bool = False) -> str | None:
    """Why ``output`` cannot be written as a movie, in words (an extension other than
    .gif or .mp4, .mp4 without ffmpeg, .gif without pillow, an existing file without
    ``overwrite``, or one that is not a regular file); None where it can."""
    output = Path(output)
    suffix = output.suffix.lower()
    ffmpeg = "found" if suffix != ".mp4" or ffmpeg_available() else "not found"
    if suffix not in FORMATS:
        return (
            f"plot --movie: {str(output)!r} has the extension {output.suffix or '(none)'!r}; "
            "give a .gif (written with pillow) or an .mp4 (written with ffmpeg, where it "
            "is installed)"
        )
    if suffix == ".mp4" and ffmpeg == "not found":
        return (
            f"plot --movie: {str(output)!r}: an .mp4 needs the ffmpeg program, which is not "
            "installed here; give a .gif instead (written with pillow)"
        )
    if suffix == ".gif" and importlib.util.find_spec("PIL") is None:
        return (
            f"plot --movie: {str(output)!r}: a .gif needs pillow; install the movie extra "
            "(pip install 'wrinkling-sandbox[movie]')"
        )
    if output.exists() and not output.is_file():
        return f"plot --movie: {str(output)!r} is not a regular file; give another file"
    if output.exists() and not overwrite:
        return (
            f"plot --movie: {str(output)!r} exists; use --overwrite to replace it, or give "
            "another file"
        )
    return None


def _limits(ds) -> tuple[float, float]:
    """u's range over every frame (one colour scale for the whole movie)."""
    u = ds["u"]
    low, high = float(u.min()), float(u.max())
    return low, (high if high > low else low + 1e-12)


def write_movie(
    path: str | Path, output: str | Path, *, overwrite: bool = False, fps: int = FPS
) -> dict[str, Any]:
    """Every frame of the result file ``path`` as a movie ``output`` (.gif or .mp4):
    the surface in 3-D (curved surfaces) beside the map, titled with the frame's time.
    Refuses (:class:`~sandbox.plotting.PlotError`) what :func:`movie_problem` names and a
    result with fewer than two frames. The movie replaces ``output`` whole (never half
    written). Returns ``path`` (the movie), ``frames`` and ``seconds`` (wall time)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    from .analysis import grid_of, open_result
    from .plotting import WIDE_MAP, map_axes, plot_map, plot_surface, surface_faces, unit_of
    from .studies.pages.files import replace_file

    started = clock.perf_counter()
    path, output = Path(path), Path(output)
    if problem := movie_problem(output, overwrite):
        raise PlotError(problem)
    with open_result(path) as ds:
        frames = int(ds.sizes.get("time", 0))
        if frames < 2:
            raise PlotError(
                f"plot --movie: {str(path)!r} has {frames} saved frame(s); a movie needs at "
                "least 2 (save more often: time.save_every below time.t_end), or draw the "
                "frame with plot (no --movie)"
            )
        limits = _limits(ds)
        curved = "K" in ds
        grid = grid_of(ds)
        drawn = map_axes(grid)
        aspect = float(np.ptp(drawn.x) / np.ptp(drawn.y))
        wide = curved and aspect > WIDE_MAP  # the map below the surface, as in plot
        if wide:
            fig = plt.figure(figsize=(8, 4.8 + 8 / aspect + 1.6), layout="constrained")
            rows = fig.add_gridspec(2, 1, height_ratios=[4.8, 8 / aspect + 1.6])
            surface_ax = fig.add_subplot(rows[0], projection="3d")
            map_ax = fig.add_subplot(rows[1])
        else:
            fig = plt.figure(figsize=(11 if curved else 6.4, 4.8), layout="constrained")
            surface_ax = fig.add_subplot(1, 2, 1, projection="3d") if curved else None
            map_ax = fig.add_subplot(1, 2, 2) if curved else fig.add_subplot(1, 1, 1)
        times = ds["time"].values
        mesh = plot_map(map_ax, ds, float(times[0]), limits=limits)["mesh"]
        surface = None
        if surface_ax is not None:
            first = plot_surface(surface_ax, ds, float(times[0]), limits=limits)
            surface, norm = first["surface"], first["norm"]
            margin = max(abs(limits[0]), abs(limits[1]))  # room for the growing u
            for get, set_ in (
                (surface_ax.get_xlim, surface_ax.set_xlim),
                (surface_ax.get_ylim, surface_ax.set_ylim),
                (surface_ax.get_zlim, surface_ax.set_zlim),
            ):
                low, high = get()
                set_(low - margin, high + margin)
        unit = unit_of(ds, "time")

        def draw(k: int) -> None:
            u = np.asarray(ds["u"].isel(time=k).values)
            if surface is not None:
                quads, colours = surface_faces(grid, u, norm)
                surface.set_verts(quads)
                surface.set_facecolor(colours)
            mesh.set_array(u.T)
            fig.suptitle(f"{path.name}: t = {times[k]:g} {unit}")

        gif = output.suffix.lower() == ".gif"
        writer_class = animation.PillowWriter if gif else animation.FFMpegWriter

        def write(to: Path) -> None:
            writer = writer_class(fps=fps)
            with writer.saving(fig, str(to), dpi=100):
                for k in range(frames):
                    draw(k)
                    writer.grab_frame()

        try:
            replace_file(output, write)
        finally:
            plt.close(fig)
    return {"path": output, "frames": frames, "seconds": clock.perf_counter() - started}
