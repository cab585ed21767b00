"""import-rosbag: a cotbench export round-trips; a foreign robot's bag (other topics,
JPEG and compressedDepth, a map -> odom -> base_link -> camera tf tree, Odometry, a
discharging BatteryState) imports as ROS 1, ROS 2 sqlite3 and mcap; bad bags are one line."""

import json
import shutil
import struct
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation, Slerp

pytest.importorskip("rosbags")
from rosbags.rosbag1 import Writer as Writer1  # noqa: E402
from rosbags.rosbag2 import StoragePlugin, Writer as Writer2  # noqa: E402
from rosbags.typesys import Stores, get_types_from_msg, get_typestore  # noqa: E402

from cotbench.data.dataset import episode_names, read_poses, read_tum_list, validate  # noqa: E402
from cotbench.data.episode import Episode  # noqa: E402
from cotbench.data.generate import generate  # noqa: E402
from cotbench.data.recipe import load_recipe  # noqa: E402
from cotbench.data.ros.bags import ImportOptions, import_bag  # noqa: E402
from cotbench.data.ros.export import export_episode, robot_camera_mount  # noqa: E402
from cotbench.experiments.benchmark import run  # noqa: E402
from tests.recipes import PAIRING_RECORDING  # noqa: E402

RECIPE = '[dataset]\nname = "bags"\nseed = 5\n' + PAIRING_RECORDING + \
    '[[walk]]\nterrain = "flat"\ndistance_m = 1.2\nrepeats = 2\n'
T_FLOAT = get_typestore(Stores.ROS2_HUMBLE).types["std_msgs/msg/Float64"]
BENCH = {"learners": ["igmn"], "features": ["Lab-M"], "progress": False, "workers": 1}


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    """Two simulated flat walks (320 x 240 at 1 Hz, 1.2 m: past the 0.8 m the camera sees ahead, so views pair)."""
    root = tmp_path_factory.mktemp("bags")
    (root / "recipe.toml").write_text(RECIPE)
    generate(load_recipe(root / "recipe.toml"), root / "sim", workers=2, progress=False)
    return root / "sim"


@pytest.fixture(scope="module")
def round_trip(sim, tmp_path_factory):
    """Each walk exported and imported back with no flags."""
    root = tmp_path_factory.mktemp("round")
    for name in episode_names(sim):
        export_episode(sim / name, root / f"{name}.bag")  # a ROS 2 folder named *.bag, as the README's commands
        import_bag(root / f"{name}.bag", root / "imported", progress=False)
    return root / "imported"


def _depth(path: Path) -> np.ndarray:
    return cv2.imread(str(path), cv2.IMREAD_UNCHANGED).astype(int)


def test_an_exported_battery_is_the_walks_own(sim, tmp_path):
    from rosbags.highlevel import AnyReader

    bag = export_episode(sim / "walk-flat-0", tmp_path / "walk")
    battery = json.loads((sim / "walk-flat-0" / "meta.json").read_text())["robot"]["power"]["battery"]
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        conn = next(c for c in reader.connections if c.topic == "/battery")
        _, _, raw = next(reader.messages(connections=[conn]))
        assert reader.deserialize(raw, conn.msgtype).design_capacity == pytest.approx(battery["capacity_ah"])


def test_an_exported_walk_imports_back_with_no_flags(sim, round_trip):
    assert validate(round_trip) == []
    assert episode_names(round_trip) == episode_names(sim)
    for name in episode_names(sim):
        a, b = sim / name, round_trip / name
        assert Episode.open(b).recorded and Episode.open(b).terrain == "flat"
        assert (a / "rgb.txt").read_text() == (b / "rgb.txt").read_text()
        assert (a / "depth.txt").read_text() == (b / "depth.txt").read_text()
        for _, (file,) in read_tum_list(a / "rgb.txt") + read_tum_list(a / "depth.txt"):
            assert (a / file).read_bytes() == (b / file).read_bytes()  # rgb8 and 32FC1 m hold them exactly
        for poses in ("groundtruth.txt", "trajectory.txt"):
            ta, pa, qa = read_poses(a / poses)
            tb, pb, qb = read_poses(b / poses)
            assert np.array_equal(ta, tb)
            assert np.abs(pa - pb).max() <= 1e-6
            assert (Rotation.from_quat(qa).inv() * Rotation.from_quat(qb)).magnitude().max() <= 1e-6
        assert (a / "power.csv").read_bytes() == (b / "power.csv").read_bytes()
        assert (a / "joints.csv").read_bytes() == (b / "joints.csv").read_bytes()  # at the frames' own stamps
        meta = json.loads((b / "meta.json").read_text())
        assert meta["bag"]["base_pose"] == "/base/pose_estimate" and meta["bag"]["frames"]["world"] == "world"
        assert meta["bag"]["ground_z_m"] == 0.0 and abs(meta["bag"]["floor_z_m"]) < 0.05  # the floor the depth sees
        assert meta["robot"]["mass_kg"] == json.loads((a / "meta.json").read_text())["robot"]["mass_kg"]


