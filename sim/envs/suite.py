"""The hexapod as a dm_control suite domain: a :class:`Physics` with named accessors,
``base.Task`` subclasses and ``control.Environment``, loaded by name.

    from sim.envs import suite
    env = suite.load("walk", terrain="blocks", random=0)
    timestep = env.reset()

    from dm_control import viewer
    viewer.launch(functools.partial(suite.load, "walk_efficient", terrain="grass"))

One environment walks one terrain segment (drawn from ``random`` when it is loaded, as a
suite domain has one model); every episode starts the robot on the start pad, treads the
soft layers afresh and powers up a new plant (servo spread, sensor noise from the
task's ``random``). Actions are the 18 servo goals in radians (joint order of
``sim.kinematics.JOINT_NAMES``), held for the control step (20 ms, 10 physics steps)
while the servo firmware, the motor electrics, the soil and the battery run each step.

Tasks (``SUITE``):

- ``walk``: reward = upright * speed, speed rising linearly from 0 at standstill to 1
  at ``speed_m_s`` (3 cm/s) and above;
- ``walk_efficient``: the walk reward times an efficiency term in (0, 1], 1 while the
  Cost of Transport over the last control step is at most ``cot`` (50) and falling as
  ``cot / CoT`` above it.

Both end (discount 0) when the torso tilts past 60 deg, and are cut at the time limit
(20 s). Observations, by name: ``joint_angles`` (servo position registers, rad),
``servo_loads`` (load registers, PWM duty), ``imu_orientation`` (w x y z),
``imu_gyro`` (rad/s), ``torso_velocity`` (world frame, m/s, from the localization's
pose difference over the step), ``battery_power`` (W, the 62 Hz current sensor), and
with ``height_scan=True`` ``height_scan`` (:mod:`sim.envs.height_scan`, m), with
``sheet=True`` ``sheet`` (m: the loose sheet's displacement in x and y under the torso,
0 off a sheet, and any sheet's largest; ``Physics.sheet_under_torso``).
"""

from __future__ import annotations

import collections
from dataclasses import dataclass, field

import numpy as np
from dm_control import mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import containers, rewards
from dm_env import specs

from sim import limits
from sim.energy import walk_cot
from sim.envs.core import check_number
from sim.envs.height_scan import HeightScan
from sim.plant import Plant
from sim.power import PowerSpec
from sim.robot import N_JOINTS
from sim.scene import EpisodeSeeds, RobotScene, robot_scene
from sim.terrain import Course
from sim.terrain.layout import off_terrain
from sim.terrain.materials import as_materials

CONTROL_TIMESTEP_S = 0.02
TIME_LIMIT_S = 20.0
MAX_TILT_DEG = 60.0

SUITE = containers.TaggedTasks()


@dataclass
class _Episode:
    """What one episode of the suite's physics holds beyond MuJoCo's state."""

    plant: Plant
    goal_rad: np.ndarray  # the servo goals, rad
    start_x_m: float  # where the torso started along x
    velocity_m_s: np.ndarray = field(default_factory=lambda: np.zeros(3))  # the torso's over the last step
    step_power_w: float = 0.0  # the battery's mean power over the last step


