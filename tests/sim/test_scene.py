"""The scene factory: arenas without a robot, the robot attached once, named seed streams."""

import mujoco
import numpy as np

from sim.episode import Walk, WalkConfig
from sim.recording import AerialScan
from sim.robot import FOOT_GEOMS
from sim.scene import START_X_M, EpisodeSeeds, robot_scene
from sim.terrain import Course, build_arena


def _bodies(model):
    return [model.body(i).name for i in range(model.nbody)]


def test_the_arena_has_no_robot():
    spec, _, _ = build_arena(Course.single("black_rough", 1.0), 0)
    model = spec.compile()
    assert _bodies(model) == ["world"] and model.nu == 0 and model.nkey == 0


def test_the_robot_is_attached_once_at_its_start():
    scene = robot_scene(Course.single("grass", 1.0), 0)
    model = scene.robot.model
    names = _bodies(model)
    assert names.count("torso") == 1 and model.nu == 18 and model.nkey == 1
    assert [model.geom(n).id for n in FOOT_GEOMS] == list(scene.robot.foot_geom_ids)
    assert scene.robot.torso_position_m[0] == START_X_M and scene.ground is not None


def test_walks_envs_and_aerial_scans_build_through_the_factory():
    import gymnasium as gym

    import sim.envs  # noqa: F401  registers the env

    walk = Walk(WalkConfig(terrain="black", distance_m=0.5))
    assert _bodies(walk.robot.model).count("torso") == 1
    env = gym.make("HexapodTerrain-v0", terrains=("black",))
    env.reset(seed=0)
    task = env.unwrapped.task
    assert task.plant.ground is not None and _bodies(task.robot.model).count("torso") == 1
    env.close()
    aerial = AerialScan(Course.single("black", 0.5), terrain_seed=0, seed=0)
    assert _bodies(aerial.model) == ["world"] and aerial.model.ncam == 1


def test_seed_streams_are_named_independent_and_recorded():
    seeds = EpisodeSeeds.from_seed(7)
    draws = {name: seeds.rng(name).random() for name in ("start", "plant", "terrain", "sensor", "localization")}
    assert len(set(draws.values())) == 5
    assert EpisodeSeeds.from_seed(7).rng("plant").random() == draws["plant"]
    shared = EpisodeSeeds.from_seed(8, terrain_seed=3)
    assert shared.rng("terrain").random() == np.random.default_rng(np.random.SeedSequence(3)).random()
    handler = mujoco.get_mju_user_warning()  # None, or dm_control's once it is imported
    record = Walk(WalkConfig(distance_m=0.2, seed=7)).terrain_record["episode_seeds"]
    assert record["plant"] == {"entropy": "7", "spawn_key": [1]}
    assert mujoco.get_mju_user_warning() is handler  # the factory restored MuJoCo's warning handler
