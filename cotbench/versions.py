"""The versions that can move a number, and the lock the published numbers were measured under.

``requirements-lock.txt`` beside this module pins every package exactly. It is made by a
tool, never by hand (the command is in its header)::

    uv pip compile pyproject.toml --all-extras --python-version 3.11 \\
        --python-platform x86_64-manylinux_2_28 --no-emit-package cotbench -o cotbench/requirements-lock.txt

Install through it with ``pip install -e . -c cotbench/requirements-lock.txt``. Without it,
pip takes the newest versions that ``pyproject.toml``'s ranges allow, and the numbers may
then differ from the README's: :func:`drift` names the packages that differ.
"""

from __future__ import annotations

import importlib.metadata
import platform
import re
from functools import cache
from pathlib import Path

from cotbench import __version__

LOCK = Path(__file__).with_name("requirements-lock.txt")
# the distributions whose version can change a walk, a feature or a learner's number
NUMERIC_PACKAGES = ("mujoco", "numpy", "scipy", "scikit-learn", "scikit-image", "opencv-python-headless", "numba",
                    "river", "PyWavelets", "trimesh", "dm-control", "gymnasium")


def _normal(name: str) -> str:
    """A distribution's name as PEP 503 compares it."""
    return re.sub(r"[-_.]+", "-", name).lower()


def installed(name: str) -> str | None:
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


@cache
def blas_core() -> str | None:
    """The kernels every loaded OpenBLAS runs (``sim.BLAS_CORE`` unless numpy was imported
    before ``sim`` or ``cotbench``, or ``OPENBLAS_CORETYPE`` says otherwise); None without
    OpenBLAS."""
    import numpy  # noqa: F401  (loads numpy's BLAS, as every computation here does)
    import threadpoolctl

    cores = sorted({i.get("architecture") or "?" for i in threadpoolctl.threadpool_info()
                    if i.get("internal_api") == "openblas"})
    return ", ".join(cores) if cores else None


@cache
def numpy_simd() -> str | None:
    """numpy's CPU dispatch targets that run on this machine (``sim.SIMD_CEILING`` unless
    numpy was imported before ``sim`` or ``cotbench``, or ``NPY_DISABLE_CPU_FEATURES`` says
    otherwise); None where this numpy does not say."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:
        return None
    return ", ".join(t for t in __cpu_dispatch__ if __cpu_features__.get(t)) or "baseline"


def software() -> dict[str, str | None]:
    """The versions recorded with every episode, dataset, benchmark result and report
    (None: not installed), the BLAS kernels, numpy's SIMD loops, the Python version and the
    platform."""
    return {"cotbench": __version__, **{name: installed(name) for name in NUMERIC_PACKAGES},
            "blas": blas_core(), "simd": numpy_simd(), "python": platform.python_version(),
            "platform": platform.platform()}


@cache
def numeric_versions() -> tuple[tuple[str, str | None], ...]:
    """The installed versions of :data:`NUMERIC_PACKAGES`, the BLAS kernels and numpy's SIMD
    loops (cache keys hold them: another version of a dependency, or other kernels or loops,
    recomputes what it may have moved)."""
    return (*((name, installed(name)) for name in NUMERIC_PACKAGES), ("blas", blas_core()),
            ("simd", numpy_simd()))


@cache
def locked() -> dict[str, str]:
    """The lock's pins of :data:`NUMERIC_PACKAGES` and its Python (major.minor)."""
    text = LOCK.read_text()
    pins = dict(re.findall(r"^([A-Za-z0-9_.-]+)==(\S+)", text, flags=re.M))
    pins = {_normal(k): v for k, v in pins.items()}
    python = re.search(r"--python-version (\S+)", text)
    return {**{name: pins[_normal(name)] for name in NUMERIC_PACKAGES if _normal(name) in pins},
            "python": python.group(1) if python else None, **_locked_blas()}


def _locked_blas() -> dict[str, str]:
    """The BLAS kernels and numpy's SIMD loops the README's numbers were measured with, where
    this machine can run them (an x86-64 with AVX2: ``sim.BLAS_CORE``, ``sim.SIMD_CEILING``)."""
    import sim

    return {"blas": sim.BLAS_CORE, "simd": sim.SIMD_CEILING} if sim.BLAS_PINNED else {}


def drift(versions: dict[str, str | None] | None = None) -> dict[str, tuple[str | None, str]]:
    """``{package: (installed, locked)}`` for every package whose version is not the lock's
    (of ``versions``, a :func:`software` record; the running environment by default)."""
    versions = software() if versions is None else versions
    out = {}
    for name, pin in locked().items():
        have = versions.get(name)
        if name in ("blas", "simd") and name not in versions:  # a record from before they were recorded
            continue
        same = have is not None and (have.startswith(pin + ".") or have == pin) if name == "python" else have == pin
        if not same:
            out[name] = (have, pin)
    return out


def drift_line(versions: dict[str, str | None] | None = None) -> str | None:
    """One line naming what differs from the lock, or None under the lock."""
    moved = drift(versions)
    if not moved:
        return None
    blas, simd = moved.pop("blas", None), moved.pop("simd", None)
    lines = []
    if moved:
        listed = ", ".join(f"{name} {have or 'absent'} (lock {pin})" for name, (have, pin) in moved.items())
        lines.append(f"outside the lock ({LOCK.name}): {listed}; numbers may differ from the README's "
                     f"(install with: pip install -e . -c cotbench/{LOCK.name})")
    if blas:
        lines.append(f"OpenBLAS runs {blas[0] or 'no'} kernels, not {blas[1]}'s: numbers may differ from the "
                     f"README's (import sim or cotbench before numpy, or set OPENBLAS_CORETYPE={blas[1]})")
    if simd:
        import sim

        lines.append(f"numpy runs its {simd[0] or 'unknown'} loops, not only {simd[1]}: numbers may differ from the "
                     f"README's (import sim or cotbench before numpy, or set "
                     f"NPY_DISABLE_CPU_FEATURES=\"{sim.SIMD_ABOVE_CEILING}\")")
    return "; ".join(lines)
