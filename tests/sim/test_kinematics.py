import numpy as np
import pytest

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


def _numpy_forward(g: LegGeometry, q: np.ndarray) -> np.ndarray:
    """``LegGeometry.forward`` as numpy expressions over the six legs (the code the kernel replaced)."""
    q = np.asarray(q, dtype=float).reshape(6, 3)
    a, b = q[:, 1], q[:, 1] + q[:, 2]
    rho = g.coxa_m + g.femur_m * np.cos(a) + g.tibia_m * np.cos(b)
    z = g.femur_m * np.sin(a) + g.tibia_m * np.sin(b)
    yaw = g.mount_yaw_rad + q[:, 0]
    return g.mount_m + np.stack([rho * np.cos(yaw), rho * np.sin(yaw), z], axis=1)


def _numpy_inverse(g: LegGeometry, feet: np.ndarray) -> np.ndarray:
    """``LegGeometry.inverse`` as numpy expressions over the six legs."""
    d = np.asarray(feet, dtype=float) - g.mount_m
    coxa = (np.arctan2(d[:, 1], d[:, 0]) - g.mount_yaw_rad + np.pi) % (2.0 * np.pi) - np.pi
    rho = np.hypot(d[:, 0], d[:, 1]) - g.coxa_m
    z = d[:, 2]
    l2, l3 = g.femur_m, g.tibia_m
    dist2 = np.clip(rho**2 + z**2, (l3 - l2) ** 2 * 1.0001, (l2 + l3) ** 2 * 0.9999)
    knee = -np.arccos(np.clip((dist2 - l2**2 - l3**2) / (2.0 * l2 * l3), -1.0, 1.0))
    femur = np.arctan2(z, rho) - np.arctan2(l3 * np.sin(knee), l2 + l3 * np.cos(knee))
    return np.stack([coxa, femur, knee], axis=1).reshape(18)


def test_the_compiled_kinematics_are_the_numpy_arithmetic_bit_for_bit():
    """On the pinned arithmetic numpy's float64 loops are libm's, as the kernels' are; feet
    within reach, out of it (pulled onto the boundary) and joint angles over +-3 rad."""
    import sim

    if not sim.BLAS_PINNED:
        pytest.skip("numpy's own loops run here (no x86-64 with AVX2): they may round otherwise than libm")
    g = LegGeometry.from_model(Hexapod.from_xml().model)
    rng = np.random.default_rng(3)
    for k in range(3000):
        feet = g.radial_stance(0.14, 0.10) + rng.normal(0.0, 0.02 if k % 2 else 0.2, (6, 3))
        assert np.array_equal(g.inverse(feet), _numpy_inverse(g, feet)), k
        q = rng.uniform(-3.0, 3.0, 18)
        assert np.array_equal(g.forward(q), _numpy_forward(g, q)), k
    assert np.array_equal(g.forward(q.reshape(6, 3)), g.forward(q))
    feet[2, 1] = np.nan  # a bad target stays visible
    assert np.array_equal(g.inverse(feet), _numpy_inverse(g, feet), equal_nan=True)
    assert np.isnan(g.inverse(feet)[6:9]).all() and not np.isnan(np.delete(g.inverse(feet), [6, 7, 8])).any()
