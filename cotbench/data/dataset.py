"""The on-disk dataset (``datasets/README.md``): writing episodes atomically, validating.

An episode is written into a hidden ``.<name>.partial`` folder beside its final place
and renamed when complete, so an interrupted generation never leaves a half episode that
looks whole. Layout per episode is TUM RGB-D's (``rgb/``, ``depth/``, ``rgb.txt``,
``depth.txt``, ``groundtruth.txt``) plus ``trajectory.txt``, ``power.csv``,
``joints.csv``, ``meta.json``, the terrain label map and, on a loose sheet,
``sheet.npz`` (its displacement per frame).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import cv2
import numpy as np

from sim import limits  # bounds only: the format needs no simulator to be read

if TYPE_CHECKING:  # the format needs no simulator to be read
    from sim.recording import Frame

# OpenCV's own warnings about unreadable files stay out: the checks name them
cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
FORMAT = "cotbench-dataset/1"
DEPTH_SCALE = 5000.0  # depth PNG units per metre (TUM): 16-bit, 0 = no data
META_KEYS = ("kind", "name", "seed", "terrain", "camera", "depth_scale", "units", "status", "frames")
UNITS = {"time": "s", "length": "m", "angle": "rad", "voltage": "V", "current": "A", "power": "W",
         "quaternion": "x y z w (TUM)", "depth_png": "1/5000 m, 0 = no data"}
SOURCES = ("simulated", "recorded")  # meta.json's "source": generated here, or imported from a robot's bag
POWER_HEADERS = (["t", "voltage_v", "current_a"], ["t", "power_w"])  # a battery sensor, or a power topic


def recorded(meta: dict[str, Any]) -> bool:
    """Whether an episode was recorded by a robot (imported from a bag) rather than simulated."""
    return meta.get("source", "simulated") == "recorded"
_TUM_HEADER = "# {what}\n# file: '{name}'\n# timestamp {column}\n"


def stamp(t: float) -> str:
    return f"{t:.6f}"


def tum_header(what: str, name: str, column: str) -> str:
    """The comment lines that open a TUM list (``rgb.txt``, ``groundtruth.txt``, ...)."""
    return _TUM_HEADER.format(what=what, name=name, column=column)


def pose_line(t: float, position, quat_xyzw) -> str:
    """One line of a TUM trajectory: ``timestamp tx ty tz qx qy qz qw``, 1 um / 1e-6."""
    return stamp(t) + " " + " ".join(f"{v:.6f}" for v in (*position, *quat_xyzw)) + "\n"


def power_row(t: float, voltage_v: float, current_a: float) -> list[str]:
    """One row of ``power.csv`` (``t,voltage_v,current_a``)."""
    return [stamp(t), f"{voltage_v:.4f}", f"{current_a:.4f}"]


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
            self._files[n].write(tum_header(what, name, column))
        self._power = csv.writer(self._files["power.csv"])
        self._power.writerow(["t", "voltage_v", "current_a"])
        self._joints = csv.writer(self._files["joints.csv"])
        self._joints_header = False
        self._sheets: list[tuple] = []  # per frame: the loose sheets' states
        self._times: list[float] = []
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
            self._files[n].write(pose_line(frame.time_s, p, q))
        self.write_power(frame.power)
        if frame.joint_angles_rad is not None:
            if not self._joints_header:
                from sim.kinematics import JOINT_NAMES

                self._joints.writerow(["t", *(f"{j}_rad" for j in JOINT_NAMES)])
                self._joints_header = True
            self._joints.writerow([ts, *(f"{a:.5f}" for a in frame.joint_angles_rad)])
        self._times.append(float(ts))
        self._sheets.append(frame.sheets)
        self.frames += 1

    def write_power(self, samples: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        """Battery-line samples (t s, V, A), appended to ``power.csv``."""
        for row in zip(*samples):
            self._power.writerow(power_row(*row))

    def finish(self, meta: dict[str, Any], labels_from: Any = None) -> Path:
        """Write ``meta.json`` (and the label map of the layout ``labels_from``) and move
        the episode into place."""
        for f in self._files.values():
            f.close()
        if labels_from is not None:
            from sim.terrain.layout import write_label_map

            write_label_map(labels_from, self.tmp / "terrain_labels.png")
        if self._sheets and self._sheets[0]:
            arrays = {"t": np.array(self._times)}
            for k, first in enumerate(self._sheets[0]):
                arrays[f"sheet_{k}_bounds_m"] = np.array(first.bounds_m)
                arrays[f"sheet_{k}_u_m"] = np.stack([states[k].u_m for states in self._sheets]).astype(np.float32)
            write_npz(self.tmp / "sheet.npz", arrays)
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


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """A compressed ``.npz`` (``np.load`` reads it) whose bytes depend on the arrays alone:
    numpy's own ``savez`` stamps each member with the time of writing."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            with archive.open(info, "w") as member:
                np.lib.format.write_array(member, np.ascontiguousarray(array), allow_pickle=False)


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


