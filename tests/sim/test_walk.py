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


def _drive(gait, base_xy, ticks):
    """Run the adaptive gait on synthetic feedback: every foot reported 2 cm above its
    target (so each lowering touches down at once), the base at ``base_xy(tick)``."""
    from sim.proprioception import Proprioception

    legs = []
    for k in range(ticks):
        feet = gait.feet_m.copy()
        feet[:, 2] += 0.02
        obs = Proprioception(time_s=0.02 * k, joint_angles_rad=gait.geometry.inverse(feet), servo_load=np.zeros(18),
                             imu_quat_wxyz=np.array([1.0, 0, 0, 0]), imu_gyro_rad_s=np.zeros(3),
                             base_xy_m=np.asarray(base_xy(k), dtype=float), base_yaw_rad=0.0)
        gait.step(obs, 0.02)
        legs.append(gait.swing_leg)
    return legs


def test_slip_reflex_replaces_the_foot_once_when_the_body_move_carries_nothing():
    from sim.gait import AdaptiveGait
    from sim.kinematics import LegGeometry

    geometry = LegGeometry.from_model(Hexapod.from_xml().model)
    slipping = AdaptiveGait(geometry)
    legs = _drive(slipping, lambda k: (0.0, 0.0), 120)  # the torso never advances
    # every foot is re-placed once, then the next leg swings
    assert slipping.replacements >= 1 and 2 * slipping.replacements in (slipping.swings, slipping.swings + 1)
    assert len(set(legs)) >= 2
    gripping = AdaptiveGait(geometry)
    _drive(gripping, lambda k: (0.0015 * k, 0.0), 120)  # the torso advances 15 mm per body move
    assert gripping.replacements == 0 and gripping.swings >= 2


FLAT_MAP = '[patch_map]\ncell_m = 1.0\nrows = [["flat", "flat"], ["flat", "flat"], ["flat", "flat"]]\n'


def test_a_path_walk_reaches_every_waypoint_within_5_cm(tmp_path):
    (tmp_path / "flat.toml").write_text(FLAT_MAP)
    path = ((-0.3, 0.0), (0.5, 0.0), (0.5, 0.6), (1.2, 0.9))  # a left turn of 90 degrees, then one of 67
    log = walk(WalkConfig(course=str(tmp_path / "flat.toml"), path=path, distance_m=None, seed=0))
    assert log.status == "ok" and log.distance_m == pytest.approx(0.8 + 0.6 + np.hypot(0.7, 0.3))
    xy = log.position_m[:, :2]
    for waypoint in path:
        assert np.hypot(*(xy - waypoint).T).min() < 0.05, waypoint


@pytest.mark.parametrize("config, word", [
    (dict(path=((0.0, 0.0),)), "two or more"),
    (dict(path=((0.0, 0.0), (0.0, 0.0))), "repeats"),
    (dict(path=((0.0, 0.0), (1.0, float("nan")))), "finite"),
    (dict(path=((0.0, 0.0), (1.0, 0.0)), gait="tripod"), "adaptive"),
    (dict(path=((0.0, 0.0), (1.0, 0.0)), distance_m=1.0), "not both"),
])
def test_bad_paths_are_refused(config, word):
    with pytest.raises(ValueError, match=word):
        WalkConfig(**{"distance_m": None, **config})


def test_a_path_off_the_terrain_is_refused():
    with pytest.raises(ValueError, match="outside"):
        Walk(WalkConfig(path=((-0.3, 0.0), (1.0, 2.0)), distance_m=None))


def test_a_walk_that_leaves_the_terrain_ends_off_terrain_not_ok():
    log = walk(WalkConfig(path=((-0.6, 0.4), (-0.2, 0.4)), distance_m=None, seed=0))  # along the wall
    assert log.status == "off_terrain" and np.abs(log.position_m[:, 1]).max() < 0.41  # stopped at the wall


@pytest.mark.parametrize("path, word", [
    (tuple((0.1 * k, 0.0) for k in range(1200)), "waypoints"),
    (((0.0, 0.0), (60.0, 0.0), (0.0, 0.0)), "at most 100 m"),
])
def test_an_unbounded_path_is_refused(path, word):
    with pytest.raises(ValueError, match=word):
        WalkConfig(path=path, distance_m=None)


def test_elevator_reflex_fires_on_a_foot_stalled_over_the_ground_while_the_body_slides_back():
    """At a fabric -> blocks boundary: the swing foot meets a block face and stays put over
    the ground while the stance feet slide and push the body back. In the torso frame the
    foot still moves (the old rule's stall never showed); over the ground it has stopped."""
    from sim.gait import AdaptiveGait, _Phase
    from sim.kinematics import LegGeometry
    from sim.proprioception import Proprioception

    geometry = LegGeometry.from_model(Hexapod.from_xml().model)
    gait = AdaptiveGait(geometry)
    p, dt, slide_m_s = gait.params, 0.02, 0.03  # the body slides back faster than a stalled foot moves
    leg, base_x, held, torso_speeds = gait.swing_leg, 0.0, None, []
    for k in range(100):
        feet = gait.feet_m.copy()
        if gait._phase is _Phase.TRANSFER and gait._reflex_m == 0.0:
            base_x -= slide_m_s * dt
            if held is None:  # the face stops the foot where it is now, over the ground
                held = feet[leg, :2] + [base_x, 0.0]
            before = gait._last_xy.copy()
            feet[leg, :2] = held - [base_x, 0.0]
            torso_speeds.append(np.linalg.norm(feet[leg, :2] - before) / dt)
        obs = Proprioception(time_s=dt * k, joint_angles_rad=geometry.inverse(feet), servo_load=np.zeros(18),
                             imu_quat_wxyz=np.array([1.0, 0, 0, 0]), imu_gyro_rad_s=np.zeros(3),
                             base_xy_m=np.array([base_x, 0.0]), base_yaw_rad=0.0)
        gait.step(obs, dt)
        if gait._reflex_m > 0.0:
            break
    assert gait._reflex_m == p.reflex_lift_m and gait.swing_leg == leg  # it fired once, on the swing leg
    assert min(torso_speeds[1:]) > p.stalled_speed_m_s  # the torso-frame rule saw a moving foot throughout
