"""``cotbench costmap``: the Cost of Transport predicted over an aerial scan, on a grid.

A learner is taught (descriptor, CoT) pairs from named walks (the thesis' storage and
pairing, descriptors from the aerial scan seen along each walk, as in flight-to-flight),
then predicts CoT at every grid cell of the aerial scan's cloud. A cell holding fewer
than ``min_points`` cloud points is *unknown*. Layers, each (rows, cols) with row 0 at
the lowest y:

- ``cot``: predicted CoT (NaN where unknown);
- ``std``: the predictive standard deviation, for learners that give one (the IGMN);
- ``count``: cloud points in the cell;
- ``elevation``: mean height of those points, m.

:class:`Costmap` saves to a folder (``layers.npz`` + ``costmap.json``, what ``cotbench
plan`` reads) and exports to planners' and GIS tools' formats (:mod:`cotbench.maps.mapfiles`).
"""

from __future__ import annotations

import inspect
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from cotbench.experiments import learners
from cotbench.perception import features
from cotbench.data.dataset import DatasetError, episode_names, read_label_map
from cotbench.data.episode import Episode
from cotbench.perception.descriptors import TRACK_GROUND, scan_cloud
from cotbench.perception.features import FeatureContext
from cotbench.experiments.scenarios import new_learner
from cotbench.perception.pairs import Pairs, walk_pairs

DEFAULT_LEARNER = "igmn"
DEFAULT_FEATURE = "Lab-M Height"  # the best IGMN feature of flight-to-flight in the README's full run
CELL_M = 0.05
MIN_POINTS = 20  # fewer cloud points in a cell: unknown
_CHUNK = 2000  # cells whose neighbourhoods are held in memory at once
LAYERS = ("cot", "std", "count", "elevation")


@dataclass(frozen=True)
class CellGrid:
    """Square cells of ``cell_m``; ``origin_m`` is the lower-left corner of cell (0, 0)."""

    origin_m: tuple[float, float]
    cell_m: float
    shape: tuple[int, int]  # rows (along +y), columns (along +x)

    @classmethod
    def covering(cls, bounds_m: tuple[tuple[float, float], tuple[float, float]], cell_m: float) -> CellGrid:
        (x0, x1), (y0, y1) = bounds_m
        return cls((float(x0), float(y0)), float(cell_m),
                   (int(np.ceil((y1 - y0) / cell_m - 1e-9)), int(np.ceil((x1 - x0) / cell_m - 1e-9))))

    def cell_of(self, xy_m: np.ndarray) -> np.ndarray:
        """(n, 2) row, column of points (may lie outside the grid)."""
        xy = np.atleast_2d(np.asarray(xy_m, float))
        return np.floor((xy[:, ::-1] - self.origin_m[::-1]) / self.cell_m).astype(int)

    def contains(self, rc: np.ndarray) -> np.ndarray:
        rc = np.atleast_2d(rc)
        return (rc[:, 0] >= 0) & (rc[:, 0] < self.shape[0]) & (rc[:, 1] >= 0) & (rc[:, 1] < self.shape[1])

    def centres_m(self, rc: np.ndarray) -> np.ndarray:
        """(n, 2) x, y of cell centres."""
        rc = np.atleast_2d(rc)
        return np.column_stack([self.origin_m[0] + (rc[:, 1] + 0.5) * self.cell_m,
                                self.origin_m[1] + (rc[:, 0] + 0.5) * self.cell_m])

    def extent_m(self) -> tuple[float, float, float, float]:
        """left, right, bottom, top (for pictures)."""
        x0, y0 = self.origin_m
        return x0, x0 + self.shape[1] * self.cell_m, y0, y0 + self.shape[0] * self.cell_m