def _is_number(value: Any, low: float = -np.inf, integer: bool = False) -> bool:
    ok = isinstance(value, int if integer else int | float) and not isinstance(value, bool)
    return ok and bool(np.isfinite(value)) and value >= low


def _meta_problems(path: Path, meta: Any) -> list[str]:
    """What ``meta.json`` must hold, with the types the pipeline reads."""
    if not isinstance(meta, dict):
        return [f"{path}: expected a JSON object, got {type(meta).__name__}"]
    problems = [f"{path}: key '{k}' missing" for k in META_KEYS if k not in meta]
    if problems:
        return problems
    if meta["kind"] not in ("walk", "aerial"):
        problems.append(f"{path}: key 'kind': expected 'walk' or 'aerial', got {meta['kind']!r}")
    if not isinstance(meta["name"], str) or not meta["name"]:  # the recorded name; the folder may be renamed
        problems.append(f"{path}: key 'name': expected the episode's name, got {meta['name']!r}")
    if meta.get("source", "simulated") not in SOURCES:
        problems.append(f"{path}: key 'source': expected one of {', '.join(SOURCES)}, got {meta['source']!r}")
    elif not recorded(meta) and not _is_number(meta["seed"], 0, integer=True):  # a robot's bag has no seed
        problems.append(f"{path}: key 'seed': expected an integer >= 0, got {meta['seed']!r}")
    camera = meta["camera"]
    if not isinstance(camera, dict):
        return problems + [f"{path}: key 'camera': expected an object, got {camera!r}"]
    for key in ("width", "height"):
        if not _is_number(camera.get(key), 1, integer=True):
            problems.append(f"{path}: key 'camera.{key}': expected a positive integer, got {camera.get(key)!r}")
    for key in ("fx", "fy", "cx", "cy"):
        if not _is_number(camera.get(key), 0) or camera.get(key) == 0:
            problems.append(f"{path}: key 'camera.{key}': expected a positive number, got {camera.get(key)!r}")
    if not problems and not (camera["cx"] < camera["width"] and camera["cy"] < camera["height"]):
        problems.append(f"{path}: key 'camera': principal point ({camera['cx']}, {camera['cy']}) outside the "
                        f"{camera['width']} x {camera['height']} image")
    if not _is_number(meta["rate_hz"], 0) or meta["rate_hz"] == 0:
        problems.append(f"{path}: key 'rate_hz': expected a positive number, got {meta['rate_hz']!r}")
    if meta["depth_scale"] != DEPTH_SCALE or isinstance(meta["depth_scale"], bool):  # what every reader divides by
        problems.append(f"{path}: key 'depth_scale': expected {DEPTH_SCALE} (the format's: 16-bit depth, "
                        f"{DEPTH_SCALE} = 1 m), got {meta['depth_scale']!r}")
    if not recorded(meta) and (meta["kind"] == "aerial") != ("aerial" in meta):  # a scan's own record says which
        problems.append(f"{path}: key 'kind': {meta['kind']!r}, but the episode's record is "
                        f"{'an aerial scan' if 'aerial' in meta else 'a walk'}'s")
    if not _is_number(meta["frames"], 0, integer=True):
        problems.append(f"{path}: key 'frames': expected an integer >= 0, got {meta['frames']!r}")
    if meta["kind"] == "walk":
        mass = (meta.get("robot") or {}).get("mass_kg") if isinstance(meta.get("robot"), dict) else None
        if not _is_number(mass, 0) or not _inside(mass, limits.ROBOT_MASS_KG):
            problems.append(f"{path}: key 'robot.mass_kg': expected a robot's mass in {limits.ROBOT_MASS_KG} kg "
                            f"(walks; sim/limits.py), got {mass!r}")
    return problems


