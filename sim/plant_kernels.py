"""The compiled per-step arithmetic of the servo bank (``sim.servo``) and the energy budget
(``sim.energy``), in one module (numba's cache keys a compiled function on its own file
only, as in ``sim.terrain.kernels``).

Each kernel does, operation for operation, what the numpy expressions it replaced did, so
a walk is the same bit for bit; it only leaves out numpy's per-call overhead (about 10 us
of a 2 ms physics step, a third of a walk's time). The sums of products are summed in the
order of OpenBLAS's Haswell ``ddot`` kernel, the ``np.dot`` that the golden numbers were
made with (``sim.BLAS_CORE``); so they no longer depend on the BLAS a machine loads.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

# columns of ServoBank's constants row
SERVO_INV_QUANTUM, SERVO_QUANTUM, SERVO_SLOPE_GAIN, SERVO_SLOPE_OFFSET, SERVO_MARGIN, SERVO_K_T = range(6)


@intrinsic
def _fma(typingctx, a, b, c):
    """a * b + c rounded once (the FMA instruction OpenBLAS's kernel accumulates with)."""
    def codegen(context, builder, signature, args):
        f64 = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [f64], ir.FunctionType(f64, [f64, f64, f64]))
        return builder.call(fn, args)
    return types.float64(types.float64, types.float64, types.float64), codegen


@numba.njit(cache=True)
def haswell_dot(x: np.ndarray, y: np.ndarray) -> float:
    """``np.dot(x, y)`` of two contiguous float64 vectors, exactly as OpenBLAS's Haswell
    kernel sums it: blocks of 16 products in 16 lanes (FMA after the first block), the
    lanes added pairwise (halves, then accumulators), then the rest one by one."""
    n = x.shape[0]
    blocks = n & -16
    dot = 0.0
    if blocks:
        lanes = np.empty(16)
        for j in range(16):
            lanes[j] = x[j] * y[j] + 0.0  # fma(x, y, +0): a -0 product is +0
        for i in range(16, blocks, 16):
            for j in range(16):
                lanes[j] = _fma(x[i + j], y[i + j], lanes[j])
        low = (lanes[0] + lanes[2]) + (lanes[4] + lanes[6])
        high = (lanes[1] + lanes[3]) + (lanes[5] + lanes[7])
        low2 = (lanes[8] + lanes[10]) + (lanes[12] + lanes[14])
        high2 = (lanes[9] + lanes[11]) + (lanes[13] + lanes[15])
        dot = (low + low2) + (high + high2)
    for i in range(blocks, n):
        dot += y[i] * x[i]
    return dot


@numba.njit(cache=True)
def servo_step(goal_rad, angle_rad, speed_rad_s, supply_v, constants, inv_r, emf_over_r, duty, motor_current_a,
               torque_nm) -> None:
    """One control period of the bank (``ServoBank.step``): writes ``duty``,
    ``motor_current_a`` (A) and ``torque_nm`` (N m), each (n,)."""
    inv_q, quantum = constants[SERVO_INV_QUANTUM], constants[SERVO_QUANTUM]
    gain, offset, margin = constants[SERVO_SLOPE_GAIN], constants[SERVO_SLOPE_OFFSET], constants[SERVO_MARGIN]
    k_t = constants[SERVO_K_T]
    for i in range(goal_rad.shape[0]):
        error = goal_rad[i] - np.rint(angle_rad[i] * inv_q) * quantum
        size = abs(error)
        magnitude = np.minimum(1.0, size * gain + offset)
        duty[i] = np.copysign(magnitude * (1.0 if size > margin else 0.0), error)
        motor_current_a[i] = duty[i] * (supply_v * inv_r[i]) - speed_rad_s[i] * emf_over_r[i]
        torque_nm[i] = k_t * motor_current_a[i]


@numba.njit(cache=True)
def holding_power_w(speed_rad_s, motor_current_a, resistance_ohm, holding_speed_rad_s, scratch) -> float:
    """Copper loss of the servos turning slower than ``holding_speed_rad_s``, W."""
    for i in range(speed_rad_s.shape[0]):
        still = 1.0 if abs(speed_rad_s[i]) < holding_speed_rad_s else 0.0
        scratch[i] = still * motor_current_a[i] * motor_current_a[i]
    return haswell_dot(scratch, resistance_ohm)


@numba.njit(cache=True)
def quantise(angle_rad, half_range_rad, inv_quantum, quantum):
    """``np.round(np.clip(angle_rad, -half, half) * inv_quantum) * quantum`` (numpy's clip:
    a NaN stays, a bound is taken only where the angle is strictly beyond it)."""
    out = np.empty(angle_rad.shape[0])
    for i in range(angle_rad.shape[0]):
        a = angle_rad[i]
        if a < -half_range_rad:
            a = -half_range_rad
        elif a > half_range_rad:
            a = half_range_rad
        out[i] = np.rint(a * inv_quantum) * quantum
    return out
