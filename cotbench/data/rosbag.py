"""Export an episode to a ROS 2 bag (``rosbags``, extra ``[ros]``).

Topics (frame ids: ``world``, ``camera_optical``, ``base_link``):

- ``/camera/color/image_raw`` sensor_msgs/Image rgb8, ``/camera/depth/image_raw`` 16UC1
  (millimetres, the ROS convention; 0 = no data), ``/camera/color/camera_info`` CameraInfo;
- ``/camera/pose`` and ``/base/pose`` (ground truth), ``/base/pose_estimate`` (SLAM-like)
  geometry_msgs/PoseStamped;
- ``/battery`` sensor_msgs/BatteryState (62 Hz), ``/joint_states`` sensor_msgs/JointState.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np

from cotbench.data.dataset import DatasetError, read_tum_list
from cotbench.data.episode import Episode


class ExportError(RuntimeError):
    pass


def _ns(t: float) -> int:
    return int(round(t * 1e9))


def export_episode(episode: str | Path, bag: str | Path) -> Path:
    try:
        from rosbags.rosbag2 import Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ExportError("export-rosbag needs rosbags: pip install 'cotbench[ros]'") from None
    episode, bag = Path(episode), Path(bag)
    try:
        opened = Episode.open(episode)
        meta = opened.meta
    except DatasetError as exc:
        raise ExportError(str(exc)) from None
    if bag.exists():
        raise ExportError(f"{bag}: exists already")
    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]

    def header(t: float, frame: str):
        return Header(stamp=Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)) % 1_000_000_000), frame_id=frame)

    def pose(t: float, values: list[str], frame: str):
        p = [float(v) for v in values]
        P, Pt, Q = T["geometry_msgs/msg/PoseStamped"], T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
        return P(header=header(t, frame),
                 pose=T["geometry_msgs/msg/Pose"](position=Pt(x=p[0], y=p[1], z=p[2]),
                                                  orientation=Q(x=p[3], y=p[4], z=p[5], w=p[6])))

    cam = meta["camera"]
    info = dict(height=cam["height"], width=cam["width"], distortion_model="plumb_bob", d=np.zeros(5),
                k=np.array([cam["fx"], 0, cam["cx"], 0, cam["fy"], cam["cy"], 0, 0, 1.0]),
                r=np.eye(3).ravel(), p=np.array([cam["fx"], 0, cam["cx"], 0, 0, cam["fy"], cam["cy"], 0, 0, 0, 1, 0.0]),
                binning_x=0, binning_y=0,
                roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))
    try:
        with Writer(bag, version=9) as writer:
            topics = {name: writer.add_connection(name, kind, typestore=ts) for name, kind in [
                ("/camera/color/image_raw", "sensor_msgs/msg/Image"), ("/camera/depth/image_raw", "sensor_msgs/msg/Image"),
                ("/camera/color/camera_info", "sensor_msgs/msg/CameraInfo"),
                ("/camera/pose", "geometry_msgs/msg/PoseStamped"), ("/base/pose", "geometry_msgs/msg/PoseStamped"),
                ("/base/pose_estimate", "geometry_msgs/msg/PoseStamped"),
                ("/battery", "sensor_msgs/msg/BatteryState"), ("/joint_states", "sensor_msgs/msg/JointState")]}

            def put(topic: str, t: float, msg) -> None:
                writer.write(topics[topic], _ns(t), ts.serialize_cdr(msg, msg.__msgtype__))

            frames = opened.frames()  # paired by timestamp, each image checked as it is read
            for t, rgb, depth_m, _, _ in frames:
                depth_mm = np.round(depth_m.astype(np.float64) * 1000.0).astype(np.uint16)
                h, w = rgb.shape[:2]
                put("/camera/color/image_raw", t, T["sensor_msgs/msg/Image"](
                    header=header(t, "camera_optical"), height=h, width=w, encoding="rgb8", is_bigendian=0, step=3 * w,
                    data=np.ascontiguousarray(rgb).ravel()))
                put("/camera/depth/image_raw", t, T["sensor_msgs/msg/Image"](
                    header=header(t, "camera_optical"), height=h, width=w, encoding="16UC1", is_bigendian=0, step=2 * w,
                    data=depth_mm.view(np.uint8).ravel()))
                put("/camera/color/camera_info", t, T["sensor_msgs/msg/CameraInfo"](header=header(t, "camera_optical"),
                                                                                    **info))
            for topic, name, frame in [("/camera/pose", "groundtruth.txt", "world"),
                                       ("/base/pose", "base_groundtruth.txt", "world"),
                                       ("/base/pose_estimate", "trajectory.txt", "world")]:
                for t, values in read_tum_list(episode / name):
                    put(topic, t, pose(t, values, frame))
            with open(episode / "power.csv") as f:
                for row in csv.DictReader(f):
                    t = float(row["t"])
                    put("/battery", t, T["sensor_msgs/msg/BatteryState"](
                        header=header(t, "base_link"), voltage=float(row["voltage_v"]), temperature=float("nan"),
                        current=-float(row["current_a"]), charge=float("nan"), capacity=float("nan"),
                        design_capacity=2.2, percentage=float("nan"), power_supply_status=2, power_supply_health=0,
                        power_supply_technology=3, present=True, cell_voltage=np.zeros(0, np.float32),
                        cell_temperature=np.zeros(0, np.float32), location="battery", serial_number=""))
            joints = episode / "joints.csv"
            if joints.is_file() and joints.stat().st_size > 0:
                with open(joints) as f:
                    reader = csv.reader(f)
                    names = [n.removesuffix("_rad") for n in next(reader)[1:]]
                    for row in reader:
                        t = float(row[0])
                        put("/joint_states", t, T["sensor_msgs/msg/JointState"](
                            header=header(t, "base_link"), name=names, position=np.array(row[1:], float),
                            velocity=np.zeros(0), effort=np.zeros(0)))
    except DatasetError as exc:  # an image or file found damaged while exporting: no half bag stays
        shutil.rmtree(bag, ignore_errors=True)
        raise ExportError(str(exc)) from None
    return bag
