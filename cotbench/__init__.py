"""cotbench: datasets, features, learners and the thesis' experiments on a simulated hexapod."""

__version__ = "0.1.0"
