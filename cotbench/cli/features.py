"""``cotbench features``: an episode's terrain descriptors as CSV."""

from __future__ import annotations

import argparse
from pathlib import Path

from cotbench.cli.arguments import integer, out_file
from cotbench.cli.common import SEED


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("features", help="terrain descriptors of an episode (CSV)")
    p.add_argument("episode", help="episode folder of a dataset")
    p.add_argument("--features", nargs="+", required=True, help='feature names, e.g. "Lab-M Ori" Wave')
    p.add_argument("--samples", type=integer(1, 10_000), default=30, help="points of interest per step (default: 30)")
    p.add_argument("--seed", type=SEED, default=0, help="sampling seed (default: 0)")
    p.add_argument("--out", type=out_file(".csv"), required=True, help="output CSV")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    import csv

    from cotbench.perception import features
    from cotbench.perception.descriptors import episode_descriptors

    try:
        dims = {n: features.feature_set(n).dim for n in args.features}
    except ValueError as exc:
        parser.error(str(exc))
    out = Path(args.out)
    tmp = out.with_name(f".{out.name}.partial")
    rows = 0
    try:
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["t", "frame", "x_m", "y_m", "z_m",
                             *(f"{n}[{i}]" for n, d in dims.items() for i in range(d))])
            for step in episode_descriptors(args.episode, args.features, seed=args.seed, samples=args.samples):
                for k, seen in enumerate(step.points_m):
                    values = [v for n in dims for v in step.values[n][k]]
                    writer.writerow([f"{step.time_s:.6f}", step.frame, *(f"{c:.5f}" for c in seen),
                                     *(f"{v:.6g}" for v in values)])
                    rows += 1
    except (ValueError, OSError) as exc:  # DatasetError, aerial image features, unwritable
        tmp.unlink(missing_ok=True)
        parser.error(str(exc))
    tmp.rename(out)
    print(f"{out}: {rows} descriptors")
    return 0
