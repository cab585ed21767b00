"""``cotbench walk``: walk the hexapod once and print its summary."""

from __future__ import annotations

import argparse
from pathlib import Path

from cotbench.cli.arguments import real
from cotbench.cli.common import print_result, SEED
from cotbench.data import recipes
from sim import limits


def add(sub: argparse._SubParsersAction) -> None:

    p = sub.add_parser("walk", help="walk the hexapod and print a summary")
    source = p.add_mutually_exclusive_group()
    source.add_argument("--terrain", help="terrain type: a built-in name, package.module:attr or an entry point "
                        "of the group cotbench.terrains (default: flat)")
    source.add_argument("--course", help="course or patch-map TOML file, or a bundled one: "
                        f"{', '.join(recipes.names('course'))} (instead of --terrain)")
    source.add_argument("--costmap", help="a costmap folder: walk the terrain it was built from (its aerial scan's "
                        "course and terrain seed), e.g. along the path `cotbench plan` made on it")
    p.add_argument("--gait", default="adaptive", help="adaptive, tripod or wave (default: adaptive)")
    p.add_argument("--distance", type=real(*limits.WALK_DISTANCE_M),
                   help="distance along +x, m (default: 1.0; the whole course)")
    p.add_argument("--path", help="waypoints CSV (x_m,y_m, as `cotbench plan` writes): start on the first, "
                   "follow them (instead of --distance)")
    p.add_argument("--seed", type=SEED, default=0, help="root seed: the walk's every stream (default: 0)")
    p.add_argument("--terrain-seed", type=SEED, help="terrain seed, as `terrain preview --terrain-seed` (default: "
                   "derived from --seed)")
    p.add_argument("--materials", help="a materials file (TOML): the ground's parameters where not the built-in "
                   "ones, as `cotbench calibrate` writes (default: a costmap's own, else the built-in ground)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.maps.planning import read_waypoints
    from cotbench.cli.summary import walk_summary
    from sim.episode import Walk, WalkConfig
    from sim.terrain.materials import as_materials

    distance = args.distance if args.distance is not None or args.course or args.path else 1.0
    try:
        path = read_waypoints(args.path) if args.path else None
        course = str(recipes.resolve(args.course, "course")) if args.course else None
        terrain, terrain_seed = args.terrain or "flat", args.terrain_seed
        materials = as_materials(args.materials)
        if args.costmap and args.terrain_seed is not None:
            parser.error("--terrain-seed: the costmap's aerial scan sets the terrain seed")
        if args.costmap:  # the terrain the costmap was built from: its aerial scan's layout, seed and materials
            terrain, course, terrain_seed, scanned = _mapped_terrain(args.costmap)
            materials = materials if args.materials else as_materials(scanned)
        walk = Walk(WalkConfig(terrain=terrain, gait=args.gait, distance_m=distance, seed=args.seed,
                               course=course, path=path, terrain_seed=terrain_seed, materials=materials))
    except ValueError as exc:  # bad arguments, or a LayoutError naming file and key
        parser.error(str(exc))
    summary = walk_summary(walk.run())
    print_result(summary, args.json)
    return 0 if summary["status"] == "ok" else 3


def _mapped_terrain(costmap: str) -> tuple[str, str | None, int, dict[str, float]]:
    """(terrain type, course file, terrain seed, materials' values) of the aerial scan a
    costmap was built from."""
    from cotbench.data.dataset import DatasetError
    from cotbench.data.episode import Episode
    from cotbench.maps.costmap import Costmap

    made = Costmap.load(costmap).meta
    scan = Episode.open(Path(made["dataset"]) / made["aerial"]).meta
    if scan.get("course") is None and not _names_a_terrain(scan["terrain"]):
        raise DatasetError(f"{Path(costmap) / 'costmap.json'}: its aerial scan names no terrain type or course")
    return ((scan["terrain"] if scan.get("course") is None else "flat"), scan.get("course"), int(scan["terrain_seed"]),
            scan["terrain_record"].get("materials", {}).get("values", {}))


def _names_a_terrain(ref: str) -> bool:
    from sim.terrain import terrain_type

    try:
        terrain_type(ref)
    except ValueError:
        return False
    return True
