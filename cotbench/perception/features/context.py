"""What the features look at: a cloud (with a KD-tree and a ground-plane frame) and,
for walk scans, the image of the step and where each sampled point falls in it."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

STATISTICS_POINTS = 50_000  # neighbourhood statistics use a random subset of the cloud this big
MAX_NEIGHBOURS = 2000  # and a random subset of larger neighbourhoods
MIN_NEIGHBOURS = 5  # fewer: a documented fallback instead of a statistic


@dataclass(frozen=True)
class GroundFrame:
    """Rows of ``axes`` are the frame's x, y, z (z = plane normal, up) in the world."""

    origin: np.ndarray
    axes: np.ndarray

    def __post_init__(self) -> None:  # its own read-only arrays: a frame is shared (the track's, a context's)
        for name in ("origin", "axes"):
            array = np.array(getattr(self, name), float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @classmethod
    def fit(cls, points: np.ndarray, rng: np.random.Generator, max_points: int = 20_000) -> GroundFrame:
        """One plane through the whole cloud (least squares), normal turned up."""
        if len(points) > max_points:
            points = points[rng.choice(len(points), max_points, replace=False)]
        centre = points.mean(axis=0)
        normal = np.linalg.svd(points - centre, full_matrices=False)[2][-1]
        return cls.from_normal(centre, normal)

    @classmethod
    def from_normal(cls, origin: np.ndarray, normal: np.ndarray) -> GroundFrame:
        z = np.asarray(normal, float) / np.linalg.norm(normal)
        z = -z if z[2] < 0 else z
        x = np.array([1.0, 0.0, 0.0]) - z[0] * z
        x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-9 else np.array([0.0, 1.0, 0.0])
        return cls(np.asarray(origin, float), np.stack([x, np.cross(z, x), z]))

    def local(self, points: np.ndarray) -> np.ndarray:
        return (points - self.origin) @ self.axes.T


@dataclass
class FeatureContext:
    """The cloud the features see. Sphere statistics (means, spreads, covariances,
    normals) are computed on a random subset of STATISTICS_POINTS points: unbiased, and
    bounded in cost on a 500,000-point cloud."""

    points: np.ndarray  # (n, 3) world
    colours: np.ndarray  # (n, 3) RGB 0-1
    rng: np.random.Generator
    ground: GroundFrame | None = None  # fitted when None
    image: np.ndarray | None = None  # (H, W, 3) uint8 RGB of the step (walk scans)
    pixels: np.ndarray | None = None  # (k, 2) (u, v) of the sampled points in ``image``
    centre_colours: np.ndarray | None = None  # (k, 3) colours of the sampled points, if known
    subset: np.ndarray | None = None  # indices of the cloud's points the features see (None: all)
    cache: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        seen = self.subset  # indices of the points kept (None: all)
        if self.ground is None:
            self.ground = GroundFrame.fit(self.points if seen is None else self.points[seen], self.rng)
        n = len(self.points) if seen is None else len(seen)
        if n > STATISTICS_POINTS:
            pick = np.sort(self.rng.choice(n, STATISTICS_POINTS, replace=False, shuffle=False))
            seen = pick if seen is None else seen[pick]
        if seen is not None:
            self.points, self.colours = np.take(self.points, seen, axis=0), np.take(self.colours, seen, axis=0)
        self.subset = None  # points and colours are now what the features see

    def read_only(self, rng: np.random.Generator) -> FeatureContext:
        """A copy for a plug-in: the same cloud, image and cached statistics as read-only
        views (an in-place change raises, so it changes no other feature's values), its
        own cache dictionary and the random stream ``rng``."""
        own = copy.copy(self)
        for name in ("points", "colours", "image", "pixels", "centre_colours"):
            setattr(own, name, _read_only(getattr(self, name)))
        for name in ("tree", "local_points"):  # cached_property values, where computed
            if name in self.__dict__:
                own.__dict__[name] = _read_only(self.__dict__[name])
        own.cache = {key: _read_only(value) for key, value in self.cache.items()}
        own.rng = rng
        return own

    @cached_property
    def tree(self) -> cKDTree:
        tree = cKDTree(self.points, balanced_tree=False, compact_nodes=False)
        for array in (tree.data, tree.indices):  # what its queries read: nobody may write it
            array.setflags(write=False)
        return tree

    @cached_property
    def local_points(self) -> np.ndarray:
        return self.ground.local(self.points)

    def neighbourhoods(self, centres: np.ndarray, radius_m: float) -> list[np.ndarray]:
        """Indices of the cloud points within ``radius_m`` of each centre (a random subset
        of MAX_NEIGHBOURS when there are more)."""
        key = ("ball", radius_m, centres.tobytes())
        if key not in self.cache:
            out = []
            for idx in self.tree.query_ball_point(centres, radius_m, return_sorted=False):
                idx = np.fromiter(idx, np.int64, len(idx))  # a list of ints: fromiter knows the type and the length
                if len(idx) > MAX_NEIGHBOURS:
                    idx = self.rng.choice(idx, MAX_NEIGHBOURS, replace=False)
                out.append(idx)
            self.cache[key] = out
        return self.cache[key]


def _read_only(value: Any) -> Any:
    """A read-only view of an array (and of the arrays in a list or tuple); else the value."""
    if isinstance(value, np.ndarray):
        view = value.view()
        view.setflags(write=False)
        return view
    if isinstance(value, list | tuple):
        return type(value)(_read_only(v) for v in value)
    return value
