import ast
from pathlib import Path

import numpy as np
import pytest

import sim.gait
from sim.episode import Walk, WalkConfig, walk
from sim.plant import Plant
from sim.robot import Hexapod


@pytest.fixture(scope="module")
def adaptive_flat():
    return walk(WalkConfig(gait="adaptive", distance_m=1.0, seed=0))


def test_adaptive_gait_walks_a_metre_straight(adaptive_flat):
    log = adaptive_flat
    speed = log.distance_m / log.time_s[-1]
    assert log.status == "ok" and log.distance_m >= 1.0
    assert log.lateral_drift_m < 0.1
    assert 0.01 <= speed <= 0.15
    assert log.warnings == {}


def test_tripod_is_faster_than_adaptive(adaptive_flat):
    tripod = walk(WalkConfig(gait="tripod", distance_m=1.0, seed=0))
    assert tripod.status == "ok"
    assert tripod.distance_m / tripod.time_s[-1] > adaptive_flat.distance_m / adaptive_flat.time_s[-1]


def test_adaptive_gait_detects_every_touch_down_on_flat_from_servo_feedback():
    w = Walk(WalkConfig(gait="adaptive", distance_m=0.2))
    w.run()
    assert w.gait.swings >= 6
    assert w.gait.touchdowns == w.gait.swings  # none ran down to the max depth


def test_walking_costs_more_power_than_standing(adaptive_flat):
    robot = Hexapod.from_xml()
    robot.reset_home()
    plant = Plant(robot, np.random.default_rng(0))
    plant.advance(robot.home_joint_angles_rad, 5000)
    standing = plant.power.log.arrays()
    assert np.mean(adaptive_flat.power_w) > np.mean(standing[1] * standing[2])


def test_same_seed_same_arrays_different_seed_differs():
    a = walk(WalkConfig(gait="adaptive", distance_m=0.15, seed=5))
    b = walk(WalkConfig(gait="adaptive", distance_m=0.15, seed=5))
    c = walk(WalkConfig(gait="adaptive", distance_m=0.15, seed=6))
    assert np.array_equal(a.position_m, b.position_m) and np.array_equal(a.current_a, b.current_a)
    assert not np.array_equal(a.current_a[: len(c.current_a)], c.current_a[: len(a.current_a)])
    n = min(len(a.position_m), len(c.position_m))
    assert not np.array_equal(a.position_m[:n], c.position_m[:n])


def test_random_commands_raise_no_mujoco_warnings():
    robot = Hexapod.from_xml()
    robot.reset_home()
    plant = Plant(robot, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    lo, hi = robot.model.jnt_range[1:].T
    for _ in range(100):  # 10 s, a new random goal every 0.1 s
        plant.advance(rng.uniform(lo, hi), 50)
    assert robot.warnings() == {}
    assert np.all(np.isfinite(robot.data.qpos))


# names through which MuJoCo exposes contacts, contact forces or true foot poses
_FORBIDDEN = ("contact", "cfrc", "efc_", "sensordata", "site_xpos", "foot_positions", "xpos")


@pytest.mark.parametrize("module", ["gait", "kinematics", "proprioception"])
def test_gait_never_reads_contacts(module):
    """The gait's modules use no contact names, and only kinematics (which reads the leg
    geometry from the model once) imports mujoco."""
    tree = ast.parse(Path(sim.gait.__file__).with_name(f"{module}.py").read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    names |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    imports = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    imports |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    assert module == "kinematics" or not any("mujoco" in i or "robot" in i or "plant" in i for i in imports)
    used = sorted(n for n in names if any(f in n.lower() for f in _FORBIDDEN))
    assert used == [], f"sim/{module}.py uses {used}"
