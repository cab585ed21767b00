"""``cotbench reproduce``: the thesis' dataset and its five scenarios."""

from __future__ import annotations

import argparse
import sys

from cotbench.cli.arguments import out_folder
from cotbench.cli.common import chosen_replicates, long_run_arguments, scheduler_of
from cotbench.executors import TaskTimeout


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="generate the thesis dataset and run all five scenarios")
    p.add_argument("--out", type=out_folder, required=True, help="results folder: dataset, scenarios, REPORT.md")
    p.add_argument("--quick", action="store_true", help="a small dataset and grid (minutes)")
    long_run_arguments(p, "reproduce", "OUT/dataset", "one episode, one part's pairs or one cell")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.experiments.reproduce import reproduce

    try:
        report = reproduce(args.out, quick=args.quick, workers=args.workers, progress=sys.stderr.isatty(),
                           scheduler=scheduler_of(args), overwrite=args.overwrite, seeds=chosen_replicates(args),
                           task_timeout_s=args.task_timeout)
    except (ValueError, OSError, RuntimeError, TaskTimeout) as exc:
        parser.error(str(exc))
    print(report)
    return 0
