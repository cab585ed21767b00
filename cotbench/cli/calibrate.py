"""``cotbench calibrate``: fit the ground's parameters to recorded walks or to an ordering."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cotbench.cli.arguments import integer, real
from cotbench.cli.common import SEED, print_result, scheduler_of, where_arguments
from sim import limits

BUNDLED = {"thesis-ordering": Path(__file__).parents[1] / "experiments" / "thesis-ordering.toml"}


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("calibrate", help="fit the ground's parameters to a robot's walks or to an ordering")
    p.add_argument("targets", help=f"targets file (TOML: recorded walks or ordinal constraints), or a bundled one: "
                   f"{', '.join(BUNDLED)}")
    p.add_argument("--out", required=True, help="the materials file to write (TOML); its walks are cached beside "
                   "it (<out>.walks.jsonl: a rerun resumes)")
    p.add_argument("--parameters", nargs="+", help="ground parameters to fit, two or more (default: every one "
                   "acting on the targets' terrains; see sim/terrain/README.md)")
    p.add_argument("--evaluations", type=integer(2, 100_000), default=48,
                   help="candidates to walk, in whole generations of the search (default: 48)")
    p.add_argument("--seeds", type=integer(1, 1000), default=2,
                   help="walks per terrain and candidate, seeds 0..n-1 at every candidate (default: 2)")
    p.add_argument("--length", type=real(*limits.WALK_DISTANCE_M), default=1.0,
                   help="walk distance from the start pad, m (default: 1.0)")
    p.add_argument("--seed", type=SEED, default=0, help="the search's seed (default: 0)")
    where_arguments(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.executors import ClusterError
    from cotbench.experiments.calibration import CalibrationError, acting, calibrate, read_targets
    from sim.terrain.materials import PARAMETERS

    try:
        import cma  # noqa: F401
    except ImportError:
        parser.error('the search needs the cma package: pip install "cotbench[baselines]"')
    try:
        path = BUNDLED.get(args.targets, Path(args.targets))
        targets = read_targets(path)
        parameters = args.parameters or sorted({n for names in acting(targets.terrains, list(PARAMETERS)).values()
                                                for n in names})
        record = calibrate(targets, parameters, Path(args.out), args.evaluations, args.seeds, args.length, args.seed,
                           args.workers, scheduler_of(args), progress=sys.stderr.isatty())
    except (CalibrationError, ClusterError, OSError) as exc:
        parser.error(str(exc))
    print_result({"materials": args.out, **{k: record[k] for k in ("source", "evaluations", "answer", "loss")},
                  "fit": record["fit"], "spread": record["spread"]}, args.json)
    return 0

