"""Dataset recipes (TOML): what to record, checked completely before anything runs.

    [dataset]
    name = "quick"
    seed = 0                      # root seed: every episode's seeds derive from it
    # materials = "ground.toml"   # optional: the ground's parameters (sim.terrain.materials), relative to the recipe

    [recording]                   # optional; defaults in sim.recording.Recording
    rate_hz = 3.0
    width_px = 320
    height_px = 240

    [[walk]]                      # one or more walk scans
    terrain = "flat"              # or: course = "courses/thesis-track.toml" (relative to the recipe)
    distance_m = 1.0
    # [walk.power.battery]        # optional: the robot's electrics (sim.power.PowerSpec), any field
    # capacity_ah = 5.0
    repeats = 2                   # walks of this entry (same track, different walks)
    gait = "adaptive"
    # path = [[-0.3, 0.8], [2.1, 0.8]]  # instead of distance_m: waypoints (x, y) m to follow

    [[aerial]]                    # aerial scans of the same tracks
    terrain = "flat"
    height_m = 1.35
    lane_spacing_m = 0.8          # optional: parallel passes this far apart over the width

Every episode gets a seed from ``SeedSequence([root_seed, index])`` and every track (a
terrain type or a course file) a terrain seed from its name, so walks and aerial scans
of one track see the same terrain, and nothing depends on the number of workers.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim import limits
from sim.config import ConfigError, check_keys, key_error, number, read_toml
from sim.gait import GAITS
from sim.terrain import terrain_type


REPEATS = (1, 1000)  # walks of one [[walk]] entry


class RecipeError(ConfigError):
    """A recipe is wrong; the message names the file, the key and what was expected."""


@dataclass(frozen=True)
class EpisodeJob:
    """One episode to generate; everything a worker needs (picklable)."""

    name: str
    kind: str  # "walk" or "aerial"
    track: str  # the terrain type's name, or the course file's stem
    terrain: str | None
    course: str | None  # absolute path of a course file
    seed: int
    terrain_seed: int
    distance_m: float | None
    path: tuple[tuple[float, float], ...] | None  # waypoints of a path walk, m
    gait: str
    recording: dict[str, Any]
    aerial: dict[str, Any]
    power: dict[str, dict[str, float]]  # the walk's electrics where not the default (``PowerSpec.replaced``)
    materials: dict[str, float]  # the ground's parameters where not the built-in ones (``sim.terrain.materials``)


@dataclass(frozen=True)
class Recipe:
    path: Path
    name: str
    seed: int
    recording: dict[str, Any]
    jobs: tuple[EpisodeJob, ...]
    raw: dict[str, Any]


_TOP = {"dataset", "recording", "walk", "aerial"}
_RECORDING = {"rate_hz": float, "width_px": int, "height_px": int, "depth_noise": bool}
_DRIFT = {"drift_m_per_m", "yaw_drift_rad_per_m", "jitter_m"}
_WALK = {"terrain", "course", "distance_m", "repeats", "gait", "path", "power"}
_AERIAL = {"terrain", "course", "repeats", "height_m", "speed_m_s", "pitch_deg", "lane_spacing_m"}


def _err(path: Path, key: str, expected: str, got: Any = None) -> RecipeError:
    return key_error(RecipeError, path, key, expected, got)


def _keys(path: Path, prefix: str, table: Any, allowed: set[str]) -> None:
    check_keys(RecipeError, path, prefix, table, allowed)


_BOUNDS = {"rate_hz": limits.FRAME_RATE_HZ, "width_px": limits.IMAGE_WIDTH_PX, "height_px": limits.IMAGE_HEIGHT_PX,
           "drift_m_per_m": limits.DRIFT_M_PER_M, "yaw_drift_rad_per_m": limits.YAW_DRIFT_RAD_PER_M,
           "jitter_m": limits.JITTER_M, "seed": limits.SEED, "repeats": REPEATS,
           "distance_m": limits.WALK_DISTANCE_M, "height_m": limits.AERIAL_HEIGHT_M,
           "speed_m_s": limits.AERIAL_SPEED_M_S, "pitch_deg": limits.AERIAL_PITCH_DEG,
           "lane_spacing_m": limits.LANE_SPACING_M}  # sim.limits, by the key's last part


def _number(path: Path, key: str, value: Any, kind: type = float, positive: bool = True) -> Any:
    return number(RecipeError, path, key, value, kind, positive, _BOUNDS.get(key.rsplit(".", 1)[-1]))


def _track(path: Path, prefix: str, entry: dict) -> tuple[str, str | None, str | None]:
    if ("terrain" in entry) == ("course" in entry):
        raise _err(path, f"{prefix}.terrain", "exactly one of 'terrain' or 'course'")
    if "terrain" in entry:
        try:
            return terrain_type(entry["terrain"]).name, entry["terrain"], None
        except ValueError as exc:
            raise RecipeError(f"{path}: key '{prefix}.terrain': {exc}") from None
    course = (path.parent / str(entry["course"])).resolve()
    from sim.terrain import load_layout

    try:
        load_layout(course)
    except ValueError as exc:
        raise _err(path, f"{prefix}.course", f"a valid course file ({exc})") from None
    return course.stem, None, str(course)


def _power(path: Path, key: str, value: Any) -> dict[str, dict[str, float]]:
    """A walk's ``power`` table: part -> field -> a finite positive number (``initial_soc``
    and ``converter_efficiency`` at most 1, ``cells`` and ``adc_bits`` whole numbers)."""
    from dataclasses import fields

    from sim.power import PowerSpec

    spec = PowerSpec()
    _keys(path, key, value, {f.name for f in fields(spec)})
    out = {}
    for part, table in value.items():
        numbers = {f.name: f.type for f in fields(getattr(spec, part)) if f.type in ("int", "float")}
        _keys(path, f"{key}.{part}", table, set(numbers))
        checked = {}
        for name, given in sorted(table.items()):
            kind = int if numbers[name] == "int" else float
            bounds = (0.0, 1.0) if name in ("initial_soc", "converter_efficiency") else None
            checked[name] = number(RecipeError, path, f"{key}.{part}.{name}", given, kind, True, bounds)
        out[part] = checked
    return dict(sorted(out.items()))


def _materials(path: Path, value: Any) -> dict[str, float]:
    """The values of the materials file ``[dataset] materials`` names (relative to the recipe)."""
    from sim.terrain.materials import Materials, MaterialsError

    if not isinstance(value, str):
        raise _err(path, "dataset.materials", "a materials file's path (TOML, relative to the recipe)", value)
    try:
        return dict(Materials.read(path.parent / value).values)
    except MaterialsError as exc:
        raise _err(path, "dataset.materials", f"a valid materials file ({exc})") from None


def _waypoints(path: Path, key: str, value: Any) -> tuple[tuple[float, float], ...]:
    ok = isinstance(value, list) and len(value) >= 2 and all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(c, int | float) and not isinstance(c, bool)
                                                    and np.isfinite(c) for c in p) for p in value)
    if not ok:
        raise _err(path, key, "a list of two or more [x, y] waypoints in metres", value)
    return tuple((float(x), float(y)) for x, y in value)


def _check_frames(path: Path, prefix: str, terrain: str | None, course: str | None, aerial: dict[str, float],
                  recording: dict[str, Any]) -> None:
    """An aerial scan's frame count, before any work: at most ``limits.EPISODE_FRAMES``."""
    from sim.recording import AerialPath, Recording
    from sim.terrain import Course, load_layout

    layout = load_layout(course) if course else Course.single(terrain)
    frames = AerialPath(**aerial).frames(layout, recording.get("rate_hz", Recording.rate_hz))
    if frames > limits.EPISODE_FRAMES:
        raise _err(path, prefix, f"a scan of at most {limits.EPISODE_FRAMES:,} frames (a slower pass, closer lanes "
                   "or a higher frame rate make more)", f"{frames:,} frames")


