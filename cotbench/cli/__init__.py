"""The ``cotbench`` command line.

Every mistake a user can make ends in one line on stderr and a non-zero exit code:
2 for bad arguments (as argparse does), 1 for bad inputs found while working.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from pathlib import Path
from collections.abc import Sequence
from typing import Any, NoReturn

from cotbench import __version__
from cotbench.cli.arguments import integer, out_file, out_folder, out_prefix, point, real, seeds
from cotbench.data import recipes
from cotbench.executors import SCHEDULER_TIMEOUT_S, Scheduler
from cotbench.locks import FolderBusy
from sim import limits

SEED = integer(*limits.SEED)
WORKERS = integer(*limits.WORKERS)
TASK_TIMEOUT_S = (0.0, 7 * 24 * 3600.0)  # (exclusive, inclusive): up to a week, s


class _Parser(argparse.ArgumentParser):
    """argparse, but an error is one line (no usage dump) and exit code 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _print(result: dict[str, Any], as_json: bool) -> None:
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


def _cmd_walk(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.maps.planning import read_waypoints
    from cotbench.cli.summary import walk_summary
    from sim.episode import Walk, WalkConfig

    distance = args.distance if args.distance is not None or args.course or args.path else 1.0
    try:
        path = read_waypoints(args.path) if args.path else None
        course = str(recipes.resolve(args.course, "course")) if args.course else None
        terrain, terrain_seed = args.terrain or "flat", args.terrain_seed
        if args.costmap and args.terrain_seed is not None:
            parser.error("--terrain-seed: the costmap's aerial scan sets the terrain seed")
        if args.costmap:  # the terrain the costmap was built from: its aerial scan's layout and terrain seed
            terrain, course, terrain_seed = _mapped_terrain(args.costmap)
        walk = Walk(WalkConfig(terrain=terrain, gait=args.gait, distance_m=distance, seed=args.seed,
                               course=course, path=path, terrain_seed=terrain_seed))
    except ValueError as exc:  # bad arguments, or a LayoutError naming file and key
        parser.error(str(exc))
    summary = walk_summary(walk.run())
    _print(summary, args.json)
    return 0 if summary["status"] == "ok" else 3


def _mapped_terrain(costmap: str) -> tuple[str, str | None, int]:
    """(terrain type, course file, terrain seed) of the aerial scan a costmap was built from."""
    from cotbench.data.dataset import DatasetError
    from cotbench.data.episode import Episode
    from cotbench.maps.costmap import Costmap

    made = Costmap.load(costmap).meta
    scan = Episode.open(Path(made["dataset"]) / made["aerial"]).meta
    if scan.get("course") is None and not _names_a_terrain(scan["terrain"]):
        raise DatasetError(f"{Path(costmap) / 'costmap.json'}: its aerial scan names no terrain type or course")
    return (scan["terrain"] if scan.get("course") is None else "flat"), scan.get("course"), int(scan["terrain_seed"])


def _names_a_terrain(ref: str) -> bool:
    from sim.terrain import terrain_type

    try:
        terrain_type(ref)
    except ValueError:
        return False
    return True


def _layout(args: argparse.Namespace, parser: argparse.ArgumentParser):
    from sim.terrain import Course, load_layout, terrain_type

    try:
        if args.course:
            return load_layout(recipes.resolve(args.course, "course"))
        terrain_type(args.terrain)
        return Course.single(args.terrain, args.length)
    except ValueError as exc:
        parser.error(str(exc))


def _cmd_terrain_preview(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sim.preview import render_preview

    layout = _layout(args, parser)
    try:
        path = render_preview(layout, args.terrain_seed, args.out)
    except OSError as exc:
        parser.error(str(exc))
    print(path)
    return 0


def _cmd_terrain_labels(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from sim.terrain.layout import write_label_map

    try:
        write_label_map(_layout(args, parser), args.out)
    except OSError as exc:
        parser.error(str(exc))
    print(args.out)
    return 0


def _cmd_generate(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.data.generate import GenerateError, generate_many
    from cotbench.experiments import replicates
    from cotbench.data.recipe import load_recipe

    try:
        path = recipes.resolve(args.recipe)
        if not path.exists():
            parser.error(f"{args.recipe}: no such recipe file, nor a bundled recipe ({', '.join(recipes.names())})")
        chosen = _replicates(args)
        runs = ([(load_recipe(path), Path(args.out))] if chosen is None else
                [(load_recipe(path, seed=s), replicates.folder(args.out, s)) for s in chosen])
    except ValueError as exc:
        parser.error(str(exc))
    try:
        done = generate_many(runs, workers=args.workers, scheduler=_scheduler(args), progress=sys.stderr.isatty(),
                             overwrite=args.overwrite)
    except (GenerateError, FolderBusy) as exc:
        parser.error(str(exc))
    total = sum(len(recipe.jobs) for recipe, _ in runs)
    where = f" ({len(runs)} replicates)" if chosen is not None else ""
    print(f"{args.out}: {len(done)} episodes generated, {total - len(done)} already there{where}")
    return 0


def _cmd_validate(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.data.dataset import validate

    problems = validate(args.dataset)
    for line in problems:
        print(line, file=sys.stderr)
    if not problems:
        print(f"{args.dataset}: valid")
    return 1 if problems else 0


def _cmd_features(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    import csv

    from cotbench.perception import features
    from cotbench.perception.descriptors import episode_descriptors

    try:
        dims = {n: features.dimension(n) for n in args.features}
    except ValueError as exc:
        parser.error(str(exc))
    out = Path(args.out)
    tmp = out.with_name(f".{out.name}.partial")
    rows = 0
    try:
        with open(tmp, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["t", "frame", "x_m", "y_m", "z_m",
                             *(f"{n}[{i}]" for n, d in dims.items() for i in range(d))])
            for step in episode_descriptors(args.episode, args.features, seed=args.seed, samples=args.samples):
                for k, seen in enumerate(step.points_m):
                    values = [v for n in dims for v in step.values[n][k]]
                    writer.writerow([f"{step.time_s:.6f}", step.frame, *(f"{c:.5f}" for c in seen),
                                     *(f"{v:.6g}" for v in values)])
                    rows += 1
    except (ValueError, OSError) as exc:  # DatasetError, aerial image features, unwritable
        tmp.unlink(missing_ok=True)
        parser.error(str(exc))
    tmp.rename(out)
    print(f"{out}: {rows} descriptors")
    return 0


def _cmd_costmap(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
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


def _cmd_plan(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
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


def _cmd_benchmark(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.experiments.benchmark import run_benchmark
    from cotbench.executors import ClusterError, TaskTimeout

    try:
        chosen = _replicates(args)
        if chosen is not None:
            return _benchmark_replicates(args, chosen)
        cells = run_benchmark(args.dataset, args.scenario, args.out, learners=args.learners,
                              feature_names=args.features, workers=args.workers, seed=args.seed,
                              progress=sys.stderr.isatty(), scheduler=_scheduler(args), in_sample=args.in_sample,
                              task_timeout_s=args.task_timeout)
    except (ValueError, OSError, ClusterError, FolderBusy, TaskTimeout) as exc:  # bad data, no cluster, a hang
        parser.error(str(exc))
    best = min(cells, key=lambda c: c["mean_abs_error"])  # every cell scores all its inference pairs
    print(f"{args.out}: {len(cells)} cells; best {best['learner']} with {best['feature']}: "
          f"mean absolute error {best['mean_abs_error']:.3f}")
    return 0


def _benchmark_replicates(args: argparse.Namespace, chosen: tuple[int, ...]) -> int:
    """``benchmark --replicates``: replicate ``s`` of the dataset (``DATASET/seed-<s>``)
    with seed ``s`` into ``OUT/seed-<s>``, all in one pool, then the verdicts."""
    from cotbench.experiments import replicates
    from cotbench.experiments.benchmark import plan_grid, run_grids
    from cotbench.experiments.verdicts import write_verdicts

    if args.seed:
        raise ValueError("--seed and --replicates/--seeds: a replicate's seed is its dataset's (give one of them)")
    out = Path(args.out)
    grids = [(plan_grid(replicates.folder(args.dataset, s), args.scenario, out / "cache", args.learners,
                        args.features, s, args.in_sample), replicates.folder(out, s)) for s in chosen]
    run_grids(grids, args.workers, sys.stderr.isatty(), _scheduler(args), args.task_timeout)
    print(write_verdicts(out))
    return 0


def _replicates(args: argparse.Namespace) -> tuple[int, ...] | None:
    from cotbench.experiments import replicates

    return replicates.chosen(args.replicates, args.seeds)


def _cmd_reproduce(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.experiments.reproduce import reproduce

    try:
        report = reproduce(args.out, quick=args.quick, workers=args.workers, progress=sys.stderr.isatty(),
                           scheduler=_scheduler(args), overwrite=args.overwrite, seeds=_replicates(args))
    except (ValueError, OSError, RuntimeError) as exc:
        parser.error(str(exc))
    print(report)
    return 0


def _cmd_report(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.experiments.report import write_report

    try:
        print(write_report(args.results))
    except ValueError as exc:
        parser.error(str(exc))
    except (OSError, KeyError) as exc:
        parser.error(f"{args.results}: cannot rebuild the report ({exc})")
    return 0


def _cmd_readme(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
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


def _cmd_export_rosbag(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.data.ros import RosError
    from cotbench.data.ros.export import export_episode

    try:
        print(export_episode(args.episode, args.out))
    except RosError as exc:
        parser.error(str(exc))
    return 0


def _cmd_import_rosbag(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.data.ros import RosError
    from cotbench.data.ros.bags import ImportOptions, episode_name, import_bag

    if args.name and len(args.bag) > 1:
        parser.error("--name names one episode: give one bag with it")
    options = ImportOptions(
        colour_topic=args.rgb_topic, depth_topic=args.depth_topic, camera_info_topic=args.camera_info_topic,
        power_topic=args.power_topic, base_pose_topic=args.base_pose_topic, world_frame=args.world_frame,
        base_frame=args.base_frame, camera_pose=args.camera_pose, max_dt_s=args.max_dt, rate_hz=args.rate_hz,
        terrain=args.terrain, mass_kg=args.mass_kg, name=args.name, joints_topic=args.joints_topic,
        ground_z_m=args.ground_z)
    try:  # two bags of one name would import the first, then fail: checked before any is written
        names = {}
        for bag in args.bag:
            names.setdefault(episode_name(bag, options), []).append(bag)
    except RosError as exc:
        parser.error(str(exc))
    for name, bags in names.items():
        if len(bags) > 1:
            parser.error(f"{' and '.join(bags)}: each would be episode {name!r}; import them one at a time with --name")
    for bag in args.bag:
        try:
            s = import_bag(bag, args.out, options, progress=not args.quiet)
        except (RosError, FolderBusy) as exc:
            parser.error(str(exc))
        d = s["dropped"]
        print(f"{bag} -> {s['episode']}: {s['written']} of {s['colour_frames']} colour frames "
              f"(dropped {d['without_depth']} without depth, {d['without_pose']} without a pose, "
              f"{d['duplicate_stamps']} duplicate stamps, {d['thinned']} by --rate-hz); terrain {s['terrain']}; "
              f"camera {s['frames']['world']} -> {s['frames']['camera']}, base from {s['base_pose']}; "
              f"power: {s['power']}")
    return 0


def _cmd_bench(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.cli import bench

    only = [s.strip() for s in args.only.split(",")] if args.only else None
    try:
        result = bench.run(only)
    except ValueError as exc:
        parser.error(str(exc))
    _print(result, args.json)
    return 0


def _where_arguments(p: argparse.ArgumentParser) -> None:
    """Where a long run works: local processes, or a Dask cluster."""
    p.add_argument("--workers", type=WORKERS, help="local worker processes (default: all cores)")
    p.add_argument("--scheduler", help="Dask scheduler address (needs the [dask] extra)")
    p.add_argument("--scheduler-timeout", type=real(*limits.SCHEDULER_TIMEOUT_S), default=SCHEDULER_TIMEOUT_S,
                   help=f"seconds to wait for a Dask worker to join (default: {SCHEDULER_TIMEOUT_S:g})")


def _replicate_arguments(p: argparse.ArgumentParser, what: str) -> None:
    """Replicates: the recipe again under other dataset seeds, each in OUT/seed-<s>."""
    group = p.add_mutually_exclusive_group()
    group.add_argument("--replicates", type=integer(*limits.REPLICATES), metavar="N",
                       help=f"{what} replicates 0 .. N-1 (the recipe with [dataset] seed = s), each in OUT/seed-<s>")
    group.add_argument("--seeds", type=seeds, metavar="S,S", help="replicates of these seeds, e.g. 3,7")


def _scheduler(args: argparse.Namespace) -> Scheduler | None:
    return Scheduler(args.scheduler, args.scheduler_timeout) if args.scheduler else None


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cotbench", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"cotbench {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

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
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_walk, parser=p)

    terrain = sub.add_parser("terrain", help="look at terrains").add_subparsers(
        dest="terrain_command", required=True, parser_class=_Parser)
    for name, func, help_text in [("preview", _cmd_terrain_preview, "render a top and an oblique view (PNG)"),
                                  ("labels", _cmd_terrain_labels, "write the terrain label map (PNG + JSON)")]:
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

    p = sub.add_parser("generate", help="generate a dataset from a recipe")
    p.add_argument("recipe", help=f"recipe TOML, or a bundled one: {', '.join(recipes.names())}")
    p.add_argument("--out", type=out_folder, required=True, help="dataset folder (created; re-run to resume)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the episodes of another dataset found in --out (default: refuse)")
    _where_arguments(p)
    _replicate_arguments(p, "generate")
    p.set_defaults(func=_cmd_generate, parser=p)

    p = sub.add_parser("validate", help="check a dataset against the format")
    p.add_argument("dataset", help="dataset folder")
    p.set_defaults(func=_cmd_validate, parser=p)

    p = sub.add_parser("features", help="terrain descriptors of an episode (CSV)")
    p.add_argument("episode", help="episode folder of a dataset")
    p.add_argument("--features", nargs="+", required=True, help='feature names, e.g. "Lab-M Ori" Wave')
    p.add_argument("--samples", type=integer(1, 10_000), default=30, help="points of interest per step (default: 30)")
    p.add_argument("--seed", type=SEED, default=0, help="sampling seed (default: 0)")
    p.add_argument("--out", type=out_file(".csv"), required=True, help="output CSV")
    p.set_defaults(func=_cmd_features, parser=p)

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
    p.set_defaults(func=_cmd_costmap, parser=p)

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
    p.set_defaults(func=_cmd_plan, parser=p)

    p = sub.add_parser("benchmark", help="learner x feature grid on one scenario")
    p.add_argument("dataset", help="dataset folder")
    p.add_argument("--scenario", required=True, help="walk-to-flight, walk-to-walk, flight-to-flight, "
                   "exploration-walk or exploration-flight")
    p.add_argument("--learners", nargs="+", help="learners (default: igmn hoeffding svr tree mean): built-in names, "
                   "import paths package.module:attr or entry points (cotbench.learners), each with optional "
                   "parameters, e.g. 'igmn(delta=0.7)' 'mypkg.knn:KNN(n_neighbors=7)'")
    p.add_argument("--features", nargs="+", help='features (default: the thesis grid): names, import paths or entry '
                   'points (cotbench.features), combined with spaces, e.g. "Lab-M Ori" "Lab-M mypkg.rough:Roughness"')
    _where_arguments(p)
    p.add_argument("--seed", type=SEED, default=0)
    p.add_argument("--in-sample", action="store_true", help="allow learning and inferring on the same walk "
                   "(a dataset with one walk per terrain); results are marked in-sample")
    p.add_argument("--task-timeout", type=real(*TASK_TIMEOUT_S, low_open=True), metavar="S",
                   help="end the run when one part's pairs or one cell runs longer than S seconds, naming it "
                        "(a plug-in that never returns; local workers)")
    p.add_argument("--out", type=out_folder, required=True, help="results folder (re-run to resume)")
    _replicate_arguments(p, "benchmark (DATASET/seed-<s>, made by generate --replicates)")
    p.set_defaults(func=_cmd_benchmark, parser=p)

    p = sub.add_parser("reproduce", help="generate the thesis dataset and run all five scenarios")
    p.add_argument("--out", type=out_folder, required=True, help="results folder: dataset, scenarios, REPORT.md")
    p.add_argument("--quick", action="store_true", help="a small dataset and grid (minutes)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the episodes of another dataset found in OUT/dataset (default: refuse)")
    _where_arguments(p)
    _replicate_arguments(p, "reproduce")
    p.set_defaults(func=_cmd_reproduce, parser=p)

    p = sub.add_parser("report", help="rebuild REPORT.md, tables and figures from saved results")
    p.add_argument("results", help="a reproduce folder")
    p.set_defaults(func=_cmd_report, parser=p)

    p = sub.add_parser("readme", help="render the README's result tables from the committed result files")
    p.add_argument("--readme", default="README.md", help="the README (default: README.md)")
    p.add_argument("--results", default="docs/results", help="the result files, NAME.json (default: docs/results)")
    p.add_argument("--check", action="store_true", help="only say whether a table would change (exit 1)")
    p.set_defaults(func=_cmd_readme, parser=p)

    p = sub.add_parser("export-rosbag", help="export an episode to a ROS 2 bag (needs the [ros] extra)")
    p.add_argument("episode", help="episode folder of a dataset")
    p.add_argument("--out", type=out_folder, required=True, help="bag folder to create")
    p.set_defaults(func=_cmd_export_rosbag, parser=p)

    from cotbench.data import ros

    p = sub.add_parser("import-rosbag", help="import a robot's ROS 1 / ROS 2 bags as walk episodes (needs [ros])",
                       description="One walk episode per bag, added to the dataset OUT (made if missing). A topic "
                                   "not given is the first of its defaults that the bag holds.")
    p.add_argument("bag", nargs="+", help="a ROS 1 .bag file or a ROS 2 bag folder (sqlite3 or mcap)")
    p.add_argument("--out", type=out_folder, required=True, help="dataset folder to add the episodes to")
    p.add_argument("--rgb-topic", help=f"colour: Image rgb8/bgr8 or CompressedImage (default: {', '.join(ros.COLOUR_TOPICS)})")
    p.add_argument("--depth-topic", help="depth registered to colour: Image 16UC1 (mm) / 32FC1 (m) or "
                                         f"compressedDepth (default: {', '.join(ros.DEPTH_TOPICS)})")
    p.add_argument("--camera-info-topic", help=f"CameraInfo (default: {', '.join(ros.CAMERA_INFO_TOPICS)})")
    p.add_argument("--power-topic", help="BatteryState, or Float32/Float64 in W "
                                         f"(default: {', '.join(ros.BATTERY_TOPICS)})")
    p.add_argument("--ground-z", type=float, help="the floor's height in the world frame, m, taken off every pose "
                                                 "(default: the floor the depth sees must lie at z = 0)")
    p.add_argument("--joints-topic", help=f"sensor_msgs/JointState of the joint angles for joints.csv (default: "
                                          f"{ros.JOINTS_TOPIC} where the bag has it)")
    p.add_argument("--base-pose-topic", help="PoseStamped / PoseWithCovarianceStamped / Odometry of the base "
                                             f"(default: {', '.join(ros.BASE_POSE_TOPICS)}, else the tf chain)")
    p.add_argument("--world-frame", help="the fixed frame poses are given in, e.g. map or odom "
                                         "(default: the root of the camera's tf tree)")
    p.add_argument("--base-frame", default=ros.BASE_FRAME, help="the robot's base frame (default: %(default)s)")
    p.add_argument("--camera-pose", choices=("tf", "base"), default="tf",
                   help="camera poses from the tf chain to the image's frame, or from the base pose and the "
                        "static base-to-camera tf (default: %(default)s)")
    p.add_argument("--max-dt", type=real(0, 1, low_open=True), default=0.02,
                   help="colour-depth association tolerance, s (TUM's rule; default: %(default)s)")
    p.add_argument("--rate-hz", type=real(0, 1000, low_open=True), help="keep at most this many frames a second")
    p.add_argument("--terrain", help="the terrain walked (default: the bag's /cotbench/episode, else unknown)")
    p.add_argument("--mass-kg", type=real(*limits.ROBOT_MASS_KG), help="the robot's mass, kg (needed for CoT; "
                                                                         "default: the bag's /cotbench/episode)")
    p.add_argument("--name", help="episode name (default: walk-<bag name>, or the exported episode's)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_import_rosbag, parser=p)

    p = sub.add_parser("perf", aliases=["bench"], help="performance benchmark (alias: bench); the benchmark of "
                       "learners and features is `benchmark`")
    p.add_argument("--only", help="comma-separated sections (default: all)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_bench, parser=p)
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
