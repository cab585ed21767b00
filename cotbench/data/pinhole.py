"""Pinhole geometry of a registered RGB-D frame: its depth image back to points, and
points from the camera's optical frame to the world."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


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