class Physics(mujoco.Physics):
    """The hexapod scene; :meth:`step` runs the plant at the goals of :meth:`set_goals`.
    Build it with :meth:`of_scene`."""

    @classmethod
    def of_scene(cls, scene: RobotScene, power: PowerSpec = PowerSpec()) -> Physics:
        physics = cls(wrapper.MjData(scene.robot.data))
        physics.scene, physics.robot, physics.power = scene, scene.robot, power
        physics._episode = None  # an _Episode from the first start_episode on
        return physics

    def start_episode(self, rng: np.random.Generator, joint_noise_rad: float) -> None:
        """The scene restarted (``RobotScene.restart``) and a fresh plant."""
        robot = self.robot
        self.scene.restart(rng, joint_noise_rad)
        self._episode = _Episode(Plant(robot, rng, ground=self.scene.ground, power=self.power),
                                 robot.home_joint_angles_rad, float(robot.torso_position_m[0]))

    @property
    def episode(self) -> _Episode:
        """The running episode's state; ``RuntimeError`` before the first reset."""
        if getattr(self, "_episode", None) is None:
            raise RuntimeError("the physics has no episode yet: reset the environment first")
        return self._episode

    @property
    def plant(self) -> Plant:
        return self.episode.plant

    def set_goals(self, goal_rad: np.ndarray) -> None:
        """Servo goals (18,) rad; a wrong shape or a non-finite goal raises ``ValueError``."""
        goal = np.asarray(goal_rad, dtype=float)
        if goal.shape != (N_JOINTS,) or not np.isfinite(goal).all():
            raise ValueError(f"servo goals must be {N_JOINTS} finite angles in rad, got {goal_rad!r}")
        self.episode.goal_rad = goal

    def step(self, nstep: int = 1) -> None:
        episode = self.episode
        before, energy_before = self.robot.torso_position_m.copy(), episode.plant.energy_j()
        with self.check_invalid_state():  # as dm_control's own step: a diverged state raises PhysicsError
            episode.plant.advance(episode.goal_rad, nstep)
        dt = nstep * self.robot.timestep_s
        episode.velocity_m_s = (self.robot.torso_position_m - before) / dt
        episode.step_power_w = (episode.plant.energy_j() - energy_before) / dt

    # named accessors
    def torso_upright(self) -> float:
        """z of the torso's up axis: 1 upright, <= 0 on its side or back."""
        return self.robot.torso_up_z()

    def torso_velocity(self) -> np.ndarray:
        """Torso velocity over the last control step (world frame), m/s."""
        return self.episode.velocity_m_s.copy()

    def forward_velocity(self) -> float:
        return float(self.episode.velocity_m_s[0])

    def joint_angles(self) -> np.ndarray:
        """The servos' position registers (quantised), rad."""
        return self.plant.servos.quantise(self.robot.joint_angles_rad)

    def servo_loads(self) -> np.ndarray:
        return self.plant.servos.load.copy()

    def imu_orientation(self) -> np.ndarray:
        return self.robot.imu_quat_wxyz().copy()

    def imu_gyro(self) -> np.ndarray:
        return self.robot.imu_gyro_rad_s().copy()

    def battery_power(self) -> float:
        """The current sensor's last reading times the bus voltage, W."""
        return self.plant.power.last_power_w

    def off_terrain(self) -> bool:
        """The torso has left the terrain (past its end or a side wall)."""
        return off_terrain(self.scene.layout, self.robot.torso_position_m[:2])

    def distance(self) -> float:
        """Progress along +x this episode, m."""
        return float(self.robot.torso_position_m[0]) - self.episode.start_x_m

    def energy(self) -> float:
        """Battery energy this episode, J."""
        return self.plant.energy_j()

    def cot(self) -> float:
        """Cost of Transport over the episode so far, E / (m g d) (inf before any progress)."""
        return walk_cot(self.energy(), self.robot.mass_kg, self.distance())

    def step_power(self) -> float:
        """The battery's mean power over the last control step, W (its energy over the step)."""
        return self.episode.step_power_w

    def step_cot(self) -> float:
        """Cost of Transport over the last control step, P / (m g v) with the step's mean
        power (inf without progress)."""
        return walk_cot(self.step_power(), self.robot.mass_kg, self.forward_velocity())

    def sheet_under_torso(self) -> np.ndarray:
        """The loose sheets under the torso, m (3,): the displacement in x and y of the sheet
        there (0 off a sheet) and any sheet's largest (``DeformableGround.sheet_under_m``)."""
        ground = self.scene.ground
        return np.zeros(3) if ground is None else ground.sheet_under_m(*self.robot.torso_position_m[:2])

    def height_scan(self, scan: HeightScan) -> np.ndarray:
        r = self.robot
        return scan.heights_m(r.model, r.data, r.torso_position_m, r.torso_yaw_rad())


