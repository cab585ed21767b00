"""Everything physical: the hexapod, its AX-12A servos and power, gaits, terrain, sensors.

Importing it sets three environment defaults that must be in place before mujoco and numpy
are first imported (``cotbench`` imports this package first for the same reason); set
either variable yourself to override it.
"""

import os
import platform
import sys
import warnings

# Headless rendering by default (Mesa llvmpipe on CPU, the GPU where there is one).
os.environ.setdefault("MUJOCO_GL", "egl")

# OpenBLAS (numpy's and scipy's) picks its kernels by the CPU it loads on, and kernels sum
# in different orders: on one machine SkylakeX's (AVX-512) and Haswell's (AVX2) matrix
# products differ in their last bits, and a walk's contacts grow that into another walk
# (the golden 0.15 m walk: 439.85 J against 439.69 J). So every x86-64 machine with AVX2
# runs Haswell's kernels, and the same seed gives the same walk on any of them.
BLAS_CORE = "Haswell"


def _has_avx2() -> bool:
    try:
        with open("/proc/cpuinfo") as f:
            return any(line.startswith("flags") and " avx2" in line and " fma" in line for line in f)
    except OSError:
        return False


BLAS_PINNED = platform.machine() == "x86_64" and _has_avx2()  # where Haswell's kernels run

# numpy picks its float64 loops by the CPU too: on an AVX-512 machine its exp, log, tan,
# arcsin, arccos, arctan, arctan2 and power run vectorised versions whose results differ in
# the last bit from the AVX2 loops' for 0.4-9 % of inputs (arccos 9 %, exp 4.6 %), and a walk
# grows that into another walk (the quick recipe's replicate 1: every cell of its table
# moved). So wherever Haswell's kernels run, numpy runs at most its AVX2 loops (X86_V3), by
# turning off its dispatch targets above them (numpy 2.4's names; an earlier numpy is
# outside the lock, and ``cotbench.versions`` says which loops ran).
SIMD_CEILING = "X86_V3"
SIMD_ABOVE_CEILING = "X86_V4 AVX512_ICL AVX512_SPR"


def _numpy_names_targets_by_level() -> bool:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return tuple(int(p) for p in version("numpy").split(".")[:2]) >= (2, 4)
    except (PackageNotFoundError, ValueError):
        return False


# the environment defaults that pin the arithmetic here (none where Haswell's kernels cannot run)
PINS = {"OPENBLAS_CORETYPE": BLAS_CORE} if BLAS_PINNED else {}
if BLAS_PINNED and _numpy_names_targets_by_level():
    PINS["NPY_DISABLE_CPU_FEATURES"] = SIMD_ABOVE_CEILING
# numpy loaded before this module could pin its arithmetic (a script importing numpy or
# gymnasium first): this process, and every worker it forks, computes with the machine's own
_LOADED_TOO_EARLY = "numpy" in sys.modules and any(name not in os.environ for name in PINS)
for _name, _value in PINS.items():
    os.environ.setdefault(_name, _value)
if _LOADED_TOO_EARLY:
    warnings.warn("numpy was imported before sim: its BLAS kernels and SIMD loops are this machine's, not the "
                  "pinned ones, so numbers may differ from the README's (import sim or cotbench first, or set "
                  + " ".join(f'{k}="{v}"' for k, v in PINS.items()) + ")", RuntimeWarning, stacklevel=2)
