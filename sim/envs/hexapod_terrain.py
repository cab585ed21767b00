"""``HexapodTerrain-v0``: the AX-12A hexapod on procedural terrain, as a gymnasium env."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from sim.envs.core import STATE_SIZE, STATE_SLICES, HexapodTask, TaskConfig, check_number
from sim.envs.height_scan import HeightScan
from sim.power import PowerSpec
from sim.render import PresentState, offscreen_renderer
from sim.terrain.build import arena_timestep_s
from sim.terrain.catalogue import TERRAIN_TYPES
from sim.terrain.materials import Materials


class HexapodTerrainEnv(gym.Env):
    """
    ## Description
    A PhantomX-like hexapod (18 Dynamixel AX-12A servos, 2.8 kg) walks along +x over a
    procedurally generated terrain segment (one of the thesis' six types, drawn at every
    reset). The servos are modelled electrically (PWM duty, back-EMF, stall limits), and
    the battery power is measured as on the real robot, so energy and Cost of Transport
    are physical, not proxies.

    ## Action Space
    ``action_type="joints"`` (default): ``Box(-1, 1, (18,))``, one goal per servo, mapped
    linearly onto each joint's range (order: legs lf lm lr rf rm rr, each coxa, femur,
    tibia). ``action_type="gait"``: ``Box(-1, 1, (3,))``, the built-in tripod gait's
    stride (0.02-0.10 m), swing height (0.015-0.06 m) and period (0.6-2.0 s); the gait
    steers toward y = 0 on its own.

    ## Observation Space
    ``Box(-inf, inf, (47,), float64)``: servo position registers (18, rad, 0.29 deg
    steps), servo load registers (18, PWM duty -1..1), IMU orientation quaternion (4,
    w x y z), IMU angular velocity (3, rad/s), torso velocity from the localization (3,
    m/s, world frame), battery power from the 62 Hz current sensor (1, W); by name:
    ``HexapodTerrainEnv.state_slices`` (``sim.envs.core.STATE_SLICES``), e.g.
    ``obs[env.unwrapped.state_slices["imu_quat_wxyz"]]``.
    With ``height_scan=True`` or ``depth_observation=True`` a ``Dict`` of ``"state"`` (the
    above) and ``"height_scan"`` (11 x 11 float64, m: terrain height minus torso height on
    a 4 cm grid around the torso, heading-aligned, from ray casts; see
    ``sim.envs.height_scan``) and/or ``"depth"`` (``camera_height x camera_width``
    float32, metres, onboard RGB-D camera, 0 beyond ``depth_max_m``); with
    ``sheet_observation=True`` also ``"sheet"`` (3, m: the loose sheet's displacement in x
    and y under the torso, 0 off a sheet, and any sheet's largest displacement; the fabric
    slides and stretches over its floor, ``sim.terrain.sheet``).

    ## Rewards
    ``reward = forward + energy + healthy`` with
    ``forward = forward_reward_weight * x_velocity`` (m/s),
    ``energy = -energy_cost_weight * power_w / (m g)`` (m/s: power per weight, so that
    forward - energy/v is the CoT trade-off) and ``healthy = healthy_reward`` per step.
    ``power_w`` is the battery's mean power over the step (W: its energy over the step's
    time, the integral ``episode_energy_j`` sums), not the sensor's last 62 Hz reading
    that the observation holds. ``info`` holds every term and ``x_position``,
    ``x_velocity``, ``power_w``, ``cot``
    (``P / (m g |v|)``, speed floored at 1 mm/s), ``terrain``, ``difficulty``, and the
    episode so far:
    ``episode_energy_j``, ``episode_distance_m``, ``episode_cot`` (``E / (m g d)``) and the
    energy budget ``energy_<term>_j`` (electronics, standby, holding, motion, ground), so
    the last step's ``info`` carries the episode's totals (the keys leave Gymnasium's
    ``RecordEpisodeStatistics``' ``"episode"`` alone).

    ## Terrain difficulty and fast resets
    ``difficulty`` in [0, 1] scales the terrain's hardness (block height spread and top
    slopes, fabric folds, soft-layer thickness and underside slipperiness; 0: level
    blocks, thin firm layers; see ``TerrainSpec.at_difficulty``); ``set_difficulty``
    changes it for the next reset, as ``sim.envs.curriculum.TerrainCurriculum`` does.
    By default every reset builds a new terrain (about 40 ms on blocks). With
    ``scene_pool_size=n`` each (terrain, difficulty) has ``n`` scenes, each built on
    first use from ``scene_pool_seed``, and a reset draws one with the env's RNG and
    restarts it in place (robot home, soil untrodden, a new plant): a few ms.

    ## Starting State
    The ``home`` stance on a flat start pad 0.3 m before the segment, joint angles with
    uniform noise of +-``reset_noise_scale`` rad.

    ## Episode End
    Termination when the torso tilts more than ``max_tilt_deg``. Truncation when the
    torso leaves the terrain (past the segment's end strip, behind the start pad or beyond
    a side wall: ``info["truncation"] == "off_terrain"``; what follows would be bare
    floor, not the terrain named in ``info``), and after ``max_episode_steps`` (1000 at
    registration: 20 s at the default 50 Hz).

    ## Arguments
    ``terrains``, ``terrain_probs`` (the reset distribution), ``segment_length_m``,
    ``action_type``, ``frame_skip`` (2 ms physics steps per env step), reward weights,
    ``max_tilt_deg``, ``reset_noise_scale``, ``difficulty``, ``scene_pool_size``,
    ``scene_pool_seed``, ``height_scan``, ``depth_observation``, ``sheet_observation``, ``camera_width``,
    ``camera_height``, ``depth_max_m``, ``render_mode`` (``rgb_array`` from a tracking
    camera, ``depth_array`` from the onboard camera), ``power`` (the robot's electrics,
    ``sim.power.PowerSpec``), ``materials`` (the ground's parameters: a
    ``sim.terrain.materials.Materials`` or a materials file's path). A terrain is a built-in name, an import path
    ``package.module:attr`` of a ``sim.terrain.TerrainType`` or an entry point of the group
    ``cotbench.terrains``.

    ## Version History
    - v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array", "depth_array"], "render_fps": 50}
    state_slices = STATE_SLICES  # the state vector's parts by name

    def __init__(
        self,
        terrains: tuple[str, ...] = TERRAIN_TYPES,
        terrain_probs: tuple[float, ...] | None = None,
        segment_length_m: float = 3.0,
        action_type: str = "joints",
        frame_skip: int = 10,
        forward_reward_weight: float = 1.0,
        energy_cost_weight: float = 0.05,
        healthy_reward: float = 0.01,
        max_tilt_deg: float = 60.0,
        reset_noise_scale: float = 0.02,
        difficulty: float = 1.0,
        scene_pool_size: int = 0,
        scene_pool_seed: int = 0,
        height_scan: bool = False,
        depth_observation: bool = False,
        sheet_observation: bool = False,
        camera_width: int = 160,
        camera_height: int = 120,
        depth_max_m: float = 3.5,
        render_mode: str | None = None,
        power: PowerSpec = PowerSpec(),
        materials: Materials | str | None = None,
    ) -> None:
        self.task = HexapodTask(TaskConfig(
            terrains=terrains if isinstance(terrains, str) else tuple(terrains), terrain_probs=terrain_probs, segment_length_m=segment_length_m,
            action_type=action_type, frame_skip=frame_skip, forward_reward_weight=forward_reward_weight,
            energy_cost_weight=energy_cost_weight, healthy_reward=healthy_reward, max_tilt_deg=max_tilt_deg,
            reset_noise_scale=reset_noise_scale, difficulty=difficulty, scene_pool_size=scene_pool_size,
            scene_pool_seed=scene_pool_seed, power=power, materials=materials))
        for name, value in (("camera_width", camera_width), ("camera_height", camera_height)):
            if isinstance(value, bool) or not isinstance(value, int) or not 16 <= value <= 4096:
                raise ValueError(f"{name} must be an integer number of pixels in [16, 4096], got {value!r}")
        if not isinstance(depth_max_m, int | float) or not 0.1 <= depth_max_m <= 100.0:
            raise ValueError(f"depth_max_m must be a number of metres in [0.1, 100], got {depth_max_m!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unknown render_mode {render_mode!r}; expected one of {self.metadata['render_modes']}")
        self.render_mode = render_mode
        self.depth_observation = depth_observation
        self.height_scan = HeightScan() if height_scan else None
        self.camera_width, self.camera_height, self.depth_max_m = camera_width, camera_height, depth_max_m
        # one frame a control step, as Gymnasium's MujocoEnv derives it: frame_skip x the model's timestep
        self.metadata = {**self.metadata, "render_fps": round(1.0 / (frame_skip * arena_timestep_s()))}
        self.action_space = spaces.Box(-1.0, 1.0, (self.task.config.action_size,), np.float32)
        state = spaces.Box(-np.inf, np.inf, (STATE_SIZE,), np.float64)
        parts = {"state": state}
        if self.height_scan is not None:
            s = self.height_scan
            parts["height_scan"] = spaces.Box(-s.max_depth_m, s.source_height_m, s.shape, np.float64)
        self.sheet_observation = bool(sheet_observation)
        if sheet_observation:
            parts["sheet"] = spaces.Box(-np.inf, np.inf, (3,), np.float64)
        if depth_observation:
            parts["depth"] = spaces.Box(0.0, depth_max_m, (camera_height, camera_width), np.float32)
        self.observation_space = spaces.Dict(parts) if len(parts) > 1 else state
        self._renderers: dict[str, mujoco.Renderer] = {}
        self._present: PresentState | None = None  # of the model the renderers draw

    # ------------------------------------------------------------------ gymnasium API

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._close_renderers()  # a new terrain is a new model
        state = self.task.reset(self.np_random)
        return self._observation(state), {"terrain": self.task.terrain, "difficulty": self.task.difficulty}

    def step(self, action):
        state, terms, terminated = self.task.step(action)
        reward = terms["reward_forward"] + terms["reward_energy"] + terms["reward_healthy"]
        info = {**terms, "terrain": self.task.terrain, "difficulty": self.task.difficulty}
        truncated = self.task.off_terrain  # past the terrain's end or a wall: not the terrain named any more
        if truncated:
            info["truncation"] = "off_terrain"
        return self._observation(state), float(reward), terminated, truncated, info

    def set_difficulty(self, difficulty: float) -> None:
        """The terrain difficulty of the next reset, in [0, 1]."""
        check_number("difficulty", difficulty, 0.0, 1.0)
        self.task.difficulty = float(difficulty)

    def render(self):
        if self.render_mode == "rgb_array":
            return self._render("rgb_array")
        if self.render_mode == "depth_array":
            return self._render("depth_array")
        return None

    def close(self) -> None:
        self._close_renderers()

    # ------------------------------------------------------------------ helpers

    def _observation(self, state: np.ndarray):
        if not isinstance(self.observation_space, spaces.Dict):
            return state
        obs = {"state": state}
        if self.height_scan is not None:
            r = self.task.robot
            obs["height_scan"] = self.height_scan.heights_m(r.model, r.data, r.torso_position_m, r.torso_yaw_rad())
        if self.sheet_observation:
            obs["sheet"] = self.task.sheet_under_torso_m()
        if self.depth_observation:
            depth = self._render("depth_array").astype(np.float32)
            depth[depth > self.depth_max_m] = 0.0
            obs["depth"] = depth
        return obs

    def _render(self, mode: str) -> np.ndarray:
        r = self.task.robot
        if mode not in self._renderers:
            renderer = offscreen_renderer(r.model, self.camera_height, self.camera_width)
            if mode == "depth_array":
                renderer.enable_depth_rendering()
            self._renderers[mode] = renderer
        renderer = self._renderers[mode]
        if self._present is None:
            self._present = PresentState(r.model)
        now = self._present.of(r.data)  # the state the observation's qpos reports, not the step's start
        if mode == "depth_array":
            renderer.update_scene(now, camera="rgbd")
        else:
            cam = mujoco.MjvCamera()
            cam.lookat[:], cam.distance, cam.azimuth, cam.elevation = r.torso_position_m, 1.0, 135.0, -25.0
            renderer.update_scene(now, cam)
        return renderer.render().copy()

    def _close_renderers(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
        self._present = None
