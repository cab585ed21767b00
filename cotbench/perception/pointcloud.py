"""Point clouds from RGB-D frames (thesis section 4.1.1).

Back-projection (thesis eq. 9): a pixel (u, v) with planar depth z is the camera-frame
point ((u - cx) z / fx, (v - cy) z / fy, z); the pose (eq. 11) moves it to the world.
Frames merge one by one: a new point is added only where the merged cloud has fewer than
``dense_count`` points within ``radius_m`` (density gate); of those, only points with at
least ``outlier_count`` neighbours within ``radius_m`` in the merged cloud plus the
candidates stay (outlier gate). While building, a cloud over ``build_cap`` points loses
a random third until it fits; at most ``feature_cap`` points go on to the features.
"""

from __future__ import annotations

from pathlib import Path

import numba
import numpy as np
from scipy.spatial.transform import Rotation

from cotbench.data.pinhole import back_project, to_world


CELL_PER_RADIUS = 0.999 / np.sqrt(3)  # cell side / radius: two points in one cell are nearer than the radius
TILE_BITS = 4  # a tile is 2^4 = 16 cells a side (92 mm at 10 mm): neighbours lie in the adjacent tiles
_COORD_BITS = 21  # cell coordinates within +-2^20 cells of the origin (+-6 km at 10 mm)
_LOW_BITS = 2 * TILE_BITS + _COORD_BITS  # below: the cell within its tile, and z
_TILE_Y_BITS = _COORD_BITS - TILE_BITS
_VIEW_SLACK_M, _VIEW_SLACK_PX = 1e-6, 1e-3  # the compiled view test's margins (rounding is ~1e-13 of them)


def _cells(points: np.ndarray, cell_m: float) -> np.ndarray:
    """Integer cell coordinates (n, 3), offset to be non-negative, of ``points`` in cells of side ``cell_m``."""
    c = np.floor(points / cell_m).astype(np.int64) + (1 << (_COORD_BITS - 1))
    if len(c) and (c.min() < 2 or c.max() >= (1 << _COORD_BITS) - 2):  # a neighbour's cell is two cells on at most
        raise ValueError(f"point cloud reaches farther than {cell_m * (1 << (_COORD_BITS - 1)):.0f} m from the origin")
    return c


_Z_MASK = (1 << _COORD_BITS) - 1  # a key's z cell
_COLUMN_MASK = (1 << 2 * TILE_BITS) - 1  # a key's column within its tile, above the z bits


@numba.njit(cache=True)
def _column_index(keys: np.ndarray, tiles: np.ndarray) -> np.ndarray:
    """(len(tiles), 2^8, 2): where each column (x, y cell) of each of the sorted ``tiles``
    starts and ends in the sorted cell ``keys`` (a column's keys are one run, by z)."""
    index = np.zeros((len(tiles), _COLUMN_MASK + 1, 2), np.int64)
    for t in range(len(tiles)):
        j = np.searchsorted(keys, tiles[t] << _LOW_BITS)
        end = np.searchsorted(keys, (tiles[t] + 1) << _LOW_BITS)
        while j < end:
            column, start = (keys[j] >> _COORD_BITS) & _COLUMN_MASK, j
            while j < end and (keys[j] >> _COORD_BITS) & _COLUMN_MASK == column:
                j += 1
            index[t, column, 0], index[t, column, 1] = start, j
    return index


# the 5 x 5 column offsets around a cell, nearest first: a count that reaches its goal stops sooner
_AROUND = np.array(sorted(((dx, dy) for dx in range(-2, 3) for dy in range(-2, 3)), key=lambda d: d[0] ** 2 + d[1] ** 2))


@numba.njit(cache=True)
def _column_run(cell: np.ndarray, k: int, tiles: np.ndarray, index: np.ndarray, runs: np.ndarray) -> None:
    """In place: ``runs[k]`` = the key run (start, end) of the column at offset
    ``_AROUND[k]`` from ``cell``, from the column ``index`` over the sorted ``tiles``. A
    neighbour's cell is at most two cells away on each axis (a cell's side is under
    radius / sqrt(3), more than half the radius), so in a tile beside the cell's."""
    low = (1 << TILE_BITS) - 1
    cx, cy = cell[0] + _AROUND[k, 0], cell[1] + _AROUND[k, 1]
    t = np.searchsorted(tiles, (cx >> TILE_BITS) << _TILE_Y_BITS | (cy >> TILE_BITS))
    column = (cx & low) << TILE_BITS | (cy & low)
    runs[k, 0], runs[k, 1] = index[t, column, 0], index[t, column, 1]


