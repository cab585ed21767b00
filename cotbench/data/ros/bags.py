"""A robot's recordings in: ROS 1 ``.bag`` and ROS 2 bags (sqlite3, mcap) to episodes.

``import_bag(bag, dataset, options)`` reads a bag through ``rosbags``' ``AnyReader`` and
writes one walk episode into the dataset folder (adding it to ``dataset.json``, or making
one), in the format :mod:`cotbench.data.dataset` documents, so that ``validate``,
``features``, ``benchmark`` and ``costmap`` read it as they read a generated walk.

How each file is filled (``datasets/README.md`` says the same):

- ``rgb/``: the colour topic (sensor_msgs/Image rgb8 or bgr8, or CompressedImage jpeg or
  png), at its header stamps; ``depth/``: the depth topic (Image 16UC1 in mm or 32FC1 in
  m, or compressedDepth), converted to 1/5000 m (0 = no data, and beyond 13.1 m, which
  the TUM format cannot hold). Depth must be registered to the colour camera: the same
  frame id and size; it is refused otherwise. Images with lens distortion in their
  CameraInfo are undistorted (colour bilinear, depth nearest) to the pinhole ``K``.
- Each colour frame is paired with a depth frame by TUM's rule (nearest, one to one,
  within ``max_dt_s``) and needs a camera pose and a base pose at its stamp; frames
  without are dropped and counted, never paired apart.
- ``groundtruth.txt``: the camera's optical frame in the world frame, from ``/tf`` and
  ``/tf_static`` (the chain from the world frame to the image's frame id, dynamic links
  interpolated, never extrapolated), or from the base pose and the static base-to-camera
  transform. For a robot this is its localization, not ground truth.
- ``trajectory.txt``: the base's pose in the world frame at each frame: a PoseStamped,
  PoseWithCovarianceStamped or Odometry topic (brought into the world frame through tf
  where its frame differs), or the tf chain to the base frame.
- ``power.csv``: sensor_msgs/BatteryState as ``t,voltage_v,current_a`` with the current's
  magnitude (ROS has discharge negative; both signs are taken and the one seen is
  recorded), or a std_msgs Float32/Float64 power topic (W) as ``t,power_w``; every sample.
- ``meta.json``: ``source: recorded``, the bag's path and SHA-256, the topics and frames
  used, what was dropped; the terrain named for the bag (or ``unknown``), the robot's
  mass. No label map: the walk's terrain is the one named.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import struct
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from tqdm import tqdm

from cotbench.data import ros
from cotbench.data.dataset import (DEPTH_SCALE, FORMAT, PARTIAL, POWER_HEADERS, UNITS, check_episode,
                                   enclosing_dataset, match_times, pose_line, power_row, remove_partials, stamp,
                                   tum_header, write_npz)
from cotbench.data.episode import hash_files
from cotbench.data.pinhole import back_project, to_world
from cotbench.data.ros.tf import Poses, TfError, TfTree, interpolate
from cotbench.locks import output_lock
from cotbench.versions import software

UNKNOWN_TERRAIN = "unknown"
IMAGE = ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage")
POSE = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/PoseWithCovarianceStamped", "nav_msgs/msg/Odometry")
POWER = ("sensor_msgs/msg/BatteryState", "std_msgs/msg/Float32", "std_msgs/msg/Float64")
TF = ("tf2_msgs/msg/TFMessage", "tf/msg/tfMessage")
REGISTERED_HINT = ("record depth registered to colour (realsense2_camera: align_depth.enable:=true, "
                   "/camera/aligned_depth_to_color/image_raw; openni2: depth_registration:=true, "
                   "/camera/depth_registered/image_raw)")


@dataclass(frozen=True)
class ImportOptions:
    """What to read from a bag; ``None``: the first of the defaults (:mod:`cotbench.data.ros`) it holds."""

    colour_topic: str | None = None
    depth_topic: str | None = None
    camera_info_topic: str | None = None
    power_topic: str | None = None
    base_pose_topic: str | None = None  # None: the first default topic held, else the tf chain to base_frame
    world_frame: str | None = None  # None: the root of the camera's tf tree
    base_frame: str = ros.BASE_FRAME
    camera_pose: str = "tf"  # "tf": the chain to the image's frame; "base": base pose + static base-to-camera
    max_dt_s: float = 0.02  # TUM associate.py's default
    rate_hz: float | None = None  # keep at most this many frames a second (None: all)
    terrain: str | None = None  # None: the bag's /cotbench/episode, else "unknown"
    mass_kg: float | None = None  # None: the bag's /cotbench/episode; required otherwise
    name: str | None = None  # None: the bag's /cotbench/episode, else walk-<bag name>
    joints_topic: str | None = None  # None: /joint_states where the bag holds it (else joints.csv stays empty)
    ground_z_m: float | None = None  # the floor's height in the world frame (None: the floor must be at z = 0)


@dataclass
class _Read:
    """What one pass over the bag gathered (images are written as they come)."""

    colour: list[tuple[float, str, tuple[int, int]]] = field(default_factory=list)  # stamp, frame id, (h, w)
    depth: list[tuple[float, str, tuple[int, int]]] = field(default_factory=list)
    duplicates: int = 0
    far_depth: int = 0  # depth pixels beyond what the TUM format holds, set to no data
    tf: TfTree = field(default_factory=TfTree)
    base: list[tuple[float, str, np.ndarray, np.ndarray]] = field(default_factory=list)
    power: list[tuple[float, float, float]] = field(default_factory=list)  # t, volts (nan: a power topic), A or W
    joints: list[tuple[float, tuple[str, ...], np.ndarray]] = field(default_factory=list)  # stamp, names, rad
    sheets: list[tuple[float, str, np.ndarray]] = field(default_factory=list)  # stamp, sheet_<k>, (ny, nx, 2) m
    current_signs: list[int] = field(default_factory=lambda: [0, 0])  # samples with negative, positive current


def _listing(connections) -> str:
    return ", ".join(f"{c.topic} ({c.msgtype.replace('/msg/', '/')}, {c.msgcount})" for c in
                     sorted(connections, key=lambda c: c.topic)) or "no topics"


def _fail(bag: Path, what: str, connections=()) -> ros.RosError:
    held = f"; the bag holds: {_listing(connections)}" if connections is not None else ""
    return ros.RosError(f"{bag}: {what}{held}")


def _pick(bag: Path, connections, given: str | None, defaults: Sequence[str], types: Sequence[str], what: str,
          flag: str, required: bool = True):
    """The connection of the given topic, or of the first default the bag holds."""
    by_topic = {c.topic: c for c in connections}
    if given is not None:
        if given not in by_topic:
            raise _fail(bag, f"no topic {given} ({what}, {flag})", connections)
        chosen = by_topic[given]
    else:
        chosen = next((by_topic[t] for t in defaults if t in by_topic), None)
        if chosen is None:
            if not required:
                return None
            raise _fail(bag, f"no {what} topic (tried {', '.join(defaults)}; give {flag})", connections)
    if chosen.msgtype not in types:
        raise _fail(bag, f"{chosen.topic} is a {chosen.msgtype}, not a {what} topic "
                         f"({' or '.join(t.replace('/msg/', '/') for t in types)})", connections)
    if chosen.msgcount == 0:
        if not required and given is None:  # an optional default topic left empty: as if absent
            return None
        raise _fail(bag, f"{chosen.topic} ({what}) holds no messages", connections)
    return chosen


def _image(msg, depth: bool) -> tuple[np.ndarray, str]:
    """A decoded image: colour as BGR uint8, depth in metres float32 (0 = no data)."""
    if msg.__msgtype__.endswith("CompressedImage"):
        fmt = msg.format.lower()
        data = np.asarray(msg.data, np.uint8)
        if depth:
            if "compresseddepth" not in fmt or "rvl" in fmt:
                raise ValueError(f"depth format {msg.format!r} not read (16UC1 or 32FC1; compressedDepth png)")
            png = data[12:]  # a 12-byte header: format, and the inverse-depth quantisation of 32FC1
            raw = cv2.imdecode(png, cv2.IMREAD_UNCHANGED)
            if raw is None:
                raise ValueError("compressedDepth image that does not decode")
            if fmt.startswith("32fc1"):
                _, quant_a, quant_b = struct.unpack("<iff", data[:12].tobytes())
                value = raw.astype(np.float32)
                with np.errstate(divide="ignore"):
                    metres = np.where(raw > 0, quant_a / (value - quant_b), 0.0)
                return metres.astype(np.float32), "32FC1"
            return raw.astype(np.float32) / 1000.0, "16UC1"
        if not any(k in fmt for k in ("jpeg", "jpg", "png")):
            raise ValueError(f"colour format {msg.format!r} not read (jpeg, png)")
        image = cv2.imdecode(data, cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError("compressed colour image that does not decode")
        return image, fmt
    h, w, step, encoding = msg.height, msg.width, msg.step, msg.encoding
    data = np.asarray(msg.data, np.uint8)
    if len(data) < h * step:
        raise ValueError(f"image of {len(data)} bytes for {h} rows of {step}")
    rows = data[: h * step].reshape(h, step)
    if depth:
        kinds = {"16UC1": ("u2", 1e-3), "mono16": ("u2", 1e-3), "32FC1": ("f4", 1.0)}
        if encoding not in kinds:
            raise ValueError(f"depth encoding {encoding!r} not read (16UC1 in mm, 32FC1 in m)")
        dtype, scale = kinds[encoding]
        dtype = (">" if msg.is_bigendian else "<") + dtype
        values = rows[:, : w * np.dtype(dtype).itemsize].copy().view(dtype).astype(np.float32) * scale
        return values, encoding
    if encoding not in ("rgb8", "bgr8"):
        raise ValueError(f"colour encoding {encoding!r} not read (rgb8, bgr8)")
    pixels = rows[:, : 3 * w].reshape(h, w, 3)
    return np.ascontiguousarray(pixels[..., ::-1] if encoding == "rgb8" else pixels), encoding


def _depth_png(metres: np.ndarray) -> tuple[np.ndarray, int]:
    """Depth at 1/5000 m; no data (0, NaN, negative) and what 16 bits cannot hold (beyond
    13.1 m) as 0, counted."""
    scaled = np.where(np.isfinite(metres) & (metres > 0), np.round(metres.astype(np.float64) * DEPTH_SCALE), 0.0)
    far = scaled > 65535
    scaled[far] = 0
    return scaled.astype(np.uint16), int(far.sum())


def _calibration(info, name: str) -> np.ndarray:
    """A CameraInfo matrix: ``k``, ``d`` in ROS 2, ``K``, ``D`` in ROS 1."""
    return np.asarray(getattr(info, name, None) if hasattr(info, name) else getattr(info, name.upper()), float)


class _Undistort:
    """Maps a distorted image to the pinhole camera ``K`` (identity where the CameraInfo has no distortion)."""

    def __init__(self, info) -> None:
        self.k = _calibration(info, "k").reshape(3, 3)
        d = _calibration(info, "d")
        self.model = info.distortion_model
        self.maps = None
        if d.size and np.any(d != 0):
            size = (info.width, info.height)
            if self.model in ("plumb_bob", "rational_polynomial"):
                self.maps = cv2.initUndistortRectifyMap(self.k, d, None, self.k, size, cv2.CV_32FC1)
            elif self.model == "equidistant":
                self.maps = cv2.fisheye.initUndistortRectifyMap(self.k, d[:4], None, self.k, size, cv2.CV_32FC1)
            else:
                raise ValueError(f"distortion model {self.model!r} not read (plumb_bob, rational_polynomial, "
                                 "equidistant)")

    def __call__(self, image: np.ndarray, depth: bool) -> np.ndarray:
        if self.maps is None:
            return image
        return cv2.remap(image, *self.maps, cv2.INTER_NEAREST if depth else cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def _pose(msg) -> tuple[np.ndarray, np.ndarray]:
    pose = msg.pose.pose if msg.__msgtype__ != "geometry_msgs/msg/PoseStamped" else msg.pose
    p, q = pose.position, pose.orientation
    return np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w])


def bag_sha256(bag: Path) -> str:
    """Hash of a bag: its file, or every file of a ROS 2 bag's folder (names and bytes)."""
    if bag.is_file():
        return hash_files(hashlib.sha256(), bag.parent, [bag.name])
    return hash_files(hashlib.sha256(), bag, sorted(str(p.relative_to(bag)) for p in bag.rglob("*") if p.is_file()))