def _inside(value: float, bounds: tuple[float, float]) -> bool:
    return bounds[0] <= value <= bounds[1]


def _times_problems(path: Path, times: list[float]) -> list[str]:
    t = np.asarray(times, float)
    if not np.isfinite(t).all():
        return [f"{path}: line with a timestamp that is not a finite number"]
    bad = np.flatnonzero(np.diff(t) <= 0)
    return [f"{path}: timestamps out of order (at t = {t[bad[0] + 1]:.6f} s)"] if bad.size else []


def image_problem(path: Path, image: np.ndarray | None, kind: str, camera: dict) -> str | None:
    """What is wrong with a frame's image (None if nothing): readable, 8-bit RGB or
    16-bit depth, of the camera's size."""
    if image is None:
        return f"{path}: missing or unreadable PNG"
    if kind == "depth" and (image.dtype != np.uint16 or image.ndim != 2):
        return f"{path}: depth must be 16-bit, one channel, got {image.dtype} x {image.shape[2:] or 1}"
    if kind == "rgb" and (image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3):
        return f"{path}: rgb must be 8-bit, 3 channels"
    if image.shape[:2] != (camera["height"], camera["width"]):
        return (f"{path}: {image.shape[1]} x {image.shape[0]} pixels, meta.json's camera says "
                f"{camera['width']} x {camera['height']}")
    return None


def _pose_problems(path: Path, n_frames: int | None) -> list[str]:
    try:
        rows = read_tum_list(path)
    except FileNotFoundError:
        return [f"{path}: missing"]
    except ValueError:
        return [f"{path}: a line is not 'timestamp tx ty tz qx qy qz qw'"]
    if any(len(r) != 7 for _, r in rows):
        return [f"{path}: a line is not 'timestamp tx ty tz qx qy qz qw'"]
    try:
        values = np.array([[float(v) for v in r] for _, r in rows]).reshape(-1, 7)
    except ValueError:
        return [f"{path}: a pose value is not a number"]
    problems = _times_problems(path, [t for t, _ in rows])
    finite = np.isfinite(values).all(axis=1)
    if not finite.all():
        problems.append(f"{path}: pose at t = {rows[int(np.argmin(finite))][0]:.6f} s is not finite")
    norms = np.linalg.norm(values[:, 3:], axis=1)
    off = np.flatnonzero(finite & (np.abs(norms - 1.0) > 1e-3))
    if off.size:
        problems.append(f"{path}: quaternion at t = {rows[off[0]][0]:.6f} s is not of unit length "
                        f"(|q| = {norms[off[0]]:.4f})")
    if n_frames is not None and len(rows) != n_frames:
        problems.append(f"{path}: {len(rows)} poses for {n_frames} frames")
    return problems


def _power_problems(path: Path, walk: bool) -> list[str]:
    if not path.is_file():
        return [f"{path}: missing"]
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError:
        rows = []
    if not rows or rows[0] not in POWER_HEADERS:
        return [f"{path}: line 1: header must be {' or '.join(','.join(h) for h in POWER_HEADERS)}"]
    header = ",".join(rows[0])
    values = []
    for line, row in enumerate(rows[1:], start=2):
        try:
            numbers = [float(x) for x in row]
        except ValueError:
            numbers = []
        if len(numbers) != len(rows[0]):
            return [f"{path}: line {line}: expected {len(rows[0])} numbers {header}, got {','.join(row)!r}"]
        if not np.isfinite(numbers).all():
            return [f"{path}: line {line}: values must be finite, got {','.join(row)!r}"]
        if len(numbers) == 3 and not (_inside(numbers[1], limits.BATTERY_VOLTAGE_V)
                                      and _inside(numbers[2], limits.BATTERY_CURRENT_A)):
            return [f"{path}: line {line}: expected a battery's voltage in {limits.BATTERY_VOLTAGE_V} V and current "
                    f"in {limits.BATTERY_CURRENT_A} A (sim/limits.py), got {numbers[1]} V, {numbers[2]} A"]
        if len(numbers) == 2 and not _inside(numbers[1], limits.POWER_W):
            return [f"{path}: line {line}: expected power in {limits.POWER_W} W (sim/limits.py), got {numbers[1]}"]
        values.append(numbers[0])
    if walk and len(values) < 2:
        return [f"{path}: a walk needs power samples, it has {len(values)}"]
    return _times_problems(path, values)


