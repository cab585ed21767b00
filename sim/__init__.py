"""Everything physical: the hexapod, its AX-12A servos and power, gaits, terrain, sensors.

Importing it sets two environment defaults that must be in place before mujoco and numpy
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