def _episode_message(reader, connections) -> dict[str, Any]:
    """The bag's /cotbench/episode (a cotbench export), or nothing."""
    conn = next((c for c in connections if c.topic == ros.EPISODE_TOPIC and c.msgtype == "std_msgs/msg/String"), None)
    if conn is None:
        return {}
    for _, _, msg in reader.messages(connections=[conn]):
        try:
            value = json.loads(msg.data)
        except ValueError:
            return {}
        return value if isinstance(value, dict) else {}
    return {}


def _world_poses(bag: Path, read: _Read, world: str, times: np.ndarray) -> Poses:
    """The base pose topic's poses at ``times``, in the world frame."""
    samples = sorted(read.base, key=lambda s: s[0])
    t = np.array([s[0] for s in samples])
    keep = np.concatenate([[True], np.diff(t) > 0])  # one pose per stamp
    t = t[keep]
    frames = {s[1].lstrip("/") for s in samples}
    if len(frames) > 1:
        raise _fail(bag, f"the base pose topic changes frame ({', '.join(sorted(frames))})", None)
    poses = interpolate(t, np.array([s[2] for s in samples])[keep], np.array([s[3] for s in samples])[keep], times)
    frame = frames.pop()
    if frame == world:
        return poses
    if not read.tf:
        raise _fail(bag, f"the base poses are in frame {frame!r}, not {world!r}, and the bag has no tf to relate them",
                    None)
    return read.tf.lookup(world, frame, times).compose(poses)


