"""A tf tree as a bag holds it: static and dynamic transforms between named frames.

``TfTree.lookup(target, source, times)`` is tf2's ``lookupTransform``: the pose of
``source`` in ``target`` at each time, composed along the tree's chain between the two.
Dynamic transforms are interpolated between their samples (linear in translation, slerp
in rotation) and, as tf2 does, never extrapolated: a time outside a dynamic link's
samples has no transform. Quaternions are x y z w (ROS, scipy).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation


UNIT_QUATERNION_TOLERANCE = 0.01  # |q|^2 may be off 1 by this much: tf2's QUATERNION_NORMALIZATION_TOLERANCE


class TfError(ValueError):
    """The tree cannot give the transform; the message says why."""


@dataclass(frozen=True)
class Poses:
    """Poses of one frame in another at given times; ``valid`` is False where there is none."""

    position_m: np.ndarray  # (n, 3)
    rotation: Rotation  # n rotations
    valid: np.ndarray  # (n,) bool

    def compose(self, other: Poses) -> Poses:
        """``self`` then ``other`` (the pose of C in A from B in A and C in B)."""
        return Poses(self.position_m + self.rotation.apply(other.position_m), self.rotation * other.rotation,
                     self.valid & other.valid)

    def inverse(self) -> Poses:
        inverse = self.rotation.inv()
        return Poses(-inverse.apply(self.position_m), inverse, self.valid)

    @property
    def quat_xyzw(self) -> np.ndarray:
        return self.rotation.as_quat()


def identity(n: int) -> Poses:
    return Poses(np.zeros((n, 3)), Rotation.identity(n), np.ones(n, bool))


def interpolate(times_s: np.ndarray, position_m: np.ndarray, quat_xyzw: np.ndarray, at_s: np.ndarray) -> Poses:
    """Samples (time-ordered) of a moving pose, at ``at_s``: linear in position, slerp in
    rotation, exact at a sample's time, invalid outside the samples (no extrapolation)."""
    at = np.asarray(at_s, float)
    n = len(times_s)
    valid = (at >= times_s[0]) & (at <= times_s[-1])
    i = np.clip(np.searchsorted(times_s, at, side="right") - 1, 0, max(n - 2, 0))
    j = np.minimum(i + 1, n - 1)
    span = times_s[j] - times_s[i]
    f = np.where(span > 0, (at - times_s[i]) / np.where(span > 0, span, 1.0), 0.0)[:, None]
    q0, q1 = quat_xyzw[i], quat_xyzw[j].copy()
    q1[np.sum(q0 * q1, axis=1) < 0] *= -1  # the shorter way round
    angle = np.arccos(np.clip(np.sum(q0 * q1, axis=1), -1.0, 1.0))[:, None]
    small = angle < 1e-9
    sin = np.where(small, 1.0, np.sin(angle))
    w0 = np.where(small, 1 - f, np.sin((1 - f) * angle) / sin)
    w1 = np.where(small, f, np.sin(f * angle) / sin)
    q = np.where(f == 0, q0, np.where(f == 1, q1, w0 * q0 + w1 * q1))
    p = np.where(f == 0, position_m[i], np.where(f == 1, position_m[j], (1 - f) * position_m[i] + f * position_m[j]))
    return Poses(p, Rotation.from_quat(q), valid)


@dataclass
class _Link:
    parent: str
    static: bool
    times_s: list[float]
    position_m: list[np.ndarray]
    quat_xyzw: list[np.ndarray]


