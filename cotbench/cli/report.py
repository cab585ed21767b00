"""``cotbench report``: REPORT.md, tables and figures rebuilt from saved results."""

from __future__ import annotations

import argparse


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="rebuild REPORT.md, tables and figures from saved results")
    p.add_argument("results", help="a reproduce folder")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.experiments.report import write_report

    try:
        print(write_report(args.results))
    except ValueError as exc:
        parser.error(str(exc))
    except (OSError, KeyError) as exc:
        parser.error(f"{args.results}: cannot rebuild the report ({exc})")
    return 0
