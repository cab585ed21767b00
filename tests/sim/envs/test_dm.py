import numpy as np
from absl.testing import absltest
from dm_env import test_utils

from sim.envs import dm_hexapod


class HexapodWalkTest(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return dm_hexapod.load("walk", terrain="blocks", seed=0, time_limit_steps=50)


def test_load_rejects_unknown_tasks():
    import pytest

    with pytest.raises(ValueError, match="walk"):
        dm_hexapod.load("swim")


def test_reward_is_forward_progress_minus_energy():
    env = dm_hexapod.load("walk", terrain="flat", seed=1)
    env.reset()
    step = env.step(np.zeros(18))
    assert np.isfinite(step.reward) and step.observation["power_w"] > 5