class TfTree:
    """Transforms of a bag's ``/tf`` and ``/tf_static`` (each child has one parent)."""

    def __init__(self) -> None:
        self._links: dict[str, _Link] = {}

    def add(self, parent: str, child: str, time_s: float, position_m, quat_xyzw, static: bool) -> None:
        parent, child = parent.lstrip("/"), child.lstrip("/")  # tf2 drops a leading slash (ROS 1 frame ids)
        position_m, quat_xyzw = np.asarray(position_m, float), np.asarray(quat_xyzw, float)
        if not (np.isfinite(position_m).all() and np.isfinite(quat_xyzw).all()
                and abs(quat_xyzw @ quat_xyzw - 1.0) <= UNIT_QUATERNION_TOLERANCE):  # as tf2 refuses it
            raise TfError(f"transform {parent!r} -> {child!r} at {time_s:.3f} s: expected a finite translation and "
                          f"a unit quaternion (|q|^2 within {UNIT_QUATERNION_TOLERANCE} of 1, as tf2), got "
                          f"{position_m.tolist()} and {quat_xyzw.tolist()}")
        link = self._links.setdefault(child, _Link(parent, static, [], [], []))
        if link.parent != parent:
            raise TfError(f"frame {child!r} has two parents in tf ({link.parent!r} and {parent!r})")
        if link.static != static:
            raise TfError(f"transform {parent!r} -> {child!r} is both static and dynamic in tf")
        if static and link.times_s:  # a latched static transform may be recorded again: the last holds
            link.position_m[0], link.quat_xyzw[0] = position_m, quat_xyzw
            return
        link.times_s.append(float(time_s))
        link.position_m.append(position_m)
        link.quat_xyzw.append(quat_xyzw)

    def __bool__(self) -> bool:
        return bool(self._links)

    @property
    def frames(self) -> list[str]:
        return sorted(set(self._links) | {link.parent for link in self._links.values()})

    def parent(self, frame: str) -> str | None:
        link = self._links.get(frame.lstrip("/"))
        return link.parent if link else None

    def _up(self, frame: str) -> list[str]:
        """``frame`` and its ancestors up to the root."""
        chain = [frame]
        while (parent := self.parent(chain[-1])) is not None:
            if parent in chain:
                raise TfError(f"tf has a loop through {parent!r}")
            chain.append(parent)
        return chain

    def root(self, frame: str) -> str:
        return self._up(frame.lstrip("/"))[-1]

    def _ancestor(self, target: str, source: str) -> str:
        """The nearest frame that both ``target`` and ``source`` descend from."""
        for frame in (target, source):
            if frame not in self.frames:
                raise TfError(f"frame {frame!r} is not in tf (it has {', '.join(self.frames) or 'no frames'})")
        up_target, up_source = self._up(target), self._up(source)
        common = next((f for f in up_target if f in up_source), None)
        if common is None:
            raise TfError(f"tf has no chain from {target!r} to {source!r}: their trees' roots are "
                          f"{up_target[-1]!r} and {up_source[-1]!r}")
        return common

    def _from_ancestor(self, ancestor: str, frame: str, at: np.ndarray) -> Poses:
        """The pose of ``frame`` in its ancestor ``ancestor``."""
        pose = identity(len(at))
        while frame != ancestor:
            link = self._links[frame]
            if link.static:
                step = Poses(np.tile(link.position_m[0], (len(at), 1)),
                             Rotation.from_quat(np.tile(link.quat_xyzw[0], (len(at), 1))), np.ones(len(at), bool))
            else:
                t = np.array(link.times_s)
                order = np.argsort(t, kind="stable")
                step = interpolate(t[order], np.array(link.position_m)[order], np.array(link.quat_xyzw)[order], at)
            pose = step.compose(pose)
            frame = link.parent
        return pose

    def lookup(self, target: str, source: str, times_s) -> Poses:
        """The pose of ``source`` in ``target`` at each time (``valid`` False where a
        dynamic link of the chain has no samples around that time)."""
        target, source = target.lstrip("/"), source.lstrip("/")
        common = self._ancestor(target, source)
        at = np.atleast_1d(np.asarray(times_s, float))
        return self._from_ancestor(common, target, at).inverse().compose(self._from_ancestor(common, source, at))

    def is_static(self, target: str, source: str) -> bool:
        """Whether every link of the chain between the two frames is static."""
        target, source = target.lstrip("/"), source.lstrip("/")
        common = self._ancestor(target, source)
        links = [f for start in (target, source) for f in self._up(start)[:self._up(start).index(common)]]
        return all(self._links[f].static for f in links)
