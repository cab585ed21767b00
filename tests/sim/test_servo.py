import mujoco
import numpy as np
import pytest

from sim.robot import Hexapod
from sim.servo import AX12A, ServoBank

SUPPLY_V = 12.0


def test_stall_torque_and_current_match_datasheet():
    servos = ServoBank(1)
    torque = servos.step(np.array([1.0]), np.zeros(1), np.zeros(1), SUPPLY_V)
    assert torque[0] == pytest.approx(1.5, rel=0.05)
    assert servos.motor_current_a[0] == pytest.approx(1.5, rel=0.05)


def _single_servo_no_load_speed_rpm() -> float:
    """A free output shaft with the hexapod joints' armature and friction, full duty at 12 V."""
    joint = Hexapod.from_xml().model.joint("lf_coxa")
    xml = f"""<mujoco><option timestep="0.002" gravity="0 0 0"/><worldbody><body>
      <joint name="shaft" type="hinge" axis="0 0 1" armature="{joint.armature[0]}"
             frictionloss="{joint.frictionloss[0]}"/>
      <geom type="cylinder" size="0.01 0.005" mass="0.001"/></body></worldbody>
      <actuator><motor joint="shaft"/></actuator></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    servos = ServoBank(1)
    ahead = servos.quantise(np.array([1.0]))
    for _ in range(2000):  # 4 s, many mechanical time constants
        # goal always 1 rad ahead of the shaft (endless-turn mode): full duty
        data.ctrl[:] = servos.step(ahead, np.zeros(1), data.qvel[:1], SUPPLY_V)
        mujoco.mj_step(model, data)
    return float(data.qvel[0]) * 60.0 / (2.0 * np.pi)


def test_unloaded_speed_matches_datasheet():
    assert _single_servo_no_load_speed_rpm() == pytest.approx(59.0, rel=0.05)


def test_torque_falls_with_speed_through_back_emf():
    servos = ServoBank(1)
    slow = servos.step(np.array([1.0]), np.zeros(1), np.array([0.0]), SUPPLY_V)[0]
    fast = servos.step(np.array([1.0]), np.zeros(1), np.array([3.0]), SUPPLY_V)[0]
    assert fast == pytest.approx(slow * (1.0 - 3.0 / (SUPPLY_V / AX12A().back_emf_v_s_rad)), rel=1e-6)


def test_position_feedback_is_quantised_and_margin_gives_no_output():
    p = AX12A()
    servos = ServoBank(1)
    assert np.deg2rad(0.29) == pytest.approx(p.resolution_rad, rel=0.02)
    readings = servos.quantise(np.linspace(0.0, 0.1, 1000))
    assert np.allclose(np.diff(np.unique(readings)), p.resolution_rad)
    inside = servos.step(np.array([p.resolution_rad]), np.zeros(1), np.zeros(1), SUPPLY_V)
    assert inside[0] == 0.0 and servos.load[0] == 0.0


def test_holding_a_load_costs_i2r_power():
    servos = ServoBank(1)
    servos.step(servos.quantise(np.array([0.05])), np.zeros(1), np.zeros(1), SUPPLY_V)
    i = servos.motor_current_a[0]
    extra = servos.supply_current_a[0] - AX12A().standby_current_a
    assert i > 0 and extra * SUPPLY_V == pytest.approx(i**2 * AX12A().resistance_ohm, rel=1e-9)


def test_resistance_spread_needs_rng_and_is_seeded():
    with pytest.raises(ValueError):
        ServoBank(18, resistance_spread=0.03)
    a = ServoBank(18, resistance_spread=0.03, rng=np.random.default_rng(1)).resistance_ohm
    b = ServoBank(18, resistance_spread=0.03, rng=np.random.default_rng(1)).resistance_ohm
    assert np.array_equal(a, b) and a.std() > 0


def test_joint_ranges_lie_inside_the_servo_range():
    model = Hexapod.from_xml().model
    assert np.all(np.abs(model.jnt_range[1:]) <= AX12A().half_range_rad)
