"""``cotbench plan``: a minimum-energy path over a costmap."""

from __future__ import annotations

import argparse
from pathlib import Path

from cotbench.cli.arguments import out_prefix, point, real


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="minimum-energy path over a costmap")
    p.add_argument("costmap", help="costmap folder (from cotbench costmap)")
    p.add_argument("--start", type=point, required=True, help="X,Y in metres")
    p.add_argument("--goal", type=point, required=True, help="X,Y in metres")
    p.add_argument("--std-weight", type=real(0.0, 1000.0), default=0.0,
                   help="add this times the predictive std to the CoT")
    p.add_argument("--unknown-cot", type=real(0.0, 1e6, low_open=True),
                   help="CoT of unknown cells (default: impassable)")
    p.add_argument("--simplify", type=real(0.0, 1.0), help="waypoint simplification tolerance, m (default: 0.1)")
    p.add_argument("--out", type=out_prefix, required=True,
                   help="output prefix: writes PREFIX.csv (waypoints) and PREFIX.png")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.maps import mapfiles
    from cotbench.maps.costmap import Costmap
    from cotbench.maps.planning import plan_path, write_waypoints

    try:
        out = Path(args.out)
        if out.with_suffix(".png").resolve() == (Path(args.costmap) / "costmap.png").resolve():
            raise ValueError(f"{out.with_suffix('.png')}: the costmap's own picture; give --out another name")
        costmap = Costmap.load(args.costmap)
        simplify = {} if args.simplify is None else {"simplify_m": args.simplify}
        planned = plan_path(costmap, args.start, args.goal, std_weight=args.std_weight, unknown_cot=args.unknown_cot,
                            **simplify)
        write_waypoints(out.with_suffix(".csv"), planned.waypoints_m)
        mapfiles.write_picture(costmap, out.with_suffix(".png"), paths={"planned": planned.waypoints_m})
    except (ValueError, OSError) as exc:
        parser.error(str(exc))
    print(f"{out.with_suffix('.csv')}: {len(planned.waypoints_m)} waypoints, {planned.length_m:.2f} m, "
          f"predicted energy / (m g) {planned.cost_m:.2f} m")
    return 0
