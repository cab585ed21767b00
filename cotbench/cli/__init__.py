"""The ``cotbench`` command line.

One module per command holds its parser (``add``) and its handler; ``build_parser``
assembles them.

Every mistake a user can make ends in one line on stderr and a non-zero exit code:
2 for bad arguments (as argparse does), 1 for bad inputs found while working.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
from collections.abc import Sequence
from typing import Any

from cotbench import __version__
from cotbench.cli import (benchmark, calibrate, costmap, features, generate, perf, plan, readme, report, reproduce,
                          rosbag, terrain, validate, walk)
from cotbench.cli.common import Parser

COMMANDS = (walk, terrain, generate, validate, features, costmap, plan, benchmark, reproduce, report, readme, rosbag,
            calibrate, perf)  # in the order ``--help`` lists them


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="cotbench", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"cotbench {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add(sub)
    return parser


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # Ctrl-C, and what a job runner or `timeout` sends


def _interrupt(signum: int, frame: Any) -> None:
    """Stop the run; a second Ctrl-C or SIGTERM while it stops its workers changes nothing
    (it would cut the clean-up short with a traceback or another exit code)."""
    for stop in STOP_SIGNALS:
        signal.signal(stop, signal.SIG_IGN)
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = {stop: signal.signal(stop, _interrupt) for stop in STOP_SIGNALS}
    try:
        return args.func(args, args.parser)  # errors are reported by the subcommand's own parser
    except KeyboardInterrupt:
        print(f"cotbench {args.command}: interrupted (workers stopped); run the same command again to resume",
              file=sys.stderr)
        previous.clear()  # stop signals stay ignored while the interpreter ends (its pools' threads join)
        return 130
    except BrokenPipeError:  # the reader of our output went away (| head): nothing more to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    finally:
        for stop, handler in previous.items():
            signal.signal(stop, handler)
