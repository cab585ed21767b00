"""Terrain descriptors along an episode (thesis 4.2.1): per step, the cloud seen so far,
up to ``samples`` points of interest in the camera's view, and their features.

Walk scans build their cloud incrementally (a step sees only what the robot has seen);
an aerial scan builds one cloud first. The ground plane is the world's z = 0 (the
track's floor), so geometric features use it as given.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from cotbench import plugins
from cotbench.perception import features
from cotbench.data.episode import Episode
from cotbench.perception.features import FeatureContext, GroundFrame
from cotbench.perception.pointcloud import MergedCloud, frame_cloud, sample_points, visible

WALK_RANGE_M = 2.0
AERIAL_RANGE_M = 1.5
VIEW_MIN_RANGE_M = 0.3
TRACK_GROUND = GroundFrame.from_normal(np.zeros(3), np.array([0.0, 0.0, 1.0]))


@dataclass(frozen=True)
class StepDescriptors:
    time_s: float
    frame: int
    camera_position_m: np.ndarray
    points_m: np.ndarray  # (k, 3) sampled points, world
    values: dict[str, np.ndarray]  # feature name -> (k, dim)


def _pixels(points: np.ndarray, position: np.ndarray, quat: np.ndarray, k: dict) -> np.ndarray:
    local = (points - position) @ Rotation.from_quat(quat).as_matrix()
    return np.column_stack([k["fx"] * local[:, 0] / local[:, 2] + k["cx"], k["fy"] * local[:, 1] / local[:, 2] + k["cy"]])


def sample_in_view(points: np.ndarray, subset: np.ndarray | None, position_m: np.ndarray, quat_xyzw: np.ndarray,
                   intrinsics: dict, samples: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of up to ``samples`` points of interest (:func:`sample_points`) among the
    cloud points (of ``subset``, when given) a camera at this pose sees."""
    seen = visible(points, position_m, quat_xyzw, intrinsics, VIEW_MIN_RANGE_M, WALK_RANGE_M)
    if subset is not None:  # only those in the subset (seen stays sorted)
        member = np.zeros(len(points), bool)
        member[subset] = True
        seen = seen[member[seen]]
    return seen[sample_points(points[seen], samples, rng)] if len(seen) else seen


def scan_cloud(episode: str | Path, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The merged cloud of a whole scan (points, colours), as the features see it."""
    episode = Episode.open(episode)
    cloud = MergedCloud(rng=rng)
    max_range = WALK_RANGE_M if episode.kind == "walk" else AERIAL_RANGE_M
    for _, rgb, depth, p, q in episode.frames():
        cloud.add(*frame_cloud(rgb, depth, episode.meta["camera"], p, q, max_range))
    return cloud.for_features()


def episode_descriptors(episode: str | Path, names: Sequence[str], seed: int = 0, samples: int = 30,
                        views: str | Path | None = None, given: dict[str, Any] | None = None
                        ) -> Iterator[StepDescriptors]:
    """Descriptors ``names`` (feature names, combinations allowed) at each step.

    Without ``views`` the steps are the episode's own frames. With ``views`` (a walk
    episode), the steps are that walk's frames and its camera's view selects the points:
    an aerial scan's cloud seen along the robot's walk (walk-to-flight, flight-to-flight).
    ``given``: feature objects by name (from Python), beside the built-in and plug-in specs.
    """
    episode = Episode.open(episode)
    view_episode = Episode.open(views) if views is not None else None
    meta = episode.meta
    walk = episode.kind == "walk" and views is None
    chosen = [features.feature_set(n, given) for n in names]  # resolved once: the steps parse nothing
    for one in chosen:
        if one.needs_image and not walk:
            raise ValueError(f"feature {one.name!r} needs walk-scan images; {episode} gives none here")
    # separate streams: which points are sampled does not depend on which features are asked
    rng, feature_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    plugin_rngs = {p: plugins.stream(seed, p) for one in chosen for p in one.plugin_parts}
    intrinsics = meta["camera"]
    view_intrinsics = view_episode.meta["camera"] if view_episode is not None else intrinsics
    subset = None  # the features see these points of the cloud (None: all)
    if walk:  # the cloud grows step by step
        cloud = MergedCloud(rng=rng)
    else:  # one cloud from the whole scan
        points, colours = scan_cloud(episode.path, rng)
    if view_episode is None:
        steps = episode.frames()
    else:  # only the walk's camera poses are needed
        steps = ((t, None, None, p, q) for t, p, q in zip(*view_episode.poses()))
    for k, (t, rgb, depth, p, q) in enumerate(steps):
        if walk:
            cloud.add(*frame_cloud(rgb, depth, intrinsics, p, q, WALK_RANGE_M))
            points, colours, subset = cloud.points, cloud.colours, cloud.feature_subset()
        index = sample_in_view(points, subset, p, q, view_intrinsics, samples, rng)
        if len(index) == 0:
            continue
        centres = points[index]
        ctx = FeatureContext(points, colours, feature_rng, ground=TRACK_GROUND, image=rgb if walk else None,
                             pixels=_pixels(centres, p, q, view_intrinsics) if walk else None,
                             centre_colours=colours[index], subset=subset)
        yield StepDescriptors(t, k, p, centres, {one.name: features.extract(one, ctx, centres,
                                                                            plugin_rngs=plugin_rngs)
                                                    for one in chosen})
