"""Terrain difficulty, the curriculum's promote/demote rule, and the scene pool."""

import gymnasium as gym
import numpy as np
import pytest

import sim  # noqa: F401  registers the env
from sim.envs.curriculum import TerrainCurriculum


def test_curriculum_promotes_after_a_good_episode_and_demotes_after_a_bad_one():
    env = TerrainCurriculum(gym.make("HexapodTerrain-v0", terrains=("blocks",), action_type="gait",
                                     segment_length_m=0.2, scene_pool_size=1), start_level=5,
                            expected_speed_m_s=0.1)
    obs, info = env.reset(seed=0)
    assert info["difficulty_level"] == 5 and info["difficulty"] == pytest.approx(5 / 9)
    walk = np.array([0.0, 0.0, -0.5], np.float32)  # the tripod at mid stride, a short period
    for _ in range(150):
        *_, info = env.step(walk)
    assert info["episode_distance_m"] > 0.1  # past half the 0.2 m segment
    _, info = env.reset()
    assert info["difficulty_level"] == 6 and env.unwrapped.task.difficulty == pytest.approx(6 / 9)
    creep = np.array([-1.0, -1.0, 1.0], np.float32)  # the shortest stride, lowest lift, slowest period
    for _ in range(100):
        *_, info = env.step(creep)
    assert info["episode_distance_m"] < 0.5 * 0.1 * 2.0  # under half of 2 s at 0.1 m/s
    _, info = env.reset()
    assert info["difficulty_level"] == 5


def test_pooled_resets_are_seeded_and_reuse_their_scenes():
    def make():
        return gym.make("HexapodTerrain-v0", terrains=("flat", "blocks"), scene_pool_size=2, difficulty=0.5)

    env, other = make(), make()
    a, info_a = env.reset(seed=3)
    record, robot = env.unwrapped.task.terrain_record, env.unwrapped.task.robot
    env.step(env.action_space.sample())
    b, info_b = env.reset(seed=3)
    assert np.array_equal(a, b) and info_a == info_b and env.unwrapped.task.robot is robot
    c, _ = other.reset(seed=3)  # a fresh pool: the same scene from the same seed
    assert np.array_equal(a, c) and other.unwrapped.task.terrain_record == record
    env.close()
    other.close()


def test_difficulty_out_of_range_is_refused():
    with pytest.raises(ValueError, match=r"difficulty must be a finite number in \[0, 1\]"):
        gym.make("HexapodTerrain-v0", difficulty=1.5)