@dataclass
class Costmap:
    grid: CellGrid
    cot: np.ndarray  # (rows, cols) float32, NaN where unknown
    std: np.ndarray | None  # (rows, cols) float32, NaN where unknown; None: the learner gives none
    count: np.ndarray  # (rows, cols) int32
    elevation: np.ndarray  # (rows, cols) float32 m, NaN where no point
    rgb: np.ndarray  # (rows, cols, 3) float32 0-1: the aerial scan's colour mosaic (white where no point)
    meta: dict[str, Any] = field(default_factory=dict)  # how it was made (learner, feature, episodes, ...)

    @property
    def known(self) -> np.ndarray:
        return np.isfinite(self.cot)

    def terrain_labels(self) -> tuple[np.ndarray, dict[str, Any]] | None:
        """The true terrain label map of the scan it was predicted over, while that dataset is there."""
        episode = Path(self.meta.get("dataset", "")) / str(self.meta.get("aerial", ""))
        return read_label_map(episode) if (episode / "terrain_labels.json").is_file() else None

    def layers(self) -> dict[str, np.ndarray]:
        out = {"cot": self.cot, "std": self.std, "count": self.count, "elevation": self.elevation}
        return {k: v for k, v in out.items() if v is not None}

    def save(self, folder: str | Path) -> Path:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(folder / "layers.npz", rgb=self.rgb, **self.layers())
        doc = {"origin_m": list(self.grid.origin_m), "cell_m": self.grid.cell_m, "shape": list(self.grid.shape),
               "row_axis": "+y", "column_axis": "+x", "layers": list(self.layers()), **self.meta}
        (folder / "costmap.json").write_text(json.dumps(doc, indent=1))
        return folder

    @classmethod
    def load(cls, folder: str | Path) -> Costmap:
        """A saved costmap; a missing or damaged one raises ``DatasetError`` naming the file."""
        folder = Path(folder)
        path = folder / "costmap.json"
        try:
            doc = json.loads(path.read_text())
            grid = CellGrid(tuple(doc["origin_m"]), float(doc["cell_m"]), tuple(doc["shape"]))
            with np.load(folder / "layers.npz") as z:
                layers = {k: z[k] for k in z.files}
        except FileNotFoundError as exc:
            raise DatasetError(f"{exc.filename}: missing (not a cotbench costmap folder)") from None
        except (ValueError, KeyError, TypeError, OSError) as exc:
            raise DatasetError(f"{path}: damaged costmap ({exc})") from None
        if not (grid.cell_m > 0 and np.isfinite(grid.cell_m) and np.isfinite(grid.origin_m).all()
                and len(grid.shape) == 2 and min(grid.shape) >= 1):
            raise DatasetError(f"{path}: damaged costmap (cell_m {doc['cell_m']!r}, origin_m {doc['origin_m']!r}, "
                               f"shape {doc['shape']!r}: expected a positive cell, a finite origin, cells)")
        if any(layers.get(k) is None or layers[k].shape[:2] != grid.shape
               for k in ("cot", "count", "elevation", "rgb")):
            raise DatasetError(f"{folder / 'layers.npz'}: layers missing or not of shape {grid.shape}")
        for name in ("cot", "std"):  # unknown is NaN; a known cost or spread is never negative nor infinite
            band = layers.get(name)
            if band is not None and (np.isinf(band).any() or (band[np.isfinite(band)] < 0).any()):
                raise DatasetError(f"{folder / 'layers.npz'}: damaged costmap (layer {name!r} holds negative or "
                                   "infinite values)")
        meta = {k: v for k, v in doc.items() if k not in ("origin_m", "cell_m", "shape", "row_axis", "column_axis",
                                                         "layers")}
        return cls(grid, layers["cot"], layers.get("std"), layers["count"], layers["elevation"], layers["rgb"], meta)


