import pytest

import sim  # noqa: F401  (before any test module imports numpy or mujoco: headless rendering, one BLAS kernel)


OPT_IN = ("long", "thesis_targets", "recovery", "stress")  # run only when asked for by name: pytest -m long


def pytest_collection_modifyitems(config, items):
    """Tests marked with an ``OPT_IN`` marker run only when ``-m`` names it."""
    asked = config.getoption("-m") or ""
    for marker in OPT_IN:
        if marker in asked:
            continue
        skip = pytest.mark.skip(reason=f"opt in with -m {marker}")
        for item in items:
            if marker in item.keywords:
                item.add_marker(skip)