@pytest.mark.stress  # 50 s: the files it reads are the originals' byte for byte (the test above)
def test_walk_to_walk_on_the_imported_walks_gives_the_originals_table(sim, round_trip, tmp_path):
    original = run(sim, "walk-to-walk", tmp_path / "a", **BENCH)
    imported = run(round_trip, "walk-to-walk", tmp_path / "b", **BENCH)
    assert [{k: v for k, v in r.items() if k != "wall_s"} for r in original] == \
        [{k: v for k, v in r.items() if k != "wall_s"} for r in imported]


# --------------------------------------------------------------------------- a foreign robot's bag

MAP_TO_ODOM_0 = (np.array([0.5, -0.2, 0.0]), Rotation.from_euler("z", 10, degrees=True))
MAP_TO_ODOM_1 = (np.array([0.56, -0.17, 0.0]), Rotation.from_euler("z", 12, degrees=True))
VOLTS = 11.1  # the foreign robot's battery, as its BatteryState says
BASE_TO_LINK = (np.array([0.135, 0.0, 0.06]), Rotation.from_euler("y", 25, degrees=True))  # camera_link


def _map_to_odom(t: np.ndarray, t0: float, t1: float):
    f = np.clip((t - t0) / (t1 - t0), 0, 1)[:, None]
    rot = Slerp([t0, t1], Rotation.concatenate([MAP_TO_ODOM_0[1], MAP_TO_ODOM_1[1]]))(np.clip(t, t0, t1))
    return (1 - f) * MAP_TO_ODOM_0[0] + f * MAP_TO_ODOM_1[0], rot


def _link_to_optical() -> tuple[np.ndarray, Rotation]:
    """camera_link -> camera_color_optical_frame: the rest of the mount (static)."""
    p, q = robot_camera_mount()
    mount = Rotation.from_quat(q)
    rot = BASE_TO_LINK[1].inv() * mount
    return BASE_TO_LINK[1].inv().apply(p - BASE_TO_LINK[0]), rot


def _compose(a, b):
    return a[0] + a[1].apply(b[0]), a[1] * b[1]


def _inverse(a):
    inv = a[1].inv()
    return -inv.apply(a[0]), inv


