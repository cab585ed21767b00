"""Recording episodes: walk scans (the onboard camera during a walk) and aerial scans (an
elevated camera flying over the course, no robot), streamed frame by frame.

Each :class:`Frame` carries the images, the ground-truth camera pose, the base pose and
its SLAM-like estimate, and the power samples taken since the previous frame, so a
writer can put everything to disk as it comes and keep memory flat.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim.episode import Walk, WalkConfig
from sim.render import PresentState
from sim.scene import EpisodeSeeds
from sim.sensors import DriftingLocalization, DriftSpec, RGBDCamera, XtionSpec, camera_pose
from sim.terrain import build_arena
from sim.terrain.ground import show_soil
from sim.terrain.layout import Layout
from sim.terrain.materials import BUILT_IN, Materials

AERIAL_CAMERA = "aerial"


@dataclass(frozen=True)
class Recording:
    """What to record and how."""

    rate_hz: float = 5.0  # frames per second (the Xtion's native rate is 30 Hz)
    camera: XtionSpec = XtionSpec()
    drift: DriftSpec = DriftSpec()
    depth_noise: bool = True


@dataclass(frozen=True)
class AerialPath:
    """Straight UAV passes along +x, camera tilted forward: one along the centre line, or
    with ``lane_spacing_m`` parallel lanes that far apart, centred on the layout and
    covering its width (a lawn-mower survey of a patch map)."""

    height_m: float = 1.35
    speed_m_s: float = 0.25
    pitch_deg: float = 70.0  # below the horizon: 90 looks straight down
    margin_m: float = 0.3  # start before and end after the layout
    lane_spacing_m: float | None = None

    def frames_per_lane(self, layout: Layout, rate_hz: float) -> int:
        """Frames of one pass over ``layout`` (margins included) at ``rate_hz``."""
        (x0, x1), _ = layout.bounds_m
        return int(np.floor((x1 - x0 + 2.0 * self.margin_m) / self.speed_m_s * rate_hz)) + 1

    def frames(self, layout: Layout, rate_hz: float) -> int:
        """Frames of the whole scan: every lane's pass."""
        return self.frames_per_lane(layout, rate_hz) * len(self.lanes_y_m(layout.bounds_m[1]))

    def lanes_y_m(self, y_bounds_m: tuple[float, float]) -> np.ndarray:
        """The lanes' y, m."""
        if self.lane_spacing_m is None:
            return np.zeros(1)
        y0, y1 = y_bounds_m
        n = max(1, int(np.ceil((y1 - y0) / self.lane_spacing_m - 1e-9)))
        return (y0 + y1) / 2.0 + (np.arange(n) - (n - 1) / 2.0) * self.lane_spacing_m


@dataclass(frozen=True)
class Frame:
    time_s: float
    rgb: np.ndarray  # (H, W, 3) uint8
    depth_m: np.ndarray  # (H, W) float32, 0 = no data
    camera_position_m: np.ndarray  # (3,) optical frame in the world (TUM convention)
    camera_quat_xyzw: np.ndarray
    base_position_m: np.ndarray  # (3,) robot torso (aerial: the camera), ground truth
    base_quat_xyzw: np.ndarray
    base_estimate_position_m: np.ndarray  # the localization's estimate
    base_estimate_quat_xyzw: np.ndarray
    joint_angles_rad: np.ndarray | None = None  # (18,) walk scans only
    power: tuple[np.ndarray, np.ndarray, np.ndarray] = field(default=(np.empty(0),) * 3)  # t, V, I since last
    sheets: tuple[SheetState, ...] = ()  # the loose sheets' in-plane displacement (walk scans)


@dataclass(frozen=True)
class SheetState:
    """A loose sheet's displacement field at a frame (``sim.terrain.sheet``)."""

    bounds_m: tuple[float, float, float, float]  # x0, x1, y0, y1 of its node grid
    u_m: np.ndarray  # (ny, nx, 2) displacement of each node from where the sheet was laid


def _xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    return np.array([q_wxyz[1], q_wxyz[2], q_wxyz[3], q_wxyz[0]])


