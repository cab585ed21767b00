"""The drift check: under the lock, a short walk and a tiny benchmark cell give the pinned
numbers bit for bit. Any change of physics, rendering, features or learners, from the code
or from a dependency, fails it. A change meant to move numbers regenerates the fixture
(``python -m tests.golden.measure --write``) in the same commit as the README's tables."""

import json
import os

import pytest

from cotbench.versions import drift_line
from tests.golden.measure import FIXTURE, measure

REGENERATE = "python -m tests.golden.measure --write"


@pytest.fixture(scope="module")
def measured():
    moved = drift_line()
    if moved is not None:
        if os.environ.get("CI"):  # CI installs through the lock: a drift there is a failure
            pytest.fail(f"CI ran {moved}")
        pytest.skip(f"the numbers are pinned under the lock only; this environment is {moved}")
    return measure()


@pytest.mark.parametrize("part", ["walk", "cell"])
def test_the_numbers_are_the_pinned_ones(measured, part):
    pinned = json.loads(FIXTURE.read_text())[part]
    assert measured[part] == pinned, (
        f"{part} numbers moved from {FIXTURE.name}; if that is meant, run `{REGENERATE}` and "
        "re-measure the README's tables in the same commit")
