"""Which ground parameters decide what each terrain costs: a Morris screening study.

    pip install -e ".[sensitivity]"
    python examples/ground_sensitivity.py --out datasets/out/sensitivity --trajectories 6 --seeds 2

Every uncertain parameter of ``sim.terrain.materials`` (22: the fabric's, the turf's, PVC
and wood friction) moves over its search range (``sim/terrain/README.md``) along SALib's
Morris trajectories (``--levels`` grid levels). At every point each terrain is walked
(adaptive gait, ``--length`` m from the start pad) with the same ``--seeds`` seeds
(common random numbers: the same terrain draws' quantiles and the same start), and a
terrain is walked again only where a parameter that acts on it moved
(``sim.terrain.materials.acts_on``). The outputs are the terrain ratios of the thesis'
ordering on the three CoT statistics (energy per metre, peaks, median; each the mean
over seeds) and the speed on fabric over flat; the default ground is walked alike, so
the ratios' baseline at this length stands beside the 3 m table's. Each walk's summary
is appended to ``walks.jsonl`` in ``--out`` (a rerun walks only what is missing); the
study's mu* and sigma per parameter and ratio go to ``morris.json``, a Markdown table
to stdout, and ``--figure`` draws mu* against sigma. Walks decorrelate once their ground
differs (a walk's round-off is chaotic), so each ratio also gets the mu* that noise
alone would give, from its walks' spread over seeds: a parameter below it is not
told apart from chance.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import sim  # noqa: F401  first: it pins numpy's arithmetic (BLAS kernels, SIMD loops) before numpy loads
import numpy as np



def main() -> None:
    from SALib.analyze import morris as analyze
    from SALib.sample import morris as sample
    from tqdm import tqdm

    from cotbench.experiments.calibration import STATISTICS, WalkCache, acting, mean_statistics, walk_job, walk_key
    from cotbench.experiments.sensitivity import RATIOS, figure, markdown
    from sim.terrain import TERRAIN_TYPES
    from sim.terrain.materials import GROUND_PARAMETERS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for walks.jsonl and morris.json")
    parser.add_argument("--trajectories", type=int, default=6)
    parser.add_argument("--levels", type=int, default=4)
    parser.add_argument("--seeds", type=int, default=2, help="walks per terrain and point (seeds 0..n-1)")
    parser.add_argument("--length", type=float, default=0.6, help="walk distance from the start pad, m")
    parser.add_argument("--sample-seed", type=int, default=0, help="the trajectories' seed")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--figure", help="draw mu* against sigma per ratio to this PNG")
    args = parser.parse_args()

    names = [p.name for p in GROUND_PARAMETERS]
    problem = {"num_vars": len(names), "names": names, "bounds": [[p.low, p.high] for p in GROUND_PARAMETERS]}
    points = sample.sample(problem, args.trajectories, num_levels=args.levels, seed=args.sample_seed)
    acts = acting(TERRAIN_TYPES, names)

    def jobs(point: dict[str, float]) -> dict[str, list[tuple]]:
        """Per terrain, its walks at ``point`` (the values rounded: a rerun keys them alike)."""
        return {t: [walk_job(t, s, args.length, {n: round(float(point[n]), 12) for n in acts[t]})
                    for s in range(args.seeds)] for t in TERRAIN_TYPES}

    defaults = {p.name: p.default for p in GROUND_PARAMETERS}
    rows = [dict(zip(names, x)) for x in points]
    wanted = {walk_key(j): j for r in [defaults, *rows] for runs in jobs(r).values() for j in runs}
    cache = WalkCache(Path(args.out) / "walks.jsonl")
    todo = [j for k, j in wanted.items() if k not in cache.done]
    print(f"{len(points)} points, {len(wanted)} distinct walks, {len(todo)} to walk", flush=True)
    with tqdm(total=len(todo), desc="walks") as bar:
        cache.run(todo, args.workers, progress=bar.update)
    means = [mean_statistics(cache, jobs(r)) for r in rows]
    baseline = mean_statistics(cache, jobs(defaults))

    def spread(top: str, bottom: str, figure: str) -> float:
        """The ratio's standard error from its walks' spread over seeds (mean over points)."""
        def per_seed(point: dict[str, float]) -> list[float]:
            pairs = zip(*(jobs(point)[t] for t in (top, bottom)))
            return [np.nan if cache[a][figure] is None or cache[b][figure] is None
                    else cache[a][figure] / cache[b][figure] for a, b in pairs]
        return float(np.nanmean([np.nanstd(per_seed(r), ddof=1) for r in rows]) / np.sqrt(args.seeds))

    outputs = [(a, b, f) for a, b in RATIOS for f in STATISTICS.values()] + [("black", "flat", "mean_speed_m_s")]
    delta = args.levels / (2.0 * (args.levels - 1))  # a Morris step, in units of the range
    results = {}
    for a, b, f in outputs:
        y = np.array([m[a][f] / m[b][f] for m in means])
        found = analyze.analyze(problem, points, y, num_levels=args.levels, seed=args.sample_seed)
        # walks decorrelate under common random numbers once the ground differs (round-off is chaotic): an
        # elementary effect of noise alone is (e1 - e2) / delta, whose mean |.| is 2 se / (delta sqrt(pi))
        floor = 2.0 * spread(a, b, f) / (delta * np.sqrt(np.pi)) if args.seeds > 1 else float("nan")
        results[f"{a}/{b} {f}"] = {"baseline": baseline[a][f] / baseline[b][f], "mean": float(np.mean(y)),
                                   "noise_floor": floor,
                                   "mu_star": [float(v) for v in found["mu_star"]],
                                   "mu_star_conf": [float(v) for v in found["mu_star_conf"]],
                                   "sigma": [float(v) for v in found["sigma"]], "mu": [float(v) for v in found["mu"]]}
    walls = [cache.done[k]["wall_time_s"] for k in wanted]
    failed = sum(cache.done[k]["status"] != "ok" for k in wanted)
    study = {"kind": "morris", "parameters": names, "trajectories": args.trajectories, "levels": args.levels,
             "seeds": args.seeds,
             "length_m": args.length, "sample_seed": args.sample_seed, "walks": len(wanted), "walks_not_ok": failed,
             "walk_wall_s": float(np.sum(walls)), "ratios": results}
    (Path(args.out) / "morris.json").write_text(json.dumps(study, indent=1) + "\n")
    print(f"{len(wanted)} walks ({failed} not ok), {np.sum(walls) / 60:.1f} min of walking\n")
    print(markdown(study))
    if args.figure:
        figure(study, args.figure)


if __name__ == "__main__":
    main()