def random_state(random: int | np.random.RandomState | None) -> np.random.RandomState | None:
    """dm_control's ``random`` for any non-negative integer seed, as Gymnasium takes one:
    below 2**32 the seed itself (dm_control's own), above it its 32-bit words."""
    if random is None or isinstance(random, np.random.RandomState):
        return random
    if isinstance(random, bool) or not isinstance(random, int | np.integer) or random < 0:
        raise ValueError(f"random: expected a non-negative integer seed, a RandomState or None, got {random!r}")
    random = int(random)
    if random < 2**32:
        return np.random.RandomState(random)
    return np.random.RandomState([(random >> (32 * k)) & 0xFFFFFFFF for k in range((random.bit_length() + 31) // 32)])


class WalkTask(base.Task):
    """Walk along +x at ``speed_m_s`` or faster, upright (see the module docstring)."""

    def __init__(self, speed_m_s: float = 0.03, joint_noise_rad: float = 0.02, height_scan: bool = False,
                 sheet: bool = False, random: int | np.random.RandomState | None = None) -> None:
        super().__init__(random=random_state(random))
        check_number("speed_m_s", speed_m_s, 1e-3, 1.0)
        check_number("joint_noise_rad", joint_noise_rad, 0.0, 0.5)
        self.speed_m_s, self.joint_noise_rad, self.sheet = speed_m_s, joint_noise_rad, bool(sheet)
        self.scan = HeightScan() if height_scan else None

    def initialize_episode(self, physics: Physics) -> None:
        physics.start_episode(np.random.default_rng(self.random.randint(2**31)), self.joint_noise_rad)
        super().initialize_episode(physics)

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        lo, hi = physics.model.jnt_range[1:].T
        return specs.BoundedArray((N_JOINTS,), np.float64, lo, hi, name="servo_goals_rad")

    def before_step(self, action: np.ndarray, physics: Physics) -> None:
        physics.set_goals(action)

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        obs = collections.OrderedDict(
            joint_angles=physics.joint_angles(),
            servo_loads=physics.servo_loads(),
            imu_orientation=physics.imu_orientation(),
            imu_gyro=physics.imu_gyro(),
            torso_velocity=physics.torso_velocity(),
            battery_power=np.array([physics.battery_power()]),
        )
        if self.scan is not None:
            obs["height_scan"] = physics.height_scan(self.scan)
        if self.sheet:
            obs["sheet"] = physics.sheet_under_torso()
        return obs

    def get_reward(self, physics: Physics) -> float:
        upright = (1.0 + physics.torso_upright()) / 2.0
        move = rewards.tolerance(physics.forward_velocity(), bounds=(self.speed_m_s, float("inf")),
                                 margin=self.speed_m_s, value_at_margin=0.0, sigmoid="linear")
        return float(upright * move)

    def get_termination(self, physics: Physics) -> float | None:
        """0 (a failure) when the torso tips over; 1 when it leaves the terrain (past its
        end or a wall: what follows is bare floor); None while it walks."""
        if physics.torso_upright() < np.cos(np.deg2rad(MAX_TILT_DEG)):
            return 0.0
        return 1.0 if physics.off_terrain() else None


class WalkEfficientTask(WalkTask):
    """The walk, times ``min(1, cot / CoT)`` of the last control step."""

    def __init__(self, cot: float = 50.0, **kwargs) -> None:
        super().__init__(**kwargs)
        check_number("cot", cot, 1e-3, 1e6)  # the CoT at which a step earns the full reward
        self.cot = cot

    def get_reward(self, physics: Physics) -> float:
        step_cot = physics.step_cot()
        efficiency = min(1.0, self.cot / step_cot) if np.isfinite(step_cot) else 0.0
        return super().get_reward(physics) * efficiency


def _environment(task: WalkTask, terrain: str, difficulty: float, segment_length_m: float,
                 environment_kwargs: dict | None, power: PowerSpec, materials) -> control.Environment:
    low, high = limits.COURSE_LENGTH_M
    if not isinstance(segment_length_m, int | float) or not low <= segment_length_m <= high:
        raise ValueError(f"segment_length_m must be a number of metres in [{low:g}, {high:g}], got "
                         f"{segment_length_m!r}")
    seeds = EpisodeSeeds.from_seed(int(task.random.randint(2**31)))
    course = Course.single(terrain, segment_length_m, difficulty)
    physics = Physics.of_scene(robot_scene(course, seeds.terrain, materials=as_materials(materials)), power)
    kwargs = {"time_limit": TIME_LIMIT_S, "control_timestep": CONTROL_TIMESTEP_S, **(environment_kwargs or {})}
    return control.Environment(physics, task, legacy_step=False, **kwargs)


@SUITE.add("benchmarking")
def walk(terrain: str = "flat", difficulty: float = 1.0, segment_length_m: float = 3.0, random=None,
         environment_kwargs=None, power: PowerSpec = PowerSpec(), materials=None, **task_kwargs
         ) -> control.Environment:
    """Walk along +x over one ``terrain`` segment."""
    return _environment(WalkTask(random=random, **task_kwargs), terrain, difficulty, segment_length_m,
                        environment_kwargs, power, materials)


@SUITE.add("benchmarking")
def walk_efficient(terrain: str = "flat", difficulty: float = 1.0, segment_length_m: float = 3.0, random=None,
                   environment_kwargs=None, power: PowerSpec = PowerSpec(), materials=None, **task_kwargs
                   ) -> control.Environment:
    """Walk along +x over one ``terrain`` segment at a low Cost of Transport."""
    return _environment(WalkEfficientTask(random=random, **task_kwargs), terrain, difficulty, segment_length_m,
                        environment_kwargs, power, materials)


def load(task_name: str, terrain: str = "flat", difficulty: float = 1.0, random=None, environment_kwargs=None,
         power: PowerSpec = PowerSpec(), materials=None, **task_kwargs) -> control.Environment:
    """The task ``task_name`` of ``SUITE`` on ``terrain`` at ``difficulty`` in [0, 1]
    (``random``: seed or RandomState for the terrain and the episodes; ``power``: the
    robot's electrics; ``materials``: the ground's parameters, a ``Materials`` or a
    materials file's path; ``task_kwargs``: the task's arguments). A terrain is a built-in
    name, an import path ``package.module:attr`` or an entry point of ``cotbench.terrains``."""
    if task_name not in SUITE:
        raise ValueError(f"unknown task {task_name!r}; expected one of {', '.join(SUITE)}")
    return SUITE[task_name](terrain=terrain, difficulty=difficulty, random=random,
                            environment_kwargs=environment_kwargs, power=power, materials=materials, **task_kwargs)
