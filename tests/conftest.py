import os

import pytest

# Headless rendering, before any test module imports mujoco (sim sets the same default).
os.environ.setdefault("MUJOCO_GL", "egl")


def pytest_collection_modifyitems(config, items):
    """``thesis_targets`` tests run only when asked for by name (``-m thesis_targets``)."""
    if "thesis_targets" in (config.getoption("-m") or ""):
        return
    skip = pytest.mark.skip(reason="opt in with -m thesis_targets")
    for item in items:
        if "thesis_targets" in item.keywords:
            item.add_marker(skip)
