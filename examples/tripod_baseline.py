"""Scripted baseline: the built-in tripod gait through HexapodTerrain-v0's gait action.

    python examples/tripod_baseline.py --terrain flat --seconds 20
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import sim  # noqa: F401  registers HexapodTerrain-v0
from sim.envs.core import G_M_S2

DEFAULT_ACTION = np.array([0.5, 0.0, -0.5], np.float32)  # stride 0.06 m, lift 0.0375 m, period 1.0 s


def rollout(env: gym.Env, action: np.ndarray, seconds: float, seed: int) -> dict[str, float]:
    """Hold one gait action; return distance (m), energy (J), CoT and whether it fell."""
    env.reset(seed=seed)
    task = env.unwrapped.task
    x0, energy, fell = float(task.robot.torso_position_m[0]), 0.0, False
    for _ in range(int(seconds / task.control_dt_s)):
        _, _, terminated, truncated, info = env.step(action)
        energy += info["power_w"] * task.control_dt_s
        if terminated or truncated:
            fell = terminated
            break
    distance = float(task.robot.torso_position_m[0]) - x0
    cot = energy / (task.robot.mass_kg * G_M_S2 * distance) if distance > 0.01 else float("inf")
    return {"distance_m": distance, "energy_j": energy, "cot": cot, "fell": fell}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terrain", default="flat")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = gym.make("HexapodTerrain-v0", terrains=(args.terrain,), action_type="gait", max_episode_steps=100_000)
    result = rollout(env, DEFAULT_ACTION, args.seconds, args.seed)
    print(f"tripod on {args.terrain}: {result['distance_m']:.2f} m in {args.seconds:.0f} s, "
          f"{result['energy_j']:.0f} J, CoT {result['cot']:.1f}, fell: {result['fell']}")
    env.close()


if __name__ == "__main__":
    main()
