"""Run one walk: the robot, a gait and the power model, streamed tick by tick.

``Walk`` is iterable: each control tick yields a :class:`Tick` with the torso pose, so a
writer can stream to disk while memory stays flat; ``Walk.run()`` collects everything
into a :class:`WalkLog`. Same config (seed included) => same arrays, bit for bit.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from sim import limits
from sim.footing import FootingMonitor
from sim.gait import GAITS, AdaptiveGait, make_gait
from sim.kinematics import LegGeometry
from sim.plant import Plant
from sim.power import PowerSpec
from sim.scene import START_X_M, EpisodeSeeds, robot_scene
from sim.steering import Route
from sim.terrain import Course, load_layout, terrain_type
from sim.terrain.layout import Layout, off_terrain
from sim.terrain.materials import BUILT_IN, Materials

SEGMENT_LENGTH_M = 3.0  # a terrain's track is one segment this long (the thesis' 3 m), or the walk's distance


@dataclass(frozen=True)
class WalkConfig:
    """One walk along +x: over one ``terrain`` segment, or over the course in the TOML
    file ``course`` (then ``distance_m`` None walks the whole course). With ``path``
    (waypoints, x y in m; adaptive gait) the robot is put down on the first waypoint,
    heading for the second, follows the polyline and ends ``ok`` past the last.

    ``max_time_s`` defaults to the time the distance takes at 5 mm/s plus a minute; a walk
    that runs out of time or makes less than ``stuck_progress_m`` over ``stuck_window_s``
    ends ``stuck``; one whose torso tips more than ``fall_tilt_deg`` ends ``fallen``.
    ``deformable_ground=False`` leaves the soft layers out of the physics (the feet meet
    the rigid floor and blocks beneath them) and ``sheet_mechanics=False`` pins the loose
    sheets (fabric) to their floors: for comparisons and timing only.
    """

    terrain: str = "flat"
    gait: str = "adaptive"
    distance_m: float | None = 1.0
    course: str | None = None
    terrain_seed: int | None = None  # None: derived from ``seed``; share it to walk one track twice
    seed: int = 0
    control_hz: float = 50.0
    initial_yaw_jitter_rad: float = 0.03  # std of the start heading
    max_time_s: float | None = None
    stuck_window_s: float = 30.0
    stuck_progress_m: float = 0.02
    fall_tilt_deg: float = 60.0
    deformable_ground: bool = True
    sheet_mechanics: bool = True
    path: tuple[tuple[float, float], ...] | None = None
    power: PowerSpec = PowerSpec()  # the robot's electrics
    materials: Materials = BUILT_IN  # the ground's uncertain parameters (``sim.terrain.materials``)

    def __post_init__(self) -> None:
        terrain_type(self.terrain)  # a ValueError naming it if it names no terrain type
        if self.gait not in GAITS:
            raise ValueError(f"unknown gait {self.gait!r}; expected one of {', '.join(GAITS)}")
        if self.path is not None:
            route = Route(np.array(self.path, dtype=float))  # raises for a bad polyline
            low, high = limits.PATH_WAYPOINTS
            if not low <= len(self.path) <= high:
                raise ValueError(f"a path has {low}-{high} waypoints, got {len(self.path)}")
            if route.length_m > limits.WALK_DISTANCE_M[1]:
                raise ValueError(f"a path is at most {limits.WALK_DISTANCE_M[1]:g} m long (as a walk), got "
                                 f"{route.length_m:.1f} m")
            if self.gait != "adaptive":
                raise ValueError(f"a path needs the adaptive gait (it turns on the spot at corners), not {self.gait!r}")
            if self.distance_m is not None:
                raise ValueError("a walk follows a path or walks a distance, not both")
        elif self.distance_m is None and self.course is None:
            raise ValueError("distance must be given unless a course or a path is")
        low, high = limits.WALK_DISTANCE_M
        if self.distance_m is not None and not low <= self.distance_m <= high:
            raise ValueError(f"distance must be in [{low:g}, {high:g}] m, got {self.distance_m}")

    def layout(self) -> Layout:
        """The course walked (raises ``LayoutError`` for a bad course file)."""
        if self.course is not None:
            return load_layout(self.course)
        return Course.single(self.terrain, max(SEGMENT_LENGTH_M, self.distance_m or 0.0))

    def route(self, layout: Layout) -> Route | None:
        """The path as a route, checked to lie inside ``layout``; None without a path."""
        if self.path is None:
            return None
        (x0, x1), (y0, y1) = layout.bounds_m
        for k, (x, y) in enumerate(self.path):
            if not (x0 <= x <= x1 and y0 <= y <= y1):
                raise ValueError(f"path waypoint {k} ({x:g}, {y:g}) m lies outside the terrain "
                                 f"(x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m)")
        return Route(np.array(self.path, dtype=float))

    def distance_on(self, layout: Layout) -> float:
        if self.path is not None:
            return self.route(layout).length_m
        if self.distance_m is not None:
            return self.distance_m
        return layout.bounds_m[0][1] + START_X_M  # torso reaches the last end strip

    def time_limit_s(self, distance_m: float) -> float:
        return self.max_time_s if self.max_time_s is not None else distance_m / 0.005 + 60.0


@dataclass(frozen=True)
class Tick:
    time_s: float
    position_m: np.ndarray  # (3,) torso, world
    quat_wxyz: np.ndarray  # (4,) torso, world
    joint_angles_rad: np.ndarray  # (18,) true joint angles


@dataclass(frozen=True)
class WalkLog:
    """Everything a walk recorded. Poses at the control rate, power at the sensor rate."""

    config: WalkConfig
    status: str
    mass_kg: float
    terrain: dict  # the built scene's record: every drawn terrain and lighting value
    time_s: np.ndarray  # (n,)
    position_m: np.ndarray  # (n, 3)
    quat_wxyz: np.ndarray  # (n, 4)
    joint_angles_rad: np.ndarray  # (n, 18)
    power_time_s: np.ndarray  # (m,)
    voltage_v: np.ndarray  # (m,)
    current_a: np.ndarray  # (m,)
    wall_time_s: float
    warnings: dict[str, int]
    energy_j: dict[str, float]  # battery energy by where it went (``sim.energy.TERMS``)
    footing: dict[str, float]  # sinkage, slip, touch-down delay (``sim.footing``)
    sheet_peak_m: float | None = None  # the loose sheets' largest displacement during the walk, m (None: no sheet)
    path_progress_m: float = float("nan")  # distance along the path reached (path walks), m

    @property
    def power_w(self) -> np.ndarray:
        return self.voltage_v * self.current_a

    @property
    def distance_m(self) -> float:
        """Progress along +x (along the path, for a path walk), m."""
        if self.config.path is not None:
            return self.path_progress_m
        return float(self.position_m[-1, 0] - self.position_m[0, 0])

    @property
    def mean_speed_m_s(self) -> float:
        """Progress over the walk's time, m/s."""
        return self.distance_m / float(self.time_s[-1] - self.time_s[0])

    @property
    def lateral_drift_m(self) -> float:
        return float(np.abs(self.position_m[:, 1] - self.position_m[0, 1]).max())