class Foreign:
    """A walk as another robot would record it: the facts a test checks the import against."""

    def __init__(self, episode: Path) -> None:
        ep = Episode.open(episode)
        self.frames = list(ep.frames())
        self.t = np.array([f[0] for f in self.frames]) + 1.7e9  # the robot's clock: Unix time
        self.base_t, bp, bq = read_poses(episode / "base_groundtruth.txt")
        self.base_t = self.base_t + 1.7e9
        self.base = (bp, Rotation.from_quat(bq))
        pt, watts = ep.power()
        self.power_t, self.watts = pt + 1.7e9, watts
        self.t0, self.t1 = self.t[0] - 1.0, self.t[-1] + 1.0
        # odometry and tf come at their own stamps, half-way between the frames (interpolated)
        self.pose_t = np.concatenate([[self.base_t[0]], (self.base_t[:-1] + self.base_t[1:]) / 2,
                                      [self.base_t[-1]]])
        slerp = Slerp(self.base_t, self.base[1])
        self.base_at = lambda t: (np.column_stack([np.interp(t, self.base_t, bp[:, k]) for k in range(3)]),
                                  slerp(t))
        self.mass_kg, self.camera = ep.meta["robot"]["mass_kg"], ep.meta["camera"]

    def expected_camera(self, t: np.ndarray):
        """map -> camera_color_optical_frame at ``t``, composed here apart from the import:
        map->odom (slerp) o odom->base (slerp between the odometry's samples) o the statics."""
        odom_base = self._odom_samples()
        slerp = Slerp(self.pose_t, odom_base[1])
        ob = (np.column_stack([np.interp(t, self.pose_t, odom_base[0][:, k]) for k in range(3)]), slerp(t))
        base = _compose(_map_to_odom(t, self.t0, self.t1), ob)
        return _compose(_compose(base, BASE_TO_LINK), _link_to_optical()), base

    def _odom_samples(self):
        return _compose(_inverse(_map_to_odom(self.pose_t, self.t0, self.t1)), self.base_at(self.pose_t))

    def write(self, path: Path, storage: str, skip_depth_of: int = 2) -> Path:
        ros1 = storage == "ros1"
        ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
        if ros1:  # rosbags' Noetic store has no tf2_msgs
            ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage"))
        T = ts.types
        Time = T["builtin_interfaces/msg/Time"]

        def header(t, frame, seq=0):
            ns = int(round(t * 1e9))
            extra = {"seq": seq} if ros1 else {}
            return T["std_msgs/msg/Header"](**extra, stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=frame)

        def tf(t, parent, child, pose):
            p, r = pose
            q = r.as_quat()
            return T["geometry_msgs/msg/TransformStamped"](
                header=header(t, parent), child_frame_id=child, transform=T["geometry_msgs/msg/Transform"](
                    translation=T["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
                    rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))

        messages = []  # (t, topic, msg)
        h, w = self.frames[0][1].shape[:2]
        cam = self.camera
        for k, (t, (_, rgb, depth_m, _, _)) in enumerate(zip(self.t, self.frames)):
            ok, jpeg = cv2.imencode(".jpg", rgb[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 95])
            messages.append((t, "/robot/front/color/compressed", T["sensor_msgs/msg/CompressedImage"](
                header=header(t, "camera_color_optical_frame"), format="rgb8; jpeg compressed bgr8",
                data=jpeg.ravel())))
            info = dict(height=h, width=w, distortion_model="plumb_bob",
                        roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                                  do_rectify=False), binning_x=0, binning_y=0)
            K = [cam["fx"], 0, cam["cx"], 0, cam["fy"], cam["cy"], 0, 0, 1.0]
            P = [cam["fx"], 0, cam["cx"], 0, 0, cam["fy"], cam["cy"], 0, 0, 0, 1, 0.0]
            mats = ({"K": np.array(K), "R": np.eye(3).ravel(), "P": np.array(P), "D": np.zeros(5)} if ros1 else
                    {"k": np.array(K), "r": np.eye(3).ravel(), "p": np.array(P), "d": np.zeros(5)})
            messages.append((t, "/robot/front/color/info", T["sensor_msgs/msg/CameraInfo"](
                header=header(t, "camera_color_optical_frame"), **info, **mats)))
            if k == skip_depth_of:  # a colour frame without depth: dropped and counted
                continue
            mm = np.round(depth_m.astype(np.float64) * 1000).astype(np.uint16)
            ok, png = cv2.imencode(".png", mm)
            data = np.frombuffer(struct.pack("<iff", 0, 0.0, 0.0), np.uint8)
            messages.append((t + 0.004, "/robot/front/depth/compressedDepth", T["sensor_msgs/msg/CompressedImage"](
                header=header(t + 0.004, "camera_color_optical_frame"), format="16UC1; compressedDepth png",
                data=np.concatenate([data, png.ravel()]))))
        # a last colour frame after the last tf: no pose there, dropped
        messages.append((self.t[-1] + 2.0, "/robot/front/color/compressed", T["sensor_msgs/msg/CompressedImage"](
            header=header(self.t[-1] + 2.0, "camera_color_optical_frame"), format="jpeg", data=jpeg.ravel())))
        messages.append((self.t[-1] + 2.004, "/robot/front/depth/compressedDepth", T["sensor_msgs/msg/CompressedImage"](
            header=header(self.t[-1] + 2.004, "camera_color_optical_frame"), format="16UC1; compressedDepth png",
            data=np.concatenate([data, png.ravel()]))))
        TF = T["tf2_msgs/msg/TFMessage"]
        messages.append((self.t0, "/tf_static", TF(transforms=[
            tf(self.t0, "base_link", "camera_link", BASE_TO_LINK),
            tf(self.t0, "camera_link", "camera_color_optical_frame", _link_to_optical())])))
        for t in (self.t0, self.t1):
            p, r = _map_to_odom(np.array([t]), self.t0, self.t1)
            messages.append((t, "/tf", TF(transforms=[tf(t, "map", "odom", (p[0], r[0]))])))
        odom = self._odom_samples()
        for t, p, r in zip(self.pose_t, odom[0], odom[1]):
            messages.append((t, "/tf", TF(transforms=[tf(t, "odom", "base_link", (p, r))])))
            q = r.as_quat()
            pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
                                               orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2],
                                                                                            w=q[3]))
            zero = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
            messages.append((t, "/robot/odom", T["nav_msgs/msg/Odometry"](
                header=header(t, "odom"), child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=zero, angular=zero), covariance=np.zeros(36)))))
        for t, watts in zip(self.power_t, self.watts):
            messages.append((t, "/robot/battery", T["sensor_msgs/msg/BatteryState"](
                header=header(t, "battery"), voltage=VOLTS, temperature=float("nan"), current=-watts / VOLTS,
                charge=float("nan"), capacity=float("nan"), design_capacity=2.2, percentage=float("nan"),
                power_supply_status=2, power_supply_health=0, power_supply_technology=3, present=True,
                cell_voltage=np.zeros(0, np.float32), cell_temperature=np.zeros(0, np.float32), location="",
                serial_number="")))
        messages.sort(key=lambda m: m[0])
        if ros1:
            with Writer1(path) as writer:
                conns = {}
                for t, topic, msg in messages:
                    if topic not in conns:
                        conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=ts)
                    writer.write(conns[topic], int(round(t * 1e9)), ts.serialize_ros1(msg, msg.__msgtype__))
        else:
            plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
            with Writer2(path, version=9, storage_plugin=plugin) as writer:
                conns = {}
                for t, topic, msg in messages:
                    if topic not in conns:
                        conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=ts)
                    writer.write(conns[topic], int(round(t * 1e9)), ts.serialize_cdr(msg, msg.__msgtype__))
        return path


