"""Top and oblique views of a terrain layout, for people to look at (PNG)."""

from __future__ import annotations

from pathlib import Path

import cv2
import mujoco
import numpy as np

from sim.render import offscreen_renderer
from sim.scene import robot_scene
from sim.terrain.layout import Layout

WIDTH_PX, HEIGHT_PX = 640, 480


def _views(layout: Layout) -> list[mujoco.MjvCamera]:
    (x0, x1), (y0, y1) = layout.bounds_m
    centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2, 0.0])
    span = max(x1 - x0, (y1 - y0) * WIDTH_PX / HEIGHT_PX)
    top, oblique = mujoco.MjvCamera(), mujoco.MjvCamera()
    top.lookat[:], top.distance, top.azimuth, top.elevation = centre, 1.25 * span, 90.0, -90.0
    oblique.lookat[:], oblique.distance, oblique.azimuth, oblique.elevation = centre, 0.7 * span, 145.0, -28.0
    return [top, oblique]


def render_preview(layout: Layout, seed: int, path: str | Path) -> Path:
    """Render the layout built with ``seed`` (robot at its start) side by side: top, oblique."""
    robot = robot_scene(layout, seed).robot
    model, data = robot.model, robot.data
    renderer = offscreen_renderer(model, HEIGHT_PX, WIDTH_PX)
    try:
        images = []
        for cam in _views(layout):
            renderer.update_scene(data, cam)
            images.append(renderer.render())
    finally:
        renderer.close()
    path = Path(path)
    if not cv2.imwrite(str(path), np.hstack(images)[..., ::-1]):
        raise OSError(f"could not write {path}")
    return path