def _read_bag(bag: Path, reader, conns: dict[str, Any], tmp: Path, undistort: _Undistort, progress: bool) -> _Read:
    """One pass over the bag: images decoded and written into ``tmp`` as they come (in
    threads: OpenCV releases the GIL), the rest gathered."""
    read = _Read()
    wanted = list({id(c): c for c in conns.values() if c is not None}.values())
    roles: dict[int, list[str]] = {}  # what each connection serves (one topic may serve two roles)
    for role, conn in conns.items():
        roles.setdefault(id(conn), []).append(role)
    tf_conns = [c for c in reader.connections if c.topic in ("/tf", "/tf_static") and c.msgtype in TF]
    seen: dict[str, set[str]] = {"colour": set(), "depth": set()}
    workers = os.cpu_count() or 1
    with ThreadPoolExecutor(workers) as pool:
        pending = []

        def write(path: Path, image: np.ndarray) -> None:
            if not cv2.imwrite(str(path), image):
                raise OSError(f"could not write {path}")

        total = sum(c.msgcount for c in wanted + tf_conns)
        with tqdm(total=total, desc=f"import {bag.name}", unit="msg", disable=not progress, leave=False) as bar:
            for conn, bag_ns, msg in reader.messages(connections=wanted + tf_conns):
                bar.update()
                if conn in tf_conns:
                    for tr in msg.transforms:
                        p, q = tr.transform.translation, tr.transform.rotation
                        read.tf.add(tr.header.frame_id, tr.child_frame_id, ros.stamp_s(tr.header.stamp),
                                    [p.x, p.y, p.z], [q.x, q.y, q.z, q.w], static=conn.topic == "/tf_static")
                    continue
                for role in roles[id(conn)]:
                    if role in ("colour", "depth"):
                        t = ros.stamp_s(msg.header.stamp)
                        name = stamp(t)
                        if name in seen[role]:
                            read.duplicates += 1
                            continue
                        seen[role].add(name)
                        image, _ = _image(msg, depth=role == "depth")
                        image = undistort(image, depth=role == "depth")
                        if role == "depth":
                            image, far = _depth_png(image)
                            read.far_depth += far
                        folder = "rgb" if role == "colour" else "depth"
                        pending.append(pool.submit(write, tmp / folder / f"{name}.png", image))
                        getattr(read, role).append((t, msg.header.frame_id.lstrip("/"), image.shape[:2]))
                        if len(pending) > 4 * workers:  # bounded: images wait in memory only so long
                            pending.pop(0).result()
                    elif role == "sheet":
                        read.sheets.append((ros.stamp_s(msg.header.stamp), msg.header.frame_id, _sheet_field(msg)))
                    elif role == "joints":
                        read.joints.append((ros.stamp_s(msg.header.stamp), tuple(msg.name),
                                            np.asarray(msg.position, float)))
                    elif role == "base":
                        read.base.append((ros.stamp_s(msg.header.stamp), msg.header.frame_id, *_pose(msg)))
                    elif role == "power":
                        if conn.msgtype == "sensor_msgs/msg/BatteryState":
                            read.current_signs[int(msg.current > 0)] += msg.current != 0
                            read.power.append((ros.stamp_s(msg.header.stamp), float(msg.voltage),
                                               abs(float(msg.current))))
                        else:  # a plain power topic has no header: the time it was recorded
                            read.power.append((bag_ns * 1e-9, float("nan"), float(msg.data)))
        for job in pending:
            job.result()
    return read


