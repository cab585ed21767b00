"""Height scan: terrain heights on a grid around the torso, as legged-locomotion RL
observes them (legged_gym's ``measured_heights``), from one ``mj_multiRay`` call.

The grid is aligned with the torso's heading and centred under it; every ray starts at
one point ``source_height_m`` above the torso and ends at its grid point on the level
of the torso, so the rays are within a few degrees of vertical and a height is read
where its ray meets the terrain. Only the arena's geoms (group 0: floor, blocks, the
visible surface of the soft layers, walls) are hit, never the robot.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

_ARENA_GROUPS = np.array([1, 0, 0, 0, 0, 0], dtype=np.uint8)  # the arena's geoms are group 0


@dataclass(frozen=True)
class HeightScan:
    """A ``points_x`` x ``points_y`` grid, ``spacing_m`` apart, x forward along the heading."""

    points_x: int = 11
    points_y: int = 11
    spacing_m: float = 0.04
    source_height_m: float = 1.0  # where the rays start, above the torso
    max_depth_m: float = 1.0  # reported for rays that meet nothing (below the torso, m)

    @property
    def shape(self) -> tuple[int, int]:
        return self.points_x, self.points_y

    @functools.cached_property
    def offsets_m(self) -> np.ndarray:
        """Grid points in the torso's heading frame, (points_x, points_y, 2) m."""
        ax = (np.arange(self.points_x) - (self.points_x - 1) / 2) * self.spacing_m
        ay = (np.arange(self.points_y) - (self.points_y - 1) / 2) * self.spacing_m
        return np.stack(np.meshgrid(ax, ay, indexing="ij"), axis=-1)

    def heights_m(self, model: mujoco.MjModel, data: mujoco.MjData, torso_m: np.ndarray, yaw_rad: float
                  ) -> np.ndarray:
        """Terrain height minus the torso's height at every grid point, (points_x, points_y) m."""
        c, s = np.cos(yaw_rad), np.sin(yaw_rad)
        local = self.offsets_m.reshape(-1, 2)
        targets = np.empty((len(local), 3))
        targets[:, 0] = torso_m[0] + c * local[:, 0] - s * local[:, 1]
        targets[:, 1] = torso_m[1] + s * local[:, 0] + c * local[:, 1]
        targets[:, 2] = torso_m[2]
        source = np.array([torso_m[0], torso_m[1], torso_m[2] + self.source_height_m])
        rays = targets - source
        rays /= np.linalg.norm(rays, axis=1, keepdims=True)
        n = len(rays)
        geom, dist = np.empty(n, dtype=np.int32), np.empty(n)
        mujoco.mj_multiRay(model, data, source, rays.ravel(), _ARENA_GROUPS, 1, -1, geom, dist, None, n,
                           self.source_height_m + self.max_depth_m + 1.0)
        height = self.source_height_m + dist * rays[:, 2]  # rays point down: rays[:, 2] < 0
        height = np.where(geom >= 0, height, -self.max_depth_m)
        return np.clip(height, -self.max_depth_m, self.source_height_m).reshape(self.shape)
