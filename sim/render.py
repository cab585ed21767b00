"""Headless offscreen rendering, set up once for every camera, env and preview."""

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