@contextmanager
def _reading(bag: Path) -> Iterator[None]:
    """Reading the bag itself (opening it, its messages, deserialising one): what a damaged
    or foreign file raises there (rosbags' errors, a message that does not deserialise, a
    database that is not one) is one line naming the bag."""
    import sqlite3

    from rosbags.highlevel import AnyReaderError
    from rosbags.rosbag1 import ReaderError as Ros1Error
    from rosbags.rosbag2 import ReaderError as Ros2Error
    from rosbags.serde import SerdeError
    from rosbags.typesys import TypesysError

    try:
        yield
    except (AnyReaderError, Ros1Error, Ros2Error, SerdeError, TypesysError, sqlite3.DatabaseError, struct.error,
            IndexError, KeyError, EOFError, UnicodeDecodeError, ValueError) as exc:
        raise ros.RosError(f"{bag}: cannot be read as a ROS bag ({type(exc).__name__}: "
                           f"{str(exc).splitlines()[0] if str(exc) else 'damaged'})") from None


class _Reader:
    """An open ``AnyReader`` whose reading errors are :func:`_reading`'s one line."""

    def __init__(self, bag: Path, reader) -> None:
        self.bag, self._reader = bag, reader
        self.connections = reader.connections

    def messages(self, connections):
        """(connection, bag time ns, message) in time order, deserialised."""
        with _reading(self.bag):
            for conn, bag_ns, raw in self._reader.messages(connections=connections):
                yield conn, bag_ns, self._reader.deserialize(raw, conn.msgtype)


@contextmanager
def _opened(bag: Path) -> Iterator[_Reader]:
    """The bag, open for reading; ``RosError`` naming it where it is none."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    if not bag.exists():
        raise ros.RosError(f"{bag}: no such bag")
    if bag.is_dir() and not (bag / "metadata.yaml").is_file():
        what = "a cotbench episode" if (bag / "meta.json").exists() else "a folder"
        raise ros.RosError(f"{bag}: {what}, not a ROS 2 bag (a bag folder holds metadata.yaml)")
    with tempfile.TemporaryDirectory() as alias:
        source = bag
        if bag.is_dir() and bag.suffix == ".bag":  # AnyReader takes any *.bag for ROS 1: a ROS 2 bag
            source = Path(alias) / "rosbag2"  # folder of that name is read through a link without it
            source.symlink_to(bag.resolve(), target_is_directory=True)
        with _reading(bag):
            opened = AnyReader([source], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
            opened.open()
        try:
            yield _Reader(bag, opened)
        finally:
            opened.close()


def _episode_name(bag: Path, held: dict[str, Any], options: ImportOptions) -> str:
    """The episode a bag becomes: ``--name``, else the name a cotbench export holds, else
    ``walk-<bag's name>``."""
    if options.name is not None:
        return options.name  # "" is no name: the index refuses it
    return held.get("name") or f"walk-{bag.stem if bag.is_file() else bag.name}"


def episode_name(bag: str | Path, options: ImportOptions = ImportOptions()) -> str:
    """The episode name that :func:`import_bag` gives ``bag`` (it opens the bag)."""
    ros.need_rosbags("import-rosbag")
    with _opened(Path(bag)) as reader:
        return _episode_name(Path(bag), _episode_message(reader, reader.connections), options)


def import_bag(bag: str | Path, dataset: str | Path, options: ImportOptions = ImportOptions(),
               progress: bool = True) -> dict[str, Any]:
    """Import one bag as a walk episode of ``dataset``; its summary. ``RosError`` (one
    line naming the bag, what is missing, and the topics the bag holds) otherwise, with
    nothing written."""
    ros.need_rosbags("import-rosbag")
    bag, dataset = Path(bag), Path(dataset)
    outer = enclosing_dataset(dataset)
    if outer is not None or (dataset / "meta.json").exists():
        raise ros.RosError(f"{dataset}: " + (f"inside the dataset {outer}" if outer else "an episode folder")
                           + "; give --out the dataset folder itself")
    made = not dataset.exists()  # removed again if the import fails: nothing half-written stays
    with _opened(bag) as reader, output_lock(dataset, f"cotbench import-rosbag {bag}"):
        if not made:
            remove_partials(dataset)  # what a killed import or generate left: under the lock, no one writes them
        tmp = Path(tempfile.mkdtemp(prefix=f".{bag.name}{PARTIAL}{os.getpid()}-", dir=dataset))
        try:
            (tmp / "rgb").mkdir()
            (tmp / "depth").mkdir()
            summary = _import_walk(bag, dataset, reader, tmp, options, progress)
        except BaseException:
            shutil.rmtree(dataset if made else tmp, ignore_errors=True)
            raise
    return summary


