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

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation


def _tree(points: np.ndarray) -> cKDTree:
    return cKDTree(points, balanced_tree=False, compact_nodes=False)


def _has_neighbours(tree: cKDTree, points: np.ndarray, count: int, radius_m: float) -> np.ndarray:
    """Whether each point has at least ``count`` tree points within ``radius_m`` (the
    count-th nearest is that close; cheaper than counting whole balls)."""
    if tree.n < count:
        return np.zeros(len(points), bool)
    distance, _ = tree.query(points, k=[count], distance_upper_bound=radius_m)
    return np.isfinite(distance[:, 0])


def back_project(depth_m: np.ndarray, intrinsics: dict, max_range_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Camera-frame points (n, 3) of the valid pixels (0 < z <= max_range_m) and their
    flat pixel indices (n,)."""
    h, w = depth_m.shape
    flat = np.flatnonzero((depth_m > 0) & (depth_m <= max_range_m))
    v, u = np.divmod(flat, w)
    z = depth_m.ravel()[flat].astype(np.float64)
    x = (u - intrinsics["cx"]) * z / intrinsics["fx"]
    y = (v - intrinsics["cy"]) * z / intrinsics["fy"]
    return np.column_stack([x, y, z]), flat


def to_world(points: np.ndarray, position_m: np.ndarray, quat_xyzw: np.ndarray) -> np.ndarray:
    """Camera-frame (optical) points to the world with the camera's pose."""
    return points @ Rotation.from_quat(quat_xyzw).as_matrix().T + position_m


def frame_cloud(rgb: np.ndarray, depth_m: np.ndarray, intrinsics: dict, position_m: np.ndarray,
                quat_xyzw: np.ndarray, max_range_m: float) -> tuple[np.ndarray, np.ndarray]:
    """World points (n, 3) and their colours (n, 3, float 0-1) of one RGB-D frame."""
    points, flat = back_project(depth_m, intrinsics, max_range_m)
    colours = rgb.reshape(-1, 3)[flat].astype(np.float32) / 255.0
    return to_world(points, position_m, quat_xyzw), colours


@dataclass
class MergedCloud:
    """A growing world point cloud with colours; see the module docstring for the rules."""

    radius_m: float = 0.01
    dense_count: int = 5
    outlier_count: int = 3
    build_cap: int = 2_000_000
    feature_cap: int = 500_000
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    points: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    colours: np.ndarray = field(default_factory=lambda: np.empty((0, 3), np.float32))

    def __len__(self) -> int:
        return len(self.points)

    def add(self, points: np.ndarray, colours: np.ndarray) -> int:
        """Merge new points; return how many were kept."""
        if len(points) == 0:
            return 0
        nearby = self._near(points)
        if len(nearby) >= self.dense_count:
            sparse = ~_has_neighbours(_tree(nearby), points, self.dense_count, self.radius_m)
            points, colours = points[sparse], colours[sparse]
        if len(points) == 0:
            return 0
        both = np.vstack([self._near(points), points])
        # at least outlier_count neighbours besides the point itself
        kept = _has_neighbours(_tree(both), points, self.outlier_count + 1, self.radius_m)
        self.points = np.vstack([self.points, points[kept]])
        self.colours = np.vstack([self.colours, colours[kept]])
        self._cap(self.build_cap)
        return int(kept.sum())

    def _near(self, points: np.ndarray) -> np.ndarray:
        """The merged points that can be within ``radius_m`` of ``points`` (their bounding
        box grown by the radius): the trees are built over these only."""
        lo, hi = points.min(axis=0) - self.radius_m, points.max(axis=0) + self.radius_m
        return self.points[np.all((self.points >= lo) & (self.points <= hi), axis=1)]

    def _cap(self, cap: int) -> None:
        while len(self.points) > cap:
            keep = np.ones(len(self.points), bool)
            keep[self.rng.choice(len(self.points), len(self.points) // 3, replace=False)] = False
            self.points, self.colours = self.points[keep], self.colours[keep]

    def for_features(self) -> tuple[np.ndarray, np.ndarray]:
        """At most ``feature_cap`` points (a random subset, same rule) for the features."""
        if len(self.points) <= self.feature_cap:
            return self.points, self.colours
        copy = MergedCloud(rng=self.rng, points=self.points, colours=self.colours)
        copy._cap(self.feature_cap)
        return copy.points, copy.colours


def write_ply(path: str | Path, points: np.ndarray, colours: np.ndarray) -> Path:
    """Coloured point cloud as binary PLY (trimesh), readable by Open3D, CloudCompare..."""
    import trimesh

    rgba = np.column_stack([np.clip(colours * 255, 0, 255).astype(np.uint8), np.full(len(points), 255, np.uint8)])
    trimesh.PointCloud(points, colors=rgba).export(str(path))
    return Path(path)


def sample_points(candidates: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of up to ``n`` points of interest: the first uniformly at random, each next
    with probability proportional to its squared distance from those already taken (so
    a point close to a taken one is discounted, as in k-means++)."""
    if len(candidates) == 0:
        return np.empty(0, int)
    chosen = [int(rng.integers(len(candidates)))]
    d2 = np.sum((candidates - candidates[chosen[0]]) ** 2, axis=1)
    while len(chosen) < min(n, len(candidates)):
        total = d2.sum()
        if total <= 0:
            break
        k = int(rng.choice(len(candidates), p=d2 / total))
        chosen.append(k)
        d2 = np.minimum(d2, np.sum((candidates - candidates[k]) ** 2, axis=1))
    return np.array(chosen)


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
