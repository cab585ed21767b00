"""``cotbench costmap``: the predicted CoT over an aerial scan (nav2, GeoTIFF, picture)."""

from __future__ import annotations

import argparse
import sys

from cotbench.cli.arguments import integer, out_folder, real
from cotbench.cli.common import SEED


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("costmap", help="predicted CoT over an aerial scan: nav2 map, GeoTIFF, picture")
    p.add_argument("dataset", help="dataset folder")
    p.add_argument("--walks", nargs="+", help="walk episodes to learn from (default: every walk)")
    p.add_argument("--aerial", help="aerial episode to map (default: the dataset's only one)")
    p.add_argument("--learner", help="learner name (default: igmn, which gives a std layer)")
    p.add_argument("--feature", help='feature name (default: "Lab-M Height")')
    p.add_argument("--cell", type=real(0.005, 5.0), help="cell size, m (default: 0.05)")
    p.add_argument("--min-points", type=integer(1, 1_000_000), help="fewer cloud points: unknown cell (default: 20)")
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--out", type=out_folder, required=True, help="costmap folder to write")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.maps import mapfiles
    from cotbench.maps.costmap import build_costmap

    given = {"learner": args.learner, "feature": args.feature, "cell_m": args.cell, "min_points": args.min_points}
    try:
        costmap = build_costmap(args.dataset, walks=args.walks, aerial=args.aerial, seed=args.seed,
                                progress=sys.stderr.isatty(), **{k: v for k, v in given.items() if v is not None})
        out = costmap.save(args.out)
        mapfiles.write_nav2(costmap, out)
        mapfiles.write_picture(costmap, out / "costmap.png")
    except (ValueError, OSError) as exc:  # unknown names, missing or damaged data, unwritable output
        parser.error(str(exc))
    try:
        mapfiles.write_geotiff(costmap, out / "costmap.tif")
    except RuntimeError as exc:  # rasterio not installed: the other files stand
        print(f"{out / 'costmap.tif'}: not written ({exc})", file=sys.stderr)
    known = costmap.known
    print(f"{out}: {costmap.grid.shape[1]} x {costmap.grid.shape[0]} cells of {costmap.grid.cell_m:g} m, "
          f"{int(known.sum())} known; predicted CoT {float(costmap.cot[known].min()):.2f}"
          f"..{float(costmap.cot[known].max()):.2f}")
    return 0
