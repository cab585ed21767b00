"""The terrain catalogue: one object per type, stored label ids, plug-in terrains from
outside the tree in walks, the gym environment and the dm_control suite."""

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import sim.envs  # noqa: F401  registers HexapodTerrain-v0
from sim.envs import suite
from sim.terrain import TERRAIN_TYPES, Course, terrain_type
from sim.terrain.catalogue import BUILTIN
from sim.terrain.layout import label_map

PLUGIN = Path(__file__).resolve().parents[3] / "examples" / "plugin"
GRAVEL = "cotbench_example_plugin.gravel:GRAVEL"


@pytest.fixture()
def example_package():
    sys.path.insert(0, str(PLUGIN))
    yield
    sys.path.remove(str(PLUGIN))


def test_the_builtin_terrains_keep_their_label_ids_and_the_tracks_order():
    """Stored, never a list position: changing one relabels every dataset made before."""
    assert {t.name: t.label for t in BUILTIN} == {"flat": 0, "grass": 1, "black": 2, "blocks": 3, "grass_rough": 4,
                                                  "black_rough": 5}
    assert TERRAIN_TYPES == ("flat", "grass", "black", "blocks", "grass_rough", "black_rough")
    assert all(terrain_type(t.name) is t and t.description and t.colour.startswith("#") for t in BUILTIN)


def test_a_plugin_terrain_takes_its_own_label_in_the_map(example_package):
    labels, georef = label_map(Course.single(GRAVEL, 1.0))
    assert set(np.unique(labels).tolist()) == {0, 64}  # the start pad's flat and the gravel
    assert georef["classes"]["64"] == GRAVEL and georef["classes"]["0"] == "flat"


def test_a_plugin_terrain_runs_in_the_gym_env_and_the_suite(example_package):
    env = gym.make("HexapodTerrain-v0", terrains=(GRAVEL, "flat"), max_episode_steps=20)
    obs, info = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(env.action_space.sample())
    assert np.isfinite(obs).all()
    env.close()
    walk = suite.load("walk", terrain=GRAVEL, random=0)
    step = walk.reset()
    assert all(np.isfinite(v).all() for v in step.observation.values())


@pytest.mark.parametrize("ref, says", [("gravel", "unknown terrain"), ("no_such_pkg.mod:X", "cannot import"),
                                       (3, "unknown terrain"), (["flat"], "unknown terrain")])
def test_a_terrain_that_names_nothing_is_one_line(ref, says):
    with pytest.raises(ValueError, match=says):
        terrain_type(ref)