def _laid_sheets(path: Path, meta: dict[str, Any]) -> list[tuple[tuple[float, ...], tuple[int, int]]]:
    """What a simulated walk's terrain record (in ``path``) lays as loose sheets, in the
    ground's order: per sheet its bounds (x0 x1 y0 y1, m) and node rows and columns (ny, nx)."""
    from sim.terrain.sheet import node_counts

    record = meta.get("terrain_record")
    if meta["kind"] != "walk" or recorded(meta) or not isinstance(record, dict):
        return []
    laid = []
    try:
        for patch in record["patches"]:
            for part in ("layer", "cover"):
                if patch["values"].get(part, {}).get("loose"):
                    nx, ny = node_counts(patch["x_m"], patch["y_m"], float(record["sheet_cell_m"]))
                    laid.append((tuple(float(v) for v in (*patch["x_m"], *patch["y_m"])), (ny, nx)))
    except (KeyError, TypeError, ValueError, AttributeError):
        raise DatasetError(f"{path}: key 'terrain_record': expected patches with x_m, y_m and values, "
                           "and sheet_cell_m") from None
    return laid


def _sheet_problems(path: Path, frames: int | None, laid: list[tuple[tuple[float, ...], tuple[int, int]]]) -> list[str]:
    """``sheet.npz`` (where a loose sheet lies): per sheet of the terrain record its node
    grid's bounds and a finite displacement field per frame, at the frames' stamps."""
    if not path.exists():
        return [f"{path}: missing (the terrain record lays {len(laid)} loose sheet(s))"] if laid else []
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        return [f"{path}: not a readable .npz ({exc})"]
    t = arrays.pop("t", None)
    if t is None or t.ndim != 1 or (frames is not None and len(t) != frames):
        return [f"{path}: key 't': expected the {frames} frames' stamps"]
    sheets = sorted({name.rsplit("_", 2)[0] for name in arrays})
    if laid and len(sheets) != len(laid):
        return [f"{path}: {len(sheets)} sheet(s), but the terrain record lays {len(laid)}"]
    for k, sheet in enumerate(sheets):
        bounds, u = arrays.get(f"{sheet}_bounds_m"), arrays.get(f"{sheet}_u_m")
        if bounds is None or bounds.shape != (4,) or not (bounds[0] < bounds[1] and bounds[2] < bounds[3]):
            return [f"{path}: key '{sheet}_bounds_m': expected x0 x1 y0 y1 with x0 < x1, y0 < y1"]
        if laid and not np.array_equal(bounds, laid[k][0]):
            return [f"{path}: key '{sheet}_bounds_m': {bounds.tolist()}, but the terrain record lays it over "
                    f"{list(laid[k][0])}"]
        rows = f"{laid[k][1][0]} x {laid[k][1][1]}" if laid else "ny x nx"
        if (u is None or u.ndim != 4 or u.shape[0] != len(t) or u.shape[3] != 2 or not np.isfinite(u).all()
                or (laid and u.shape[1:3] != laid[k][1])):
            return [f"{path}: key '{sheet}_u_m': expected ({len(t)} frames, {rows} nodes, 2) finite metres"]
    return []


def _association_problems(ep: Path, lists: dict[str, list]) -> list[str]:
    """Whether every colour frame has its depth frame and its pose, as the readers pair them."""
    rgb_t = np.array(sorted(t for t, _ in lists["rgb"]))
    try:
        associate(rgb_t, np.array([t for t, _ in lists["depth"]]), f"{ep / 'depth.txt'}")
        associate(rgb_t, read_poses(ep / "groundtruth.txt")[0], f"{ep / 'groundtruth.txt'}")
    except DatasetError as exc:
        return [str(exc)]
    return []


