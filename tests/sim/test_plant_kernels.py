"""The compiled plant step is the numpy arithmetic it replaced, bit for bit."""

import numpy as np
import pytest

import sim
from sim.plant_kernels import haswell_dot
from sim.servo import AX12A, ServoBank


@pytest.mark.skipif(not sim.BLAS_PINNED or np.__config__.CONFIG["Build Dependencies"]["blas"]["name"]
                    != "scipy-openblas", reason="np.dot runs OpenBLAS's Haswell kernel only where it is pinned")
@pytest.mark.parametrize("n", [0, 1, 5, 15, 16, 17, 18, 31, 32, 33, 50, 64])
def test_haswell_dot_is_numpys_dot(n):
    rng = np.random.default_rng(n)
    for k in range(300):
        x, y = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3), rng.standard_normal(n)
        if k % 3 == 0:
            x[rng.random(n) < 0.5] = -0.0  # signed zeros among the products
        got, want = haswell_dot(x, y), np.dot(x, y)
        assert got == want, (n, k)  # +-0 compare equal: a zero sum adds as either


def _numpy_step(bank: ServoBank, goal, angle, speed, supply_v):
    """``ServoBank.step`` as numpy expressions (the code the kernel replaced)."""
    p = bank.params
    q = p.resolution_rad
    margin = p.compliance_margin_units * q
    inv_slope = 1.0 / (p.compliance_slope_units * q)
    error = goal - np.rint(angle * (1.0 / q)) * q
    size = np.abs(error)
    magnitude = np.minimum(1.0, size * inv_slope + (p.punch - margin * inv_slope))
    duty = np.copysign(magnitude * (size > margin), error)
    current = duty * (supply_v * (1.0 / bank.resistance_ohm)) - speed * (p.back_emf_v_s_rad / bank.resistance_ohm)
    return duty, current, p.torque_constant_nm_a * current


def test_servo_step_is_the_numpy_expressions():
    rng = np.random.default_rng(0)
    bank = ServoBank(18, AX12A(), 0.03, np.random.default_rng(1))
    for _ in range(200):
        goal = bank.quantise(rng.uniform(-1.5, 1.5, 18))
        angle = goal + rng.normal(0.0, 0.02, 18) * (rng.random(18) < 0.7)
        speed, supply = rng.normal(0.0, 3.0, 18), rng.uniform(10.5, 12.6)
        duty, current, torque = _numpy_step(bank, goal, angle, speed, supply)
        got = bank.step(goal, angle, speed, supply)
        assert np.array_equal(got, torque) and np.array_equal(bank.duty, duty)
        assert np.array_equal(np.signbit(bank.duty), np.signbit(duty))
        assert np.array_equal(bank.motor_current_a, current)


def test_quantise_is_numpys_round_of_the_clip_signed_zeros_and_nans_included():
    bank = ServoBank(18, AX12A(), 0.03, np.random.default_rng(1))
    half, q = bank.params.half_range_rad, bank.params.resolution_rad
    specials = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, half, -half, 2 * half, -2 * half, 1e-300, -1e-300])
    rng = np.random.default_rng(2)
    for k in range(2000):
        x = rng.uniform(-1.5 * half, 1.5 * half, 18)
        if k % 2:
            x[rng.integers(0, 18, 6)] = rng.choice(specials, 6)
        if k % 5 == 0:
            x = np.round(x / q * 2.0) / 2.0 * q  # ties between two register values
        want, got = np.round(np.clip(x, -half, half) * (1.0 / q)) * q, bank.quantise(x)
        assert np.array_equal(got, want, equal_nan=True) and np.array_equal(np.signbit(got), np.signbit(want)), k
    assert bank.quantise(x.reshape(6, 3)).shape == (6, 3)
