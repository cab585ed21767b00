"""One scene factory: the arena of a layout, with the hexapod attached where one is wanted
(dm_control's arena/walker split; the robot stays menagerie's self-contained folder).

:class:`EpisodeSeeds` owns the named seed streams of an episode; :func:`robot_scene`
builds the arena from the terrain stream, attaches the robot once, puts it at its start
and hands back the robot with the deformable ground under its feet. Walks, the
environments and the preview build through it; the aerial scan builds the arena alone.
"""

from __future__ import annotations

import warnings
from collections import OrderedDict
from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np

from sim import limits
from sim.robot import FOOT_GEOMS, N_JOINTS, ROBOT_XML, Hexapod
from sim.terrain import Course, build_arena, terrain_type
from sim.terrain.ground import DeformableGround, show_soil
from sim.terrain.layout import Layout
from sim.terrain.materials import BUILT_IN, Materials

START_X_M = -0.3  # torso start, on the flat start pad before the course


@dataclass(frozen=True)
class EpisodeSeeds:
    """The independent random streams of one episode, by name."""

    start: np.random.SeedSequence  # start heading
    plant: np.random.SeedSequence  # servo spread, current sensor noise
    terrain: np.random.SeedSequence  # the arena: geometry, contact and soil values, textures, light
    sensor: np.random.SeedSequence  # depth noise
    localization: np.random.SeedSequence  # SLAM-like drift

    @classmethod
    def from_seed(cls, seed: int, terrain_seed: int | None = None) -> EpisodeSeeds:
        """All streams from ``seed``; ``terrain_seed`` (if given) builds the arena instead,
        so that several episodes walk one track."""
        start, plant, terrain, sensor, localization = np.random.SeedSequence(seed).spawn(5)
        if terrain_seed is not None:
            terrain = np.random.SeedSequence(terrain_seed)
        return cls(start, plant, terrain, sensor, localization)

    def rng(self, name: str) -> np.random.Generator:
        return np.random.default_rng(getattr(self, name))

    def record(self) -> dict[str, Any]:
        """Each stream's entropy and spawn key (JSON), for metadata."""
        return {name: {"entropy": str(s.entropy), "spawn_key": list(s.spawn_key)} for name, s in asdict(self).items()}


_UNPREFIXED = "Attaching a spec with an empty prefix"


def compile_with_robot(arena: mujoco.MjSpec) -> mujoco.MjModel:
    """Attach the hexapod (bodies, actuators, sensors, camera, ``home`` key) to ``arena``
    once, and compile. Names stay unprefixed (one robot per scene); MuJoCo's warning that
    such a scene may not save to XML is silenced here, as nothing saves it."""
    robot = mujoco.MjSpec.from_file(str(ROBOT_XML))
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: None if message.startswith(_UNPREFIXED) else warnings.warn(message))
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=_UNPREFIXED)
            arena.attach(robot, frame=arena.worldbody.add_frame(), prefix="")
            return arena.compile()
    finally:
        mujoco.set_mju_user_warning(previous)


@dataclass
class RobotScene:
    robot: Hexapod
    ground: DeformableGround | None  # None: no soft patch, or the layer switched off
    record: dict[str, Any]  # every drawn terrain and lighting value
    layout: Layout  # the terrain it was built from

    def restart(self, rng: np.random.Generator, joint_noise_rad: float) -> None:
        """Back to the start in place: the robot home on the start pad (heading +x, joint
        angles perturbed uniformly by up to ``joint_noise_rad``), the soil untrodden."""
        robot = self.robot
        robot.reset_home(xy_m=(START_X_M, 0.0))
        robot.joint_angles_rad[:] += rng.uniform(-joint_noise_rad, joint_noise_rad, N_JOINTS)
        if self.ground is not None:
            self.ground.reset()
        mujoco.mj_forward(robot.model, robot.data)


def robot_scene(layout: Layout, terrain_seed: int | np.random.SeedSequence, yaw_rad: float = 0.0,
                deformable_ground: bool = True, start_xy_m: tuple[float, float] = (START_X_M, 0.0),
                sheet_mechanics: bool = True, materials: Materials = BUILT_IN) -> RobotScene:
    """The arena of ``layout`` made of ``materials`` with the robot at ``start_xy_m`` (by
    default the start pad's ``START_X_M`` on the centre line), heading ``yaw_rad``;
    ``sheet_mechanics=False`` pins the loose sheets to their floors
    (``DeformableGround``'s ``sheets``)."""
    spec, record, grids = build_arena(layout, terrain_seed, materials=materials)
    robot = Hexapod(compile_with_robot(spec))
    robot.reset_home(yaw_rad=yaw_rad, xy_m=start_xy_m)
    show_soil(robot.model, grids)
    ground = DeformableGround(grids, robot.model, FOOT_GEOMS, sheet_mechanics) if grids and deformable_ground else None
    return RobotScene(robot, ground, record, layout)


class ScenePool:
    """Scenes built once and restarted in place: ``size`` per (terrain, difficulty), each
    built on first use from its own seed (``seed``, the terrain, the difficulty and its
    index), so which scene an episode gets depends only on the index drawn, never on what
    was built before."""

    def __init__(self, size: int, segment_length_m: float, seed: int = 0, materials: Materials = BUILT_IN) -> None:
        if size < 1:
            raise ValueError(f"scene pool size must be >= 1, got {size}")
        self.size, self.segment_length_m, self.seed, self.materials = size, segment_length_m, seed, materials
        self._scenes: OrderedDict[tuple[str, float, int], RobotScene] = OrderedDict()

    def scene(self, terrain: str, difficulty: float, index: int) -> RobotScene:
        """The scene, built on first use; at most ``limits.SCENE_POOL_SCENES`` are kept, the
        least recently used dropped first (rebuilt alike from its seed when drawn again)."""
        key = (terrain, float(difficulty), int(index))
        if key not in self._scenes:
            entropy = [self.seed, terrain_type(terrain).label, round(difficulty * 1_000_000), int(index)]
            course = Course.single(terrain, self.segment_length_m, difficulty)
            self._scenes[key] = robot_scene(course, np.random.SeedSequence(entropy), materials=self.materials)
            while len(self._scenes) > limits.SCENE_POOL_SCENES:
                self._scenes.popitem(last=False)
        self._scenes.move_to_end(key)
        return self._scenes[key]
