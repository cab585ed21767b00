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
# The cell's errors agree to this relative tolerance across x86-64 machines, not bit for
# bit: on an AVX-512 Xeon the IGMN cell's MAE differs from the pinned one in its 15th
# digit (0.016862554072522417 against ...184) with numpy's, OpenCV's and numba's AVX-512
# paths off and OpenBLAS on Haswell's or Zen's kernels; its frames and the Hoeffding cell
# are identical. A change of the stack moves an error by far more.
CELL_RTOL = 1e-12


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
    got = measured[part]
    if part == "cell":
        assert got["mean_abs_error"] == pytest.approx(pinned["mean_abs_error"], rel=CELL_RTOL, abs=0)
        got, pinned = {**got, "mean_abs_error": None}, {**pinned, "mean_abs_error": None}
    assert got == pinned, (
        f"{part} numbers moved from {FIXTURE.name}; if that is meant, run `{REGENERATE}` and "
        "re-measure the README's tables in the same commit")
