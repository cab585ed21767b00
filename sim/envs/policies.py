"""Scripted policies for ``HexapodTerrain-v0``, and a seeded rollout that scores them.

- :class:`AdaptiveGaitPolicy`: the adaptive gait through the joint actions, from the
  env's observation alone (it integrates the torso velocity for the base position its
  heading control needs and takes the heading from the IMU);
- :data:`TRIPOD_ACTION`: the built-in tripod's default parameters as a gait action.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from sim.gait import AdaptiveGait, AdaptiveParams, euler_zyx
from sim.kinematics import LegGeometry
from sim.proprioception import Proprioception
from sim.robot import N_JOINTS

TRIPOD_ACTION = np.array([0.5, 0.0, -0.5], np.float32)  # stride 0.08 m, lift 0.0375 m, period 0.95 s (GAIT_RANGES)


class AdaptiveGaitPolicy:
    """Observation (the env's 47-vector) -> joint action in [-1, 1], through the adaptive gait."""

    def __init__(self, env: gym.Env, params: AdaptiveParams = AdaptiveParams()) -> None:
        self.task, self.params = env.unwrapped.task, params

    def reset(self) -> None:
        """After each ``env.reset``: the episode's scene and joint ranges."""
        model = self.task.robot.model
        self.control_dt_s = self.task.control_dt_s
        self.gait = AdaptiveGait(LegGeometry.from_model(model), self.params)
        self.lo, self.hi = model.jnt_range[1:].T
        self.base_xy_m = np.zeros(2)
        self.time_s = 0.0

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        n = N_JOINTS
        joints, loads, quat, gyro, velocity = obs[:n], obs[n:2 * n], obs[2 * n:2 * n + 4], obs[2 * n + 4:2 * n + 7], \
            obs[2 * n + 7:2 * n + 10]
        self.base_xy_m = self.base_xy_m + velocity[:2] * self.control_dt_s
        _, _, yaw = euler_zyx(quat)
        sensed = Proprioception(self.time_s, joints, loads, quat, gyro, self.base_xy_m, yaw)
        self.time_s += self.control_dt_s
        goals = self.gait.step(sensed, self.control_dt_s)
        return np.clip(2.0 * (goals - self.lo) / (self.hi - self.lo) - 1.0, -1.0, 1.0).astype(np.float32)


def rollout(env: gym.Env, policy, seconds: float, seed: int) -> dict[str, float]:
    """One seeded episode of ``policy`` (obs -> action; ``reset()`` if it has one): the
    episode's distance (m), energy (J), duration (s), CoT and whether it fell."""
    obs, _ = env.reset(seed=seed)
    if hasattr(policy, "reset"):
        policy.reset()
    info, fell, steps = {}, False, 0
    for steps in range(1, int(seconds / env.unwrapped.task.control_dt_s) + 1):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            fell = terminated
            break
    cot = info["episode_cot"] if info["episode_distance_m"] > 0.01 else float("inf")
    return {"distance_m": info["episode_distance_m"], "energy_j": info["episode_energy_j"],
            "time_s": steps * env.unwrapped.task.control_dt_s, "cot": cot, "fell": fell}
