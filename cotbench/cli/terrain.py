"""``cotbench terrain preview|labels``: look at a terrain or course."""

from __future__ import annotations

import argparse

from cotbench.cli.arguments import out_file, real
from cotbench.cli.common import Parser, SEED
from cotbench.data import recipes
from sim import limits


def add(sub: argparse._SubParsersAction) -> None:
    terrain = sub.add_parser("terrain", help="look at terrains").add_subparsers(
        dest="terrain_command", required=True, parser_class=Parser)
    for name, func, help_text in [("preview", preview, "render a top and an oblique view (PNG)"),
                                  ("labels", labels, "write the terrain label map (PNG + JSON)")]:
        p = terrain.add_parser(name, help=help_text)
        source = p.add_mutually_exclusive_group(required=True)
        source.add_argument("--terrain", help="one segment of this terrain type (a name, package.module:attr or an "
                        "entry point)")
        source.add_argument("--course", help="course or patch-map TOML file, or a bundled one")
        p.add_argument("--length", type=real(*limits.COURSE_LENGTH_M), default=3.0,
                       help="segment length with --terrain, m (default: 3)")
        if name == "preview":  # the label map is the layout's alone
            p.add_argument("--terrain-seed", type=SEED, default=0,
                           help="terrain seed, as `walk --terrain-seed` (default: 0)")
        p.add_argument("--out", type=out_file(".png"), required=True, help="output PNG")
        p.set_defaults(func=func, parser=p)


def _layout(args: argparse.Namespace, parser: argparse.ArgumentParser):
    from sim.terrain import Course, load_layout, terrain_type

    try:
        if args.course:
            return load_layout(recipes.resolve(args.course, "course"))
        terrain_type(args.terrain)
        return Course.single(args.terrain, args.length)
    except ValueError as exc:
        parser.error(str(exc))


def preview(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sim.preview import render_preview

    layout = _layout(args, parser)
    try:
        path = render_preview(layout, args.terrain_seed, args.out)
    except OSError as exc:
        parser.error(str(exc))
    print(path)
    return 0


def labels(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sim.terrain.layout import write_label_map

    try:
        write_label_map(_layout(args, parser), args.out)
    except OSError as exc:
        parser.error(str(exc))
    print(args.out)
    return 0
