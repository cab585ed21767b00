"""Headless offscreen rendering, set up once for every camera, env and preview, and the
state a rendered image shows."""

from __future__ import annotations

import mujoco


def offscreen_renderer(model: mujoco.MjModel, height_px: int, width_px: int) -> mujoco.Renderer:
    """A renderer of ``model`` without shadows or reflections (they cost 4-6x on the CPU);
    the offscreen buffer grows to fit. Close it when done."""
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width_px)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height_px)
    try:
        renderer = mujoco.Renderer(model, height_px, width_px)
    except Exception as exc:  # no GL: name the fix
        raise RuntimeError(
            f"cannot render headless ({exc}): set MUJOCO_GL=egl before mujoco is imported "
            "(Debian packages libegl1 libgl1-mesa-dri), or MUJOCO_GL=osmesa (package libosmesa6)"
        ) from None
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
    return renderer


class PresentState:
    """Where ``data``'s joint positions put the bodies, cameras and lights now, for
    rendering, in a data of its own (the physics' data is not touched).

    After a physics step ``data`` holds the positions of the step's start (MuJoCo computes
    them before it integrates), while its ``qpos`` and clock are the step's end: an image
    of ``data`` would show the robot one step behind the pose and time it is recorded with.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model, self.data = model, mujoco.MjData(model)

    def of(self, data: mujoco.MjData) -> mujoco.MjData:
        """The view of ``data``'s present state (this object's data, updated)."""
        view = self.data
        view.time = data.time
        view.qpos[:] = data.qpos
        view.mocap_pos[:], view.mocap_quat[:] = data.mocap_pos, data.mocap_quat
        mujoco.mj_kinematics(self.model, view)
        mujoco.mj_comPos(self.model, view)  # what a camera tracking a centre of mass needs
        mujoco.mj_camlight(self.model, view)
        return view
