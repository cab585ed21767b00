"""The locomotion task shared by the gymnasium and dm_env interfaces.

A :class:`HexapodTask` owns one episode: it draws a terrain segment, builds the scene,
drives the plant (servo model and power included) with joint goals or with the tripod
gait's parameters, and computes observations and reward terms.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from sim import limits
from sim.energy import G_M_S2, TERMS, walk_cot
from sim.gait import TRIPOD, PeriodicGait
from sim.kinematics import LegGeometry
from sim.plant import Plant
from sim.power import PowerSpec
from sim.robot import N_JOINTS, Hexapod
from sim.scene import ScenePool, robot_scene
from sim.terrain import Course, terrain_type
from sim.terrain.layout import off_terrain
from sim.terrain.materials import BUILT_IN, Materials, as_materials

# the state vector, in order: each part's name (with its unit) and size
STATE_PARTS = (("joint_positions_rad", N_JOINTS), ("servo_loads", N_JOINTS), ("imu_quat_wxyz", 4),
               ("imu_gyro_rad_s", 3), ("torso_velocity_m_s", 3), ("battery_power_w", 1))
_STARTS = (0, *itertools.accumulate(size for _, size in STATE_PARTS))
STATE_SLICES = {name: slice(a, b) for (name, _), a, b in zip(STATE_PARTS, _STARTS, _STARTS[1:])}  # name -> slice
STATE_SIZE = _STARTS[-1]
# gait action: [stride, lift, period] in [-1, 1] -> these ranges
GAIT_RANGES = {"stride_m": (0.02, 0.10), "lift_m": (0.015, 0.06), "period_s": (0.6, 2.0)}


@dataclass(frozen=True)
class TaskConfig:
    terrains: tuple[str, ...] = ("flat",)
    terrain_probs: tuple[float, ...] | None = None  # uniform when None
    segment_length_m: float = 3.0
    action_type: str = "joints"  # "joints" (18 goals) or "gait" (tripod parameters)
    frame_skip: int = 10  # physics steps per env step (2 ms each)
    forward_reward_weight: float = 1.0  # per m/s along +x
    energy_cost_weight: float = 0.05  # per m/s of P / (m g): the energy per distance term
    healthy_reward: float = 0.01
    max_tilt_deg: float = 60.0
    reset_noise_scale: float = 0.02  # rad, uniform noise on the initial joint angles
    power: PowerSpec = PowerSpec()  # the robot's electrics
    materials: Materials = BUILT_IN  # the ground's uncertain parameters (``sim.terrain.materials``)
    difficulty: float = 1.0  # the terrain's, in [0, 1] (``TerrainSpec.at_difficulty``); a curriculum moves it
    scene_pool_size: int = 0  # > 0: that many scenes per (terrain, difficulty), built once, restarted in place
    scene_pool_seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.terrains, str) or not isinstance(self.terrains, tuple | list):
            raise ValueError(f"terrains must be a tuple of terrain names, got {self.terrains!r}")
        if not self.terrains:
            raise ValueError("terrains is empty; expected one or more terrains")
        for terrain in self.terrains:
            terrain_type(terrain)  # a ValueError naming it if it names no terrain type
        object.__setattr__(self, "materials", as_materials(self.materials))  # a file's path, a mapping
        if self.action_type not in ("joints", "gait"):
            raise ValueError(f"unknown action_type {self.action_type!r}; expected 'joints' or 'gait'")
        if self.terrain_probs is not None:
            probs = np.asarray(self.terrain_probs, dtype=float)
            if probs.shape != (len(self.terrains),) or not np.isfinite(probs).all() or (probs < 0).any() \
                    or probs.sum() <= 0:
                raise ValueError(f"terrain_probs must be one finite weight >= 0 per terrain, not all 0; "
                                 f"got {self.terrain_probs!r}")
        if isinstance(self.frame_skip, bool) or not isinstance(self.frame_skip, int | np.integer) \
                or self.frame_skip < 1:
            raise ValueError(f"frame_skip must be an integer >= 1 (physics steps per env step), got {self.frame_skip!r}")
        check_number("segment_length_m", self.segment_length_m, *limits.COURSE_LENGTH_M)
        check_number("max_tilt_deg", self.max_tilt_deg, low=1.0, high=180.0)
        check_number("reset_noise_scale", self.reset_noise_scale, low=0.0, high=0.5)
        for name in ("forward_reward_weight", "energy_cost_weight", "healthy_reward"):
            check_number(name, getattr(self, name))
        check_number("difficulty", self.difficulty, 0.0, 1.0)
        for name in ("scene_pool_size", "scene_pool_seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {value!r}")

    @property
    def action_size(self) -> int:
        return N_JOINTS if self.action_type == "joints" else len(GAIT_RANGES)


def check_number(name: str, value: float, low: float = -np.inf, high: float = np.inf) -> None:
    """``value`` is a finite real number in [low, high], or ``ValueError`` naming it."""
    ok = isinstance(value, int | float | np.floating | np.integer) and not isinstance(value, bool)
    if not ok or not np.isfinite(value) or not low <= value <= high:
        bounds = f" in [{low:g}, {high:g}]" if np.isfinite(low) or np.isfinite(high) else ""
        raise ValueError(f"{name} must be a finite number{bounds}, got {value!r}")


class HexapodTask:
    def __init__(self, config: TaskConfig) -> None:
        self.config = config
        self.difficulty = config.difficulty  # of the next episode's terrain
        self.robot: Hexapod | None = None
        self.plant: Plant | None = None
        self.terrain = ""
        self.terrain_record: dict = {}
        self._pool = ScenePool(config.scene_pool_size, config.segment_length_m, config.scene_pool_seed,
                               config.materials) if config.scene_pool_size else None

    # ------------------------------------------------------------------ episode

    def reset(self, rng: np.random.Generator) -> np.ndarray:
        c = self.config
        probs = None if c.terrain_probs is None else np.asarray(c.terrain_probs) / np.sum(c.terrain_probs)
        self.terrain = str(rng.choice(c.terrains, p=probs))
        if self._pool is None:  # a new terrain every episode
            terrain_seed, plant_seed = rng.integers(0, 2**63, size=2)
            scene = robot_scene(Course.single(self.terrain, c.segment_length_m, self.difficulty), int(terrain_seed),
                                materials=c.materials)
        else:
            index, plant_seed = rng.integers(0, [c.scene_pool_size, 2**63])
            scene = self._pool.scene(self.terrain, self.difficulty, index)
        scene.restart(rng, c.reset_noise_scale)
        self.robot, self.terrain_record, self.layout = scene.robot, scene.record, scene.layout
        self.plant = Plant(self.robot, np.random.default_rng(int(plant_seed)), ground=scene.ground, power=c.power)
        self._lo, self._hi = self.robot.model.jnt_range[1:].T
        self._gait = PeriodicGait(LegGeometry.from_model(self.robot.model), TRIPOD, name="tripod")
        self._velocity = np.zeros(3)
        self._start_x_m = float(self.robot.torso_position_m[0])
        return self.state()

    @property
    def control_dt_s(self) -> float:
        return self.config.frame_skip * self.robot.timestep_s

    def goals(self, action: np.ndarray) -> np.ndarray:
        """Servo goals (18,) for an action in [-1, 1] (values beyond are clipped; a wrong
        shape or a non-finite value raises ``ValueError``)."""
        try:
            a = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            a = np.full(0, np.nan)
        if a.shape != (self.config.action_size,) or not np.isfinite(a).all():
            raise ValueError(f"action must be {self.config.action_size} finite numbers in [-1, 1], got {action!r}")
        a = np.clip(a, -1.0, 1.0)
        if self.config.action_type == "joints":
            return self._lo + (a + 1.0) / 2.0 * (self._hi - self._lo)
        values = {k: lo + (v + 1.0) / 2.0 * (hi - lo) for (k, (lo, hi)), v in zip(GAIT_RANGES.items(), a)}
        self._gait.params = replace(self._gait.params, **values)
        r = self.robot
        return self._gait.step(self.plant.sense(r.torso_position_m[:2], r.torso_yaw_rad()), self.control_dt_s)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, dict[str, float], bool]:
        """Advance one control step; return the state, the reward terms and whether the
        torso tipped over. ``off_terrain`` says when it has left the terrain."""
        c, r = self.config, self.robot
        before, energy_before = r.torso_position_m.copy(), self.plant.energy_j()
        self.plant.advance(self.goals(action), c.frame_skip)
        self._velocity = (r.torso_position_m - before) / self.control_dt_s
        power = (self.plant.energy_j() - energy_before) / self.control_dt_s  # the step's mean, as episode_energy_j
        v = float(self._velocity[0])
        weight = r.mass_kg * G_M_S2
        terms = {
            "reward_forward": c.forward_reward_weight * v,
            "reward_energy": -c.energy_cost_weight * power / weight,
            "reward_healthy": c.healthy_reward,
            "x_position": float(r.torso_position_m[0]),
            "x_velocity": v,
            "power_w": power,
            "cot": power / (weight * max(abs(v), 1e-3)),  # capped where the robot hardly moves
            **self.episode_terms(),
        }
        fallen = r.torso_up_z() < np.cos(np.deg2rad(c.max_tilt_deg))
        return self.state(), terms, bool(fallen)

    def episode_terms(self) -> dict[str, float]:
        """The episode so far: battery energy (J), distance along +x (m), CoT over the
        episode, and the energy budget (``energy_<term>_j``, ``sim.energy.TERMS``)."""
        budget = self.plant.energy_budget_j()
        energy = float(sum(budget.values()))
        distance = float(self.robot.torso_position_m[0]) - self._start_x_m
        return {"episode_energy_j": energy, "episode_distance_m": distance,
                "episode_cot": walk_cot(energy, self.robot.mass_kg, distance),
                **{f"energy_{term}_j": budget[term] for term in TERMS}}

    def sheet_under_torso_m(self) -> np.ndarray:
        """The loose sheets under the torso, m (3,): ``DeformableGround.sheet_under_m``."""
        ground = self.plant.ground
        return np.zeros(3) if ground is None else ground.sheet_under_m(*self.robot.torso_position_m[:2])

    @property
    def off_terrain(self) -> bool:
        """The torso has left the episode's terrain (past its end or a wall)."""
        return off_terrain(self.layout, self.robot.torso_position_m[:2])

    # ------------------------------------------------------------------ observations

    @property
    def sensed_power_w(self) -> float:
        """The current sensor's last reading times the bus voltage, W: what the robot senses."""
        return self.plant.power.last_power_w

    def state(self) -> np.ndarray:
        r, s = self.robot, self.plant.servos
        return np.concatenate([
            s.quantise(r.joint_angles_rad),
            s.load,
            r.imu_quat_wxyz(),
            r.imu_gyro_rad_s(),
            self._velocity,  # from the localization: pose difference over the last step
            [self.sensed_power_w],
        ])
