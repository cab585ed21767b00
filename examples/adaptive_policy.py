"""Scripted baseline: the adaptive gait as a policy of HexapodTerrain-v0 (joint actions).

    python examples/adaptive_policy.py --terrain blocks --difficulty 0.5 --seconds 20

The policy (``sim.envs.policies.AdaptiveGaitPolicy``) sees only the env's observation
(servo registers, loads, IMU, torso velocity, power): it integrates the velocity for the
base position the gait's heading control needs, takes the heading from the IMU, runs
``sim.gait.AdaptiveGait`` and maps its servo goals onto the action box.
"""

from __future__ import annotations

import argparse

import sim  # noqa: F401  first: it pins numpy's arithmetic (BLAS kernels, SIMD loops) before numpy loads
import gymnasium as gym

import sim.envs  # noqa: F401  registers HexapodTerrain-v0
from sim.envs.policies import AdaptiveGaitPolicy, rollout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terrain", default="blocks")
    parser.add_argument("--difficulty", type=float, default=1.0)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = gym.make("HexapodTerrain-v0", terrains=(args.terrain,), difficulty=args.difficulty,
                   max_episode_steps=100_000)
    result = rollout(env, AdaptiveGaitPolicy(env), args.seconds, args.seed)
    print(f"adaptive gait on {args.terrain} (difficulty {args.difficulty}): {result['distance_m']:.2f} m in "
          f"{args.seconds:.0f} s, {result['energy_j']:.0f} J, CoT {result['cot']:.1f}, fell: {result['fell']}")
    env.close()


if __name__ == "__main__":
    main()