FOREIGN = ImportOptions(colour_topic="/robot/front/color/compressed",
                        depth_topic="/robot/front/depth/compressedDepth",
                        camera_info_topic="/robot/front/color/info", power_topic="/robot/battery",
                        base_pose_topic="/robot/odom", world_frame="map", terrain="flat", name="robot-walk")


@pytest.fixture(scope="module")
def foreign(sim):
    return Foreign(sim / "walk-flat-1")


@pytest.mark.parametrize("storage", ["ros1", "sqlite3", "mcap"])
def test_a_foreign_robots_bag_imports_with_flags(foreign, tmp_path, storage):
    bag = foreign.write(tmp_path / ("walk.bag" if storage == "ros1" else "walk"), storage)
    summary = import_bag(bag, tmp_path / "ds", replace(FOREIGN, mass_kg=foreign.mass_kg),
                         progress=False)
    assert validate(tmp_path / "ds") == []
    episode = tmp_path / "ds" / "robot-walk"
    n = len(foreign.t)
    assert summary["colour_frames"] == n + 1 and summary["written"] == n - 1
    assert summary["dropped"]["without_depth"] == 1 and summary["dropped"]["without_pose"] == 1
    meta = json.loads((episode / "meta.json").read_text())
    assert meta["bag"]["storage"] == storage and meta["source"] == "recorded"
    assert "negative" in meta["bag"]["power"]
    t, p, q = read_poses(episode / "groundtruth.txt")
    kept = np.delete(foreign.t, 2)
    assert np.allclose(t, kept, atol=1e-6)
    camera, base = foreign.expected_camera(kept)
    assert np.abs(p - camera[0]).max() < 2e-6
    assert (Rotation.from_quat(q).inv() * camera[1]).magnitude().max() < 2e-6
    _, bp, _ = read_poses(episode / "trajectory.txt")
    assert np.abs(bp - base[0]).max() < 2e-6
    power_t, watts = Episode.open(episode).power()
    assert np.allclose(watts, foreign.watts, atol=1e-4 * VOLTS + 1e-6)  # 0.1 mA of current at 4 decimals
    depth = _depth(episode / read_tum_list(episode / "depth.txt")[0][1][0])
    original = np.round(foreign.frames[0][2].astype(np.float64) * 1000).astype(int) * 5
    assert np.array_equal(depth, original)