class WalkScan:
    """A walk recorded by the onboard camera; iterate for frames, then read ``walk``."""

    def __init__(self, config: WalkConfig, recording: Recording = Recording()) -> None:
        self.walk = Walk(config)
        self.recording = recording
        self._noise_rng = self.walk.seeds.rng("sensor")
        self._localization = DriftingLocalization(recording.drift, self.walk.seeds.rng("localization"))
        self._sent = 0  # power samples already handed out with a frame

    def __iter__(self) -> Iterator[Frame]:
        r = self.walk.robot
        period, next_frame = 1.0 / self.recording.rate_hz, 0.0
        log = self.walk.plant.power.log
        present = PresentState(r.model)  # the image, the camera's pose and the base's: the state at the tick
        with RGBDCamera(r.model, "rgbd", self.recording.camera, self.recording.depth_noise) as camera:
            for tick in self.walk:
                if tick.time_s + 1e-9 < next_frame:
                    continue
                next_frame += period
                now = present.of(r.data)
                if self.walk.ground is not None:  # later frames see the footprints (re-uploading a
                    # height field costs ~0.1 s: only those whose changes the camera may see)
                    camera.upload_hfields(show_soil(r.model, [g for g in self.walk.ground.grids if g.trodden
                                                             and camera.may_see(now, g.unshown_points())]))
                rgb, depth = camera.capture(now, self._noise_rng)
                cam_p, cam_q = camera_pose(r.model, now, "rgbd")
                base_q = _xyzw(tick.quat_wxyz)
                est_p, est_q = self._localization.estimate(tick.position_m, base_q)
                power = self.power_after_last_frame()
                self._sent = len(log.t)
                sheets = () if self.walk.ground is None else tuple(
                    SheetState((*sheet.x_m, *sheet.y_m), sheet.field_m()) for sheet in self.walk.ground.sheets)
                yield Frame(tick.time_s, rgb, depth, cam_p, cam_q, tick.position_m, base_q, est_p, est_q,
                            tick.joint_angles_rad, power, sheets)

    def power_after_last_frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The power samples (t, V, I) taken since the last frame: after iterating, those
        to the walk's end (a walk shorter than one frame period: all of them)."""
        log = self.walk.plant.power.log
        return tuple(np.asarray(a[self._sent:]) for a in (log.t, log.voltage_v, log.current_a))


class AerialScan:
    """An elevated camera flying over ``layout`` built from ``terrain_seed`` (the walks'
    ``WalkConfig.terrain_seed`` gives the same track) of ``materials``, no robot; ``seed``
    drives the sensor noise and the localization drift."""

    def __init__(self, layout: Layout, terrain_seed: int, seed: int, recording: Recording = Recording(),
                 path: AerialPath = AerialPath(), materials: Materials = BUILT_IN) -> None:
        self.layout, self.recording, self.path = layout, recording, path
        seeds = EpisodeSeeds.from_seed(seed, terrain_seed)
        spec, self.terrain_record, grids = build_arena(layout, seeds.terrain, materials=materials)
        pitch = np.deg2rad(path.pitch_deg)
        # looking along +x, pitched down: image right = -y, image up = (sin p, 0, cos p)
        spec.worldbody.add_camera(name=AERIAL_CAMERA, pos=[0, 0, path.height_m],
                                  xyaxes=[0, -1, 0, np.sin(pitch), 0, np.cos(pitch)])
        self.model = spec.compile()
        show_soil(self.model, grids)
        self.data = mujoco.MjData(self.model)
        self._noise_rng = seeds.rng("sensor")
        self._localization = DriftingLocalization(recording.drift, seeds.rng("localization"))

    def __iter__(self) -> Iterator[Frame]:
        (x0, x1), y_bounds = self.layout.bounds_m
        p = self.path
        start = x0 - p.margin_m
        n = p.frames_per_lane(self.layout, self.recording.rate_hz)
        cam = self.model.camera(AERIAL_CAMERA).id
        body_quat = _xyzw(self.model.cam_quat[cam])
        lanes = p.lanes_y_m(y_bounds)
        with RGBDCamera(self.model, AERIAL_CAMERA, self.recording.camera, self.recording.depth_noise) as camera:
            for k in range(n * len(lanes)):
                t = k / self.recording.rate_hz
                lane, along = divmod(k, n)
                self.model.cam_pos[cam] = [start + p.speed_m_s * along / self.recording.rate_hz, lanes[lane],
                                           p.height_m]
                mujoco.mj_kinematics(self.model, self.data)
                mujoco.mj_camlight(self.model, self.data)
                rgb, depth = camera.capture(self.data, self._noise_rng)
                cam_p, cam_q = camera_pose(self.model, self.data, AERIAL_CAMERA)
                est_p, est_q = self._localization.estimate(cam_p, body_quat)
                yield Frame(t, rgb, depth, cam_p, cam_q, cam_p.copy(), body_quat, est_p, est_q)
