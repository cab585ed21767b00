"""``cotbench validate``: a dataset checked against the format."""

from __future__ import annotations

import argparse
import sys


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="check a dataset against the format")
    p.add_argument("dataset", help="dataset folder")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.data.dataset import validate

    problems = validate(args.dataset)
    for line in problems:
        print(line, file=sys.stderr)
    if not problems:
        print(f"{args.dataset}: valid")
    return 1 if problems else 0
