"""Leg kinematics of the hexapod: forward and inverse, vectorised over the six legs.

The geometry (mount points, mount yaw, coxa/femur/tibia lengths) is read from the
compiled MuJoCo model, so ``hexapod.xml`` is its only source. All positions are in the
torso (body) frame: x forward, y left, z up, metres; angles in radians.

Forward and inverse kinematics run every control tick, so they are compiled (numba), leg by
leg, operation for operation the numpy expressions they replaced: numpy's float64 loops
under ``sim``'s pin (AVX2) are libm's, as numba's are, so the joint angles are the same bit
for bit (``tests/sim/test_kinematics.py``); a tenth of the numpy calls' time.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numba
import numpy as np

LEG_NAMES: tuple[str, ...] = ("lf", "lm", "lr", "rf", "rm", "rr")
SEGMENTS: tuple[str, ...] = ("coxa", "femur", "tibia")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{seg}" for leg in LEG_NAMES for seg in SEGMENTS)


@dataclass(frozen=True)
class LegGeometry:
    """Per-leg geometry, arrays of shape (6,) or (6, 3), SI units."""

    mount_m: np.ndarray  # (6, 3) coxa axis position in the torso frame
    mount_yaw_rad: np.ndarray  # (6,) direction the leg points at zero coxa angle
    coxa_m: float
    femur_m: float
    tibia_m: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> LegGeometry:
        def body(name: str) -> int:
            return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)

        mounts, yaws = [], []
        for leg in LEG_NAMES:
            b = body(f"{leg}_coxa")
            mounts.append(model.body_pos[b].copy())
            w, _, _, z = model.body_quat[b]
            yaws.append(2.0 * np.arctan2(z, w))
        femur = model.body_pos[body("lf_femur")][0]
        tibia = model.body_pos[body("lf_tibia")][0]
        foot = model.site_pos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "lf_foot")][0]
        return cls(np.array(mounts), np.array(yaws), float(femur), float(tibia), float(foot))

    def forward(self, q: np.ndarray) -> np.ndarray:
        """Foot positions (6, 3) in the torso frame from joint angles (18,) or (6, 3)."""
        return _forward(np.ascontiguousarray(q, dtype=float).reshape(18), self.mount_m, self.mount_yaw_rad,
                        self.coxa_m, self.femur_m, self.tibia_m)

    def inverse(self, feet: np.ndarray) -> np.ndarray:
        """Joint angles (18,) placing the feet (6, 3) in the torso frame, knee up.

        Unreachable targets are pulled onto the workspace boundary (the leg stretches
        towards them) rather than producing NaN.
        """
        return _inverse(np.asarray(feet, dtype=float), self.mount_m, self.mount_yaw_rad, self.coxa_m,
                        self.femur_m, self.tibia_m)

    def radial_stance(self, radius_m: float, height_m: float) -> np.ndarray:
        """Feet (6, 3) at ``radius_m`` from each coxa axis along the mount direction,
        ``height_m`` below the torso origin."""
        dirs = np.stack([np.cos(self.mount_yaw_rad), np.sin(self.mount_yaw_rad)], axis=1)
        xy = self.mount_m[:, :2] + radius_m * dirs
        return np.column_stack([xy, np.full(6, -height_m)])


@numba.njit(cache=True)
def _forward(q, mount, mount_yaw, coxa_m, femur_m, tibia_m):
    feet = np.empty((6, 3))
    for leg in range(6):
        a = q[3 * leg + 1]
        b = q[3 * leg + 1] + q[3 * leg + 2]
        rho = coxa_m + femur_m * np.cos(a) + tibia_m * np.cos(b)
        z = femur_m * np.sin(a) + tibia_m * np.sin(b)
        yaw = mount_yaw[leg] + q[3 * leg]
        feet[leg, 0] = mount[leg, 0] + rho * np.cos(yaw)
        feet[leg, 1] = mount[leg, 1] + rho * np.sin(yaw)
        feet[leg, 2] = mount[leg, 2] + z
    return feet


@numba.njit(cache=True)
def _inverse(feet, mount, mount_yaw, coxa_m, l2, l3):
    reach_min, reach_max = (l3 - l2) ** 2 * 1.0001, (l2 + l3) ** 2 * 0.9999  # squared, just inside the workspace
    q = np.empty(18)
    for leg in range(6):
        dx, dy, z = feet[leg, 0] - mount[leg, 0], feet[leg, 1] - mount[leg, 1], feet[leg, 2] - mount[leg, 2]
        coxa = (np.arctan2(dy, dx) - mount_yaw[leg] + np.pi) % (2.0 * np.pi) - np.pi  # wrapped to [-pi, pi)
        rho = np.hypot(dx, dy) - coxa_m
        dist2 = _clip(rho**2 + z**2, reach_min, reach_max)
        knee = -np.arccos(_clip((dist2 - l2**2 - l3**2) / (2.0 * l2 * l3), -1.0, 1.0))
        q[3 * leg] = coxa
        q[3 * leg + 1] = np.arctan2(z, rho) - np.arctan2(l3 * np.sin(knee), l2 + l3 * np.cos(knee))
        q[3 * leg + 2] = knee
    return q


@numba.njit(cache=True)
def _clip(x, low, high):
    """``np.clip`` of one number: a bound only where ``x`` is beyond it, NaN kept."""
    return low if x < low else (high if x > high else x)