@numba.njit(cache=True)
def _neighbours_up_to(query: np.ndarray, cell: np.ndarray, keys: np.ndarray, order: np.ndarray, points: np.ndarray,
                      tiles: np.ndarray, index: np.ndarray, runs: np.ndarray, looked_up: np.ndarray,
                      radius2: float, wanted: int) -> int:
    """How many of ``points`` (through ``order``, in the 5 x 5 x 5 cells around ``cell`` of
    the sorted cell ``keys``) lie nearer than the radius (squared: ``radius2``) to
    ``query``, counted up to ``wanted``. The columns' runs are looked up as they are
    reached (``runs``, ``looked_up``: kept for the next query in the same column). The
    squared distance is summed as scipy's cKDTree sums it (x, y, then z) and compared as
    it compares (strictly below the squared radius), so the count is the tree's."""
    found, z_cell = 0, cell[2]
    for k in range(len(_AROUND)):
        if not looked_up[k]:
            _column_run(cell, k, tiles, index, runs)
            looked_up[k] = True
        for j in range(runs[k, 0], runs[k, 1]):
            z = keys[j] & _Z_MASK
            if z < z_cell - 2:
                continue
            if z > z_cell + 2:
                break
            p = order[j]
            dx, dy, dz = points[p, 0] - query[0], points[p, 1] - query[1], points[p, 2] - query[2]
            if dx * dx + dy * dy + dz * dz < radius2:
                found += 1
                if found == wanted:
                    return found
    return found


@numba.njit(cache=True)
def _have_neighbours(queries: np.ndarray, cells: np.ndarray, tiles: np.ndarray, count: int, radius_m: float,
                     keys: np.ndarray, order: np.ndarray, points: np.ndarray,
                     extra_keys: np.ndarray, extra_order: np.ndarray, extra_points: np.ndarray) -> np.ndarray:
    """Whether each of ``queries`` (in cells ``cells``, those of one cell one after
    another; their tiles and those beside them are the sorted ``tiles``) has at least
    ``count`` neighbours nearer than ``radius_m`` among ``points`` and ``extra_points``."""
    radius2 = radius_m * radius_m
    has_extra = len(extra_keys) > 0  # the dense gate has none: no index to build for it
    index, extra_index = _column_index(keys, tiles), _column_index(extra_keys, tiles if has_extra else tiles[:0])
    runs, extra_runs = np.empty((len(_AROUND), 2), np.int64), np.empty((len(_AROUND), 2), np.int64)
    looked_up, extra_looked_up = np.zeros(len(_AROUND), np.bool_), np.zeros(len(_AROUND), np.bool_)
    out = np.zeros(len(queries), np.bool_)
    for i in range(len(queries)):
        if i > 0 and (cells[i, 0] != cells[i - 1, 0] or cells[i, 1] != cells[i - 1, 1]):  # another column
            looked_up[:], extra_looked_up[:] = False, False
        found = _neighbours_up_to(queries[i], cells[i], keys, order, points, tiles, index, runs, looked_up,
                                  radius2, count)
        if found < count and has_extra:
            found += _neighbours_up_to(queries[i], cells[i], extra_keys, extra_order, extra_points, tiles,
                                       extra_index, extra_runs, extra_looked_up, radius2, count - found)
        out[i] = found >= count
    return out


def cell_keys(points: np.ndarray, cell_m: float) -> np.ndarray:
    """Sort keys (int64) of the cells (side ``cell_m``) holding ``points``: equal keys,
    same cell; sorted keys group the cells by 2-D tile (the key's high bits)."""
    c = _cells(points, cell_m)
    low = (1 << TILE_BITS) - 1
    return ((c[:, 0] >> TILE_BITS) << (_LOW_BITS + _TILE_Y_BITS) | (c[:, 1] >> TILE_BITS) << _LOW_BITS
            | (c[:, 0] & low) << (TILE_BITS + _COORD_BITS) | (c[:, 1] & low) << _COORD_BITS | c[:, 2])


