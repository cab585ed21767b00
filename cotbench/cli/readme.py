"""``cotbench readme``: the README's result tables rendered from the committed result files."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("readme", help="render the README's result tables from the committed result files")
    p.add_argument("--readme", default="README.md", help="the README (default: README.md)")
    p.add_argument("--results", default="docs/results", help="the result files, NAME.json (default: docs/results)")
    p.add_argument("--check", action="store_true", help="only say whether a table would change (exit 1)")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.experiments.readme_tables import update

    try:
        changed = update(Path(args.readme), Path(args.results), check=args.check)
    except (OSError, ValueError) as exc:
        parser.error(str(exc))
    if args.check and changed:
        print(f"{args.readme}: its result tables differ from {args.results} (run: cotbench readme)", file=sys.stderr)
        return 1
    print(f"{args.readme}: {'rewritten' if changed else 'up to date'}")
    return 0
