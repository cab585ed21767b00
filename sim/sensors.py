"""Exteroception and localization: the ASUS Xtion Pro Live RGB-D camera and a SLAM-like
pose estimate.

The camera renders registered colour and depth from one MuJoCo camera (so a pixel of
the depth image and of the colour image see the same point). Depth is planar z, made
realistic in the disparity domain: disparity d = f b / z gets Gaussian noise of
``sigma_d = noise_z2 * f * b`` px (which is sigma_z = noise_z2 * z^2 m, about 5.7 mm at
2 m; Khoshelham & Elberink 2012) and is quantised to 1/8 px, as the sensor does; depth
outside the valid range is 0 (no data).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from sim.render import offscreen_renderer

# MuJoCo cameras look along -z with +y up; optical frames (OpenCV, ROS, TUM) look along
# +z with +y down: rotate 180 deg about x.
_MUJOCO_TO_OPTICAL = np.diag([1.0, -1.0, -1.0])
VIEW_MARGIN_PX = 64.0  # above any soil triangle's image: a 4 mm cell (5.7 mm across) spans 64 VGA px only < 5 cm away


@dataclass(frozen=True)
class XtionSpec:
    """ASUS Xtion Pro Live (datasheet values unless marked)."""

    width_px: int = 640
    height_px: int = 480
    fovy_deg: float = 45.0
    rate_hz: float = 30.0  # native; recordings choose their own rate
    min_range_m: float = 0.8
    max_range_m: float = 3.5
    baseline_m: float = 0.075  # projector-camera baseline (estimate, as the Kinect's)
    noise_z2: float = 1.425e-3  # sigma_z / z^2, 1/m (Khoshelham & Elberink 2012, Kinect v1)
    disparity_step_px: float = 1.0 / 8.0  # sub-pixel disparity resolution

    @property
    def focal_px(self) -> float:
        """fx = fy, px (577-579 for VGA at 45 deg)."""
        return self.height_px / 2.0 / np.tan(np.deg2rad(self.fovy_deg) / 2.0)

    def intrinsics(self) -> dict[str, float]:
        f = self.focal_px
        return {"width": self.width_px, "height": self.height_px, "fx": f, "fy": f,
                "cx": (self.width_px - 1) / 2.0, "cy": (self.height_px - 1) / 2.0}


def depth_noise(depth_m: np.ndarray, spec: XtionSpec, rng: np.random.Generator | None) -> np.ndarray:
    """The sensor's view of a perfect planar depth image: disparity noise (skipped when
    ``rng`` is None), disparity quantisation, and 0 outside the valid range."""
    fb = spec.focal_px * spec.baseline_m
    with np.errstate(divide="ignore"):
        disparity = fb / depth_m
    if rng is not None:
        disparity = disparity + spec.noise_z2 * fb * rng.standard_normal(depth_m.shape, dtype=np.float32)
        disparity = np.round(disparity / spec.disparity_step_px) * spec.disparity_step_px
    with np.errstate(divide="ignore"):
        z = np.where(disparity > 0, fb / disparity, 0.0)
    z[(z < spec.min_range_m) | (z > spec.max_range_m) | ~np.isfinite(z)] = 0.0
    return z.astype(np.float32)


class RGBDCamera:
    """Renders one MuJoCo camera as the Xtion; one per process, close it when done.

    ``noise=False`` gives the exact planar depth (still range-gated) for tests.
    """

    def __init__(self, model: mujoco.MjModel, camera: str, spec: XtionSpec = XtionSpec(), noise: bool = True):
        self.spec, self.camera, self.noise = spec, camera, noise
        model.cam_fovy[model.camera(camera).id] = spec.fovy_deg
        model.vis.quality.offsamples = 0  # no multisampling: a real sensor has none, and it halves the CPU cost
        self._renderer = offscreen_renderer(model, spec.height_px, spec.width_px)
        # A colour pass draws translucent geoms (the fabric) without writing depth, but the
        # sensor sees them: such scenes take depth from a second, opaque pass.
        self._opaque = not has_translucent_geoms(model)

    def upload_hfields(self, hfield_ids: list[int]) -> None:
        """Re-upload height fields whose data changed (the deformable ground's prints)."""
        if hfield_ids and self._renderer._gl_context is not None:
            self._renderer._gl_context.make_current()  # this camera's, whichever was current
        for h in hfield_ids:
            mujoco.mjr_uploadHField(self._renderer.model, self._renderer._mjr_context, h)

    def may_see(self, data: mujoco.MjData, points_m: np.ndarray, margin_px: float = VIEW_MARGIN_PX) -> bool:
        """Whether any world point (n, 3) lies in front of the camera and projects within
        the image grown by ``margin_px`` (so a triangle through it may cover a pixel)."""
        position, quat = camera_pose(self._renderer.model, data, self.camera)
        local = (points_m - position) @ Rotation.from_quat(quat).as_matrix()
        local = local[local[:, 2] > 0]
        k = self.spec.intrinsics()
        u = k["fx"] * local[:, 0] / local[:, 2] + k["cx"]
        v = k["fy"] * local[:, 1] / local[:, 2] + k["cy"]
        return bool(np.any((u >= -margin_px) & (u <= k["width"] - 1 + margin_px)
                           & (v >= -margin_px) & (v <= k["height"] - 1 + margin_px)))

    def capture(self, data: mujoco.MjData, rng: np.random.Generator | None) -> tuple[np.ndarray, np.ndarray]:
        """(rgb uint8 HxWx3, depth float32 HxW in m, 0 = no data) of the current state."""
        r = self._renderer
        r.update_scene(data, camera=self.camera)
        rgb, depth = self._one_pass() if self._opaque else self._colour_then_depth_pass()
        return rgb, depth_noise(depth, self.spec, rng if self.noise else None)

    def _one_pass(self) -> tuple[np.ndarray, np.ndarray]:
        """Colour and planar depth (float64, m) read from one render of the updated scene."""
        r = self._renderer
        if r._gl_context is not None:
            r._gl_context.make_current()
        rgb = np.empty((r.height, r.width, 3), np.uint8)
        window_z = np.empty((r.height, r.width), np.float32)
        mujoco.mjr_render(r._rect, r.scene, r._mjr_context)
        mujoco.mjr_readPixels(rgb, window_z, r._rect, r._mjr_context)
        return np.flipud(rgb).copy(), np.flipud(_planar_depth(window_z, r.model)).astype(np.float64)

    def _colour_then_depth_pass(self) -> tuple[np.ndarray, np.ndarray]:
        """Colour, then planar depth (float64, m) from a second, opaque pass of the scene."""
        r = self._renderer
        rgb = r.render().copy()
        r.enable_depth_rendering()  # same scene, same camera: registered by construction
        depth = r.render().astype(np.float64)
        r.disable_depth_rendering()
        return rgb, depth

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> RGBDCamera:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def has_translucent_geoms(model: mujoco.MjModel) -> bool:
    """Whether any geom is drawn with alpha < 1 (its own rgba, or its material's)."""
    material = model.geom_matid[model.geom_matid >= 0]
    return bool(np.any(model.geom_rgba[:, 3] < 1.0) or np.any(model.mat_rgba[material, 3] < 1.0))


def _planar_depth(window_z: np.ndarray, model: mujoco.MjModel) -> np.ndarray:
    """Planar depth (float32, m) of a perspective camera's reversed-Z depth buffer, computed
    as ``mujoco.Renderer`` does (float32 frustum terms, float64 division), so that both
    passes give the same bits."""
    extent = model.stat.extent
    z_far, z_near = np.float32(model.vis.map.zfar * extent), np.float32(model.vis.map.znear * extent)
    c = np.float32(-0.5) * (-(z_far + z_near) / (z_far - z_near)) - np.float32(0.5)
    d = np.float32(-0.5) * (-(np.float32(2) * z_far * z_near) / (z_far - z_near))
    return (d / (window_z.astype(np.float64) + c)).astype(np.float32)


def camera_pose(model: mujoco.MjModel, data: mujoco.MjData, camera: str) -> tuple[np.ndarray, np.ndarray]:
    """Optical-frame pose of a camera in the world: position (3,), quaternion x y z w."""
    cam = model.camera(camera).id
    rot = data.cam_xmat[cam].reshape(3, 3) @ _MUJOCO_TO_OPTICAL
    return data.cam_xpos[cam].copy(), Rotation.from_matrix(rot).as_quat()


def camera_mount(model: mujoco.MjModel, camera: str) -> tuple[str, np.ndarray, np.ndarray]:
    """Where a camera's optical frame sits on its body: the body's name, position (3,)
    and quaternion x y z w in the body's frame (a robot's static base-to-camera transform)."""
    cam = model.camera(camera).id
    rot = Rotation.from_quat(model.cam_quat[cam], scalar_first=True).as_matrix() @ _MUJOCO_TO_OPTICAL
    return model.body(model.cam_bodyid[cam]).name, model.cam_pos[cam].copy(), Rotation.from_matrix(rot).as_quat()


@dataclass(frozen=True)
class DriftSpec:
    """SLAM-like error of the base pose estimate; all zero gives the ground truth."""

    drift_m_per_m: float = 0.01  # random-walk position drift per metre travelled (std)
    yaw_drift_rad_per_m: float = 0.005
    jitter_m: float = 0.002  # white noise on every estimate (std)


class DriftingLocalization:
    """Estimate of a planar base pose that drifts with distance travelled."""

    def __init__(self, spec: DriftSpec, rng: np.random.Generator) -> None:
        self.spec, self._rng = spec, rng
        self._offset = np.zeros(2)
        self._yaw = 0.0
        self._last: np.ndarray | None = None

    def estimate(self, position_m: np.ndarray, quat_xyzw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Estimated (position, quaternion xyzw) for the true pose."""
        s, p = self.spec, np.asarray(position_m, dtype=float)
        step = 0.0 if self._last is None else float(np.linalg.norm(p[:2] - self._last[:2]))
        self._last = p
        self._offset += s.drift_m_per_m * np.sqrt(step) * self._rng.standard_normal(2)
        self._yaw += s.yaw_drift_rad_per_m * np.sqrt(step) * self._rng.standard_normal()
        yaw_error = Rotation.from_euler("z", self._yaw)
        estimate = p.copy()
        estimate[:2] += self._offset + s.jitter_m * self._rng.standard_normal(2)
        return estimate, (yaw_error * Rotation.from_quat(quat_xyzw)).as_quat()
