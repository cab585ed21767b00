"""The on-disk dataset (``datasets/README.md``): writing episodes atomically, validating.

An episode is written into a hidden ``.<name>.partial`` folder beside its final place
and renamed when complete, so an interrupted generation never leaves a half episode that
looks whole. Layout per episode is TUM RGB-D's (``rgb/``, ``depth/``, ``rgb.txt``,
``depth.txt``, ``groundtruth.txt``) plus ``trajectory.txt``, ``power.csv``,
``joints.csv``, ``meta.json`` and the terrain label map.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from sim.recording import Frame

FORMAT = "cotbench-dataset/1"
DEPTH_SCALE = 5000.0  # depth PNG units per metre (TUM): 16-bit, 0 = no data
META_KEYS = ("kind", "name", "seed", "terrain", "camera", "depth_scale", "units", "status", "frames")
_TUM_HEADER = "# {what}\n# file: '{name}'\n# timestamp {column}\n"


def stamp(t: float) -> str:
    return f"{t:.6f}"


PARTIAL = ".partial-"  # in the hidden folder name of an episode being written


def remove_partials(root: Path) -> None:
    """Delete what interrupted writers left (``.<name>.partial-*`` folders)."""
    for folder in Path(root).glob(f".*{PARTIAL}*"):
        shutil.rmtree(folder, ignore_errors=True)


class EpisodeWriter:
    """Streams frames of one episode to a hidden ``<root>/.<name>.partial-<pid>-<n>``
    folder of its own (two writers never share one); :meth:`finish` renames it."""

    def __init__(self, root: Path, name: str) -> None:
        self.root, self.name = Path(root), name
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{name}{PARTIAL}{os.getpid()}-", dir=self.root))
        (self.tmp / "rgb").mkdir(parents=True)
        (self.tmp / "depth").mkdir()
        self._files = {n: open(self.tmp / n, "w", newline="") for n in
                       ("rgb.txt", "depth.txt", "groundtruth.txt", "trajectory.txt", "base_groundtruth.txt",
                        "power.csv", "joints.csv")}
        for n, what, column in [("rgb.txt", "color images", "filename"), ("depth.txt", "depth maps", "filename"),
                                ("groundtruth.txt", "ground truth camera trajectory", "tx ty tz qx qy qz qw"),
                                ("trajectory.txt", "estimated base trajectory (SLAM-like)", "tx ty tz qx qy qz qw"),
                                ("base_groundtruth.txt", "ground truth base trajectory", "tx ty tz qx qy qz qw")]:
            self._files[n].write(_TUM_HEADER.format(what=what, name=name, column=column))
        self._power = csv.writer(self._files["power.csv"])
        self._power.writerow(["t", "voltage_v", "current_a"])
        self._joints = csv.writer(self._files["joints.csv"])
        self._joints_header = False
        self.frames = 0

    def write(self, frame: Frame) -> None:
        ts = stamp(frame.time_s)
        if not cv2.imwrite(str(self.tmp / "rgb" / f"{ts}.png"), frame.rgb[..., ::-1]):
            raise OSError(f"could not write {self.tmp / 'rgb'}")
        depth = np.clip(np.round(frame.depth_m * DEPTH_SCALE), 0, 65535).astype(np.uint16)
        cv2.imwrite(str(self.tmp / "depth" / f"{ts}.png"), depth)
        self._files["rgb.txt"].write(f"{ts} rgb/{ts}.png\n")
        self._files["depth.txt"].write(f"{ts} depth/{ts}.png\n")
        for n, p, q in [("groundtruth.txt", frame.camera_position_m, frame.camera_quat_xyzw),
                        ("trajectory.txt", frame.base_estimate_position_m, frame.base_estimate_quat_xyzw),
                        ("base_groundtruth.txt", frame.base_position_m, frame.base_quat_xyzw)]:
            self._files[n].write(ts + " " + " ".join(f"{v:.6f}" for v in (*p, *q)) + "\n")
        for row in zip(*frame.power):
            self._power.writerow([stamp(row[0]), f"{row[1]:.4f}", f"{row[2]:.4f}"])
        if frame.joint_angles_rad is not None:
            if not self._joints_header:
                from sim.kinematics import JOINT_NAMES

                self._joints.writerow(["t", *(f"{j}_rad" for j in JOINT_NAMES)])
                self._joints_header = True
            self._joints.writerow([ts, *(f"{a:.5f}" for a in frame.joint_angles_rad)])
        self.frames += 1

    def finish(self, meta: dict[str, Any], labels_from: Any = None) -> Path:
        """Write ``meta.json`` (and the label map of the layout ``labels_from``) and move
        the episode into place."""
        for f in self._files.values():
            f.close()
        if labels_from is not None:
            from sim.terrain.layout import write_label_map

            write_label_map(labels_from, self.tmp / "terrain_labels.png")
        (self.tmp / "meta.json").write_text(json.dumps({**meta, "frames": self.frames}, indent=1))
        final = self.root / self.name
        if final.exists():
            shutil.rmtree(final)
        self.tmp.rename(final)
        return final

    def abort(self) -> None:
        for f in self._files.values():
            f.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


# --------------------------------------------------------------------------- reading


def read_tum_list(path: Path) -> list[tuple[float, list[str]]]:
    """Rows of a TUM text file: (timestamp, the other fields); comments skipped."""
    rows = []
    for line in Path(path).read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            t, *rest = line.split()
            rows.append((float(t), rest))
    return rows


def is_complete(episode_dir: Path) -> bool:
    return (episode_dir / "meta.json").is_file()


def provenance_of(episode_dir: Path) -> str | None:
    """The hash of what made a complete episode (``meta.json``'s ``provenance.job_sha1``)."""
    try:
        return json.loads((episode_dir / "meta.json").read_text())["provenance"]["job_sha1"]
    except (FileNotFoundError, json.JSONDecodeError, KeyError, TypeError):
        return None


# --------------------------------------------------------------------------- validation


def _check_episode(root: Path, name: str) -> list[str]:
    ep = root / name
    problems: list[str] = []
    if not ep.is_dir():
        return [f"{ep}: episode listed in dataset.json is missing"]
    try:
        meta = json.loads((ep / "meta.json").read_text())
    except FileNotFoundError:
        return [f"{ep / 'meta.json'}: missing (incomplete episode)"]
    except json.JSONDecodeError as exc:
        return [f"{ep / 'meta.json'}: not valid JSON ({exc.msg})"]
    problems += [f"{ep / 'meta.json'}: key '{k}' missing" for k in META_KEYS if k not in meta]
    lists = {}
    for name_, kind in [("rgb.txt", "rgb"), ("depth.txt", "depth")]:
        path = ep / name_
        if not path.is_file():
            problems.append(f"{path}: missing")
            continue
        try:
            rows = read_tum_list(path)
        except ValueError:
            problems.append(f"{path}: a line is not 'timestamp filename'")
            continue
        lists[kind] = rows
        times = [t for t, _ in rows]
        if any(b <= a for a, b in zip(times, times[1:])):
            problems.append(f"{path}: timestamps out of order")
        for _, (fname, *_) in rows:
            image = cv2.imread(str(ep / fname), cv2.IMREAD_UNCHANGED)
            if image is None:
                problems.append(f"{ep / fname}: missing or unreadable PNG")
            elif kind == "depth" and image.dtype != np.uint16:
                problems.append(f"{ep / fname}: depth must be 16-bit, got {image.dtype}")
            elif kind == "rgb" and (image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3):
                problems.append(f"{ep / fname}: rgb must be 8-bit, 3 channels")
    n_frames = len(lists.get("rgb", []))
    if "depth" in lists and len(lists["depth"]) != n_frames:
        problems.append(f"{ep / 'depth.txt'}: {len(lists['depth'])} depth frames for {n_frames} rgb frames")
    for pose_file in ("groundtruth.txt", "trajectory.txt"):
        path = ep / pose_file
        if not path.is_file():
            problems.append(f"{path}: missing")
            continue
        try:
            rows = read_tum_list(path)
            bad = [r for r in rows if len(r[1]) != 7]
        except ValueError:
            rows, bad = [], [None]
        if bad:
            problems.append(f"{path}: a line is not 'timestamp tx ty tz qx qy qz qw'")
        elif len(rows) != n_frames:
            problems.append(f"{path}: {len(rows)} poses for {n_frames} frames")
    power = ep / "power.csv"
    if not power.is_file():
        problems.append(f"{power}: missing")
    else:
        with open(power) as f:
            header = next(csv.reader(f), [])
        if header != ["t", "voltage_v", "current_a"]:
            problems.append(f"{power}: header must be t,voltage_v,current_a")
    for label in ("terrain_labels.png", "terrain_labels.json"):
        if not (ep / label).is_file():
            problems.append(f"{ep / label}: missing")
    return problems


def validate(root: str | Path) -> list[str]:
    """Every problem of the dataset at ``root``, one line each (empty when valid)."""
    root = Path(root)
    index = root / "dataset.json"
    try:
        meta = json.loads(index.read_text())
    except FileNotFoundError:
        return [f"{index}: missing (not a cotbench dataset)"]
    except json.JSONDecodeError as exc:
        return [f"{index}: not valid JSON ({exc.msg})"]
    if meta.get("format") != FORMAT:
        return [f"{index}: key 'format': expected {FORMAT!r}, got {meta.get('format')!r}"]
    problems = []
    for name in meta.get("episodes", []):
        problems += _check_episode(root, name)
    return problems


# --------------------------------------------------------------------------- episodes


class DatasetError(ValueError):
    """A dataset or episode cannot be read; the message names the file."""


def read_meta(episode_dir: str | Path) -> dict[str, Any]:
    path = Path(episode_dir) / "meta.json"
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise DatasetError(f"{path}: missing (not a complete episode)") from None
    except json.JSONDecodeError as exc:
        raise DatasetError(f"{path}: damaged ({exc.msg})") from None


def read_poses(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t (n,), position (n, 3), quaternion xyzw (n, 4)) of a TUM trajectory file, in time
    order (TUM files are matched by timestamp, whatever the order of their lines)."""
    try:
        rows = np.array([[t, *map(float, r)] for t, r in read_tum_list(path)]).reshape(-1, 8)
    except (FileNotFoundError, ValueError):
        raise DatasetError(f"{path}: missing or not 'timestamp tx ty tz qx qy qz qw'") from None
    rows = rows[np.argsort(rows[:, 0], kind="stable")]
    if (np.diff(rows[:, 0]) <= 0).any():
        raise DatasetError(f"{path}: a timestamp appears twice")
    return rows[:, 0], rows[:, 1:4], rows[:, 4:8]


ASSOCIATE_TOLERANCE_S = 0.02  # TUM RGB-D associate.py's default max_difference


def associate(times_s: np.ndarray, other_s: np.ndarray, what: str, tolerance_s: float = ASSOCIATE_TOLERANCE_S
              ) -> np.ndarray:
    """For each time of ``times_s``, the index of the nearest time of ``other_s``, one to
    one and within ``tolerance_s`` (as TUM's associate.py pairs RGB, depth and poses);
    ``DatasetError`` naming ``what`` where a time has no partner."""
    times, other = np.asarray(times_s, float), np.asarray(other_s, float)
    if len(other) == 0:
        raise DatasetError(f"{what}: no entries to pair the frames with")
    order = np.argsort(other, kind="stable")
    ranked = other[order]
    right = np.clip(np.searchsorted(ranked, times), 0, len(other) - 1)
    left = np.clip(right - 1, 0, len(other) - 1)
    index = order[np.where(np.abs(ranked[left] - times) <= np.abs(ranked[right] - times), left, right)]
    far = np.abs(other[index] - times) > tolerance_s
    if far.any():
        raise DatasetError(f"{what}: no entry within {tolerance_s} s of the frame at t = {times[far][0]:.6f} s")
    if len(np.unique(index)) != len(index):
        raise DatasetError(f"{what}: two frames pair with one entry (duplicated or missing timestamps)")
    return index


def read_power(episode_dir: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    path = Path(episode_dir) / "power.csv"
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (FileNotFoundError, ValueError):
        raise DatasetError(f"{path}: missing or damaged") from None
    return data[:, 0], data[:, 1], data[:, 2]


def iter_frames(episode_dir: str | Path):
    """(t, rgb uint8 HxWx3, depth m float32, camera position, camera quaternion xyzw) per
    frame, read as needed."""
    ep = Path(episode_dir)
    pose_t, positions, quats = read_poses(ep / "groundtruth.txt")
    try:
        rgbs = sorted(read_tum_list(ep / "rgb.txt"))
        depths = read_tum_list(ep / "depth.txt")
    except (FileNotFoundError, ValueError):
        raise DatasetError(f"{ep}: rgb.txt or depth.txt missing or not 'timestamp filename'") from None
    rgb_t = np.array([t for t, _ in rgbs])
    to_depth = associate(rgb_t, np.array([t for t, _ in depths]), f"{ep / 'depth.txt'}")
    to_pose = associate(rgb_t, pose_t, f"{ep / 'groundtruth.txt'}")
    for (t, (rgb_file, *_)), d, k in zip(rgbs, to_depth, to_pose):
        depth_file = depths[d][1][0]
        p, q = positions[k], quats[k]
        rgb = cv2.imread(str(ep / rgb_file), cv2.IMREAD_COLOR)
        depth = cv2.imread(str(ep / depth_file), cv2.IMREAD_UNCHANGED)
        if rgb is None or depth is None or depth.dtype != np.uint16:
            raise DatasetError(f"{ep / (rgb_file if rgb is None else depth_file)}: missing or unreadable")
        yield t, rgb[..., ::-1], depth.astype(np.float32) / DEPTH_SCALE, p, q


def read_label_map(episode_dir: str | Path) -> tuple[np.ndarray, dict[str, Any]]:
    """The episode's terrain ids (uint8, row 0 at the lowest y) and their georeference."""
    ep = Path(episode_dir)
    labels = cv2.imread(str(ep / "terrain_labels.png"), cv2.IMREAD_UNCHANGED)
    try:
        georef = json.loads((ep / "terrain_labels.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        georef = None
    if labels is None or georef is None or list(labels.shape) != list(georef.get("shape", [])):
        raise DatasetError(f"{ep / 'terrain_labels.png'}: label map missing, unreadable or not matching its .json")
    return labels[::-1], georef
