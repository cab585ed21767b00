import numpy as np
import pytest

from sim.plant import Plant
from sim.power import Battery, Electronics, PowerSystem
from sim.robot import Hexapod


def test_sensor_samples_at_62_hz():
    power = PowerSystem(np.random.default_rng(0))
    dt = 0.002
    for k in range(1, 5001):
        power.step(k * dt, dt, 1.0)
    t, _, _ = power.log.arrays()
    assert np.mean(np.diff(t)) == pytest.approx(1 / 62.0, rel=0.01)


def test_battery_sags_under_load():
    power = PowerSystem(np.random.default_rng(0))
    power.step(0.002, 0.002, 0.0)
    idle = power.bus_voltage_v
    power.step(0.004, 0.002, 10.0)
    assert idle - power.bus_voltage_v == pytest.approx(10.0 * Battery().internal_resistance_ohm, rel=1e-3)
    assert 11.1 < Battery().open_circuit_v(Battery().initial_soc) <= 12.6


def test_standing_draws_more_than_the_electronics():
    robot = Hexapod.from_xml()
    robot.reset_home()
    plant = Plant(robot, np.random.default_rng(0))
    plant.advance(robot.home_joint_angles_rad, 1500)  # 3 s
    t, v, i = plant.power.log.arrays()
    standing_w = float(np.mean(v[t > 1.0] * i[t > 1.0]))
    assert standing_w > Electronics().battery_power_w + 18 * 0.05 * 11.0  # + standby, servos hold


def test_sensor_noise_is_seeded():
    def log(seed):
        power = PowerSystem(np.random.default_rng(seed))
        for k in range(1, 500):
            power.step(k * 0.002, 0.002, 1.0)
        return power.log.arrays()[2]

    assert np.array_equal(log(3), log(3))
    assert not np.array_equal(log(3), log(4))
