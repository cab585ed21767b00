"""Export an episode to a ROS 2 bag (``rosbags``, extra ``[ros]``).

Topics (names in :mod:`cotbench.data.ros`; frame ids ``world``, ``base_link``,
``camera_optical``):

- ``/camera/color/image_raw`` sensor_msgs/Image rgb8, ``/camera/depth/image_raw`` 32FC1
  (metres, REP 118's canonical depth; NaN = no data; registered: the colour camera's
  frame). A float32 holds every 1/5000 m step of the episode's depth PNGs exactly, so an
  imported export has the same depth images, where 16UC1 millimetres would round them;
  ``/camera/color/camera_info`` CameraInfo;
- ``/tf``: ``world -> base_link`` at every frame (walks; an aerial scan has no robot:
  ``world -> camera_optical``), ``/tf_static``: ``base_link -> camera_optical``, the
  camera's mount on the robot model's torso. The chain gives the camera's true pose,
  ``groundtruth.txt``, to round-off: the base's pose is that pose less the mount (the
  episode's files round the camera's and the base's poses at 1 um each, apart);
- ``/camera/pose`` and ``/base/pose`` (ground truth), ``/base/pose_estimate`` (the
  SLAM-like estimate, ``trajectory.txt``) geometry_msgs/PoseStamped;
- ``/battery`` sensor_msgs/BatteryState (62 Hz; current negative: discharging, as ROS
  has it), ``/joint_states`` sensor_msgs/JointState;
- ``/cotbench/sheet`` sensor_msgs/Image ``32FC2`` (a walk on a loose sheet, ``sheet.npz``):
  at each frame one message per sheet (frame id ``sheet_<k>``), its nodes' displacement
  in x and y (m) as an ``ny x nx`` two-channel image;
- ``/cotbench/episode`` std_msgs/String: the episode's name, kind, terrain and robot mass
  (JSON), which ``import-rosbag`` takes as its defaults, and the sheets' bounds
  (``sheets``: x0 x1 y0 y1, m).
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from cotbench.data import ros
from cotbench.data.dataset import DatasetError, read_tum_list
from cotbench.data.episode import Episode
from cotbench.data.ros.tf import Poses


def robot_camera_mount() -> tuple[np.ndarray, np.ndarray]:
    """The onboard camera's optical frame in the base (torso) frame: position, quaternion xyzw."""
    import mujoco

    from sim.robot import ROBOT_XML
    from sim.sensors import camera_mount

    _, position, quat = camera_mount(mujoco.MjModel.from_xml_path(str(ROBOT_XML)), "rgbd")
    return position, quat


class _Messages:
    """The ROS 2 messages an export writes, built from the typestore's types."""

    def __init__(self, types: dict) -> None:
        self.T = types

    def header(self, t: float, frame: str):
        ns = ros.to_ns(t)
        T = self.T
        return T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000,
                                                                             nanosec=ns % 1_000_000_000),
                                        frame_id=frame)

    def quaternion(self, q):
        return self.T["geometry_msgs/msg/Quaternion"](x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3]))

    def pose(self, t: float, values: list[str], frame: str):
        T, p = self.T, [float(v) for v in values]
        return T["geometry_msgs/msg/PoseStamped"](header=self.header(t, frame), pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]), orientation=self.quaternion(p[3:])))

    def transform(self, t: float, parent: str, child: str, position, quat):
        T = self.T
        return T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t, parent), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](translation=T["geometry_msgs/msg/Vector3"](
                x=float(position[0]), y=float(position[1]), z=float(position[2])), rotation=self.quaternion(quat)))

    def camera_info(self, cam: dict) -> dict:
        """CameraInfo's fields but its header: the pinhole of ``meta.json``'s camera."""
        return dict(height=cam["height"], width=cam["width"], distortion_model="plumb_bob", d=np.zeros(5),
                    k=np.array([cam["fx"], 0, cam["cx"], 0, cam["fy"], cam["cy"], 0, 0, 1.0]), r=np.eye(3).ravel(),
                    p=np.array([cam["fx"], 0, cam["cx"], 0, 0, cam["fy"], cam["cy"], 0, 0, 0, 1, 0.0]),
                    binning_x=0, binning_y=0, roi=self.T["sensor_msgs/msg/RegionOfInterest"](
                        x_offset=0, y_offset=0, height=0, width=0, do_rectify=False))

    def battery(self, t: float, row: dict, design_capacity_ah: float):
        return self.T["sensor_msgs/msg/BatteryState"](
            header=self.header(t, ros.BASE_FRAME), voltage=float(row["voltage_v"]), temperature=float("nan"),
            current=-float(row["current_a"]), charge=float("nan"), capacity=float("nan"),
            design_capacity=design_capacity_ah, percentage=float("nan"), power_supply_status=2,
            power_supply_health=0, power_supply_technology=3, present=True,
            cell_voltage=np.zeros(0, np.float32), cell_temperature=np.zeros(0, np.float32),
            location="battery", serial_number="")

    def image(self, t: float, pixels: np.ndarray, encoding: str, frame: str = ros.CAMERA_FRAME):
        pixels = np.ascontiguousarray(pixels)
        return self.T["sensor_msgs/msg/Image"](header=self.header(t, frame), height=pixels.shape[0],
                                               width=pixels.shape[1], encoding=encoding, is_bigendian=0,
                                               step=pixels[0].nbytes, data=pixels.view(np.uint8).ravel())


