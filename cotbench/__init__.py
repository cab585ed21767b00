"""cotbench: datasets, features, learners and the thesis' experiments on a simulated hexapod."""

import sim  # noqa: F401  (first: its environment defaults must precede numpy and mujoco)

__version__ = "0.1.0"
