"""One episode, opened once: validated at the boundary, then served.

``Episode.open(path)`` checks the episode as ``validate`` does (images as they are read)
the first time a process opens it, and again only when its files change (the check is
memoised on the folder's path and the size and modification time of every file). The
episode then serves its meta (``kind``, ``terrain`` and ``name`` come from ``meta.json``,
never from the folder's name: a renamed episode folder reads the same), its frames
associated by timestamp, its poses, power and label map, and its content hash, which is
computed once per process and read in chunks.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from cotbench.data.dataset import (DEPTH_SCALE, DatasetError, associate, check_episode, image_problem, read_label_map,
                              read_meta, read_poses, read_power, read_tum_list, recorded)

HASH_CHUNK_BYTES = 1 << 20  # files are hashed a MiB at a time: a large file costs no memory


def hash_files(digest: Any, root: Path, relatives: list[str]) -> str:
    """``digest`` (a hashlib object) over each file's relative name and bytes, read a
    chunk at a time; its hex digest."""
    for relative in relatives:
        digest.update(relative.encode() + b"\0")
        with open(root / relative, "rb") as f:
            while chunk := f.read(HASH_CHUNK_BYTES):
                digest.update(chunk)
    return digest.hexdigest()


def _signature(root: Path) -> tuple[tuple[str, int, int], ...]:
    """Every file's relative path, size and modification time (ns)."""
    files = sorted(p for p in root.rglob("*") if p.is_file())
    return tuple((str(p.relative_to(root)), (s := p.stat()).st_size, s.st_mtime_ns) for p in files)


_OPENED: dict[tuple[str, tuple], Episode] = {}  # (resolved path, signature) -> the checked episode


@dataclass(frozen=True, eq=False)
class Episode:
    path: Path
    meta: dict[str, Any]
    signature: tuple[tuple[str, int, int], ...]

    @classmethod
    def open(cls, path: str | Path) -> Episode:
        """The episode at ``path``, checked (once while its files stay as they are);
        ``DatasetError`` with its first problem otherwise."""
        root = Path(path)
        if not root.is_dir():
            raise DatasetError(f"{root}: episode missing")
        key = (str(root.resolve()), _signature(root))
        if key not in _OPENED:
            problems = check_episode(root, images=False)
            if problems:
                raise DatasetError(problems[0] + (f" (and {len(problems) - 1} more: cotbench validate)"
                                                  if len(problems) > 1 else ""))
            _OPENED[key] = cls(root, read_meta(root), key[1])
        return _OPENED[key]

    @property
    def kind(self) -> str:
        return self.meta["kind"]

    @property
    def terrain(self) -> str:
        return self.meta["terrain"]

    @property
    def name(self) -> str:
        """The name it was recorded under (``meta.json``), whatever its folder is called now."""
        return self.meta["name"]

    @cached_property
    def sha1(self) -> str:
        """Hash of the content: every file's relative path and bytes."""
        return hash_files(hashlib.sha1(), self.path, [relative for relative, _, _ in self.signature])

    def frames(self) -> Iterator[tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """(t, rgb uint8 HxWx3, depth m float32, camera position, camera quaternion xyzw) per
        frame, associated by timestamp (TUM's rule), each image checked as it is read."""
        ep, camera = self.path, self.meta["camera"]
        pose_t, positions, quats = self.poses()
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
            rgb = cv2.imread(str(ep / rgb_file), cv2.IMREAD_UNCHANGED)
            depth = cv2.imread(str(ep / depth_file), cv2.IMREAD_UNCHANGED)
            problem = (image_problem(ep / rgb_file, rgb, "rgb", camera)
                       or image_problem(ep / depth_file, depth, "depth", camera))
            if problem:
                raise DatasetError(problem)
            yield t, rgb[..., ::-1], depth.astype(np.float32) / DEPTH_SCALE, positions[k], quats[k]

    def poses(self, which: str = "groundtruth") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(t, position, quaternion xyzw) of the camera's true poses, or ``"trajectory"``:
        the robot's localization estimate."""
        return read_poses(self.path / f"{which}.txt")

    def power(self) -> tuple[np.ndarray, np.ndarray]:
        """(t s, electrical power W) of the battery line."""
        return read_power(self.path)

    @property
    def recorded(self) -> bool:
        """Recorded by a robot (imported from a bag), not simulated."""
        return recorded(self.meta)

    def label_map(self) -> tuple[np.ndarray, dict[str, Any]]:
        return read_label_map(self.path)

    def terrain_at(self, xy_m: np.ndarray) -> np.ndarray:
        """Terrain names at the points (n, 2): from the label map, or, for a robot's
        recording that has none, the one terrain its meta names."""
        if self.recorded and not (self.path / "terrain_labels.png").exists():
            return np.full(len(xy_m), self.terrain)
        from sim.terrain.layout import labels_at

        return np.array(labels_at(*self.label_map(), xy_m))
