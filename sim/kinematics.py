"""Leg kinematics of the hexapod: forward and inverse, vectorised over the six legs.

The geometry (mount points, mount yaw, coxa/femur/tibia lengths) is read from the
compiled MuJoCo model, so ``hexapod.xml`` is its only source. All positions are in the
torso (body) frame: x forward, y left, z up, metres; angles in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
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
        q = np.asarray(q, dtype=float).reshape(6, 3)
        a, b = q[:, 1], q[:, 1] + q[:, 2]
        rho = self.coxa_m + self.femur_m * np.cos(a) + self.tibia_m * np.cos(b)
        z = self.femur_m * np.sin(a) + self.tibia_m * np.sin(b)
        yaw = self.mount_yaw_rad + q[:, 0]
        return self.mount_m + np.stack([rho * np.cos(yaw), rho * np.sin(yaw), z], axis=1)

    def inverse(self, feet: np.ndarray) -> np.ndarray:
        """Joint angles (18,) placing the feet (6, 3) in the torso frame, knee up.

        Unreachable targets are pulled onto the workspace boundary (the leg stretches
        towards them) rather than producing NaN.
        """
        d = np.asarray(feet, dtype=float) - self.mount_m
        coxa = _wrap(np.arctan2(d[:, 1], d[:, 0]) - self.mount_yaw_rad)
        rho = np.hypot(d[:, 0], d[:, 1]) - self.coxa_m
        z = d[:, 2]
        l2, l3 = self.femur_m, self.tibia_m
        dist2 = np.clip(rho**2 + z**2, (l3 - l2) ** 2 * 1.0001, (l2 + l3) ** 2 * 0.9999)
        cos_knee = (dist2 - l2**2 - l3**2) / (2.0 * l2 * l3)
        knee = -np.arccos(np.clip(cos_knee, -1.0, 1.0))
        femur = np.arctan2(z, rho) - np.arctan2(l3 * np.sin(knee), l2 + l3 * np.cos(knee))
        return np.stack([coxa, femur, knee], axis=1).reshape(18)

    def radial_stance(self, radius_m: float, height_m: float) -> np.ndarray:
        """Feet (6, 3) at ``radius_m`` from each coxa axis along the mount direction,
        ``height_m`` below the torso origin."""
        dirs = np.stack([np.cos(self.mount_yaw_rad), np.sin(self.mount_yaw_rad)], axis=1)
        xy = self.mount_m[:, :2] + radius_m * dirs
        return np.column_stack([xy, np.full(6, -height_m)])


def _wrap(angle: np.ndarray) -> np.ndarray:
    return (angle + np.pi) % (2.0 * np.pi) - np.pi
