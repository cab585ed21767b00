"""``cotbench export-rosbag`` and ``import-rosbag``: episodes to ROS 2 bags and a robot's bags in."""

from __future__ import annotations

import argparse

from cotbench.cli.arguments import out_folder, real
from cotbench.locks import FolderBusy
from sim import limits


def add(sub: argparse._SubParsersAction) -> None:
    from cotbench.data import ros

    p = sub.add_parser("export-rosbag", help="export an episode to a ROS 2 bag (needs the [ros] extra)")
    p.add_argument("episode", help="episode folder of a dataset")
    p.add_argument("--out", type=out_folder, required=True, help="bag folder to create")
    p.set_defaults(func=export, parser=p)

    p = sub.add_parser("import-rosbag", help="import a robot's ROS 1 / ROS 2 bags as walk episodes (needs [ros])",
                       description="One walk episode per bag, added to the dataset OUT (made if missing). A topic "
                                   "not given is the first of its defaults that the bag holds.")
    p.add_argument("bag", nargs="+", help="a ROS 1 .bag file or a ROS 2 bag folder (sqlite3 or mcap)")
    p.add_argument("--out", type=out_folder, required=True, help="dataset folder to add the episodes to")
    p.add_argument("--rgb-topic", help="colour: Image rgb8/bgr8 or CompressedImage "
                                       f"(default: {', '.join(ros.COLOUR_TOPICS)})")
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
    p.set_defaults(func=import_bags, parser=p)


def export(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from cotbench.data.ros import RosError
    from cotbench.data.ros.export import export_episode

    try:
        print(export_episode(args.episode, args.out))
    except RosError as exc:
        parser.error(str(exc))
    return 0


def import_bags(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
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