def _import_walk(bag: Path, dataset: Path, reader, tmp: Path, options: ImportOptions, progress: bool) -> dict[str, Any]:
    """Read, associate and write one bag's walk into ``tmp``; then into ``dataset``."""
    connections = reader.connections
    held = _episode_message(reader, connections)
    conns, info_conn = _topics(bag, connections, options)
    info = next(iter(reader.messages(connections=[info_conn])))[2]
    try:
        undistort = _Undistort(info)
    except ValueError as exc:
        raise _fail(bag, f"{info_conn.topic}: {exc}", connections) from None
    mass = options.mass_kg if options.mass_kg is not None else (held.get("robot") or {}).get("mass_kg")
    if not isinstance(mass, int | float) or not mass > 0:
        raise _fail(bag, "the robot's mass is not known (a CoT needs it): give --mass-kg", None)
    name = _episode_name(bag, held, options)
    index = _index(dataset, name)
    try:
        read = _read_bag(bag, reader, conns, tmp, undistort, progress)
    except ValueError as exc:
        raise _fail(bag, str(exc), None) from None
    camera_frame = _camera_frame(bag, read, conns, info, connections)
    walk = _associate(bag, read, options, camera_frame, connections)
    power = _power_samples(bag, read, conns, connections)
    colour_t, depth_t, partner, keep = walk.colour_t, walk.depth_t, walk.partner, walk.keep
    used_depth = set(partner[keep].tolist())
    for k in np.flatnonzero(~keep):
        (tmp / "rgb" / f"{stamp(colour_t[k])}.png").unlink()
    for k in set(range(len(depth_t))) - used_depth:
        (tmp / "depth" / f"{stamp(depth_t[k])}.png").unlink()
    frames = np.flatnonzero(keep)
    _check_overlap(bag, (colour_t[frames[0]], colour_t[frames[-1]]), (power[0][0], power[-1][0]))
    k = _calibration(info, "k")
    floor_z = _floor_z(tmp, depth_t[partner[frames]], walk.camera, frames, k)
    ground_z = _check_floor(bag, floor_z, walk.world, options.ground_z_m)
    camera, base = (Poses(p.position_m - [0.0, 0.0, ground_z], p.rotation, p.valid) for p in (walk.camera, walk.base))
    _write_lists(tmp, name, colour_t[frames], depth_t[partner[frames]], camera, base, frames, power)
    _write_joints(tmp / "joints.csv", colour_t[frames], read.joints)
    if read.sheets:
        _write_sheets(bag, tmp / "sheet.npz", colour_t[frames], read.sheets, held.get("sheets"))
    duration = colour_t[frames[-1]] - colour_t[frames[0]]
    meta = {
        "kind": "walk", "name": name, "seed": None,
        "terrain": options.terrain or held.get("terrain") or UNKNOWN_TERRAIN, "source": "recorded",
        "camera": {"width": int(info.width), "height": int(info.height), "fx": k[0], "fy": k[4], "cx": k[2],
                   "cy": k[5]},
        "depth_scale": DEPTH_SCALE, "rate_hz": (len(frames) - 1) / duration if duration > 0 else 1.0,
        "units": UNITS, "status": "ok", "robot": {"mass_kg": float(mass)},
        "bag": {"path": str(bag.resolve()), "sha256": bag_sha256(bag), "storage": _storage(bag),
                "topics": {role: c.topic for role, c in conns.items()} | {"camera_info": info_conn.topic},
                "frames": {"world": walk.world, "camera": camera_frame, "base": options.base_frame},
                "camera_pose": "tf chain" if options.camera_pose == "tf" else "base pose + static tf",
                "base_pose": (conns["base"].topic if "base" in conns
                              else f"tf chain {walk.world} -> {options.base_frame}"),
                "depth_encoding": conns["depth"].msgtype.rsplit("/", 1)[-1],
                "undistorted": undistort.model if undistort.maps is not None else None,
                "power": _power_source(conns["power"].msgtype, read.current_signs),
                "colour_frames": len(colour_t), "depth_frames": len(depth_t), "dropped": walk.dropped,
                "depth_beyond_16_bit_px": read.far_depth, "max_dt_s": options.max_dt_s,
                "ground_z_m": ground_z, "floor_z_m": None if np.isnan(floor_z) else round(floor_z - ground_z, 4)},
        "software": software(), "frames": int(len(frames)),
    }
    return _finish(dataset, index, tmp, name, meta)


def _topics(bag: Path, connections, options: ImportOptions) -> tuple[dict[str, Any], Any]:
    """The connection of each role (colour, depth, power; base and joints where the bag has
    them) and the camera info's."""
    conns = {
        "colour": _pick(bag, connections, options.colour_topic, ros.COLOUR_TOPICS, IMAGE, "colour", "--rgb-topic"),
        "depth": _pick(bag, connections, options.depth_topic, ros.DEPTH_TOPICS, IMAGE, "depth", "--depth-topic"),
        "power": _pick(bag, connections, options.power_topic, ros.BATTERY_TOPICS, POWER, "power", "--power-topic"),
    }
    base_conn = _pick(bag, connections, options.base_pose_topic, ros.BASE_POSE_TOPICS, POSE, "base pose",
                      "--base-pose-topic", required=False)
    if base_conn is not None:
        conns["base"] = base_conn
    joints_conn = _pick(bag, connections, options.joints_topic, (ros.JOINTS_TOPIC,), ("sensor_msgs/msg/JointState",),
                        "joint states", "--joints-topic", required=False)
    if joints_conn is not None:
        conns["joints"] = joints_conn
    sheet_conn = next((c for c in connections if c.topic == ros.SHEET_TOPIC and c.msgtype == "sensor_msgs/msg/Image"),
                      None)
    if sheet_conn is not None:  # cotbench's own export of a walk on a loose sheet
        conns["sheet"] = sheet_conn
    info_conn = _pick(bag, connections, options.camera_info_topic, ros.CAMERA_INFO_TOPICS,
                      ("sensor_msgs/msg/CameraInfo",), "camera info", "--camera-info-topic")
    return conns, info_conn


