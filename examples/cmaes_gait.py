"""CMA-ES baseline: tune the adaptive and the tripod gait for a low CoT on blocks.

    pip install -e ".[baselines]"      # the cma package
    python examples/cmaes_gait.py --difficulty 0.5 --generations 8 --workers 2

Each candidate is scored by its mean episode CoT (``info["episode_cot"]``: battery
energy / (m g distance)) over ``--train-seeds`` seeded HexapodTerrain-v0 episodes of
``--seconds`` on blocks at ``--difficulty`` (an episode that falls scores 1000). The
adaptive gait runs as a scripted policy through the joint actions
(``sim.envs.policies.AdaptiveGaitPolicy``) with its timing and geometry parameters searched; the
tripod through the env's gait action (stride, swing height, period). The default and the
tuned gait are then compared on held-out seeds; the table is printed as Markdown.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np

FELL_COT = 1000.0
# the adaptive gait's searched parameters and their box (AdaptiveParams fields)
ADAPTIVE_BOX = {"stride_m": (0.05, 0.12), "lift_m": (0.03, 0.08), "lift_s": (0.06, 0.2),
                "transfer_s": (0.1, 0.3), "lower_speed_m_s": (0.08, 0.3), "settle_s": (0.1, 0.3)}


def _adaptive_params(x: np.ndarray):
    from sim.gait import AdaptiveParams

    values = {k: lo + (v + 1.0) / 2.0 * (hi - lo) for (k, (lo, hi)), v in zip(ADAPTIVE_BOX.items(), x)}
    return replace(AdaptiveParams(), **values)


def _default_x(gait: str) -> np.ndarray:
    if gait == "tripod":
        from sim.envs.policies import TRIPOD_ACTION

        return TRIPOD_ACTION.astype(float)
    from sim.gait import AdaptiveParams

    p = AdaptiveParams()
    return np.array([2.0 * (getattr(p, k) - lo) / (hi - lo) - 1.0 for k, (lo, hi) in ADAPTIVE_BOX.items()])


def episode_cot(job: tuple[str, tuple[float, ...], int, float, float]) -> float:
    """CoT of one seeded episode of gait ``gait`` with parameters ``x`` (in [-1, 1])."""
    import gymnasium as gym

    import sim.envs  # noqa: F401  registers HexapodTerrain-v0
    from sim.envs.policies import AdaptiveGaitPolicy, rollout

    gait, x, seed, seconds, difficulty = job
    x = np.clip(np.asarray(x), -1.0, 1.0)
    kwargs = {"action_type": "gait"} if gait == "tripod" else {}
    env = gym.make("HexapodTerrain-v0", terrains=("blocks",), difficulty=difficulty, max_episode_steps=100_000,
                   **kwargs)
    action = x.astype(np.float32)
    policy = (lambda obs: action) if gait == "tripod" else AdaptiveGaitPolicy(env, _adaptive_params(x))
    result = rollout(env, policy, seconds, seed)
    env.close()
    return FELL_COT if result["fell"] else min(result["cot"], FELL_COT)


def mean_cot(pool: ProcessPoolExecutor, gait: str, xs: list[np.ndarray], seeds: list[int], seconds: float,
             difficulty: float) -> list[float]:
    jobs = [(gait, tuple(map(float, x)), s, seconds, difficulty) for x in xs for s in seeds]
    cots = np.array(list(pool.map(episode_cot, jobs))).reshape(len(xs), len(seeds))
    return cots.mean(axis=1).tolist()


def tune(pool, gait: str, args) -> tuple[np.ndarray, float]:
    import cma

    es = cma.CMAEvolutionStrategy(_default_x(gait), args.sigma,
                                  {"bounds": [-1.0, 1.0], "popsize": args.popsize, "seed": args.seed + 1,
                                   "maxiter": args.generations, "verbose": -9})
    train = list(range(args.train_seeds))
    while not es.stop():
        xs = es.ask()
        es.tell(xs, mean_cot(pool, gait, xs, train, args.seconds, args.difficulty))
        print(f"  {gait} generation {es.countiter}: best CoT {es.result.fbest:.1f}", flush=True)
    return np.asarray(es.result.xbest), float(es.result.fbest)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--difficulty", type=float, default=0.5)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--generations", type=int, default=8)
    parser.add_argument("--popsize", type=int, default=8)
    parser.add_argument("--sigma", type=float, default=0.3, help="initial step, in the [-1, 1] box")
    parser.add_argument("--train-seeds", type=int, default=2)
    parser.add_argument("--test-seeds", type=int, default=5, help="held-out seeds, from 1000 on")
    parser.add_argument("--gaits", nargs="+", default=["adaptive", "tripod"], choices=["adaptive", "tripod"])
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    test = list(range(1000, 1000 + args.test_seeds))
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for gait in args.gaits:
            best_x, _ = tune(pool, gait, args)
            default_x = _default_x(gait)
            default, tuned = mean_cot(pool, gait, [default_x, best_x], test, args.seconds, args.difficulty)
            rows.append((gait, default, tuned, np.round(np.clip(best_x, -1, 1), 2)))
    print(f"\nblocks at difficulty {args.difficulty}, {args.seconds:.0f} s episodes, held-out seeds "
          f"{test[0]}-{test[-1]}: mean episode CoT\n")
    print("| gait | default | CMA-ES tuned | tuned parameters (in [-1, 1]) |\n|---|---|---|---|")
    for gait, default, tuned, x in rows:
        names = list(ADAPTIVE_BOX) if gait == "adaptive" else ["stride", "lift", "period"]
        print(f"| {gait} | {default:.1f} | {tuned:.1f} | " + ", ".join(f"{n} {v}" for n, v in zip(names, x)) + " |")


if __name__ == "__main__":
    main()
