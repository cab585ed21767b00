"""Where each terrain lies: courses (the thesis' track) and patch maps (2-D arrangements).

Both reduce to a list of axis-aligned :class:`Patch` rectangles. A course runs along +x:
a flat start pad, then its segments, each ending in a short flat strip; walls on both
sides keep the robot on the track. Both load from TOML::

    [course]                       # or [patch_map]
    width_m = 0.8                  #   cell_m = 1.0
    [[course.segment]]             #   rows = [["flat", "grass"], ["black", "blocks"]]
    terrain = "blocks"
    length_m = 3.0
    difficulty = 0.5               # optional, in [0, 1] (1: the terrain as specified)

Mistakes in a file raise :class:`LayoutError` naming the file, the key and what was
expected.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from sim import limits
from sim.config import ConfigError, check_keys, key_error, number, read_toml
from sim.terrain.catalogue import EXPECTED, TERRAIN_TYPES, terrain_type


class LayoutError(ConfigError):
    """A course or patch-map description is wrong; the message names file, key, expectation."""


@dataclass(frozen=True)
class Patch:
    terrain: str
    x_m: tuple[float, float]
    y_m: tuple[float, float]
    difficulty: float = 1.0  # in [0, 1], see ``TerrainSpec.at_difficulty``


@dataclass(frozen=True)
class Segment:
    terrain: str
    length_m: float = 3.0
    difficulty: float = 1.0


@dataclass(frozen=True)
class Course:
    """Segments along +x, starting at x = 0 after a flat start pad."""

    segments: tuple[Segment, ...]
    width_m: float = 0.8
    end_strip_m: float = 0.3  # flat strip at the end of every segment
    start_pad_m: float = 0.6  # flat area before the first segment, where the robot starts
    wall_height_m: float = 0.10

    @classmethod
    def single(cls, terrain: str, length_m: float = 3.0, difficulty: float = 1.0) -> Course:
        return cls((Segment(terrain, length_m, difficulty),))

    @property
    def length_m(self) -> float:
        return sum(s.length_m for s in self.segments)

    def patches(self) -> list[Patch]:
        half = self.width_m / 2.0
        out = [Patch("flat", (-self.start_pad_m, 0.0), (-half, half))]
        x = 0.0
        for seg in self.segments:
            body = max(seg.length_m - self.end_strip_m, 0.0)
            out.append(Patch(seg.terrain, (x, x + body), (-half, half), seg.difficulty))
            out.append(Patch("flat", (x + body, x + seg.length_m), (-half, half)))
            x += seg.length_m
        return out

    @property
    def bounds_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        return (-self.start_pad_m, self.length_m), (-self.width_m / 2.0, self.width_m / 2.0)


@dataclass(frozen=True)
class PatchMap:
    """Square cells of terrain; row 0 at the lowest y, column 0 at x = 0."""

    rows: tuple[tuple[str, ...], ...]
    cell_m: float = 1.0
    wall_height_m: float = 0.10
    start_pad_m: float = 0.6

    def patches(self) -> list[Patch]:
        c = self.cell_m
        y0 = -len(self.rows) * c / 2.0
        out = [Patch("flat", (-self.start_pad_m, 0.0), (y0, -y0))]
        for r, row in enumerate(self.rows):
            for k, terrain in enumerate(row):
                out.append(Patch(terrain, (k * c, (k + 1) * c), (y0 + r * c, y0 + (r + 1) * c)))
        return out

    @property
    def bounds_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        half = len(self.rows) * self.cell_m / 2.0
        return (-self.start_pad_m, max(len(r) for r in self.rows) * self.cell_m), (-half, half)


Layout = Course | PatchMap


def off_terrain(layout: Layout, xy_m: np.ndarray) -> bool:
    """Whether the point (the torso's x, y, m) has left the layout's terrain: past its end,
    behind its start pad, or beyond a side wall."""
    (x0, x1), (y0, y1) = layout.bounds_m
    x, y = float(xy_m[0]), float(xy_m[1])
    return not (x0 <= x <= x1 and y0 <= y <= y1)


# --------------------------------------------------------------------------- TOML


def _positive(path: Path, key: str, table: dict, default: float, bounds: tuple[float, float]) -> float:
    name = key.split(".")[-1]
    return default if name not in table else number(LayoutError, path, key, table[name], float,
                                                    positive=bounds[0] > 0, bounds=bounds)


def _terrain(path: Path, key: str, value: Any) -> str:
    try:
        terrain_type(value)
    except ValueError as exc:
        raise LayoutError(f"{path}: key '{key}': {exc}") from None
    return value


def _difficulty(path: Path, key: str, table: dict) -> float:
    value = table.get("difficulty", 1.0)
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 <= value <= 1.0:
        raise key_error(LayoutError, path, key, "a number in [0, 1]", value)
    return float(value)


def load_layout(path: str | Path) -> Layout:
    """Read a course or patch map from a TOML file."""
    path = Path(path)
    doc = read_toml(LayoutError, path, "course")
    if "course" in doc and "patch_map" in doc:
        raise key_error(LayoutError, path, "patch_map", "one of [course] or [patch_map] in a file, not both")
    if "course" in doc:
        return _load_course(path, doc["course"])
    if "patch_map" in doc:
        return _load_patch_map(path, doc["patch_map"])
    raise key_error(LayoutError, path, "course", "a [course] or [patch_map] table (missing)")


def _load_course(path: Path, table: dict) -> Course:
    check_keys(LayoutError, path, "course", table, {"width_m", "end_strip_m", "start_pad_m", "wall_height_m", "segment"})
    segments = table.get("segment")
    if not isinstance(segments, list) or not segments:
        raise key_error(LayoutError, path, "course.segment", "one or more [[course.segment]] tables (missing)")
    parsed = []
    for i, seg in enumerate(segments):
        prefix = f"course.segment[{i}]"
        check_keys(LayoutError, path, prefix, seg, {"terrain", "length_m", "difficulty"})
        if "terrain" not in seg:
            raise key_error(LayoutError, path, f"{prefix}.terrain", f"{EXPECTED} (missing)")
        parsed.append(Segment(_terrain(path, f"{prefix}.terrain", seg["terrain"]),
                              _positive(path, f"{prefix}.length_m", seg, 3.0, limits.COURSE_LENGTH_M),
                              _difficulty(path, f"{prefix}.difficulty", seg)))
    if sum(s.length_m for s in parsed) > limits.COURSE_LENGTH_M[1]:
        raise key_error(LayoutError, path, "course.segment", f"segments of {limits.COURSE_LENGTH_M[1]:g} m "
                        "in all at most", f"{sum(s.length_m for s in parsed):g} m")
    return Course(
        tuple(parsed),
        width_m=_positive(path, "course.width_m", table, 0.8, limits.COURSE_WIDTH_M),
        end_strip_m=_positive(path, "course.end_strip_m", table, 0.3, limits.STRIP_M),
        start_pad_m=_positive(path, "course.start_pad_m", table, 0.6, limits.STRIP_M),
        wall_height_m=_positive(path, "course.wall_height_m", table, 0.10, limits.WALL_HEIGHT_M),
    )


def _load_patch_map(path: Path, table: dict) -> PatchMap:
    check_keys(LayoutError, path, "patch_map", table, {"cell_m", "rows", "wall_height_m", "start_pad_m"})
    rows = table.get("rows")
    if not isinstance(rows, list) or not rows or not all(isinstance(r, list) and r for r in rows):
        raise key_error(LayoutError, path, "patch_map.rows", "a non-empty list of non-empty lists of terrain names",
                        rows)
    parsed = tuple(
        tuple(_terrain(path, f"patch_map.rows[{r}][{k}]", name) for k, name in enumerate(row))
        for r, row in enumerate(rows)
    )
    if sum(len(r) for r in parsed) > limits.PATCH_CELLS:
        raise key_error(LayoutError, path, "patch_map.rows", f"at most {limits.PATCH_CELLS} cells",
                        sum(len(r) for r in parsed))
    return PatchMap(
        parsed,
        cell_m=_positive(path, "patch_map.cell_m", table, 1.0, limits.PATCH_CELL_M),
        wall_height_m=_positive(path, "patch_map.wall_height_m", table, 0.10, limits.WALL_HEIGHT_M),
        start_pad_m=_positive(path, "patch_map.start_pad_m", table, 0.6, limits.STRIP_M),
    )


# --------------------------------------------------------------------------- label map

LABEL_RESOLUTION_M = 0.01
NO_TERRAIN = 255  # label outside every patch


def _classes(layout: Layout) -> dict[str, str]:
    """Label id -> terrain: every built-in type, then the plug-in types ``layout`` lays
    (two of which may not share an id)."""
    classes = {str(terrain_type(t).label): t for t in TERRAIN_TYPES}
    for ref in dict.fromkeys(p.terrain for p in layout.patches()):
        label = str(terrain_type(ref).label)
        if classes.setdefault(label, ref) != ref:
            raise ValueError(f"terrains {classes[label]!r} and {ref!r} both take label {label}")
    return classes


def label_map(layout: Layout, resolution_m: float = LABEL_RESOLUTION_M) -> tuple[np.ndarray, dict[str, Any]]:
    """Terrain id per cell (uint8, row 0 at the lowest y) and its georeference."""
    (x0, x1), (y0, y1) = layout.bounds_m
    nx, ny = int(np.ceil((x1 - x0) / resolution_m)), int(np.ceil((y1 - y0) / resolution_m))
    labels = np.full((ny, nx), NO_TERRAIN, dtype=np.uint8)
    for p in layout.patches():
        i0, i1 = (np.round((np.array(p.x_m) - x0) / resolution_m)).astype(int)
        j0, j1 = (np.round((np.array(p.y_m) - y0) / resolution_m)).astype(int)
        labels[j0:j1, i0:i1] = terrain_type(p.terrain).label
    georef = {
        "origin_m": [x0, y0],
        "resolution_m": resolution_m,
        "shape": [ny, nx],
        "row_axis": "+y",
        "column_axis": "+x",
        "classes": _classes(layout),
        "no_terrain": NO_TERRAIN,
    }
    return labels, georef


def write_label_map(layout: Layout, png_path: str | Path) -> None:
    """``terrain_labels.png`` (ids, 8-bit) and a ``.json`` beside it with the georeference."""
    labels, georef = label_map(layout)
    png_path = Path(png_path)
    if not cv2.imwrite(str(png_path), labels[::-1]):  # image row 0 = highest y, as seen from above
        raise OSError(f"could not write {png_path}")
    georef["image_row_0"] = "highest y"
    png_path.with_suffix(".json").write_text(json.dumps(georef, indent=2))


def labels_at(labels: np.ndarray, georef: dict[str, Any], xy_m: np.ndarray) -> list[str]:
    """Terrain name at each (x, y) point of a label map (row 0 at the lowest y);
    ``"none"`` outside it."""
    ij = np.floor((np.asarray(xy_m) - georef["origin_m"]) / georef["resolution_m"]).astype(int)
    out = []
    for i, j in ij:
        inside = 0 <= j < labels.shape[0] and 0 <= i < labels.shape[1]
        label = int(labels[j, i]) if inside else georef["no_terrain"]
        out.append(georef["classes"].get(str(label), "none"))
    return out


def terrain_at(layout: Layout, xy_m: np.ndarray) -> list[str]:
    """Terrain name at each (x, y) point of a layout (``"none"`` outside it)."""
    return labels_at(*label_map(layout), xy_m)
