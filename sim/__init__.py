"""Everything physical: the hexapod, its AX-12A servos and power, gaits, terrain, sensors.

Importing it sets three environment defaults that must be in place before mujoco and numpy
are first imported (``cotbench`` imports this package first for the same reason); set
either variable yourself to override it.
"""

import os
import platform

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
if BLAS_PINNED:
    os.environ.setdefault("OPENBLAS_CORETYPE", BLAS_CORE)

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


if BLAS_PINNED and _numpy_names_targets_by_level():
    os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", SIMD_ABOVE_CEILING)