def cloud_cells(grid: CellGrid, points: np.ndarray, colours: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per cell: point count (rows, cols), mean height (NaN if empty) and mean colour (rows, cols, 3)."""
    rc = grid.cell_of(points[:, :2])
    inside = grid.contains(rc)
    flat = np.ravel_multi_index(rc[inside].T, grid.shape)
    n = grid.shape[0] * grid.shape[1]
    count = np.bincount(flat, minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        height = np.bincount(flat, points[inside, 2], minlength=n) / count
        colour = np.stack([np.bincount(flat, colours[inside, c], minlength=n) / count for c in range(3)], axis=1)
    return (count.reshape(grid.shape).astype(np.int32), height.reshape(grid.shape),
            colour.reshape(*grid.shape, 3))


def learning_pairs(dataset: Path, walks: list[str], aerial: str, feature: str, seed: int) -> Pairs:
    """(descriptor, CoT) pairs of ``walks``, descriptors from the aerial scan seen along each."""
    parts = [walk_pairs(dataset / w, [feature], views_from=dataset / aerial, seed=seed) for w in walks]
    pairs = Pairs.concatenate(parts)
    if len(pairs) < 2:
        raise DatasetError(f"{dataset}: walks {', '.join(walks)} gave {len(pairs)} learning pairs (need 2 or more)")
    return pairs


def _episode_names(dataset: Path, kind: str) -> list[str]:
    """The dataset's episodes of ``kind`` (from their meta), as ``dataset.json`` lists them."""
    return [n for n in episode_names(dataset) if Episode.open(dataset / n).kind == kind]


def build_costmap(dataset: str | Path, walks: list[str] | None = None, aerial: str | None = None,
                  learner: str = DEFAULT_LEARNER, feature: str = DEFAULT_FEATURE, cell_m: float = CELL_M,
                  min_points: int = MIN_POINTS, seed: int = 0, progress: bool = False) -> Costmap:
    """Learn CoT from ``walks`` (default: every walk of the dataset), predict it over the
    cloud of the aerial scan ``aerial`` (default: the dataset's only aerial scan)."""
    dataset = Path(dataset)
    learner = learners.resolve(learner)  # an unknown name or a bad plug-in fails before any work
    chosen = features.feature_set(feature)
    if chosen.needs_image:
        raise ValueError(f"feature {feature!r} needs walk-scan images; a costmap is predicted from an aerial cloud")
    if not cell_m > 0 or not np.isfinite(cell_m):
        raise ValueError(f"cell size must be a positive number of metres, got {cell_m}")
    if min_points < 1:
        raise ValueError(f"min points must be >= 1, got {min_points}")
    aerials = _episode_names(dataset, "aerial")
    if aerial is None:
        if len(aerials) != 1:
            raise DatasetError(f"{dataset}: {len(aerials)} aerial scans ({', '.join(aerials) or 'none'}); "
                               "name the one to map with --aerial")
        aerial = aerials[0]
    scan = _meta(dataset / aerial)
    if scan.get("kind") != "aerial":
        raise DatasetError(f"{dataset / aerial}: not an aerial episode")
    if walks is None:  # the walks over the surveyed terrain
        walks = [w for w in _episode_names(dataset, "walk") if _track(dataset / w) == _track(dataset / aerial)]
        if not walks:
            raise DatasetError(f"{dataset}: no walk over the terrain of {aerial} (track {scan.get('terrain')})")
    for w in walks:
        meta = _meta(dataset / w)
        if meta.get("kind") != "walk":
            raise DatasetError(f"{dataset / w}: not a walk episode")
        if _track(dataset / w) != _track(dataset / aerial):
            raise DatasetError(f"{dataset / w}: walks track {meta.get('terrain')}, not the surveyed one "
                               f"({scan.get('terrain')} in {aerial}): its CoT cannot pair with that scan")
    pairs = learning_pairs(dataset, walks, aerial, feature, seed)
    model = new_learner(learner, pairs.y, seed).fit(pairs.X[feature], pairs.y)
    cloud_rng, feature_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    points, colours = scan_cloud(dataset / aerial, cloud_rng)
    _, georef = read_label_map(dataset / aerial)
    (x0, y0), res, (ny, nx) = georef["origin_m"], georef["resolution_m"], georef["shape"]
    grid = CellGrid.covering(((x0, x0 + nx * res), (y0, y0 + ny * res)), cell_m)
    count, height, colour = cloud_cells(grid, points, colours)
    cells = np.argwhere(count >= min_points)
    if not len(cells):  # nothing would be known: refused before any file is written
        raise ValueError(f"no cell of {cell_m:g} m holds {min_points} cloud points (the densest holds "
                         f"{int(count.max())}): lower --min-points or give larger --cell")
    cot = np.full(grid.shape, np.nan, np.float32)
    std = np.full(grid.shape, np.nan, np.float32) if _gives_std(model) else None
    ctx = FeatureContext(points, colours, feature_rng, ground=TRACK_GROUND)
    for start in tqdm(range(0, len(cells), _CHUNK), desc="costmap", unit="chunk", disable=not progress):
        rc = cells[start:start + _CHUNK]
        centres = np.column_stack([grid.centres_m(rc), height[rc[:, 0], rc[:, 1]]])
        ctx.cache.clear()
        ctx.centre_colours = colour[rc[:, 0], rc[:, 1]]
        X = features.extract(chosen, ctx, centres)
        if std is None:
            cot[rc[:, 0], rc[:, 1]] = model.predict(X)
        else:
            mean, sd = model.predict(X, return_std=True)
            cot[rc[:, 0], rc[:, 1]], std[rc[:, 0], rc[:, 1]] = mean, sd
    elevation = np.where(count > 0, height, np.nan).astype(np.float32)
    rgb = np.where(count[..., None] > 0, np.nan_to_num(colour), 1.0).astype(np.float32)
    meta = {"dataset": str(dataset.resolve()), "learn_walks": walks, "aerial": aerial, "learner": learner.spec, "feature": feature,
            "min_points": min_points, "seed": seed, "learning_pairs": len(pairs)}
    return Costmap(grid, cot, std, count, elevation, rgb, meta)


def _meta(episode: Path) -> dict[str, Any]:
    return Episode.open(episode).meta


def _track(episode: Path) -> tuple[Any, Any]:
    """Which terrain an episode saw: its track and the seed that built it."""
    meta = _meta(episode)
    return meta.get("terrain"), meta.get("terrain_seed")


def _gives_std(model: Any) -> bool:
    return "return_std" in inspect.signature(model.predict).parameters