def _check_path(path: Path, key: str, terrain: str | None, course: str | None,
                waypoints: tuple[tuple[float, float], ...], gait: str) -> None:
    from sim.episode import WalkConfig

    try:
        config = WalkConfig(terrain=terrain or "flat", course=course, distance_m=None, path=waypoints, gait=gait)
        config.route(config.layout())
    except ValueError as exc:
        raise _err(path, key, f"a path the walk can follow ({exc})") from None


def _seed(root: int, *key: int) -> int:
    return int(np.random.SeedSequence([root, *key]).generate_state(1)[0])


def load_recipe(path: str | Path, seed: int | None = None) -> Recipe:
    """The recipe in ``path``, checked; ``seed``: its replicate, the recipe with this
    ``[dataset] seed`` in place of its own (every seed stream follows from it)."""
    path = Path(path)
    raw = read_toml(RecipeError, path, "recipe")
    _keys(path, "", raw, _TOP)
    if seed is not None and isinstance(raw.get("dataset", {}), dict):  # else the check below names it
        raw = {**raw, "dataset": {**raw.get("dataset", {}), "seed": seed}}
    dataset = raw.get("dataset", {})
    _keys(path, "dataset", dataset, {"name", "seed", "materials"})
    name = str(dataset.get("name", path.stem))
    materials = _materials(path, dataset["materials"]) if "materials" in dataset else {}
    seed = _number(path, "dataset.seed", dataset.get("seed", 0), int, positive=False)
    rec = raw.get("recording", {})
    _keys(path, "recording", rec, set(_RECORDING) | _DRIFT)
    recording = {k: _number(path, f"recording.{k}", v, _RECORDING.get(k, float), positive=k not in _DRIFT)
                 for k, v in rec.items()}
    jobs: list[EpisodeJob] = []
    sources: dict[str, str | None] = {}  # track -> its terrain reference or course file
    for kind, allowed in (("walk", _WALK), ("aerial", _AERIAL)):
        entries = raw.get(kind, [])
        if not isinstance(entries, list):
            raise _err(path, kind, f"[[{kind}]] tables", entries)
        counts: dict[str, int] = {}
        for i, entry in enumerate(entries):
            prefix = f"{kind}[{i}]"
            _keys(path, prefix, entry, allowed)
            track, terrain, course = _track(path, prefix, entry)
            if sources.setdefault(track, terrain or course) != (terrain or course):
                raise _err(path, f"{prefix}.{'terrain' if terrain else 'course'}",
                           f"another track name than {sources[track]!r}'s ({track!r})", terrain or course)
            repeats = _number(path, f"{prefix}.repeats", entry.get("repeats", 1), int)
            gait = entry.get("gait", "adaptive")
            if gait not in GAITS:
                raise _err(path, f"{prefix}.gait", f"one of {', '.join(GAITS)}", gait)
            waypoints = _waypoints(path, f"{prefix}.path", entry["path"]) if "path" in entry else None
            if waypoints is not None and "distance_m" in entry:
                raise _err(path, f"{prefix}.distance_m", "no distance_m beside a path (the path sets the distance)")
            if waypoints is not None:
                _check_path(path, f"{prefix}.path", terrain, course, waypoints, gait)
            distance = entry.get("distance_m", 3.0 if terrain and waypoints is None else None)
            if distance is not None:
                distance = _number(path, f"{prefix}.distance_m", distance)
            power = _power(path, f"{prefix}.power", entry["power"]) if "power" in entry else {}
            aerial = {k: _number(path, f"{prefix}.{k}", entry[k])
                      for k in ("height_m", "speed_m_s", "pitch_deg", "lane_spacing_m") if k in entry}
            if kind == "aerial":
                _check_frames(path, prefix, terrain, course, aerial, recording)
            for _ in range(repeats):
                k = counts.get(track, 0)
                counts[track] = k + 1
                jobs.append(EpisodeJob(
                    name=f"{kind}-{track}-{k}", kind=kind, track=track, terrain=terrain, course=course,
                    seed=_seed(seed, len(jobs)), terrain_seed=_seed(seed, 1 << 20, zlib.crc32(track.encode())),
                    distance_m=distance, path=waypoints, gait=gait, recording=recording, aerial=aerial, power=power,
                    materials=materials))
    if not jobs:
        raise _err(path, "walk", "at least one [[walk]] or [[aerial]] entry (missing)")
    return Recipe(path, name, seed, recording, tuple(jobs), raw)
