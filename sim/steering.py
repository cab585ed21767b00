"""Where the gaits steer: a line to follow, the heading control onto it, and routes.

:class:`HeadingControl` turns the torso onto a :class:`Line` (by default the course's
centre line, y = 0 heading +x): desired yaw = line direction - atan(gain * cross-track
error). A :class:`Route` is a polyline of waypoints; it hands the gait the segment the
robot is on and moves to the next one when the robot passes the segment's end (its
along-track position reaches the segment's length).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def wrap_rad(angle: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


@dataclass(frozen=True)
class Line:
    """A directed line through ``origin_m`` (x, y) at ``direction_rad`` from +x."""

    origin_m: tuple[float, float] = (0.0, 0.0)
    direction_rad: float = 0.0

    def cross_track_m(self, xy_m: np.ndarray) -> float:
        """Signed distance of ``xy_m`` from the line, m (positive to its left)."""
        dx, dy = xy_m[0] - self.origin_m[0], xy_m[1] - self.origin_m[1]
        return float(-dx * np.sin(self.direction_rad) + dy * np.cos(self.direction_rad))

    def along_m(self, xy_m: np.ndarray) -> float:
        """Position of ``xy_m`` along the line from its origin, m."""
        dx, dy = xy_m[0] - self.origin_m[0], xy_m[1] - self.origin_m[1]
        return float(dx * np.cos(self.direction_rad) + dy * np.sin(self.direction_rad))


ALONG_X = Line()  # the course's centre line


@dataclass(frozen=True)
class HeadingControl:
    """Steer onto a line: desired yaw = direction - atan(gain * cross-track error).

    A heading error above ``turn_in_place_rad`` (a corner of a route) makes the adaptive
    gait turn on the spot, up to ``max_turn_in_place_rad`` per body move, before it walks on.
    """

    lateral_gain_rad_m: float = 3.0
    max_heading_rad: float = 0.35
    yaw_gain: float = 0.5  # fraction of the heading error corrected per body move
    max_turn_rad: float = 0.05  # per body move (adaptive) or per stride (periodic)
    turn_in_place_rad: float = 0.6
    max_turn_in_place_rad: float = 0.1

    def error_rad(self, xy_m: np.ndarray, yaw_rad: float, line: Line = ALONG_X) -> float:
        """Desired minus present heading, rad."""
        correction = np.clip(np.arctan(self.lateral_gain_rad_m * line.cross_track_m(xy_m)),
                             -self.max_heading_rad, self.max_heading_rad)
        return wrap_rad(line.direction_rad - correction - yaw_rad)

    def turn_rad(self, xy_m: np.ndarray, yaw_rad: float, line: Line = ALONG_X) -> float:
        """Turn for the next body move (adaptive) or stride (periodic) while walking, rad."""
        return float(np.clip(self.yaw_gain * self.error_rad(xy_m, yaw_rad, line), -self.max_turn_rad,
                             self.max_turn_rad))

    def body_move(self, xy_m: np.ndarray, yaw_rad: float, line: Line = ALONG_X) -> tuple[float, bool]:
        """The adaptive gait's next body move: (turn, rad; whether the torso advances).
        It walks on while the heading error is at most ``turn_in_place_rad``, else turns on
        the spot."""
        error = self.error_rad(xy_m, yaw_rad, line)
        if abs(error) <= self.turn_in_place_rad:
            return float(np.clip(self.yaw_gain * error, -self.max_turn_rad, self.max_turn_rad)), True
        return float(np.clip(self.yaw_gain * error, -self.max_turn_in_place_rad, self.max_turn_in_place_rad)), False


class Route:
    """A polyline to walk: ``waypoints_m`` (n >= 2, x y in m), consecutive ones apart."""

    def __init__(self, waypoints_m: np.ndarray) -> None:
        w = np.asarray(waypoints_m, dtype=float)
        if w.ndim != 2 or w.shape[1] != 2 or len(w) < 2:
            raise ValueError(f"a route needs two or more (x, y) waypoints, got shape {w.shape}")
        if not np.isfinite(w).all():
            raise ValueError("route waypoints must be finite numbers")
        steps = np.diff(w, axis=0)
        self.lengths_m = np.hypot(steps[:, 0], steps[:, 1])
        if (self.lengths_m < 1e-6).any():
            raise ValueError(f"route waypoint {int(np.argmax(self.lengths_m < 1e-6)) + 1} repeats the one before")
        self.waypoints_m = w
        self.lines = [Line((float(a[0]), float(a[1])), float(np.arctan2(d[1], d[0]))) for a, d in zip(w, steps)]
        self.segment = 0
        self.done = False

    @property
    def length_m(self) -> float:
        return float(self.lengths_m.sum())

    @property
    def start_yaw_rad(self) -> float:
        return self.lines[0].direction_rad

    def update(self, xy_m: np.ndarray) -> Line:
        """The line to follow from ``xy_m``: the present segment's, after moving on past
        every segment whose end the robot has passed (then ``done`` after the last)."""
        while not self.done and self.lines[self.segment].along_m(xy_m) >= self.lengths_m[self.segment]:
            if self.segment == len(self.lines) - 1:
                self.done = True
            else:
                self.segment += 1
        return self.lines[self.segment]

    def progress_m(self, xy_m: np.ndarray) -> float:
        """Distance along the route to the robot's projection on the present segment, m."""
        k = self.segment
        along = float(np.clip(self.lines[k].along_m(xy_m), 0.0, self.lengths_m[k]))
        return float(self.lengths_m[:k].sum()) + along