def test_a_foreign_walk_is_benchmarked_with_simulated_ones(foreign, sim, tmp_path):
    """Learn on a simulated flat walk, infer on the robot's."""
    mixed = tmp_path / "mixed"
    shutil.copytree(sim, mixed)
    index = json.loads((mixed / "dataset.json").read_text())
    index["episodes"] = ["walk-flat-0"]
    (mixed / "dataset.json").write_text(json.dumps(index))
    shutil.rmtree(mixed / "walk-flat-1")
    killed = mixed / ".walk.partial-99999-x1"  # what a SIGKILLed import leaves
    (killed / "rgb").mkdir(parents=True)
    bag = foreign.write(tmp_path / "walk", "sqlite3")
    import_bag(bag, mixed, replace(FOREIGN, mass_kg=foreign.mass_kg), progress=False)
    assert not killed.exists()
    assert episode_names(mixed) == ["walk-flat-0", "robot-walk"]
    rows = run(mixed, "walk-to-walk", tmp_path / "out", **BENCH)
    assert all(r["n_infer"] > 0 and np.isfinite(r["mean_abs_error"]) for r in rows)


# --------------------------------------------------------------------------- bad bags


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cotbench.cli", "import-rosbag", *args, "--quiet"],
                          capture_output=True, text=True)


def _one_line(proc, *words):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for word in words:
        assert word in lines[0], lines[0]


def test_bad_bags_end_in_one_line_naming_what_is_missing(foreign, sim, tmp_path):
    bag = foreign.write(tmp_path / "walk", "sqlite3")
    out = tmp_path / "out"
    flags = ["--rgb-topic", "/robot/front/color/compressed", "--depth-topic", "/robot/front/depth/compressedDepth",
             "--camera-info-topic", "/robot/front/color/info", "--power-topic", "/robot/battery",
             "--base-pose-topic", "/robot/odom", "--world-frame", "map", "--mass-kg", "2.8"]
    _one_line(_cli(str(bag), "--out", str(out)), "no colour topic", "/robot/odom (nav_msgs/Odometry")
    _one_line(_cli(str(bag), "--out", str(out), *flags[:-2]), "mass", "--mass-kg")
    _one_line(_cli(str(bag), "--out", str(out), *flags, "--power-topic", "/robot/odom"), "not a power topic")
    _one_line(_cli(str(bag), "--out", str(out), *flags, "--world-frame", "earth"), "tf", "earth")
    _one_line(_cli(str(bag), "--out", str(out), *flags, "--base-pose-topic", "/nothing"), "no topic /nothing")
    _one_line(_cli(str(bag), "--out", str(out), *flags, "--max-dt", "0.001"), "a walk needs 2")
    for name in ("../outside", "", "dataset.json", "w" * 300):  # outside, no name, the index, past NAME_MAX
        _one_line(_cli(str(bag), "--out", str(out), *flags, "--name", name), "plain folder name")
    export_episode(sim / "walk-flat-0", tmp_path / "sim.bag2")
    _one_line(_cli(str(tmp_path / "sim.bag2"), "--out", str(out), "--power-topic", "/joint_states"),
              "not a power topic")
    corrupt = tmp_path / "corrupt.bag"
    corrupt.write_bytes((bag / "walk.db3").read_bytes()[:5000] if (bag / "walk.db3").exists() else b"#ROSBAG V2.0\n")
    _one_line(_cli(str(corrupt), "--out", str(out)), "corrupt.bag", "cannot be read")
    truncated = tmp_path / "truncated.bag"
    ros1 = foreign.write(tmp_path / "whole.bag", "ros1")
    truncated.write_bytes(ros1.read_bytes()[: ros1.stat().st_size // 2])
    _one_line(_cli(str(truncated), "--out", str(out), *flags), "truncated.bag")
    again = shutil.copytree(bag, tmp_path / "again" / bag.name)  # another robot's folder, the same bag name
    _one_line(_cli(str(bag), str(again), "--out", str(out), *flags), "each would be episode", "--name")
    for inside in (sim / "walk-flat-0", sim / "walk-flat-0" / "more"):  # a dataset nested in another's episode
        _one_line(_cli(str(bag), "--out", str(inside), *flags), "inside the dataset", str(sim))
    assert not (sim / "walk-flat-0" / "more").exists() and not (sim / "walk-flat-0" / "dataset.json").exists()
    assert not out.exists()  # nothing half-written


def _rewrite(source: Path, target: Path, drop: tuple[str, ...] = (), frame_of: dict[str, str] | None = None,
             edit: dict[str, object] | None = None) -> Path:
    """A copy of a ROS 2 bag without the messages of ``drop`` (their topics stay, empty),
    with the frame ids of ``frame_of`` (topic -> frame) changed and the messages of
    ``edit`` (topic -> a function changing a message in place) changed."""
    from rosbags.rosbag2 import Reader

    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(source) as reader, Writer2(target, version=9) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=ts) for c in reader.connections}
        for conn, t, raw in reader.messages():
            if conn.topic in drop:
                continue
            if conn.topic in (frame_of or {}):
                msg = ts.deserialize_cdr(raw, conn.msgtype)
                msg.header.frame_id = frame_of[conn.topic]
                raw = ts.serialize_cdr(msg, conn.msgtype)
            if conn.topic in (edit or {}):
                msg = ts.deserialize_cdr(raw, conn.msgtype)
                edit[conn.topic](msg)
                raw = ts.serialize_cdr(msg, conn.msgtype)
            writer.write(conns[conn.id], t, raw)
    return target