def _camera_frame(bag: Path, read: _Read, conns: dict[str, Any], info, connections) -> str:
    """The colour camera's frame, with depth registered to it (one frame, one size)."""
    if not read.colour:
        raise _fail(bag, f"no colour frames on {conns['colour'].topic}", connections)
    colour_frames = {f for _, f, _ in read.colour}
    depth_frames = {f for _, f, _ in read.depth}
    if len(colour_frames) > 1:
        raise _fail(bag, f"the colour topic changes frame ({', '.join(sorted(colour_frames))})", None)
    camera_frame = colour_frames.pop()
    if depth_frames and depth_frames != {camera_frame}:
        raise _fail(bag, f"depth ({conns['depth'].topic}, frame {', '.join(sorted(depth_frames))}) is not "
                         f"registered to the colour camera (frame {camera_frame}): {REGISTERED_HINT}", None)
    sizes = {s for _, _, s in read.colour + read.depth} | {(info.height, info.width)}
    if len(sizes) > 1:
        raise _fail(bag, f"colour, depth and camera info differ in size ({', '.join(f'{w} x {h}' for h, w in sizes)})"
                         f": depth not registered to the colour camera: {REGISTERED_HINT}", None)
    return camera_frame


@dataclass(frozen=True)
class _Associated:
    """The colour frames that make the walk: each one's depth partner (-1: none), which are
    kept, why the others were dropped, and the camera's and the base's world poses."""

    colour_t: np.ndarray
    depth_t: np.ndarray
    partner: np.ndarray
    keep: np.ndarray
    dropped: dict[str, int]
    world: str
    camera: Poses
    base: Poses


def _associate(bag: Path, read: _Read, options: ImportOptions, camera_frame: str, connections) -> _Associated:
    """Colour to depth within ``max_dt_s`` (TUM's rule), poses from tf or the base topic,
    thinned to ``rate_hz``; at least two frames, or one line saying what was dropped."""
    colour_t = np.array([t for t, _, _ in read.colour])
    depth_t = np.array([t for t, _, _ in read.depth])
    partner = match_times(colour_t, depth_t, options.max_dt_s) if len(depth_t) else np.full(len(colour_t), -1)
    try:
        world = options.world_frame or (read.tf.root(camera_frame) if read.tf and camera_frame in read.tf.frames
                                        else camera_frame)
        base = (_world_poses(bag, read, world, colour_t) if read.base
                else read.tf.lookup(world, options.base_frame, colour_t))
        if options.camera_pose == "tf":
            camera = read.tf.lookup(world, camera_frame, colour_t)
        else:
            if not read.tf.is_static(options.base_frame, camera_frame):
                raise TfError(f"the transform {options.base_frame} -> {camera_frame} is not static")
            camera = base.compose(read.tf.lookup(options.base_frame, camera_frame, colour_t))
    except TfError as exc:
        raise _fail(bag, f"tf: {exc}", connections) from None
    keep = (partner >= 0) & camera.valid & base.valid
    if options.rate_hz is not None and keep.any():  # the first kept frame of each 1/rate_hz slot
        slot = np.floor((colour_t - colour_t[keep][0]) * options.rate_hz)
        first = np.zeros_like(keep)
        kept = np.flatnonzero(keep)
        _, firsts = np.unique(slot[kept], return_index=True)
        first[kept[firsts]] = True
        thinned, keep = int(keep.sum() - first.sum()), first
    else:
        thinned = 0
    dropped = {"without_depth": int((partner < 0).sum()),
               "without_pose": int(((partner >= 0) & ~(camera.valid & base.valid)).sum()),
               "duplicate_stamps": read.duplicates, "thinned": thinned}
    if keep.sum() < 2:  # a walk's speed, and so its CoT, needs two poses
        raise _fail(bag, f"{int(keep.sum())} colour frame(s) with a depth frame within {options.max_dt_s} s and a "
                         f"pose, a walk needs 2 ({len(colour_t)} colour, {len(depth_t)} depth frames; dropped: "
                         f"{dropped['without_depth']} without depth, {dropped['without_pose']} without a pose, "
                         f"{dropped['duplicate_stamps']} duplicate stamps)", None)
    return _Associated(colour_t, depth_t, partner, keep, dropped, world, camera, base)


def _power_samples(bag: Path, read: _Read, conns: dict[str, Any], connections) -> list[tuple[float, ...]]:
    """The power samples in time order, one per stamp; at least two."""
    power = sorted(read.power)
    power = [p for k, p in enumerate(power) if k == 0 or p[0] > power[k - 1][0]]
    if len(power) < 2:
        raise _fail(bag, f"no power: {conns['power'].topic} has {len(power)} sample(s); a walk's CoT needs them",
                    connections)
    return power


def _power_source(msgtype: str, signs: tuple[int, int]) -> str:
    """What the power column was made from, for ``meta.json``."""
    if msgtype != "sensor_msgs/msg/BatteryState":
        return f"{msgtype}: W, stamped when recorded"
    sign = ("negative (discharging, ROS's convention)" if signs[0] and not signs[1] else
            "positive" if signs[1] and not signs[0] else
            f"mixed ({signs[0]} negative, {signs[1]} positive)" if signs[0] else "zero")
    return "BatteryState: voltage x |current|, current " + sign


MIN_POWER_OVERLAP = 0.5  # of the frames' span: a walk's CoT needs its power along the walk


