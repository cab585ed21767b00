"""Scripted baseline: the built-in tripod gait through HexapodTerrain-v0's gait action.

    python examples/tripod_baseline.py --terrain flat --seconds 20
"""

from __future__ import annotations

import argparse

import sim  # noqa: F401  first: it pins numpy's arithmetic (BLAS kernels, SIMD loops) before numpy loads
import gymnasium as gym

import sim.envs  # noqa: F401  registers HexapodTerrain-v0
from sim.envs.policies import TRIPOD_ACTION, rollout


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terrain", default="flat")
    parser.add_argument("--difficulty", type=float, default=1.0)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = gym.make("HexapodTerrain-v0", terrains=(args.terrain,), difficulty=args.difficulty, action_type="gait",
                   max_episode_steps=100_000)
    result = rollout(env, lambda obs: TRIPOD_ACTION, args.seconds, args.seed)
    print(f"tripod on {args.terrain}: {result['distance_m']:.2f} m in {args.seconds:.0f} s, "
          f"{result['energy_j']:.0f} J, CoT {result['cot']:.1f}, fell: {result['fell']}")
    env.close()


if __name__ == "__main__":
    main()
