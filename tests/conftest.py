import os

# Headless rendering, before any test module imports mujoco (sim sets the same default).
os.environ.setdefault("MUJOCO_GL", "egl")