def _check_overlap(bag: Path, frames_s: tuple[float, float], power_s: tuple[float, float]) -> None:
    """The power log must cover at least ``MIN_POWER_OVERLAP`` of the span of the frames
    and their poses (stamps from two clocks would silently leave a walk without labels)."""
    overlap = min(frames_s[1], power_s[1]) - max(frames_s[0], power_s[0])
    if overlap < MIN_POWER_OVERLAP * (frames_s[1] - frames_s[0]) or overlap <= 0:
        raise _fail(bag, f"power and images do not overlap in time: images and poses {frames_s[0]:.3f}-"
                         f"{frames_s[1]:.3f} s, power {power_s[0]:.3f}-{power_s[1]:.3f} s (expected the power to "
                         f"cover at least {MIN_POWER_OVERLAP:.0%} of the frames' span; stamps of another clock?)",
                    None)


FLOOR_TOLERANCE_M = 0.05  # the floor the depth sees may lie this far from the world's z = 0
FLOOR_FRAMES = 8  # frames, spread over the walk, whose points find the floor
FLOOR_PERCENTILE = 2.0  # of a frame's points' world z: its floor, below the terrain's tops and above a few outliers
GROUND_Z_LIMIT_M = 100.0  # a floor farther from a world frame's origin is a mistake


def _floor_z(tmp: Path, depth_t: np.ndarray, camera: Poses, frames: np.ndarray, k: np.ndarray) -> float:
    """The world z (m) of the floor the walk's depth sees: the median over ``FLOOR_FRAMES``
    kept frames of each one's floor, the ``FLOOR_PERCENTILE``-th percentile of its valid
    pixels' world z (a frame whose pose is off tilts its floor; the median leaves it out;
    NaN where no frame has depth)."""
    intrinsics = {"fx": k[0], "fy": k[4], "cx": k[2], "cy": k[5]}
    heights = []
    for j in np.unique(np.linspace(0, len(frames) - 1, min(FLOOR_FRAMES, len(frames))).round().astype(int)):
        depth = cv2.imread(str(tmp / "depth" / f"{stamp(depth_t[j])}.png"), cv2.IMREAD_UNCHANGED) / DEPTH_SCALE
        points, _ = back_project(depth, intrinsics, np.inf)
        if len(points):
            z = to_world(points, camera.position_m[frames[j]], camera.quat_xyzw[frames[j]])[:, 2]
            heights.append(np.percentile(z, FLOOR_PERCENTILE))
    return float(np.median(heights)) if heights else float("nan")


def _check_floor(bag: Path, floor_z: float, world: str, ground_z: float | None) -> float:
    """The floor's height to take off every pose (``--ground-z``, else 0 where the depth
    finds the floor at z = 0): the geometric features take z = 0 as the floor."""
    if ground_z is not None:
        if not np.isfinite(ground_z) or abs(ground_z) > GROUND_Z_LIMIT_M:
            raise ros.RosError(f"--ground-z {ground_z}: expected the floor's height, a finite number of metres "
                               f"within +-{GROUND_Z_LIMIT_M:g}")
        return float(ground_z)
    if abs(floor_z) > FLOOR_TOLERANCE_M:  # NaN (no depth): nothing to check
        raise ros.RosError(f"{bag}: the floor the depth sees lies at z = {floor_z:.3f} m in frame {world!r} (the "
                           f"median of {FLOOR_FRAMES} frames' {FLOOR_PERCENTILE:g}th percentiles), not at 0; the "
                           f"geometric features take z = 0 as the floor: give --ground-z {floor_z:.3f}")
    return 0.0


def _storage(bag: Path) -> str:
    if bag.is_file():
        return "ros1" if bag.suffix == ".bag" else bag.suffix.lstrip(".")
    return "mcap" if any(bag.glob("*.mcap")) else "sqlite3"


def _write_lists(tmp: Path, name: str, colour_t: np.ndarray, depth_t: np.ndarray, camera: Poses, base: Poses,
                 frames: np.ndarray, power: list[tuple[float, float, float]]) -> None:
    for file, folder, what, times in [("rgb.txt", "rgb", "color images", colour_t),
                                      ("depth.txt", "depth", "depth maps", depth_t)]:
        with open(tmp / file, "w") as f:
            f.write(tum_header(what, name, "filename"))
            f.writelines(f"{stamp(t)} {folder}/{stamp(t)}.png\n" for t in times)
    for file, what, poses in [("groundtruth.txt", "camera trajectory (the robot's localization, from the bag)", camera),
                              ("trajectory.txt", "base trajectory (the robot's localization, from the bag)", base)]:
        with open(tmp / file, "w") as f:
            f.write(tum_header(what, name, "tx ty tz qx qy qz qw"))
            f.writelines(pose_line(t, pk, qk) for t, pk, qk in
                         zip(colour_t, poses.position_m[frames], poses.quat_xyzw[frames]))
    with open(tmp / "power.csv", "w", newline="") as f:  # as the episode writer has it (csv: CRLF)
        battery = np.isfinite(power[0][1])
        writer = csv.writer(f)
        writer.writerow(POWER_HEADERS[0] if battery else POWER_HEADERS[1])
        writer.writerows(power_row(t, v, i) if battery else [stamp(t), f"{i:.4f}"] for t, v, i in power)


def _sheet_field(msg) -> np.ndarray:
    """A ``/cotbench/sheet`` image: the sheet's node displacements (ny, nx, 2), m."""
    if msg.encoding != "32FC2" or msg.step != msg.width * 8 or len(msg.data) != msg.height * msg.step:
        raise ValueError(f"{ros.SHEET_TOPIC}: expected 32FC2 images of a sheet's nodes, got {msg.encoding} "
                         f"{msg.width} x {msg.height} (step {msg.step})")
    return np.frombuffer(msg.data, ">f4" if msg.is_bigendian else "<f4").reshape(msg.height, msg.width, 2).copy()


