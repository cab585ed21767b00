import numpy as np

from sim.gait import Stance
from sim.kinematics import JOINT_NAMES, LegGeometry
from sim.robot import Hexapod


def test_inverse_then_forward_returns_the_feet():
    geometry = LegGeometry.from_model(Hexapod.from_xml().model)
    rng = np.random.default_rng(0)
    feet = geometry.radial_stance(0.14, 0.10) + rng.uniform(-0.03, 0.03, (6, 3))
    assert np.allclose(geometry.forward(geometry.inverse(feet)), feet, atol=1e-9)


def test_forward_kinematics_matches_mujoco():
    robot = Hexapod.from_xml()
    geometry = LegGeometry.from_model(robot.model)
    robot.reset_home()
    robot.joint_angles_rad[:] += np.random.default_rng(1).uniform(-0.3, 0.3, len(JOINT_NAMES))
    robot.data.qpos[:7] = [0, 0, 0.112, 1, 0, 0, 0]
    import mujoco

    mujoco.mj_forward(robot.model, robot.data)
    body = robot.foot_positions_m() - robot.torso_position_m
    assert np.allclose(geometry.forward(robot.joint_angles_rad), body, atol=1e-9)


def test_home_keyframe_is_the_gait_stance():
    robot = Hexapod.from_xml()
    geometry = LegGeometry.from_model(robot.model)
    s = Stance()
    expected = geometry.inverse(geometry.radial_stance(s.radius_m, s.height_m))
    assert np.allclose(robot.home_joint_angles_rad, expected, atol=1e-4)


def test_robot_mass_and_camera_height():
    robot = Hexapod.from_xml()
    robot.reset_home()
    assert abs(robot.mass_kg - 2.8) < 0.05
    assert abs(robot.data.cam("rgbd").xpos[2] - 0.17) < 0.01
