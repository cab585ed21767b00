"""Gaits: the adaptive gait (servo-feedback contact detection, body levelling) and the
periodic tripod and wave gaits.

A gait maps :class:`~sim.proprioception.Proprioception` to 18 servo goals. It works in
the torso frame with foot targets (6, 3) and uses :class:`~sim.kinematics.LegGeometry`
for inverse kinematics (goals) and forward kinematics (where the servos say the feet
are). It never sees the simulator: no contacts, no contact forces, no true foot poses.

Heading control (:mod:`sim.steering`) steers every gait onto a line: by default y = 0,
heading +x; a route hands the gait one segment after another (``Gait.line``).
"""

from __future__ import annotations

import enum
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from sim.kinematics import LEG_NAMES, LegGeometry
from sim.proprioception import Proprioception
from sim.steering import ALONG_X, HeadingControl, Line


@dataclass(frozen=True)
class Stance:
    """Neutral stance (the ``home`` keyframe is this stance)."""

    radius_m: float = 0.142  # foot distance from its coxa axis, along the mount direction
    height_m: float = 0.100  # torso origin above the foot centres


class Gait(ABC):
    """Base class: stance, geometry, heading control; subclasses plan foot targets."""

    name: str = ""

    def __init__(self, geometry: LegGeometry, stance: Stance, heading: HeadingControl) -> None:
        self.geometry, self.stance, self.heading = geometry, stance, heading
        self.line: Line = ALONG_X  # the line the heading control steers onto
        self.neutral_m = geometry.radial_stance(stance.radius_m, stance.height_m)
        self.feet_m = self.neutral_m.copy()

    def reset(self) -> None:
        self.feet_m = self.neutral_m.copy()

    @abstractmethod
    def plan(self, obs: Proprioception, dt_s: float) -> None:
        """Advance the plan by ``dt_s`` seconds and update ``self.feet_m``."""

    def step(self, obs: Proprioception, dt_s: float) -> np.ndarray:
        """Servo goals (18,) rad for the next ``dt_s`` seconds."""
        self.plan(obs, dt_s)
        return self.geometry.inverse(self.feet_m)


# --------------------------------------------------------------------------- periodic gaits


@dataclass(frozen=True)
class PeriodicParams:
    period_s: float
    duty_factor: float  # fraction of the cycle a foot is on the ground
    phase_offsets: tuple[float, ...]  # per leg, in LEG_NAMES order, fraction of a cycle
    stride_m: float = 0.06
    lift_m: float = 0.03


TRIPOD = PeriodicParams(period_s=1.0, duty_factor=0.5, phase_offsets=(0.0, 0.5, 0.0, 0.5, 0.0, 0.5))
# wave: one leg at a time, rear to front, right side then left
WAVE = PeriodicParams(
    period_s=3.0, duty_factor=5.0 / 6.0, phase_offsets=tuple(np.array([5, 4, 3, 2, 1, 0]) / 6.0)
)


class PeriodicGait(Gait):
    """Open-loop, time-based gait: each foot follows the same stance/swing cycle at its
    phase offset. Stance moves the foot back by ``stride_m`` (and turns it about the torso
    origin for heading); swing returns it along a lifted arc."""

    def __init__(
        self,
        geometry: LegGeometry,
        params: PeriodicParams,
        stance: Stance = Stance(),
        heading: HeadingControl = HeadingControl(),
        name: str = "periodic",
    ) -> None:
        super().__init__(geometry, stance, heading)
        self.params, self.name = params, name
        self._phase = 0.0

    def reset(self) -> None:
        super().reset()
        self._phase = 0.0

    def plan(self, obs: Proprioception, dt_s: float) -> None:
        p = self.params
        self._phase = (self._phase + dt_s / p.period_s) % 1.0
        psi = (self._phase + np.asarray(p.phase_offsets)) % 1.0
        in_stance = psi < p.duty_factor
        # progress through the stride: +1/2 at touch-down, -1/2 at lift-off
        s = np.where(
            in_stance,
            0.5 - psi / p.duty_factor,
            -0.5 + _smoothstep((psi - p.duty_factor) / (1.0 - p.duty_factor)),
        )
        lift = np.where(in_stance, 0.0, p.lift_m * np.sin(np.pi * (psi - p.duty_factor) / (1.0 - p.duty_factor)))
        # stance sweeps the feet through -turn
        turn = self.heading.turn_rad(obs.base_xy_m, obs.base_yaw_rad, self.line) * s
        feet = _rotate_z(self.neutral_m, turn)
        feet[:, 0] += p.stride_m * s
        feet[:, 2] += np.where(in_stance, 0.0, lift)
        self.feet_m = feet


