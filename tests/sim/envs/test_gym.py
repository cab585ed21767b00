import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim.envs  # noqa: F401  registers the env
from sim.energy import TERMS


@pytest.mark.parametrize("kwargs", [{}, {"action_type": "gait"}, {"depth_observation": True}, {"height_scan": True},
                                    {"sheet_observation": True}])
def test_passes_gymnasiums_env_checker(kwargs):
    env = gym.make("HexapodTerrain-v0", **kwargs)
    check_env(env.unwrapped, skip_render_check=True)  # the "human" mode needs a display
    env.close()


@pytest.mark.parametrize("mode, shape", [("rgb_array", (120, 160, 3)), ("depth_array", (120, 160))])
def test_render_modes_have_the_documented_shapes(mode, shape):
    env = gym.make("HexapodTerrain-v0", render_mode=mode, terrains=("blocks",))
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == shape
    if mode == "depth_array":
        assert 0.1 < np.median(frame) < 5.0  # metres to the ground ahead
    else:
        assert frame.dtype == np.uint8 and frame.std() > 5
    env.close()


def test_reset_with_a_seed_is_reproducible_and_seeds_differ():
    env = gym.make("HexapodTerrain-v0")
    a, info_a = env.reset(seed=7)
    record_a = env.unwrapped.task.terrain_record
    b, info_b = env.reset(seed=7)
    assert np.array_equal(a, b) and info_a == info_b and record_a == env.unwrapped.task.terrain_record
    c, _ = env.reset(seed=8)
    assert not np.array_equal(a, c) or env.unwrapped.task.terrain_record != record_a
    env.close()


def test_info_holds_every_reward_term():
    env = gym.make("HexapodTerrain-v0", terrains=("flat",))
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.zeros(18, np.float32))
    assert reward == pytest.approx(info["reward_forward"] + info["reward_energy"] + info["reward_healthy"])
    assert info["power_w"] > 5 and np.isfinite(info["cot"]) and "x_velocity" in info
    env.close()


def test_the_last_info_carries_the_episodes_energy_and_cot():
    env = gym.wrappers.RecordEpisodeStatistics(gym.make("HexapodTerrain-v0", terrains=("flat",), action_type="gait",
                                                        max_episode_steps=150))
    env.reset(seed=0)
    truncated, powers = False, []
    while not truncated:
        _, _, _, truncated, info = env.step(np.array([0.0, 0.0, -0.5], np.float32))
        powers.append(info["power_w"])
    budget = sum(info[f"energy_{term}_j"] for term in TERMS)
    assert info["episode"]["l"] == 150 and info["episode_energy_j"] == pytest.approx(budget)
    # the steps' power is their mean from the same integral: it sums to the episode's energy
    assert sum(powers) * env.unwrapped.task.control_dt_s == pytest.approx(info["episode_energy_j"], rel=1e-9)
    assert info["episode_distance_m"] > 0.02  # the tripod walked
    weight_n = env.unwrapped.task.robot.mass_kg * 9.81
    assert info["episode_cot"] == pytest.approx(info["episode_energy_j"] / (weight_n * info["episode_distance_m"]))
    env.close()


def test_height_scan_sees_the_blocks_ahead():
    env = gym.make("HexapodTerrain-v0", terrains=("blocks",), height_scan=True, segment_length_m=1.0)
    obs, _ = env.reset(seed=0)
    scan = obs["height_scan"]
    assert scan.shape == (11, 11)
    assert np.ptp(scan[:, 5]) < 0.005  # on the flat start pad
    env.unwrapped.task.robot.reset_home(xy_m=(0.5, 0.0))
    obs, *_ = env.step(np.zeros(18, np.float32))
    assert np.ptp(obs["height_scan"]) > 0.02  # over blocks of several heights
    env.close()


def test_async_vector_env_steps():
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("HexapodTerrain-v0", terrains=("flat", "blocks"))] * 2)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (2, 47)
    for _ in range(100):
        obs, reward, term, trunc, info = envs.step(envs.action_space.sample())
    assert np.isfinite(obs).all() and reward.shape == (2,)
    envs.close()


def test_tripod_through_the_gait_action_walks_a_metre_on_flat():
    env = gym.make("HexapodTerrain-v0", terrains=("flat",), action_type="gait", max_episode_steps=2000)
    env.reset(seed=0)
    x0 = env.unwrapped.task.robot.torso_position_m[0]
    for _ in range(600):  # 12 s
        _, _, terminated, truncated, info = env.step(np.array([0.5, 0.0, -0.5], np.float32))
        assert not terminated
    assert info["x_position"] - x0 >= 1.0
    env.close()