TOPICS = [(ros.COLOUR_TOPIC, "sensor_msgs/msg/Image"), (ros.DEPTH_TOPIC, "sensor_msgs/msg/Image"),
          (ros.CAMERA_INFO_TOPIC, "sensor_msgs/msg/CameraInfo"), ("/tf", "tf2_msgs/msg/TFMessage"),
          ("/tf_static", "tf2_msgs/msg/TFMessage"), (ros.CAMERA_POSE_TOPIC, "geometry_msgs/msg/PoseStamped"),
          (ros.BASE_POSE_TOPIC, "geometry_msgs/msg/PoseStamped"),
          (ros.BASE_ESTIMATE_TOPIC, "geometry_msgs/msg/PoseStamped"),
          (ros.BATTERY_TOPIC, "sensor_msgs/msg/BatteryState"), (ros.JOINTS_TOPIC, "sensor_msgs/msg/JointState"),
          (ros.EPISODE_TOPIC, "std_msgs/msg/String")]  # every topic an export writes, in this order
SHEET = (ros.SHEET_TOPIC, "sensor_msgs/msg/Image")  # written where the episode lies on a loose sheet


def export_episode(episode: str | Path, bag: str | Path) -> Path:
    """The episode at ``episode`` as a new ROS 2 bag at ``bag`` (its path); ``RosError``
    (one line) where the episode is damaged or the bag exists, with no half bag left."""
    ros.need_rosbags("export-rosbag")
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    episode, bag = Path(episode), Path(bag)
    try:
        opened = Episode.open(episode)
    except DatasetError as exc:
        raise ros.RosError(str(exc)) from None
    if bag.exists():
        raise ros.RosError(f"{bag}: exists already")
    ts = get_typestore(Stores.ROS2_HUMBLE)
    msgs = _Messages(ts.types)
    try:
        sheets = _sheets(episode)
        with Writer(bag, version=9) as writer:
            topics = {name: writer.add_connection(name, kind, typestore=ts)
                      for name, kind in TOPICS + ([SHEET] if sheets else [])}

            def put(topic: str, t: float, msg) -> None:
                writer.write(topics[topic], ros.to_ns(t), ts.serialize_cdr(msg, msg.__msgtype__))

            _put_frames(put, msgs, opened, sheets)
            _put_lists(put, msgs, episode, opened.meta)
    except DatasetError as exc:  # an image or file found damaged while exporting: no half bag stays
        shutil.rmtree(bag, ignore_errors=True)
        raise ros.RosError(str(exc)) from None
    return bag


