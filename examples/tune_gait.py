"""Random search over the tripod gait's parameters for a lower CoT on a terrain.

    python examples/tune_gait.py --terrain blocks --candidates 16

Each candidate (stride, swing height, period as HexapodTerrain-v0 gait actions) is
scored by its CoT = energy / (m g distance) over a few seeded rollouts; the default
tripod is scored on the same terrains first.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import sim  # noqa: F401
from examples.tripod_baseline import DEFAULT_ACTION, rollout


def score(env: gym.Env, action: np.ndarray, seconds: float, seeds: list[int]) -> float:
    runs = [rollout(env, action, seconds, s) for s in seeds]
    return float(np.mean([np.inf if r["fell"] else r["cot"] for r in runs]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--terrain", default="blocks")
    parser.add_argument("--candidates", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=15.0)
    parser.add_argument("--episodes", type=int, default=2, help="seeded rollouts per candidate")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    seeds = list(range(args.episodes))
    env = gym.make("HexapodTerrain-v0", terrains=(args.terrain,), action_type="gait", max_episode_steps=100_000)
    best_action, best = DEFAULT_ACTION, score(env, DEFAULT_ACTION, args.seconds, seeds)
    print(f"default tripod {np.round(DEFAULT_ACTION, 2)}: CoT {best:.1f}")
    for k in range(args.candidates):
        # half the candidates explore the whole box, half refine around the best so far
        action = rng.uniform(-1, 1, 3) if k % 2 == 0 else np.clip(best_action + rng.normal(0, 0.25, 3), -1, 1)
        cot = score(env, action.astype(np.float32), args.seconds, seeds)
        if cot < best:
            best_action, best = action.astype(np.float32), cot
        print(f"candidate {k:2d} {np.round(action, 2)}: CoT {cot:.1f}   best {best:.1f}")
    print(f"tuned: action {np.round(best_action, 2)}, CoT {best:.1f}")
    env.close()


if __name__ == "__main__":
    main()