@pytest.mark.parametrize("action", [None, "go", [0.0] * 17, [float("nan")] + [0.0] * 17, [float("inf")] * 18])
def test_a_bad_action_is_refused_and_the_episode_stays_finite(action):
    env = gym.make("HexapodTerrain-v0", terrains=("flat",))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="18 finite numbers"):
        env.step(action)
    _, reward, *_ , info = env.step(np.zeros(18))
    assert np.isfinite(reward) and np.isfinite(info["power_w"]) and np.isfinite(info["episode_energy_j"])


@pytest.mark.parametrize("kwargs, word", [
    (dict(frame_skip=-1), "frame_skip"), (dict(frame_skip=0), "frame_skip"), (dict(frame_skip=2.5), "frame_skip"),
    (dict(max_tilt_deg=float("nan")), "max_tilt_deg"), (dict(camera_width=0), "camera_width"),
    (dict(terrains="flat"), "tuple"), (dict(segment_length_m=float("inf")), "segment_length_m"),
    (dict(terrain_probs=(float("nan"),)), "terrain_probs"), (dict(energy_cost_weight=float("nan")), "energy_cost"),
    (dict(scene_pool_size=-2), "scene_pool_size"), (dict(depth_max_m=0), "depth_max_m"),
    (dict(difficulty=True), "difficulty"), (dict(difficulty="0.5"), "difficulty"),
])
def test_bad_constructor_arguments_are_one_line_value_errors(kwargs, word):
    with pytest.raises(ValueError, match=word):
        gym.make("HexapodTerrain-v0", **{"terrains": ("flat",), **kwargs})


def test_an_episode_ends_where_the_robot_leaves_its_terrain():
    env = gym.make("HexapodTerrain-v0", terrains=("blocks",), action_type="gait")
    env.reset(seed=0)
    for step in range(1000):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 1.0, -1.0], np.float32))
        if terminated or truncated:
            break
    assert truncated and info["truncation"] == "off_terrain" and step < 999
    assert 3.0 <= info["x_position"] <= 3.05 and info["terrain"] == "blocks"  # the segment's end, not the floor
    env.close()


@pytest.mark.parametrize("kwargs, word", [
    (dict(levels=2.5), "integer levels"), (dict(start_level=0.5), "integer levels"),
    (dict(promote_fraction=-1), "promote_fraction"), (dict(demote_fraction=float("nan")), "demote_fraction"),
])
def test_a_bad_curriculum_is_refused_at_construction(kwargs, word):
    from sim.envs.curriculum import TerrainCurriculum

    with pytest.raises(ValueError, match=word):
        TerrainCurriculum(gym.make("HexapodTerrain-v0", terrains=("flat",)), **kwargs)


def test_the_state_reads_by_name():
    env = gym.make("HexapodTerrain-v0", terrains=("flat",))
    obs, _ = env.reset(seed=0)
    slices, task = env.unwrapped.state_slices, env.unwrapped.task
    assert sum(s.stop - s.start for s in slices.values()) == obs.shape[0] == 47
    joints = task.plant.servos.quantise(task.robot.joint_angles_rad)
    np.testing.assert_array_equal(obs[slices["joint_positions_rad"]], joints)
    assert abs(np.linalg.norm(obs[slices["imu_quat_wxyz"]]) - 1.0) < 1e-9
    obs, *_ = env.step(env.action_space.sample())
    assert obs[slices["battery_power_w"]][0] == task.sensed_power_w > 0
    env.close()


def test_the_sheet_under_the_torso_is_observed():
    """On the fabric the observation holds the loose sheet's displacement under the torso
    and any sheet's largest (both moving as the robot walks); on flat it is zero."""
    env = gym.make("HexapodTerrain-v0", terrains=("black",), segment_length_m=1.0, action_type="gait",
                   sheet_observation=True)
    obs, _ = env.reset(seed=1)
    env.unwrapped.task.robot.data.qpos[0] = 0.3  # the torso over the sheet
    seen = [env.step(np.zeros(env.action_space.shape, np.float32))[0]["sheet"] for _ in range(60)]
    ground = env.unwrapped.task.plant.ground
    sheet = ground.sheets[0]
    x, y = env.unwrapped.task.robot.torso_position_m[:2]
    assert np.array_equal(seen[-1][:2], sheet.displacement_at(x, y)) and seen[-1][2] == sheet.largest_m()
    assert max(s[2] for s in seen) > 0.0 and all(abs(s[:2]).max() <= s[2] for s in seen)
    env.close()
    flat = gym.make("HexapodTerrain-v0", terrains=("flat",), sheet_observation=True)
    obs, _ = flat.reset(seed=0)
    assert np.array_equal(obs["sheet"], np.zeros(3))
    flat.close()