def check_episode(ep: Path, images: bool = True) -> list[str]:
    """Every problem of one episode, each naming the file (and line or key): what the
    pipeline reads, with the values it needs. ``images=False`` skips decoding the PNGs
    (readers check each image as they load it, with the same messages)."""
    problems: list[str] = []
    if not ep.is_dir():
        return [f"{ep}: episode missing"]
    try:
        meta = json.loads((ep / "meta.json").read_text())
    except FileNotFoundError:
        return [f"{ep / 'meta.json'}: missing (incomplete episode)"]
    except IsADirectoryError:
        return [f"{ep / 'meta.json'}: a folder, not a file"]
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        return [f"{ep / 'meta.json'}: not valid JSON ({getattr(exc, 'msg', exc)})"]
    problems += _meta_problems(ep / "meta.json", meta)
    if problems:
        return problems
    lists = {}
    for name_, kind in [("rgb.txt", "rgb"), ("depth.txt", "depth")]:
        path = ep / name_
        try:
            rows = read_tum_list(path)
        except FileNotFoundError:
            problems.append(f"{path}: missing")
            continue
        except ValueError:
            problems.append(f"{path}: a line is not 'timestamp filename'")
            continue
        if any(len(r) != 1 for _, r in rows):
            problems.append(f"{path}: a line is not 'timestamp filename'")
            continue
        lists[kind] = rows
        problems += _times_problems(path, [t for t, _ in rows])
        for _, (fname, *_) in rows:
            if Path(fname).is_absolute() or ".." in Path(fname).parts:
                problems.append(f"{path}: entry {fname!r} points outside the episode")
                continue
            if not images:
                if not (ep / fname).is_file():
                    problems.append(f"{ep / fname}: missing or unreadable PNG")
                continue
            problem = image_problem(ep / fname, cv2.imread(str(ep / fname), cv2.IMREAD_UNCHANGED), kind,
                                    meta["camera"])
            if problem:
                problems.append(problem)
    n_frames = len(lists.get("rgb", []))
    if "rgb" in lists and n_frames != meta["frames"]:
        problems.append(f"{ep / 'meta.json'}: key 'frames': {meta['frames']}, but rgb.txt lists {n_frames}")
    if "depth" in lists and len(lists["depth"]) != n_frames:
        problems.append(f"{ep / 'depth.txt'}: {len(lists['depth'])} depth frames for {n_frames} rgb frames")
    for pose_file in ("groundtruth.txt", "trajectory.txt"):
        problems += _pose_problems(ep / pose_file, n_frames if "rgb" in lists else None)
    if "rgb" in lists and "depth" in lists and not problems:  # the readers' own pairing (TUM's rule)
        problems += _association_problems(ep, lists)
    problems += _power_problems(ep / "power.csv", meta["kind"] == "walk")
    try:
        problems += _sheet_problems(ep / "sheet.npz", n_frames if "rgb" in lists else None,
                                    _laid_sheets(ep / "meta.json", meta))
    except DatasetError as exc:
        problems.append(str(exc))
    if recorded(meta) and not (ep / "terrain_labels.png").exists():  # a robot's walk has no label map
        return problems
    try:
        problems += _terrain_problems(ep, meta, *read_label_map(ep))
    except DatasetError as exc:
        problems.append(str(exc))
    return problems