# --------------------------------------------------------------------------- adaptive gait


@dataclass(frozen=True)
class AdaptiveParams:
    order: tuple[str, ...] = ("rr", "rm", "rf", "lr", "lm", "lf")  # swing sequence
    stride_m: float = 0.09  # each foot's travel per cycle
    lift_m: float = 0.06  # swing height above the higher of start and neutral height
    lift_s: float = 0.12
    transfer_s: float = 0.20
    lower_speed_m_s: float = 0.15
    max_depth_m: float = 0.06  # below neutral height: accept the foothold anyway
    touchdown_error_m: float = 0.008  # servo-reported foot height above its target
    blocked_error_m: float = 0.015  # servo-reported foot behind its target during transfer ...
    stalled_speed_m_s: float = 0.02  # ... and hardly moving: held back by an obstacle
    reflex_lift_m: float = 0.02  # elevator reflex: back off, lift this much more, try again
    reflex_backoff_m: float = 0.02
    max_reflex_lift_m: float = 0.06
    settle_s: float = 0.20  # body move + levelling after each touch-down
    max_level_rad: float = 0.2  # largest roll/pitch correction per body move
    slip_fraction: float = 0.5  # a body move that carries the torso less than this share of its advance slipped
    firm_touchdown_error_m: float = 0.016  # after a slip: the same foot re-placed, pressed in this hard


class _Phase(enum.Enum):
    LIFT = enum.auto()
    TRANSFER = enum.auto()
    LOWER = enum.auto()
    SETTLE = enum.auto()


