"""cotbench: datasets, features, learners and the thesis' experiments on a simulated hexapod."""

import sim  # noqa: F401  first: it selects the headless GL backend before mujoco loads

__version__ = "0.1.0"
