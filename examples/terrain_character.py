"""The track's character: every terrain type x several seeds, adaptive gait, 3 m each.

    python examples/terrain_character.py --seeds 5 --workers 2

Prints a Markdown table: success rate, median CoT (median over runs of each run's
median), CoT inter-quartile range (median over runs), mean speed, mean power.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def _one(job: tuple[str, int, float]) -> dict:
    from cotbench.summary import walk_summary
    from sim.episode import WalkConfig, walk

    terrain, seed, length = job
    return walk_summary(walk(WalkConfig(terrain=terrain, distance_m=length, seed=seed)))


def main() -> None:
    from sim.terrain import TERRAIN_TYPES

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--length", type=float, default=3.0, help="segment length, m")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--json", help="also write every run's summary to this file")
    args = parser.parse_args()
    jobs = [(t, s, args.length) for t in TERRAIN_TYPES for s in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        runs = list(pool.map(_one, jobs))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(runs, f, indent=1)
    print("| terrain | success | median CoT | CoT IQR | mean speed (m/s) | mean power (W) |")
    print("|---|---|---|---|---|---|")
    for t in TERRAIN_TYPES:
        rs = [r for r in runs if r["terrain"] == t]
        ok = np.mean([r["status"] == "ok" for r in rs])
        med = np.median([r["cot_median"] for r in rs])
        iqr = np.median([r["cot_iqr"] for r in rs])
        speed = np.mean([r["mean_speed_mps"] for r in rs])
        power = np.mean([r["mean_power_w"] for r in rs])
        print(f"| {t} | {ok:.0%} ({sum(r['status'] == 'ok' for r in rs)}/{len(rs)}) | {med:.1f} | {iqr:.1f} | "
              f"{speed:.4f} | {power:.1f} |")


if __name__ == "__main__":
    main()
