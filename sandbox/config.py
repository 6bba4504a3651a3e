"""Scene files: reading them (YAML 1.2, ``--set`` overrides) and validating what was read.

A scene is a YAML mapping with these sections (README.md, "Scene files")::

    geometry: {kind: sphere, radius: 80}
    grid:     {shape: [256, 128], method: spectral}
    model:    {equation: eq43, coefficients: {...}}   # or material: {...} (Table I)
    initial:  {kind: random, amplitude: 0.01, seed: 1}
    solver:   {name: etdrk2, dt: 1.0, adaptive: true, rtol: 1.0e-4}
    time:     {t_end: 2000, save_every: 50}
    trackers: {progress: true, steady_state: {tol: 1.0e-7}}
    output:   {path: out/scene.nc}
    protocol: {continuation: {key: model.material.sigma_e, values: [...], t_max: ...}}
              # optional; or {ramp: {key, from, to, duration}} (sandbox.protocol)

:func:`load_scene` reads a file, applies ``--set key.sub=value`` overrides, and hands
the mapping to :func:`validate`, which checks it in two rounds: round 1, each section
alone (its records, defaults and own checks: :func:`sandbox.scene.check_sections`,
with neither py-pde nor numba imported, so that a refused scene's message comes at
once), then, only where round 1 found nothing, round 2, the checks across sections
(:func:`sandbox.plan.check_scene`: building the plan is the validation). Each round
reports all its problems together in one :class:`SceneError`, each naming the key,
the value, what would be valid, and the file. Lengths are in units of the film
thickness h.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .scene import (
    INITIAL_KINDS,
    METHODS,
    SCHEMA,
    TRACKER_KEYS,
    Scene,
    SceneError,
    check_sections,
    with_defaults,
)
from .yamlio import MAX_BYTES, YAMLError, read_yaml

__all__ = [
    "INITIAL_KINDS",
    "METHODS",
    "SCHEMA",
    "TRACKER_KEYS",
    "Scene",
    "SceneError",
    "apply_overrides",
    "load_scene",
    "parse_override",
    "read_scene_file",
    "validate",
    "with_defaults",
]


# --- reading ------------------------------------------------------------------------------------
def parse_override(text: str) -> tuple[list[str], Any]:
    """``key.sub=value`` → (["key", "sub"], value read as YAML 1.2)."""
    key, sep, value = str(text).partition("=")
    keys = key.strip().split(".")
    if not sep or not all(k.strip() and k.strip().isidentifier() for k in keys):
        msg = f"--set {text!r}: expected key.sub=value, e.g. --set solver.dt=0.5"
        raise SceneError([msg], "--set")
    try:
        return [k.strip() for k in keys], read_yaml(value)
    except YAMLError as err:
        raise SceneError([f"--set {text!r}: the value is {err}"], "--set") from None


def read_scene_file(path: str | Path) -> Any:
    """The YAML data of a scene (or sweep) file; SceneError if it cannot be read."""
    source = str(path)
    try:
        with open(path, "rb") as file:
            data = file.read(MAX_BYTES + 1)
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise SceneError([f"cannot read the file: {reason}"], source) from None
    try:
        return read_yaml(data)
    except YAMLError as err:
        raise SceneError([str(err)], source) from None


def apply_overrides(raw: dict[str, Any], overrides: list[str] | tuple[str, ...], source: str):
    """Set each ``key.sub=value`` of ``overrides`` in ``raw`` (in place)."""
    for override in overrides:
        keys, value = parse_override(override)
        target = raw
        for key in keys[:-1]:
            target = target.setdefault(key, {})
            if not isinstance(target, dict):
                raise SceneError([f"--set {override!r}: {key!r} is not a section"], source)
        target[keys[-1]] = value


def load_scene(
    path: str | Path, overrides: list[str] | tuple[str, ...] = (), *, steady: bool = False
) -> Scene:
    """Read, override, complete and validate a scene file (raises :class:`SceneError`);
    ``steady``: for ``sandbox steady`` / ``continue`` (see :func:`validate`)."""
    source = str(path)
    raw = read_scene_file(path)
    if not isinstance(raw, dict):
        raise SceneError(["the scene must be a mapping of sections"], source)
    apply_overrides(raw, overrides, source)
    return validate(raw, source, steady=steady)


def validate(
    raw: dict[str, Any], source: str = "<scene>", *, resolved: bool = False, steady: bool = False
) -> Scene:
    """Complete ``raw`` with defaults and check it, the first part of its plan
    (:func:`sandbox.plan.check_scene`, which says what ``resolved`` and ``steady``
    mean); raises :class:`SceneError` with every problem of round 1 (each section
    alone), or, where it has none, of round 2 (the sections together). Round 1 runs
    before the plan's module (and py-pde) is imported."""
    check_sections(raw, source, resolved=resolved, steady=steady)
    from .plan import check_scene

    return check_scene(raw, source, resolved=resolved, steady=steady)