def _write_sheets(bag: Path, path: Path, times_s: np.ndarray, sheets: list[tuple[float, str, np.ndarray]],
                  bounds: Any) -> None:
    """``sheet.npz`` as the episode writer has it: each sheet's bounds (the episode
    message's ``sheets``) and its field at every frame (refused where one is missing)."""
    seen = sorted({frame for _, frame, _ in sheets})
    names = [f"sheet_{k}" for k in range(len(bounds))] if isinstance(bounds, list) else []
    ok = set(seen) == set(names) and all(isinstance(b, list) and len(b) == 4 and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in b) for b in bounds)
    if not ok:
        raise _fail(bag, f"{ros.SHEET_TOPIC}: sheets {', '.join(seen)} without their bounds in "
                    f"{ros.EPISODE_TOPIC} ('sheets': x0 x1 y0 y1 each)", None)
    arrays = {"t": np.asarray(times_s, float)}
    for k, name in enumerate(names):
        own = [(t, u) for t, frame, u in sheets if frame == name]
        partner = match_times(times_s, np.array([t for t, _ in own]))
        if (partner < 0).any():
            raise _fail(bag, f"{ros.SHEET_TOPIC}: {name} has no field at {int((partner < 0).sum())} of the "
                        f"{len(times_s)} frames", None)
        arrays[f"{name}_bounds_m"] = np.array(bounds[k], float)
        arrays[f"{name}_u_m"] = np.stack([own[j][1] for j in partner]).astype(np.float32)
    write_npz(path, arrays)


def _write_joints(path: Path, times_s: np.ndarray, joints: list[tuple[float, tuple[str, ...], np.ndarray]]) -> None:
    """``joints.csv`` as the episode writer has it: the joint angles (rad) at each frame,
    linear between the joint-state messages that name the first message's joints with a
    finite position each (never extrapolated: a frame outside them has no row); empty
    where the bag has fewer than two such messages."""
    names = joints[0][1] if joints else ()
    samples = sorted(((t, q) for t, n, q in joints if n == names and len(q) == len(names) and np.isfinite(q).all()),
                     key=lambda s: s[0])
    if not names or len(samples) < 2:
        path.write_text("")
        return
    t, q = np.array([s[0] for s in samples]), np.array([s[1] for s in samples])
    once = np.concatenate([[True], np.diff(t) > 0])  # one sample per stamp
    t, q = t[once], q[once]
    with open(path, "w", newline="") as f:  # csv: CRLF, as the episode writer's
        writer = csv.writer(f)
        writer.writerow(["t", *(f"{n}_rad" for n in names)])
        for at in times_s[(times_s >= t[0]) & (times_s <= t[-1])]:
            writer.writerow([stamp(at), *(f"{np.interp(at, t, q[:, j]):.5f}" for j in range(len(names)))])


EPISODE_NAME_BYTES = 200  # a folder name, with room for the partial folder's suffix (most file systems: 255)


def _index(dataset: Path, name: str) -> dict[str, Any]:
    """The dataset's index (a new one where it has none), refused where ``name`` is taken
    or is no plain folder name."""
    if (not name or "/" in name or "\\" in name or name.startswith(".") or name == "dataset.json"
            or len(name.encode()) > EPISODE_NAME_BYTES):
        raise ros.RosError(f"episode name {name[:40]!r}{'...' if len(name) > 40 else ''}: expected a plain folder "
                           f"name (no '/', not starting with '.', not dataset.json, at most {EPISODE_NAME_BYTES} "
                           "bytes)")
    index_path = dataset / "dataset.json"
    try:
        index = json.loads(index_path.read_text()) if index_path.exists() else None
    except (OSError, ValueError):
        index = {}
    if index is None:
        index = {"format": FORMAT, "name": dataset.name, "software": software(), "episodes": []}
    if not isinstance(index, dict) or index.get("format") != FORMAT or not isinstance(index.get("episodes"), list):
        raise ros.RosError(f"{index_path}: not a cotbench dataset ({FORMAT}); give another --out")
    if name in index["episodes"] or (dataset / name).exists():
        raise ros.RosError(f"{dataset / name}: the dataset holds an episode of that name already "
                           "(give --name, or another --out)")
    return index


def _finish(dataset: Path, index: dict[str, Any], tmp: Path, name: str, meta: dict[str, Any]) -> dict[str, Any]:
    """Check the episode as validate would, then move it into place and list it in
    ``dataset.json`` (an episode its own validate refuses is never written)."""
    index_path = dataset / "dataset.json"
    (tmp / "meta.json").write_text(json.dumps(meta, indent=1))
    problems = check_episode(tmp, images=False)
    if problems:
        raise ros.RosError(f"{meta['bag']['path']}: the walk it holds is not valid: "
                           f"{problems[0].replace(str(tmp), str(dataset / name))}")
    tmp.rename(dataset / name)
    index["episodes"].append(name)
    index.setdefault("imported", {})[name] = {"bag": meta["bag"]["path"], "sha256": meta["bag"]["sha256"]}
    partial = dataset / ".dataset.json.partial"
    partial.write_text(json.dumps(index, indent=1))
    partial.rename(index_path)
    return {"episode": str(dataset / name),
            **{k: meta["bag"][k] for k in ("topics", "frames", "dropped", "power", "base_pose")},
            "colour_frames": meta["bag"]["colour_frames"], "written": meta["frames"], "terrain": meta["terrain"]}