def test_a_power_topic_in_watts_and_a_lower_frame_rate(sim, tmp_path):
    """A Float64 power topic (W, stamped when recorded) in place of BatteryState, and
    --rate-hz keeping at most that many frames a second."""
    from rosbags.rosbag2 import Reader

    export = export_episode(sim / "walk-flat-0", tmp_path / "sim")
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(export) as reader, Writer2(tmp_path / "watts", version=9) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=ts) for c in reader.connections
                 if c.topic != "/battery"}
        power = writer.add_connection("/power", "std_msgs/msg/Float64", typestore=ts)
        for conn, t, raw in reader.messages():
            if conn.topic == "/battery":
                msg = ts.deserialize_cdr(raw, conn.msgtype)
                watts = T_FLOAT(data=float(msg.voltage) * -float(msg.current))
                writer.write(power, t, ts.serialize_cdr(watts, watts.__msgtype__))
            else:
                writer.write(conns[conn.id], t, raw)
    summary = import_bag(tmp_path / "watts", tmp_path / "ds", ImportOptions(power_topic="/power", rate_hz=0.5),
                         progress=False)
    episode = tmp_path / "ds" / "walk-flat-0"
    assert validate(tmp_path / "ds") == []
    assert (episode / "power.csv").read_text().splitlines()[0] == "t,power_w"
    t, watts = Episode.open(episode).power()
    t0, watts0 = Episode.open(sim / "walk-flat-0").power()
    assert np.allclose(t, t0, atol=1e-6) and np.allclose(watts, watts0, atol=1e-3)
    frames = read_tum_list(episode / "rgb.txt")
    assert summary["dropped"]["thinned"] > 0 and np.diff([t for t, _ in frames]).min() >= 2.0 - 1e-6


