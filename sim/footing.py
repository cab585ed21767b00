"""How the feet meet the ground during a walk: sinkage and slip per stance, touch-down
delay. Evaluation only, from the simulator's truth; the gait never sees any of it.

A stance starts when a foot first touches (the soft layer pushes it up by more than
``load_n``, or MuJoCo reports a contact of its geom) and ends at lift-off, when the foot
has risen ``lift_m`` above where it stood (a resting foot's contacts flicker). Its slip
is the foot's horizontal travel over the ground in that time and its sinkage the deepest
the foot went below the undeformed soft surface. The touch-down
delay is the time from a swing foot's first loading to the adaptive gait's detection of
it (servo position error).
"""

from __future__ import annotations

import numba
import numpy as np

from sim.robot import Hexapod
from sim.terrain.ground import DeformableGround


class FootingMonitor:
    """Call :meth:`update` once per control tick, with the gait's count of ended swings."""

    def __init__(self, robot: Hexapod, ground: DeformableGround | None, load_n: float = 1.0,
                 lift_m: float = 0.005) -> None:
        self.robot, self.ground, self.load_n, self.lift_m = robot, ground, load_n, lift_m
        self._geoms = robot.foot_geom_ids
        n = len(self._geoms)
        self._loaded = np.zeros(n, dtype=bool)
        self._since_s = np.zeros(n)
        self._start_xy = np.zeros((n, 2))
        self._start_z = np.zeros(n)
        self._sinkage = np.zeros(n)
        self._no_soil = np.zeros(0)  # no soft layer pushes a foot
        self._swings = 0
        self.slips_m: list[float] = []
        self.sinkages_m: list[float] = []
        self.delays_s: list[float] = []

    def loaded(self, feet_m: np.ndarray) -> np.ndarray:
        """Whether each foot is in a stance now (feet_m: (6, 3) world positions, m)."""
        d = self.robot.data
        pushed = self.ground.force_n[:, 2] if self.ground is not None else self._no_soil
        return _loaded(self._geoms, d.contact.geom[: d.ncon].ravel(), pushed, self.load_n, feet_m[:, 2],
                       self._start_z, self.lift_m, self._loaded)

    def update(self, swings: int | None, swing_leg: int | None) -> None:
        """``swings``/``swing_leg``: the adaptive gait's ended swings and its current leg
        (None for gaits that detect no touch-down)."""
        t, feet = self.robot.time_s, self.robot.foot_positions_m()
        now = self.loaded(feet)
        if self.ground is not None:
            self._sinkage = np.maximum(self._sinkage, np.where(now, self.ground.sinkage_m, 0.0))
        if swings is not None and swings > self._swings or (now != self._loaded).any():
            self._record(t, feet, now, swings, swing_leg)
        self._loaded = now

    def _record(self, t: float, feet: np.ndarray, now: np.ndarray, swings: int | None, swing_leg: int | None) -> None:
        """The stances that began or ended this tick, and a detected touch-down's delay."""
        for leg in np.flatnonzero(now & ~self._loaded):
            self._since_s[leg], self._start_xy[leg], self._sinkage[leg] = t, feet[leg, :2], 0.0
            self._start_z[leg] = feet[leg, 2]
        for leg in np.flatnonzero(self._loaded & ~now):
            self.slips_m.append(float(np.linalg.norm(feet[leg, :2] - self._start_xy[leg])))
            self.sinkages_m.append(float(self._sinkage[leg]))
        if swings is not None and swings > self._swings:
            self._swings = swings
            if now[swing_leg]:
                self.delays_s.append(t - float(self._since_s[swing_leg]))

    def summary(self) -> dict[str, float]:
        """Means over the walk: sinkage per stance (mm), slip per stance, i.e. per stride
        of each foot (mm), touch-down delay (s); NaN where none was recorded."""
        def mean(values: list[float], scale: float) -> float:
            return float(np.mean(values)) * scale if values else float("nan")

        return {"sinkage_per_stance_mm": mean(self.sinkages_m, 1e3), "stance_slip_mm": mean(self.slips_m, 1e3),
                "touchdown_delay_s": mean(self.delays_s, 1.0), "stances": len(self.slips_m)}


@numba.njit(cache=True)
def _loaded(geoms, contact_geoms, pushed_n, load_n, feet_z, start_z, lift_m, was_loaded):
    """A loaded foot stays loaded until it has lifted ``lift_m`` above where its stance
    began; an unloaded one becomes loaded when its geom is in a contact or the soil
    (``pushed_n``: each foot's upward force, N; empty: no soil) pushes it over ``load_n``."""
    now = np.empty(geoms.shape[0], np.bool_)
    for leg in range(geoms.shape[0]):
        if was_loaded[leg]:
            now[leg] = not feet_z[leg] > start_z[leg] + lift_m
        else:
            touching = pushed_n.shape[0] > 0 and pushed_n[leg] > load_n
            for g in contact_geoms:
                touching = touching or g == geoms[leg]
            now[leg] = touching
    return now
