"""The versions on record and the lock: what a run outside the lock says."""

import math
from pathlib import Path

import pytest

from cotbench.experiments.report import run_lines
from cotbench.versions import LOCK, NUMERIC_PACKAGES, drift, drift_line, locked, software


def test_every_version_that_can_move_a_number_is_recorded():
    record = software()
    assert set(NUMERIC_PACKAGES) <= set(record) and {"python", "platform", "cotbench"} <= set(record)
    assert record["mujoco"] and record["numpy"]


def test_the_lock_pins_every_numeric_package_and_a_python():
    import sim

    pins = locked()
    assert set(pins) == {*NUMERIC_PACKAGES, "python", *(["blas", "simd"] if sim.BLAS_PINNED else [])}
    assert all(pins.values())
    assert "uv pip compile" in LOCK.read_text().splitlines()[1]  # made by a tool, the command on record


def test_a_record_outside_the_lock_is_named_in_one_line():
    under = {**{k: v for k, v in locked().items()}, "python": locked()["python"] + ".7"}
    assert drift(under) == {} and drift_line(under) is None
    outside = {**under, "mujoco": "4.0.1-not-the-lock", "river": None}
    assert set(drift(outside)) == {"mujoco", "river"}
    line = drift_line(outside)
    assert "\n" not in line and "mujoco 4.0.1-not-the-lock (lock " in line and "river absent" in line


def test_the_report_says_when_its_run_was_outside_the_lock():
    under = {**locked(), "python": locked()["python"] + ".7"}
    said = "\n".join(run_lines({"commands": ["cotbench reproduce"], "software": under}))
    assert "those of the lock" in said and "Not the README's versions" not in said
    said = "\n".join(run_lines({"commands": ["cotbench reproduce"], "software": {**under, "numpy": "1.0"}}))
    assert "**Not the README's versions:** outside the lock (requirements-lock.txt): numpy 1.0 (lock " in said


def test_a_resumed_run_says_its_wall_time_is_its_own_only():
    from cotbench.cli import build_parser

    said = "\n".join(run_lines({"commands": ["cotbench reproduce"], "software": {}, "wall_s": 12.0, "resumed": True}))
    assert "wall time 12.0 s (this run only: it resumed earlier work in this folder)" in said
    assert build_parser().parse_args(["reproduce", "--out", "x", "--overwrite"]).overwrite  # the remedy it names


def test_one_blas_kernel_on_every_machine_that_runs_it_and_a_run_on_others_says_so():
    import sim

    if not sim.BLAS_PINNED:
        return  # no x86-64 with AVX2: nothing is pinned, nothing to say
    assert software()["blas"] == sim.BLAS_CORE  # conftest imported sim before numpy, as cotbench does
    under = {**locked(), "python": locked()["python"] + ".7"}
    line = drift_line({**under, "blas": "SkylakeX"})
    assert "OpenBLAS runs SkylakeX kernels, not Haswell's" in line and "OPENBLAS_CORETYPE=Haswell" in line
    assert drift_line({k: v for k, v in under.items() if k != "blas"}) is None  # a record from before: no word


def test_numpy_runs_at_most_its_avx2_loops_where_haswell_kernels_run_and_a_run_on_others_says_so():
    import numpy as np

    import sim

    if not sim.BLAS_PINNED:
        return
    assert software()["simd"] == sim.SIMD_CEILING  # conftest imported sim before numpy
    # arccos is one of the loops whose AVX-512 version rounds otherwise: this one is libm's
    assert np.arccos(np.float64(0.8255111545554434)) == math.acos(0.8255111545554434)
    under = {**locked(), "python": locked()["python"] + ".7"}
    line = drift_line({**under, "simd": "X86_V3, X86_V4, AVX512_ICL"})
    assert "numpy runs its X86_V3, X86_V4, AVX512_ICL loops, not only X86_V3" in line
    assert f'NPY_DISABLE_CPU_FEATURES="{sim.SIMD_ABOVE_CEILING}"' in line
    assert drift_line({k: v for k, v in under.items() if k != "simd"}) is None  # a record from before: no word


def _without_pins() -> dict[str, str]:
    """This process's environment less the variables ``sim`` pins (as a shell that never set them)."""
    import os

    import sim

    return {k: v for k, v in os.environ.items() if k not in sim.PINS}


def test_a_process_that_imports_numpy_before_sim_is_told_its_arithmetic_is_not_pinned():
    import subprocess
    import sys

    import sim

    if not sim.PINS:
        pytest.skip("no x86-64 with AVX2: nothing is pinned here")
    said = subprocess.run([sys.executable, "-c", "import numpy, sim"], env=_without_pins(), capture_output=True,
                          text=True).stderr
    assert "RuntimeWarning: numpy was imported before sim" in said and 'OPENBLAS_CORETYPE="Haswell"' in said
    said = subprocess.run([sys.executable, "-c", "import sim, numpy"], env=_without_pins(), capture_output=True,
                          text=True).stderr
    assert "numpy was imported before sim" not in said


@pytest.mark.parametrize("example", sorted(p.name for p in (Path(__file__).parents[2] / "examples").glob("*.py")
                                           if p.name != "__init__.py"))
def test_every_example_pins_the_arithmetic_before_numpy_loads(example):
    """An example's own imports (its main not run) load sim before numpy (sys.modules keeps
    the order of loading): the tables it makes, and its forked workers, compute as the
    README's numbers were computed."""
    import subprocess
    import sys

    path = Path(__file__).parents[2] / "examples" / example
    code = ("import importlib.util, sys; s = importlib.util.spec_from_file_location('example', %r); "
            "s.loader.exec_module(importlib.util.module_from_spec(s)); loaded = list(sys.modules); "
            "print('numpy' not in loaded or 'sim' in loaded and loaded.index('sim') < loaded.index('numpy'))"
            % str(path))
    run = subprocess.run([sys.executable, "-c", code], env=_without_pins(), capture_output=True, text=True)
    assert run.stdout.strip() == "True", run.stderr[-500:]
