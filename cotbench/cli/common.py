"""What the commands share: the one-line parser, the options of long runs (local
workers, Dask, replicates) and the printing of a summary."""

from __future__ import annotations

import argparse
import json
from typing import Any, NoReturn

from cotbench import executors
from cotbench.cli.arguments import integer, real, seeds
from cotbench.executors import SCHEDULER_TIMEOUT_S, Scheduler
from cotbench.experiments import replicates
from sim import limits

SEED = integer(*limits.SEED)
WORKERS = integer(*executors.WORKERS)
TASK_TIMEOUT_S = (0.0, 7 * 24 * 3600.0)  # (exclusive, inclusive): up to a week, s


class Parser(argparse.ArgumentParser):
    """argparse, but an error is one line (no usage dump) and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def print_result(result: dict[str, Any], as_json: bool) -> None:
    if as_json:
        from cotbench.experiments.statistics import json_ready

        print(json.dumps(json_ready(result), allow_nan=False))
        return
    for key, value in result.items():
        if isinstance(value, dict):
            print(f"{key}:")
            for k, v in value.items():
                print(f"  {k:<28} {v}")
        else:
            print(f"{key:<30} {value}")


def where_arguments(p: argparse.ArgumentParser) -> None:
    """Where a long run works: local processes, or a Dask cluster."""
    p.add_argument("--workers", type=WORKERS, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (needs the [dask] extra)")
    p.add_argument("--scheduler-timeout", type=real(*executors.SCHEDULER_TIMEOUT_RANGE_S),
                   default=SCHEDULER_TIMEOUT_S,
                   help=f"seconds to wait for a Dask worker to join (default: {SCHEDULER_TIMEOUT_S:g})")


def long_run_arguments(p: argparse.ArgumentParser, what: str, dataset: str, task: str) -> None:
    """What a run that generates a dataset takes: where it works, how long one ``task``
    may run, its replicates, and whether it replaces another dataset's episodes found in
    ``dataset``."""
    p.add_argument("--overwrite", action="store_true",
                   help=f"replace the episodes of another dataset found in {dataset} (default: refuse)")
    where_arguments(p)
    task_timeout_argument(p, task)
    replicate_arguments(p, what)


def task_timeout_argument(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--task-timeout", type=real(*TASK_TIMEOUT_S, low_open=True), metavar="S",
                   help=f"end the run when {what} runs longer than S seconds, naming it (a plug-in that never "
                        "returns; on the local workers or a Dask cluster)")


def replicate_arguments(p: argparse.ArgumentParser, what: str) -> None:
    """Replicates: the recipe again under other dataset seeds, each in OUT/seed-<s>."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--replicates", type=integer(*replicates.REPLICATES), metavar="N",
                       help=f"{what} replicates 0 .. N-1 (the recipe with [dataset] seed = s), each in OUT/seed-<s>")
    group.add_argument("--seeds", type=seeds, metavar="S,S", help="replicates of these seeds, e.g. 3,7")


def scheduler_of(args: argparse.Namespace) -> Scheduler | None:
    return Scheduler(args.scheduler, args.scheduler_timeout) if args.scheduler else None


def chosen_replicates(args: argparse.Namespace) -> tuple[int, ...] | None:
    return replicates.chosen(args.replicates, args.seeds)