def _terrain_problems(ep: Path, meta: dict[str, Any], labels: np.ndarray, georef: dict[str, Any]) -> list[str]:
    """The terrain the meta names agrees with the label map: the types it lists are the
    ones the map holds, and a walk said to be on one terrain type has it in its map."""
    ids = set(np.unique(labels).tolist()) - {georef["no_terrain"]}
    mapped = sorted(georef["classes"].get(str(i), f"id {i}") for i in ids)
    listed, named = meta.get("terrain_types"), meta.get("terrain")
    if listed is not None and not (isinstance(listed, list) and all(isinstance(t, str) for t in listed)):
        return [f"{ep / 'meta.json'}: key 'terrain_types': {listed!r}, expected a list of terrain type names"]
    if not isinstance(named, str):
        return [f"{ep / 'meta.json'}: key 'terrain': {named!r}, expected a terrain type's or a course's name"]
    if listed is not None and sorted(listed) != mapped:
        return [f"{ep / 'meta.json'}: key 'terrain_types': {listed}, but terrain_labels.png holds {mapped}"]
    if named in georef["classes"].values() and named not in mapped:
        return [f"{ep / 'meta.json'}: key 'terrain': {named!r}, but terrain_labels.png holds only {mapped}"]
    if not recorded(meta) and meta.get("course") is None and named not in georef["classes"].values():
        return [f"{ep / 'meta.json'}: key 'terrain': {named!r} is no terrain type of terrain_labels.json "
                f"({', '.join(sorted(georef['classes'].values()))}), and no course is named"]
    return []


def validate(root: str | Path) -> list[str]:
    """Every problem of the dataset at ``root``, one line each (empty when valid)."""
    root = Path(root)
    if not root.is_dir():
        return [f"{root}: not a dataset folder" + (" (a file)" if root.exists() else " (missing)")]
    index = root / "dataset.json"
    try:
        meta = json.loads(index.read_text())
    except FileNotFoundError:
        return [f"{index}: missing (not a cotbench dataset)"]
    except IsADirectoryError:
        return [f"{index}: a folder, not a file"]
    except UnicodeDecodeError:
        return [f"{index}: not UTF-8 text (a JSON file is)"]
    except json.JSONDecodeError as exc:
        return [f"{index}: not valid JSON ({exc.msg})"]
    except OSError as exc:
        return [_unreadable(exc)]
    if not isinstance(meta, dict):
        return [f"{index}: expected a JSON object, got {type(meta).__name__}"]
    if meta.get("format") != FORMAT:
        return [f"{index}: key 'format': expected {FORMAT!r}, got {meta.get('format')!r}"]
    episodes = meta.get("episodes")
    if (problem := _listing_problem(index, episodes)) is not None:
        return [problem]
    problems = []
    for name in dict.fromkeys(episodes):
        if not (root / name).is_dir():
            problems.append(f"{root / name}: episode listed in dataset.json is missing")
            continue
        try:
            problems += check_episode(root / name)
        except OSError as exc:  # a file without read permission, a device error
            problems.append(_unreadable(exc))
    return problems


def enclosing_dataset(path: str | Path) -> Path | None:
    """The dataset (a folder with ``dataset.json``) that ``path`` lies inside, if any."""
    return next((parent for parent in Path(path).resolve().parents if (parent / "dataset.json").is_file()), None)


def _unreadable(exc: OSError) -> str:
    return f"{exc.filename}: cannot be read ({exc.strerror or type(exc).__name__})"


# --------------------------------------------------------------------------- episodes


class DatasetError(ValueError):
    """A dataset or episode cannot be read; the message names the file."""


def episode_names(root: str | Path) -> list[str]:
    """The episodes ``dataset.json`` lists; ``DatasetError`` naming it when it cannot say."""
    index = Path(root) / "dataset.json"
    try:
        names = json.loads(index.read_text())["episodes"]
    except FileNotFoundError:
        raise DatasetError(f"{index}: missing (not a cotbench dataset)") from None
    except IsADirectoryError:
        raise DatasetError(f"{index}: a folder, not a file") from None
    except (ValueError, KeyError, TypeError):  # not JSON, not text, no list of episodes
        raise DatasetError(f"{index}: damaged") from None
    if (problem := _listing_problem(index, names)) is not None:
        raise DatasetError(problem)
    return names


def _listing_problem(index: Path, episodes: Any) -> str | None:
    """What is wrong with ``dataset.json``'s episode list (None: nothing): every entry a
    plain folder name inside the dataset, each once. The one check of every reader."""
    plain = isinstance(episodes, list) and all(
        isinstance(e, str) and e not in ("", ".", "..") and "/" not in e and "\\" not in e for e in episodes)
    if not plain:
        return f"{index}: key 'episodes': expected a list of episode folder names (no paths), got {episodes!r}"
    twice = sorted({e for e in episodes if episodes.count(e) > 1})
    if twice:
        return f"{index}: key 'episodes': {twice[0]!r} is listed {episodes.count(twice[0])} times; expected once"
    return None


