"""Everything physical: the hexapod, its AX-12A servos and power, gaits, terrain, sensors."""

import os

# Headless rendering by default (Mesa llvmpipe on CPU, the GPU where there is one); must
# be set before mujoco is first imported. Set MUJOCO_GL yourself to override.
os.environ.setdefault("MUJOCO_GL", "egl")
