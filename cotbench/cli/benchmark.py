"""``cotbench benchmark``: a learner x feature grid on one scenario (replicates too)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cotbench.cli.arguments import out_folder
from cotbench.cli.common import (SEED, chosen_replicates, replicate_arguments, scheduler_of, task_timeout_argument,
                                 where_arguments)
from cotbench.locks import FolderBusy


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("benchmark", help="learner x feature grid on one scenario")
    p.add_argument("dataset", help="dataset folder")
    p.add_argument("--scenario", required=True, help="walk-to-flight, walk-to-walk, flight-to-flight, "
                   "exploration-walk or exploration-flight")
    p.add_argument("--learners", nargs="+", help="learners (default: igmn hoeffding svr tree mean): built-in names, "
                   "import paths package.module:attr or entry points (cotbench.learners), each with optional "
                   "parameters, e.g. 'igmn(delta=0.7)' 'mypkg.knn:KNN(n_neighbors=7)'")
    p.add_argument("--features", nargs="+", help='features (default: the thesis grid): names, import paths or entry '
                   'points (cotbench.features), combined with spaces, e.g. "Lab-M Ori" "Lab-M mypkg.rough:Roughness"')
    where_arguments(p)
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--in-sample", action="store_true", help="allow learning and inferring on the same walk "
                   "(a dataset with one walk per terrain); results are marked in-sample")
    task_timeout_argument(p, "one part's pairs or one cell")
    p.add_argument("--out", type=out_folder, required=True, help="results folder (re-run to resume)")
    replicate_arguments(p, "benchmark (DATASET/seed-<s>, made by generate --replicates)")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.experiments.benchmark import run_benchmark
    from cotbench.executors import ClusterError, TaskTimeout

    try:
        chosen = chosen_replicates(args)
        if chosen is not None:
            return _replicated(args, chosen)
        cells = run_benchmark(args.dataset, args.scenario, args.out, learners=args.learners,
                              feature_names=args.features, workers=args.workers, seed=args.seed,
                              progress=sys.stderr.isatty(), scheduler=scheduler_of(args), in_sample=args.in_sample,
                              task_timeout_s=args.task_timeout)
    except (ValueError, OSError, ClusterError, FolderBusy, TaskTimeout) as exc:  # bad data, no cluster, a hang
        parser.error(str(exc))
    best = min(cells, key=lambda c: c["mean_abs_error"])  # every cell scores all its inference pairs
    print(f"{args.out}: {len(cells)} cells; best {best['learner']} with {best['feature']}: "
          f"mean absolute error {best['mean_abs_error']:.3f}")
    return 0


def _replicated(args: argparse.Namespace, chosen: tuple[int, ...]) -> int:
    """``benchmark --replicates``: replicate ``s`` of the dataset (``DATASET/seed-<s>``)
    with seed ``s`` into ``OUT/seed-<s>``, all in one pool, then the verdicts."""
    from cotbench.experiments import replicates
    from cotbench.experiments.benchmark import plan_grid, run_grids
    from cotbench.experiments.verdicts import write_verdicts

    if args.seed:
        raise ValueError("--seed and --replicates/--seeds: a replicate's seed is its dataset's (give one of them)")
    out = Path(args.out)
    grids = [(plan_grid(replicates.folder(args.dataset, s), args.scenario, out / "cache", args.learners,
                        args.features, s, args.in_sample), replicates.folder(out, s)) for s in chosen]
    run_grids(grids, args.workers, sys.stderr.isatty(), scheduler_of(args), args.task_timeout)
    print(write_verdicts(out))
    return 0