class Walk:
    """One walk episode; iterate for ticks, then read ``status`` and ``plant``."""

    def __init__(self, config: WalkConfig) -> None:
        self.config = config
        self.seeds = EpisodeSeeds.from_seed(config.seed, config.terrain_seed)
        self.layout = config.layout()
        self.route = config.route(self.layout)
        self.distance_m = config.distance_on(self.layout)
        yaw = config.initial_yaw_jitter_rad * self.seeds.rng("start").standard_normal()
        if self.route is None:
            scene = robot_scene(self.layout, self.seeds.terrain, yaw, config.deformable_ground,
                                sheet_mechanics=config.sheet_mechanics, materials=config.materials)
        else:
            start = tuple(self.route.waypoints_m[0])
            scene = robot_scene(self.layout, self.seeds.terrain, self.route.start_yaw_rad + yaw,
                                config.deformable_ground, start, config.sheet_mechanics, config.materials)
        self.robot, self.ground = scene.robot, scene.ground
        self.terrain_record = {**scene.record, "episode_seeds": self.seeds.record()}
        self.plant = Plant(self.robot, self.seeds.rng("plant"), ground=self.ground, power=config.power)
        self.gait = make_gait(config.gait, LegGeometry.from_model(self.robot.model))
        self.footing = FootingMonitor(self.robot, self.ground)
        self._detects_touchdown = isinstance(self.gait, AdaptiveGait)  # the footing's touch-down delays
        self.status = "running"
        self.sheet_peak_m = 0.0  # the loose sheets' largest displacement so far, m
        self._substeps = max(1, round(1.0 / (config.control_hz * self.robot.timestep_s)))

    def __iter__(self) -> Iterator[Tick]:
        c, robot = self.config, self.robot
        control_dt = self._substeps * robot.timestep_s
        start_x = float(robot.torso_position_m[0])
        window = deque(maxlen=max(2, round(c.stuck_window_s / control_dt)))
        cos_fall = np.cos(np.deg2rad(c.fall_tilt_deg))
        time_limit_s = c.time_limit_s(self.distance_m)
        route = self.route
        sheets = () if self.ground is None else self.ground.sheets
        self.sheet_peak_m = 0.0
        while True:
            yield Tick(robot.time_s, robot.torso_position_m.copy(), robot.torso_quat_wxyz.copy(),
                       robot.joint_angles_rad.copy())
            xy = robot.torso_position_m[:2]
            if route is not None:
                self.gait.line = route.update(xy)
                x = route.progress_m(xy)
            else:
                x = float(xy[0])
            window.append(x)
            if robot.torso_up_z() < cos_fall:
                self.status = "fallen"
            elif (route.done if route is not None else x - start_x >= self.distance_m):
                self.status = "ok"
            elif off_terrain(self.layout, xy):
                self.status = "off_terrain"  # past a wall or the end: what follows is not this terrain
            elif robot.time_s >= time_limit_s or (
                len(window) == window.maxlen and window[-1] - window[0] < c.stuck_progress_m
            ):
                self.status = "stuck"
            if self.status != "running":
                return
            obs = self.plant.sense(robot.torso_position_m[:2], robot.torso_yaw_rad())
            self.plant.advance(self.gait.step(obs, control_dt), self._substeps)
            for sheet in sheets:
                self.sheet_peak_m = max(self.sheet_peak_m, sheet.largest_m())
            if self._detects_touchdown:
                self.footing.update(self.gait.swings, self.gait.swing_leg)
            else:
                self.footing.update(None, None)

    def _path_progress_m(self) -> float:
        if self.route is None:
            return float("nan")
        return self.distance_m if self.route.done else self.route.progress_m(self.robot.torso_position_m[:2])

    def run(self) -> WalkLog:
        start = time.perf_counter()
        ticks = list(self)
        wall = time.perf_counter() - start
        pt, v, i = self.plant.power.log.arrays()
        return WalkLog(
            config=self.config,
            status=self.status,
            mass_kg=self.robot.mass_kg,
            terrain=self.terrain_record,
            time_s=np.array([t.time_s for t in ticks]),
            position_m=np.array([t.position_m for t in ticks]),
            quat_wxyz=np.array([t.quat_wxyz for t in ticks]),
            joint_angles_rad=np.array([t.joint_angles_rad for t in ticks]),
            power_time_s=pt,
            voltage_v=v,
            current_a=i,
            wall_time_s=wall,
            warnings=self.robot.warnings(),
            energy_j=self.plant.energy_budget_j(),
            footing=self.footing.summary(),
            sheet_peak_m=self.sheet_peak_m if self.ground is not None and self.ground.sheets else None,
            path_progress_m=self._path_progress_m(),
        )


def walk(config: WalkConfig) -> WalkLog:
    """Run ``config`` to the end and return its log."""
    return Walk(config).run()