def _sheets(episode: Path) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per loose sheet of ``sheet.npz`` (none without one): its bounds (x0 x1 y0 y1, m) and
    its displacement field per frame (frames, ny, nx, 2; m)."""
    path = episode / "sheet.npz"
    if not path.is_file():
        return []
    with np.load(path, allow_pickle=False) as archive:
        count = sum(name.endswith("_u_m") for name in archive.files)
        return [(archive[f"sheet_{k}_bounds_m"], archive[f"sheet_{k}_u_m"]) for k in range(count)]


def _put_frames(put, msgs: _Messages, opened: Episode, sheets: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """The episode message, the camera mount, then each frame's tf, images, camera info
    and loose sheets."""
    meta, T = opened.meta, msgs.T
    walk = meta["kind"] == "walk"
    info = msgs.camera_info(meta["camera"])
    if walk:
        mount_p, mount_q = robot_camera_mount()
        base_in_camera = Poses(mount_p[None], Rotation.from_quat(mount_q[None]), np.ones(1, bool)).inverse()
    for row, (t, rgb, depth_m, cam_p, cam_q) in enumerate(opened.frames()):  # each image checked as it is read
        if row == 0:
            robot = {"mass_kg": meta["robot"]["mass_kg"]} if walk else None
            laid = [bounds.tolist() for bounds, _ in sheets]
            put(ros.EPISODE_TOPIC, t, T["std_msgs/msg/String"](data=json.dumps(
                {"name": meta["name"], "kind": meta["kind"], "terrain": meta["terrain"], "robot": robot,
                 **({"sheets": laid} if laid else {})})))
            if walk:
                put("/tf_static", t, T["tf2_msgs/msg/TFMessage"](transforms=[
                    msgs.transform(t, ros.BASE_FRAME, ros.CAMERA_FRAME, mount_p, mount_q)]))
        if walk:  # the base as the camera's true pose less the mount
            camera = Poses(cam_p[None], Rotation.from_quat(cam_q[None]), np.ones(1, bool))
            base = camera.compose(base_in_camera)
            moving = msgs.transform(t, ros.WORLD_FRAME, ros.BASE_FRAME, base.position_m[0], base.quat_xyzw[0])
        else:
            moving = msgs.transform(t, ros.WORLD_FRAME, ros.CAMERA_FRAME, cam_p, cam_q)
        put("/tf", t, T["tf2_msgs/msg/TFMessage"](transforms=[moving]))
        put(ros.COLOUR_TOPIC, t, msgs.image(t, rgb, "rgb8"))
        put(ros.DEPTH_TOPIC, t, msgs.image(t, np.where(depth_m > 0, depth_m, np.nan).astype("<f4"),
                                           "32FC1"))  # REP 118: NaN where no data
        put(ros.CAMERA_INFO_TOPIC, t, T["sensor_msgs/msg/CameraInfo"](header=msgs.header(t, ros.CAMERA_FRAME), **info))
        for k, (_, u) in enumerate(sheets):  # each sheet's row of this frame (sheet.npz has a row a frame)
            put(ros.SHEET_TOPIC, t, msgs.image(t, u[row].astype("<f4"), "32FC2", f"sheet_{k}"))


def _put_lists(put, msgs: _Messages, episode: Path, meta: dict) -> None:
    """The episode's pose lists, power log and joint angles."""
    for topic, name in [(ros.CAMERA_POSE_TOPIC, "groundtruth.txt"), (ros.BASE_POSE_TOPIC, "base_groundtruth.txt"),
                        (ros.BASE_ESTIMATE_TOPIC, "trajectory.txt")]:
        if (episode / name).is_file():  # a recorded episode has no ground-truth base
            for t, values in read_tum_list(episode / name):
                put(topic, t, msgs.pose(t, values, ros.WORLD_FRAME))
    battery = ((meta.get("robot") or {}).get("power") or {}).get("battery") or {}
    design_capacity_ah = float(battery.get("capacity_ah", float("nan")))  # BatteryState: NaN if unmeasured
    with open(episode / "power.csv") as f:
        for row in csv.DictReader(f):
            t = float(row["t"])
            put(ros.BATTERY_TOPIC, t, msgs.battery(t, row, design_capacity_ah))
    joints = episode / "joints.csv"
    if joints.is_file() and joints.stat().st_size > 0:
        with open(joints) as f:
            reader = csv.reader(f)
            names = [n.removesuffix("_rad") for n in next(reader)[1:]]
            for row in reader:
                t = float(row[0])
                put(ros.JOINTS_TOPIC, t, msgs.T["sensor_msgs/msg/JointState"](
                    header=msgs.header(t, ros.BASE_FRAME), name=names, position=np.array(row[1:], float),
                    velocity=np.zeros(0), effort=np.zeros(0)))
