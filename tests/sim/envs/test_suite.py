"""The dm_control suite domain: dm_env's conformance mixin for every task, and what the
named accessors and rewards mean."""

import functools

import numpy as np
import pytest
from absl.testing import absltest, parameterized
from dm_env import test_utils

from sim.envs import suite


class SuiteTaskTest(test_utils.EnvironmentTestMixin, parameterized.TestCase):
    TASK = "walk"

    def make_object_under_test(self):
        return suite.load(self.TASK, terrain="black_rough", random=0, height_scan=True, sheet=True,
                          environment_kwargs={"time_limit": 1.0})


class WalkEfficientTest(SuiteTaskTest):
    TASK = "walk_efficient"


def test_suite_lists_both_tasks_and_rejects_unknown_ones():
    assert set(suite.SUITE) == {"walk", "walk_efficient"}
    assert set(suite.SUITE.tagged("benchmarking")) == set(suite.SUITE)
    with pytest.raises(ValueError, match="walk_efficient"):
        suite.load("swim")


def test_named_observations_and_physics_accessors():
    env = suite.load("walk", terrain="flat", random=1, height_scan=True)
    step = env.reset()
    assert list(step.observation) == ["joint_angles", "servo_loads", "imu_orientation", "imu_gyro",
                                      "torso_velocity", "battery_power", "height_scan"]
    scan = step.observation["height_scan"]
    assert scan.shape == (11, 11) and np.allclose(scan, -env.physics.robot.torso_position_m[2], atol=2e-3)  # flat pad
    home = env.physics.robot.home_joint_angles_rad
    energy, steps = env.physics.energy(), []
    for _ in range(25):  # half a second holding the home stance
        step = env.step(home)
        steps.append(env.physics.step_power())
    physics = env.physics
    dt = env.control_timestep()
    assert sum(steps) * dt == pytest.approx(physics.energy() - energy, rel=1e-9)  # the steps' mean power
    assert physics.torso_upright() > 0.99 and physics.battery_power() > 5.0
    assert physics.energy() > 0 and abs(physics.distance()) < 0.01
    assert step.reward < 0.2  # standing still earns (almost) nothing


def test_seeded_environments_repeat_bit_for_bit():
    def rollout():
        env = suite.load("walk_efficient", terrain="grass", random=3)
        env.reset()
        rng = np.random.default_rng(0)
        spec = env.action_spec()
        rewards = [env.step(rng.uniform(spec.minimum, spec.maximum)).reward for _ in range(20)]
        return np.array(rewards), env.physics.data.qpos.copy()

    (r1, q1), (r2, q2) = rollout(), rollout()
    assert np.array_equal(r1, r2) and np.array_equal(q1, q2)


def test_the_viewer_runs_the_loader():
    """What ``viewer.launch(loader)`` does with a loader, short of opening a window: it
    calls it and lets its runtime start an episode and simulate frames of it."""
    from dm_control.viewer import runtime

    loader = functools.partial(suite.load, "walk", terrain="flat", random=0)
    rt = runtime.Runtime(environment=loader())
    rt.tick(0.1, paused=False)
    assert rt.state == runtime.State.RUNNING and rt.get_time() >= 0.1


if __name__ == "__main__":
    absltest.main()


def test_the_suite_ends_an_episode_off_its_terrain_without_a_failure():
    env = suite.load("walk", terrain="flat", random=0)
    env.reset()
    physics = env.physics
    assert env.task.get_termination(physics) is None
    physics.robot.reset_home(xy_m=(3.2, 0.0))  # past the segment's end
    assert physics.off_terrain() and env.task.get_termination(physics) == 1.0


@pytest.mark.parametrize("length", [300, 1e4, 0.0, "3"])
def test_an_unbounded_segment_is_refused(length):
    with pytest.raises(ValueError, match="segment_length_m"):
        suite.load("walk", segment_length_m=length)


def test_a_scene_pool_keeps_at_most_its_bound_and_rebuilds_alike(monkeypatch):
    from sim import limits
    from sim.scene import ScenePool

    monkeypatch.setattr(limits, "SCENE_POOL_SCENES", 2)
    pool = ScenePool(1, 1.0)
    first = pool.scene("blocks", 0.0, 0).record
    for difficulty in (0.5, 1.0):
        pool.scene("blocks", difficulty, 0)
    assert len(pool._scenes) == 2 and ("blocks", 0.0, 0) not in pool._scenes
    assert pool.scene("blocks", 0.0, 0).record == first  # rebuilt from its own seed


@pytest.mark.parametrize("task, kwargs, word", [
    ("walk", dict(speed_m_s=-0.01), "speed_m_s"), ("walk", dict(joint_noise_rad=-0.1), "joint_noise_rad"),
    ("walk_efficient", dict(cot=float("nan")), "cot"), ("walk_efficient", dict(cot=-50.0), "cot"),
])
def test_bad_task_arguments_are_refused_at_construction(task, kwargs, word):
    with pytest.raises(ValueError, match=word):
        suite.load(task, **kwargs)


def test_any_non_negative_integer_seed_loads_as_gymnasium_takes_it():
    from sim.envs.suite import random_state

    assert random_state(7).randint(2**31) == np.random.RandomState(7).randint(2**31)  # dm_control's own below 2**32
    draws = {random_state(seed).randint(2**31) for seed in (2**32, 2**32 + 1, 2**64 + 5)}
    assert len(draws) == 3 and random_state(2**40).randint(2**31) == random_state(2**40).randint(2**31)
    with pytest.raises(ValueError, match="non-negative integer"):
        random_state(-1)
    env = suite.load("walk", terrain="flat", random=2**40)
    assert env.reset().observation


def test_the_physics_before_the_first_reset_says_so():
    env = suite.load("walk", terrain="flat", random=0)
    with pytest.raises(RuntimeError, match="reset the environment first"):
        env.physics.battery_power()
    env.reset()
    assert env.physics.battery_power() >= 0.0