def read_meta(episode_dir: str | Path) -> dict[str, Any]:
    path = Path(episode_dir) / "meta.json"
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise DatasetError(f"{path}: missing (not a complete episode)") from None
    except IsADirectoryError:
        raise DatasetError(f"{path}: a folder, not a file") from None
    except ValueError as exc:  # not JSON, not UTF-8
        raise DatasetError(f"{path}: damaged ({getattr(exc, 'msg', exc)})") from None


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


def match_times(times_s: np.ndarray, other_s: np.ndarray, tolerance_s: float = ASSOCIATE_TOLERANCE_S) -> np.ndarray:
    """TUM's associate.py rule: of all pairs of a time of ``times_s`` and one of ``other_s``
    closer than ``tolerance_s``, the closest first, each time used once. For each time of
    ``times_s``, the index of its partner in ``other_s``, or -1 where it has none."""
    times, other = np.asarray(times_s, float), np.asarray(other_s, float)
    order = np.argsort(other, kind="stable")
    ranked = other[order]
    lo = np.searchsorted(ranked, times - tolerance_s, side="left")
    hi = np.searchsorted(ranked, times + tolerance_s, side="right")
    candidates = [(abs(times[i] - ranked[k]), i, int(order[k])) for i in range(len(times)) for k in range(lo[i], hi[i])
                  if abs(times[i] - ranked[k]) < tolerance_s]
    partner = np.full(len(times), -1)
    taken = np.zeros(len(other), bool)
    for _, i, j in sorted(candidates):
        if partner[i] < 0 and not taken[j]:
            partner[i], taken[j] = j, True
    return partner


def associate(times_s: np.ndarray, other_s: np.ndarray, what: str, tolerance_s: float = ASSOCIATE_TOLERANCE_S
              ) -> np.ndarray:
    """For each time of ``times_s``, the index of its partner in ``other_s`` by TUM's rule
    (:func:`match_times`); ``DatasetError`` naming ``what`` where a time has none."""
    if len(other_s) == 0:
        raise DatasetError(f"{what}: no entries to pair the frames with")
    index = match_times(times_s, other_s, tolerance_s)
    if (index < 0).any():
        t = np.asarray(times_s, float)[index < 0][0]
        raise DatasetError(f"{what}: no entry within {tolerance_s} s of the frame at t = {t:.6f} s "
                           "(or a nearer frame took it: duplicated or missing timestamps)")
    return index


def read_power(episode_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t s, electrical power W) of the battery line: voltage x current, or the power itself."""
    path = Path(episode_dir) / "power.csv"
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (FileNotFoundError, ValueError):
        raise DatasetError(f"{path}: missing or damaged") from None
    return data[:, 0], data[:, 1] * data[:, 2] if data.shape[1] == 3 else data[:, 1]


def read_label_map(episode_dir: str | Path) -> tuple[np.ndarray, dict[str, Any]]:
    """The episode's terrain ids (uint8, row 0 at the lowest y) and their georeference."""
    ep = Path(episode_dir)
    labels = cv2.imread(str(ep / "terrain_labels.png"), cv2.IMREAD_UNCHANGED)
    try:
        georef = json.loads((ep / "terrain_labels.json").read_text())
    except (OSError, ValueError):  # missing, not JSON, not text
        georef = None
    if isinstance(georef, dict):
        origin, resolution = georef.get("origin_m"), georef.get("resolution_m")
        shape = georef.get("shape")
        if not (isinstance(origin, list) and len(origin) == 2 and all(_is_number(v) for v in origin)
                and _is_number(resolution, 0) and resolution > 0 and isinstance(georef.get("classes"), dict)
                and isinstance(shape, list) and len(shape) == 2 and all(_is_number(v, 1, True) for v in shape)
                and _is_number(georef.get("no_terrain"), 0, True)):
            georef = None
    if labels is None or not isinstance(georef, dict) or list(labels.shape) != georef["shape"]:
        raise DatasetError(f"{ep / 'terrain_labels.png'}: label map missing, unreadable or not matching its .json")
    return labels[::-1], georef