class AdaptiveGait(Gait):
    """Free gait for rough terrain (position feedback only).

    Legs swing one at a time in ``order``: lift, move forward to half a stride ahead of
    neutral (an elevator reflex lifts the foot higher whenever the position feedback shows
    it held back by an obstacle), then lower at constant speed until the feedback shows the
    foot stopped (forward kinematics of the measured angles sits more than
    ``touchdown_error_m`` above the target: the ground holds the foot back). Then the torso
    moves forward by a sixth of a stride (not at all while the heading error exceeds the
    heading control's ``turn_in_place_rad``: at a route's corner it turns on the spot),
    turns for heading, and levels: using the IMU
    roll/pitch, the stance is rotated so the torso becomes level at the nominal height
    above the mean foothold.

    Slip reflex: when the localization shows that a body move carried the torso less than
    ``slip_fraction`` of its advance (the stance feet slid back over soft or slippery
    ground), the foot just placed is re-placed once before the next leg swings, pressed
    in harder (touch-down at ``firm_touchdown_error_m`` of position error: a firmer
    foothold through a soft layer).
    """

    name = "adaptive"

    def __init__(
        self,
        geometry: LegGeometry,
        params: AdaptiveParams = AdaptiveParams(),
        stance: Stance = Stance(),
        heading: HeadingControl = HeadingControl(),
    ) -> None:
        super().__init__(geometry, stance, heading)
        self.params = params
        self._order = [LEG_NAMES.index(leg) for leg in params.order]
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._slot = 0
        self.swings = 0  # swings that ended, by a detected touch-down or at max depth
        self.touchdowns = 0  # swings that ended by a detected touch-down
        self.replacements = 0  # feet re-placed after a slip
        self._firm = False  # this swing re-places a foot after a slip
        self._advances = True  # the last body move carried the torso forward
        self._begin(_Phase.LIFT)

    @property
    def swing_leg(self) -> int:
        return self._order[self._slot]

    def _begin(self, phase: _Phase) -> None:
        self._phase, self._elapsed = phase, 0.0
        self._start = self.feet_m.copy()
        if phase is _Phase.LIFT:
            self._reflex_m = 0.0
            self._start_of_swing = self._start[self.swing_leg].copy()
        self._last_xy = self.feet_m[self.swing_leg, :2].copy()
        self._last_world_xy: np.ndarray | None = None  # the swing foot over the ground at the last tick

    def plan(self, obs: Proprioception, dt_s: float) -> None:
        p, leg = self.params, self.swing_leg
        self._elapsed += dt_s
        start = self._start[leg]
        neutral = self.neutral_m[leg]
        if self._phase is _Phase.LIFT:
            a = _smoothstep(self._elapsed / p.lift_s)
            self.feet_m[leg, 2] = start[2] + a * (self._swing_z(start) - start[2])
            if self._elapsed >= p.lift_s:
                self._begin(_Phase.TRANSFER)
        elif self._phase is _Phase.TRANSFER:
            a = _smoothstep(self._elapsed / p.transfer_s)
            target = neutral[:2] + [p.stride_m / 2.0, 0.0]
            self.feet_m[leg, :2] = start[:2] + a * (target - start[:2])
            measured = self.geometry.forward(obs.joint_angles_rad)[leg]
            if self._held_back(measured, obs, dt_s) and self._reflex_m < p.max_reflex_lift_m:
                self._elevator_reflex(target)
            elif self._elapsed >= p.transfer_s:
                self._begin(_Phase.LOWER)
        elif self._phase is _Phase.LOWER:
            self.feet_m[leg, 2] = start[2] - p.lower_speed_m_s * self._elapsed
            measured = self.geometry.forward(obs.joint_angles_rad)[leg]
            if self._held_back(measured, obs, dt_s) and self._reflex_m < p.max_reflex_lift_m:  # against a face
                self._elevator_reflex(self.feet_m[leg, :2].copy())
                return
            threshold = p.firm_touchdown_error_m if self._firm else p.touchdown_error_m
            touched = measured[2] - self.feet_m[leg, 2] > threshold
            if touched or self.feet_m[leg, 2] <= neutral[2] - p.max_depth_m:
                self.swings += 1
                self.touchdowns += int(touched)
                self._settle_from, self._settle_to = self.feet_m.copy(), self._body_move(obs)
                self._base_before = obs.base_xy_m.copy()
                self._begin(_Phase.SETTLE)
        else:  # SETTLE
            a = _smoothstep(self._elapsed / p.settle_s)
            self.feet_m = self._settle_from + a * (self._settle_to - self._settle_from)
            if self._elapsed >= p.settle_s:
                self._firm = self._advances and self._slipped(obs) and not self._firm  # one re-placement per foot
                self.replacements += int(self._firm)
                if not self._firm:
                    self._slot = (self._slot + 1) % len(self._order)
                self._begin(_Phase.LIFT)

    def _elevator_reflex(self, target_xy: np.ndarray) -> None:
        """Back the foot off the obstacle, lift it higher, and transfer again."""
        p, leg = self.params, self.swing_leg
        away = target_xy - self._last_xy
        away /= max(float(np.linalg.norm(away)), 1e-9)
        self._reflex_m += p.reflex_lift_m
        self.feet_m[leg, :2] = self._last_xy - p.reflex_backoff_m * away
        self.feet_m[leg, 2] = self._swing_z(self._start_of_swing) + self._reflex_m
        self._begin(_Phase.TRANSFER)

    def _held_back(self, measured: np.ndarray, obs: Proprioception, dt_s: float) -> bool:
        """The swing foot (servo-reported, torso frame ``measured``) lags its target
        horizontally and has stopped moving over the ground: an obstacle. Stopped is judged
        in the world frame (localization and IMU): when the stance feet slide and the body
        is pushed back, a foot held by a block face still moves in the torso frame."""
        p, leg = self.params, self.swing_leg
        world = _over_ground(measured, obs)
        speed = np.inf if self._last_world_xy is None else np.linalg.norm(world - self._last_world_xy) / dt_s
        self._last_xy, self._last_world_xy = measured[:2], world
        lag = np.linalg.norm(self.feet_m[leg, :2] - measured[:2])
        return bool(lag > p.blocked_error_m and speed < p.stalled_speed_m_s)

    def _slipped(self, obs: Proprioception) -> bool:
        """The last body move carried the torso (localization) less than its share of the advance."""
        heading = np.array([np.cos(obs.base_yaw_rad), np.sin(obs.base_yaw_rad)])
        advance = float((obs.base_xy_m - self._base_before) @ heading)
        return advance < self.params.slip_fraction * self.params.stride_m / len(self._order)

    def _swing_z(self, start: np.ndarray) -> float:
        return max(start[2], self.neutral_m[self.swing_leg, 2]) + self.params.lift_m

    def _body_move(self, obs: Proprioception) -> np.ndarray:
        """Foot targets after moving the torso forward, turning it, and levelling it."""
        p = self.params
        roll, pitch = np.clip(euler_zyx(obs.imu_quat_wxyz)[:2], -p.max_level_rad, p.max_level_rad)
        level = _levelled(self.feet_m, roll, pitch)
        level[:, 2] -= level[:, 2].mean() + self.stance.height_m
        turn, self._advances = self.heading.body_move(obs.base_xy_m, obs.base_yaw_rad, self.line)
        if self._advances:
            level[:, 0] -= p.stride_m / len(self._order)
        return _rotate_z(level, -turn)