def _count(sorted_keys: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """How many of ``sorted_keys`` equal each of ``keys``."""
    return np.searchsorted(sorted_keys, keys, "right") - np.searchsorted(sorted_keys, keys, "left")


def _tiles_around(keys: np.ndarray) -> np.ndarray:
    """Sorted tiles (key >> _LOW_BITS) of ``keys`` and their eight neighbours."""
    tiles = np.unique(keys >> _LOW_BITS)
    x, y = tiles >> _TILE_Y_BITS, tiles & ((1 << _TILE_Y_BITS) - 1)
    steps = np.array([-1, 0, 1])
    around = ((x[:, None, None] + steps[:, None]) << _TILE_Y_BITS) | (y[:, None, None] + steps)
    return np.unique(around)


def frame_cloud(rgb: np.ndarray, depth_m: np.ndarray, intrinsics: dict, position_m: np.ndarray,
                quat_xyzw: np.ndarray, max_range_m: float) -> tuple[np.ndarray, np.ndarray]:
    """World points (n, 3) and their colours (n, 3, float 0-1) of one RGB-D frame."""
    points, flat = back_project(depth_m, intrinsics, max_range_m)
    colours = rgb.reshape(-1, 3)[flat].astype(np.float32) / 255.0
    return to_world(points, position_m, quat_xyzw), colours


def random_thirds(n: int, cap: int, rng: np.random.Generator) -> np.ndarray:
    """Indices (sorted) left of ``n`` points after removing a random third until at most ``cap``."""
    keep, size = None, n
    while size > cap:
        kept = np.ones(size, bool)
        kept[rng.choice(size, size // 3, replace=False)] = False
        left = np.flatnonzero(kept)  # of the points left before this round
        keep, size = (left if keep is None else keep[left]), len(left)
    return np.arange(n) if keep is None else keep


class MergedCloud:
    """A growing world point cloud with colours; see the module docstring for the rules.

    The gates are exact; a cell index makes them cheap. Points are kept in cells of side
    ``radius_m / sqrt(3)`` (any two in one cell are within the radius), so a new point
    whose own cell already holds enough points passes or fails a gate without a search;
    only the others are searched, in compiled code, over the 5 x 5 x 5 cells around them
    (the thesis builds a KD-tree over the whole cloud: the same answer, dearer).
    """

    def __init__(self, radius_m: float = 0.01, dense_count: int = 5, outlier_count: int = 3,
                 build_cap: int = 2_000_000, feature_cap: int = 500_000, rng: np.random.Generator | None = None,
                 points: np.ndarray | None = None, colours: np.ndarray | None = None) -> None:
        self.radius_m, self.dense_count, self.outlier_count = radius_m, dense_count, outlier_count
        self.build_cap, self.feature_cap = build_cap, feature_cap
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._cell_m = radius_m * CELL_PER_RADIUS
        self._points, self._colours, self._n = np.empty((1024, 3)), np.empty((1024, 3), np.float32), 0
        self._keys, self._order = np.empty(0, np.int64), np.empty(0, np.int64)  # sorted cell keys, point index
        if points is not None:
            self._append(*self._by_cell(np.asarray(points, float), np.asarray(colours, np.float32)))
            self._cap(self.build_cap)

    @property
    def points(self) -> np.ndarray:
        """(n, 3) world positions, m."""
        return self._points[:self._n]

    @property
    def colours(self) -> np.ndarray:
        """(n, 3) RGB, 0-1."""
        return self._colours[:self._n]

    def __len__(self) -> int:
        return self._n

    def add(self, points: np.ndarray, colours: np.ndarray) -> int:
        """Merge new points; return how many were kept."""
        if len(points) == 0:
            return 0
        points, colours, keys = self._by_cell(points, colours)  # sorted lookups are several times faster
        in_cloud = _count(self._keys, keys)
        dense = in_cloud >= self.dense_count
        dense[~dense] = self._search(points[~dense], keys[~dense], self.dense_count)
        points, colours, keys, in_cloud = points[~dense], colours[~dense], keys[~dense], in_cloud[~dense]
        if len(points) == 0:
            return 0
        # at least outlier_count neighbours besides the point itself
        kept = in_cloud + _count(keys, keys) > self.outlier_count
        kept[~kept] = self._search(points[~kept], keys[~kept], self.outlier_count + 1, (points, keys))
        self._append(points[kept], colours[kept], keys[kept])
        self._cap(self.build_cap)
        return int(kept.sum())

    def _by_cell(self, points: np.ndarray, colours: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The points and colours in cell-key order, with their keys."""
        keys = cell_keys(points, self._cell_m)
        order = np.argsort(keys, kind="stable")
        return points[order], colours[order], keys[order]

    def _search(self, points: np.ndarray, keys: np.ndarray, count: int,
                extra: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Whether each point (with its cell key) has ``count`` neighbours within the radius
        among the merged points (and the ``extra`` points with their sorted keys)."""
        if len(points) == 0:
            return np.zeros(0, bool)
        extra_points, extra_keys = extra if extra is not None else (np.empty((0, 3)), np.empty(0, np.int64))
        return _have_neighbours(points, _cells(points, self._cell_m), _tiles_around(keys), count, self.radius_m,
                                self._keys, self._order, self._points, extra_keys, np.arange(len(extra_keys)),
                                extra_points)

    def _append(self, points: np.ndarray, colours: np.ndarray, keys: np.ndarray) -> None:
        """Store points given in cell-key order (``keys`` sorted) and index them."""
        n = self._n + len(points)
        if n > len(self._points):
            size = max(n, 2 * len(self._points))
            self._points = np.resize(self._points[:self._n], (size, 3))
            self._colours = np.resize(self._colours[:self._n], (size, 3))
        self._points[self._n:n], self._colours[self._n:n] = points, colours
        self._insert(keys, np.arange(self._n, n))
        self._n = n

    def _insert(self, keys: np.ndarray, index: np.ndarray) -> None:
        """Merge sorted ``keys`` (of points ``index``) into the sorted cell index."""
        at = np.searchsorted(self._keys, keys, "right") + np.arange(len(keys))
        old = np.ones(len(self._keys) + len(keys), bool)
        old[at] = False
        merged_keys, merged_order = np.empty(len(old), np.int64), np.empty(len(old), np.int64)
        merged_keys[at], merged_order[at] = keys, index
        merged_keys[old], merged_order[old] = self._keys, self._order
        self._keys, self._order = merged_keys, merged_order

    def _cap(self, cap: int) -> None:
        if self._n <= cap:
            return
        keep = random_thirds(self._n, cap, self.rng)
        points, colours = self.points[keep], self.colours[keep]
        self._n, self._keys, self._order = 0, self._keys[:0], self._order[:0]
        self._append(*self._by_cell(points, colours))

    def feature_subset(self) -> np.ndarray | None:
        """Indices (sorted) of at most ``feature_cap`` points (a random subset, same rule)
        for the features; None: all of them."""
        return random_thirds(self._n, self.feature_cap, self.rng) if self._n > self.feature_cap else None

    def for_features(self) -> tuple[np.ndarray, np.ndarray]:
        """The points and colours of :meth:`feature_subset`."""
        keep = self.feature_subset()
        return (self.points, self.colours) if keep is None else (self.points[keep], self.colours[keep])


def write_ply(path: str | Path, points: np.ndarray, colours: np.ndarray) -> Path:
    """Coloured point cloud as binary PLY (trimesh), readable by Open3D, CloudCompare..."""
    import trimesh

    rgba = np.column_stack([np.clip(colours * 255, 0, 255).astype(np.uint8), np.full(len(points), 255, np.uint8)])
    trimesh.PointCloud(points, colors=rgba).export(str(path))
    return Path(path)


@numba.njit(cache=True)
def _discount(candidates: np.ndarray, k: int, d2: np.ndarray, cumulative: np.ndarray, first: bool) -> None:
    """In place: d2 = the squared distances to candidate k (``first``), or the smaller of
    those and d2, and ``cumulative`` their running sum; the arithmetic in numpy's order
    (differences, then x^2 + y^2 + z^2, then a sequential sum), so the draws are numpy's."""
    px, py, pz = candidates[k, 0], candidates[k, 1], candidates[k, 2]
    total = 0.0
    for i in range(len(candidates)):
        dx, dy, dz = candidates[i, 0] - px, candidates[i, 1] - py, candidates[i, 2] - pz
        d = 0.0
        d += dx * dx
        d += dy * dy
        d += dz * dz
        if first or d < d2[i]:
            d2[i] = d
        total += d2[i]
        cumulative[i] = total


def sample_points(candidates: np.ndarray, n: int, rng: np.random.Generator,
                  max_candidates: int = 20_000) -> np.ndarray:
    """Indices of up to ``n`` points of interest: the first uniformly at random, each next
    with probability proportional to its squared distance from those already taken (so
    a point close to a taken one is discounted, as in k-means++). Of more than
    ``max_candidates`` candidates, a uniform random subset that big takes part."""
    if len(candidates) == 0:
        return np.empty(0, int)
    if len(candidates) > max_candidates:
        subset = np.sort(rng.choice(len(candidates), max_candidates, replace=False))
        return subset[sample_points(candidates[subset], n, rng, max_candidates)]
    candidates = np.ascontiguousarray(candidates, dtype=float)
    chosen = [int(rng.integers(len(candidates)))]
    d2, cumulative = np.empty(len(candidates)), np.empty(len(candidates))
    _discount(candidates, chosen[0], d2, cumulative, True)
    while len(chosen) < min(n, len(candidates)):
        if cumulative[-1] <= 0:
            break
        k = min(int(np.searchsorted(cumulative, rng.random() * cumulative[-1], "right")), len(d2) - 1)
        chosen.append(k)
        _discount(candidates, k, d2, cumulative, False)
    return np.array(chosen)


@numba.njit(cache=True)
def _view_verdicts(points: np.ndarray, position: np.ndarray, rotation: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Per point, in_view's test (k: fx, fy, cx, cy, width, height, min and max range)
    computed in another order: 0 out and 1 in by more than a margin far above rounding
    (so in_view agrees), 2 within the margin of an edge (in_view decides)."""
    fx, fy, cx, cy, width, height, near, far = k
    out = np.zeros(len(points), np.int8)
    for i in range(len(points)):
        x, y, z = points[i, 0] - position[0], points[i, 1] - position[1], points[i, 2] - position[2]
        lz = x * rotation[0, 2] + y * rotation[1, 2] + z * rotation[2, 2]
        if lz < near - _VIEW_SLACK_M or lz > far + _VIEW_SLACK_M:
            continue
        u = fx * (x * rotation[0, 0] + y * rotation[1, 0] + z * rotation[2, 0]) / lz + cx
        v = fy * (x * rotation[0, 1] + y * rotation[1, 1] + z * rotation[2, 1]) / lz + cy
        edge = min(lz - near, far - lz, u, width - 1 - u, v, height - 1 - v)  # > 0 inside
        if edge > _VIEW_SLACK_PX and lz - near > _VIEW_SLACK_M and far - lz > _VIEW_SLACK_M:
            out[i] = 1
        elif edge >= -_VIEW_SLACK_PX:
            out[i] = 2
    return out


def visible(points: np.ndarray, position_m: np.ndarray, quat_xyzw: np.ndarray, intrinsics: dict,
            min_range_m: float, max_range_m: float) -> np.ndarray:
    """Indices of the points :func:`in_view` accepts (the same answer, several times
    faster): a compiled pass settles all but the points at the view's edges, which
    in_view decides."""
    k = np.array([intrinsics[n] for n in ("fx", "fy", "cx", "cy", "width", "height")] + [min_range_m, max_range_m],
                 dtype=float)
    verdict = _view_verdicts(np.ascontiguousarray(points, dtype=float), np.asarray(position_m, float),
                             Rotation.from_quat(quat_xyzw).as_matrix(), k)
    edge = np.flatnonzero(verdict == 2)
    verdict[edge[~in_view(points[edge], position_m, quat_xyzw, intrinsics, min_range_m, max_range_m)]] = 0
    return np.flatnonzero(verdict)


def in_view(points: np.ndarray, position_m: np.ndarray, quat_xyzw: np.ndarray, intrinsics: dict,
            min_range_m: float, max_range_m: float) -> np.ndarray:
    """Mask of the points a camera at this pose sees (inside the image, in range)."""
    local = (points - position_m) @ Rotation.from_quat(quat_xyzw).as_matrix()
    z = local[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intrinsics["fx"] * local[:, 0] / z + intrinsics["cx"]
        v = intrinsics["fy"] * local[:, 1] / z + intrinsics["cy"]
    return ((z >= min_range_m) & (z <= max_range_m) & (u >= 0) & (u <= intrinsics["width"] - 1)
            & (v >= 0) & (v <= intrinsics["height"] - 1))
