"""CMA-ES baseline: tune the adaptive and the tripod gait for a low CoT on blocks.

    pip install -e ".[baselines]"      # the cma package
    python examples/cmaes_gait.py --difficulty 0.5 --generations 8 --workers 2

Each candidate is scored by its mean episode CoT (``info["episode_cot"]``: battery
energy / (m g distance)) over ``--train-seeds`` seeded HexapodTerrain-v0 episodes of
``--seconds`` on blocks at ``--difficulty`` (an episode that falls scores 1000). The
adaptive gait runs as a scripted policy through the joint actions
(``sim.envs.policies.AdaptiveGaitPolicy``) with its timing and geometry parameters searched; the
tripod through the env's gait action (stride, swing height, period). The search runs once
per optimiser seed (``--optimiser-seeds``, 10 by default); every tuned gait and the
default are scored on the same held-out seeds. The table gives the held-out CoT's
interquartile mean over the optimiser seeds with a 95 % stratified bootstrap interval
(the held-out seeds are the strata; Agarwal et al., NeurIPS 2021, with numpy and scipy),
the probability that a tuned gait improves on the default (per held-out seed, over the
optimiser seeds), and what makes the CoT: the speed, the power and the falls.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import sim  # noqa: F401  first: it pins numpy's arithmetic (BLAS kernels, SIMD loops) before numpy loads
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


def episode(job: tuple[str, tuple[float, ...], int, float, float]) -> dict[str, float]:
    """One seeded episode of gait ``gait`` with parameters ``x`` (in [-1, 1]): its CoT (a
    fall scores ``FELL_COT``), speed (m/s), mean power (W) and whether it fell."""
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
    return {"cot": FELL_COT if result["fell"] else min(result["cot"], FELL_COT), "fell": float(result["fell"]),
            "speed_m_s": result["distance_m"] / result["time_s"], "power_w": result["energy_j"] / result["time_s"]}


def episodes(pool: ProcessPoolExecutor, gait: str, xs: list[np.ndarray], seeds: list[int], seconds: float,
             difficulty: float) -> dict[str, np.ndarray]:
    """Every candidate on every seed: each figure as (candidates, seeds)."""
    jobs = [(gait, tuple(map(float, x)), s, seconds, difficulty) for x in xs for s in seeds]
    results = list(pool.map(episode, jobs))
    return {k: np.array([r[k] for r in results]).reshape(len(xs), len(seeds)) for k in results[0]}


def tune(pool, gait: str, args, optimiser_seed: int) -> np.ndarray:
    import cma

    es = cma.CMAEvolutionStrategy(_default_x(gait), args.sigma,
                                  {"bounds": [-1.0, 1.0], "popsize": args.popsize, "seed": optimiser_seed + 1,
                                   "maxiter": args.generations, "verbose": -9})
    train = list(range(args.train_seeds))
    while not es.stop():
        xs = es.ask()
        es.tell(xs, episodes(pool, gait, xs, train, args.seconds, args.difficulty)["cot"].mean(axis=1).tolist())
        print(f"  {gait}, optimiser seed {optimiser_seed}, generation {es.countiter}: best CoT {es.result.fbest:.1f}",
              flush=True)
    return np.asarray(es.result.xbest)


def summary(tuned: np.ndarray, default: np.ndarray) -> dict[str, float]:
    """The tuned gaits' held-out CoT (optimiser seeds x held-out seeds) against the
    default's (held-out seeds): IQM with a stratified bootstrap interval, and the
    probability of improvement (ties count half) with a bootstrap interval."""
    from cotbench.experiments import statistics

    strata = [tuned[:, j] for j in range(tuned.shape[1])]

    def improvement(values: np.ndarray) -> float:
        runs = values.reshape(tuned.shape[1], -1).T  # back to optimiser seeds x held-out seeds
        return float(np.mean((runs < default) + 0.5 * (runs == default)))

    return {"iqm": statistics.interquartile_mean(tuned.ravel()),
            "iqm_ci": statistics.stratified_bootstrap(strata, statistics.interquartile_mean, seed=0),
            "p_improve": improvement(np.concatenate(strata)),
            "p_improve_ci": statistics.stratified_bootstrap(strata, improvement, seed=0)}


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
    parser.add_argument("--optimiser-seeds", type=int, default=10, help="searches, seeds 0 .. N-1")
    args = parser.parse_args()
    test = list(range(1000, 1000 + args.test_seeds))
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for gait in args.gaits:
            best = [tune(pool, gait, args, s) for s in range(args.optimiser_seeds)]
            held_out = episodes(pool, gait, [_default_x(gait), *best], test, args.seconds, args.difficulty)
            rows.append((gait, held_out, summary(held_out["cot"][1:], held_out["cot"][0])))
    print(f"\nblocks at difficulty {args.difficulty}, {args.seconds:.0f} s episodes, held-out seeds "
          f"{test[0]}-{test[-1]}, {args.optimiser_seeds} optimiser seeds: episode CoT\n")
    print("| gait | default: mean CoT | tuned: IQM CoT [95 % stratified bootstrap] | P(tuned < default) "
          "| speed m/s (default / tuned) | power W (default / tuned) | falls (default / tuned) |\n"
          "|---|---|---|---|---|---|---|")
    for gait, held_out, s in rows:
        def pair(key: str, digits: int) -> str:
            return f"{held_out[key][0].mean():.{digits}f} / {held_out[key][1:].mean():.{digits}f}"

        falls = f"{held_out['fell'][0].mean():.0%} / {held_out['fell'][1:].mean():.0%}"
        print(f"| {gait} | {held_out['cot'][0].mean():.1f} | {s['iqm']:.1f} [{s['iqm_ci'][0]:.1f}, "
              f"{s['iqm_ci'][1]:.1f}] | {s['p_improve']:.2f} [{s['p_improve_ci'][0]:.2f}, {s['p_improve_ci'][1]:.2f}] "
              f"| {pair('speed_m_s', 4)} | {pair('power_w', 1)} | {falls} |")


if __name__ == "__main__":
    main()