def test_bags_without_frames_power_or_a_tf_chain_and_unregistered_depth_are_refused(sim, tmp_path):
    export = export_episode(sim / "walk-flat-0", tmp_path / "sim")
    out = str(tmp_path / "out")
    _one_line(_cli(str(_rewrite(export, tmp_path / "a", frame_of={"/camera/depth/image_raw": "camera_depth_optical"})),
                   "--out", out), "not registered", "aligned_depth_to_color")
    _one_line(_cli(str(_rewrite(export, tmp_path / "b", drop=("/camera/color/image_raw",))), "--out", out),
              "/camera/color/image_raw", "holds no messages")
    _one_line(_cli(str(_rewrite(export, tmp_path / "c", drop=("/battery",))), "--out", out), "/battery",
              "holds no messages")
    _one_line(_cli(str(_rewrite(export, tmp_path / "d", drop=("/tf_static",))), "--out", out), "tf",
              "camera_optical")
    def later(msg):  # a battery on another clock: no walk may be left without labels
        msg.header.stamp.sec += 1000

    def amps_x1000(msg):  # a current no robot's battery gives: validate's own bounds, before the rename
        msg.current *= 1000

    _one_line(_cli(str(_rewrite(export, tmp_path / "e", edit={"/battery": later})), "--out", out),
              "do not overlap in time", "power")
    _one_line(_cli(str(_rewrite(export, tmp_path / "f", edit={"/battery": amps_x1000})), "--out", out),
              "power.csv", "sim/limits.py")

    def zero_rotation(msg):
        msg.transforms[0].transform.rotation.w = 0.0

    _one_line(_cli(str(_rewrite(export, tmp_path / "g", edit={"/tf": zero_rotation})), "--out", out),
              "unit quaternion", "tf2")

    def raised(msg):  # a world frame whose origin lies half a metre below the floor
        msg.transforms[0].transform.translation.z += 0.5

    on_a_raised_frame = _rewrite(export, tmp_path / "h", edit={"/tf": raised})
    _one_line(_cli(str(on_a_raised_frame), "--out", out), "the floor the depth sees lies at z = 0.", "--ground-z")
    _one_line(_cli(str(on_a_raised_frame), "--out", out, "--ground-z", "nan"), "--ground-z", "finite")
    assert _cli(str(on_a_raised_frame), "--out", str(tmp_path / "level"), "--ground-z", "0.5").returncode == 0
    (level,) = (tmp_path / "level").glob("walk-*")
    _, original, _ = read_poses(sim / "walk-flat-0" / "groundtruth.txt")
    assert np.abs(read_poses(level / "groundtruth.txt")[1] - original).max() < 1e-5  # the camera, back on its floor
    assert json.loads((level / "meta.json").read_text())["bag"]["ground_z_m"] == 0.5
    (tmp_path / "empty").mkdir()
    _one_line(_cli(str(tmp_path / "empty"), "--out", out), "not a ROS 2 bag", "metadata.yaml")
    _one_line(_cli(str(sim / "walk-flat-0"), "--out", out), "a cotbench episode, not a ROS 2 bag")
    assert not Path(out).exists()


def test_a_walk_on_a_loose_sheet_exports_and_imports_its_sheet(tmp_path):
    """sheet.npz goes into the bag (/cotbench/sheet, 32FC2 per sheet and frame, the bounds in
    the episode message) and comes back from it array for array."""
    (tmp_path / "r.toml").write_text('[dataset]\nname = "sheet"\nseed = 0\n[recording]\nrate_hz = 2.0\n'
                                     'width_px = 64\nheight_px = 48\n[[walk]]\nterrain = "black"\ndistance_m = 0.35\n')
    generate(load_recipe(tmp_path / "r.toml"), tmp_path / "sim", workers=1, progress=False)
    bag = export_episode(tmp_path / "sim" / "walk-black-0", tmp_path / "black.bag")
    import_bag(bag, tmp_path / "imported", progress=False)
    assert validate(tmp_path / "imported") == []
    with np.load(tmp_path / "sim" / "walk-black-0" / "sheet.npz") as a, \
            np.load(tmp_path / "imported" / "walk-black-0" / "sheet.npz") as b:
        assert sorted(a.files) == sorted(b.files) == ["sheet_0_bounds_m", "sheet_0_u_m", "t"]
        assert np.array_equal(a["sheet_0_u_m"], b["sheet_0_u_m"]) and np.abs(a["sheet_0_u_m"]).max() > 0
        assert np.array_equal(a["sheet_0_bounds_m"], b["sheet_0_bounds_m"])
        assert np.abs(a["t"] - b["t"]).max() < 1e-6
