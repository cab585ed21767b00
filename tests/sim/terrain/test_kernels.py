"""numba's cache keys a compiled function on its own file only: a cached kernel that calls
a compiled function of another module runs stale code once that module changes (it did
once). So no cached kernel anywhere in ``sim`` calls a kernel defined elsewhere."""

import importlib
import pkgutil
import types

import numba
from numba.core.registry import CPUDispatcher

import sim
from sim.terrain import kernels
from sim.terrain.kernels import bekker_pa


def _crossings(kernel: CPUDispatcher) -> list[str]:
    """The compiled functions of other modules ``kernel`` names, directly or as a module's
    attribute."""
    home, names = kernel.py_func.__module__, kernel.py_func.__code__.co_names
    space = kernel.py_func.__globals__
    found = [space.get(n) for n in names]
    found += [getattr(m, n, None) for m in found if isinstance(m, types.ModuleType) for n in names]
    return sorted({f"{home}.{kernel.__name__} -> {f.py_func.__module__}.{f.__name__}" for f in found
                   if isinstance(f, CPUDispatcher) and f.py_func.__module__ != home})


def test_no_cached_kernel_calls_a_kernel_of_another_module():
    kernels, crossing = 0, []
    for info in pkgutil.walk_packages(sim.__path__, "sim."):
        module = importlib.import_module(info.name)
        for obj in vars(module).values():
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == module.__name__:
                kernels += 1
                crossing += _crossings(obj)
    assert kernels >= 10 and crossing == []


@numba.njit
def _by_name(x):
    return bekker_pa(1.0, 0.0, 1.0, x, 0.01)


@numba.njit
def _by_attribute(x):
    return kernels.bekker_pa(1.0, 0.0, 1.0, x, 0.01)


def test_the_check_sees_a_call_across_modules_by_name_and_by_attribute():
    assert _crossings(_by_name) == [f"{__name__}._by_name -> sim.terrain.kernels.bekker_pa"]
    assert len(_crossings(_by_attribute)) == 1