# --------------------------------------------------------------------------- helpers


GAITS = ("adaptive", "tripod", "wave")


def make_gait(name: str, geometry: LegGeometry) -> Gait:
    """Build a gait by name: ``adaptive``, ``tripod`` or ``wave``."""
    if name == "adaptive":
        return AdaptiveGait(geometry)
    if name == "tripod":
        return PeriodicGait(geometry, TRIPOD, name="tripod")
    if name == "wave":
        return PeriodicGait(geometry, WAVE, name="wave")
    raise ValueError(f"unknown gait {name!r}; expected one of {', '.join(GAITS)}")


def _levelled(points: np.ndarray, roll: float, pitch: float) -> np.ndarray:
    """Torso-frame points in the gravity-aligned torso frame (the torso's roll and pitch undone)."""
    return points @ _rot_x(roll).T @ _rot_y(pitch).T


def _over_ground(foot_m: np.ndarray, obs: Proprioception) -> np.ndarray:
    """Where a torso-frame foot position (3,) lies over the ground, world xy (2,) m, by the
    IMU's roll and pitch and the localization's base position and heading."""
    roll, pitch, _ = euler_zyx(obs.imu_quat_wxyz)
    return obs.base_xy_m + _rotate_z(_levelled(foot_m[None], roll, pitch), obs.base_yaw_rad)[0, :2]


def _clip(x: float, low: float, high: float) -> float:
    """``np.clip`` of one float without its call overhead: a bound only where ``x`` is beyond it."""
    return low if x < low else (high if x > high else x)


def _smoothstep(a: np.ndarray | float) -> np.ndarray | float:
    a = _clip(a, 0.0, 1.0) if isinstance(a, float) else np.clip(a, 0.0, 1.0)  # a phase's progress: a float
    return a * a * (3.0 - 2.0 * a)


def _rotate_z(points: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """Rotate (n, 3) points about z by ``angle`` (scalar or (n,)), rad."""
    c, s = np.cos(angle), np.sin(angle)
    out = points.copy()
    out[:, 0] = c * points[:, 0] - s * points[:, 1]
    out[:, 1] = s * points[:, 0] + c * points[:, 1]
    return out


def _rot_x(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def euler_zyx(q_wxyz: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch and yaw (ZYX Euler), rad, from a body -> world quaternion."""
    w, x, y, z = (float(c) for c in q_wxyz)
    return (math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
            math.asin(_clip(2.0 * (w * y - z * x), -1.0, 1.0)),
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
