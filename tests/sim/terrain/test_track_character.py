"""The thesis track's character comes out of the physics (nothing sets a CoT per terrain)."""

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

SEEDS = (0, 1, 2)


def _walk(job):
    from cotbench.summary import walk_summary
    from sim.episode import WalkConfig, walk

    terrain, seed = job
    return walk_summary(walk(WalkConfig(terrain=terrain, distance_m=3.0, seed=seed)))


@pytest.fixture(scope="module")
def track():
    from sim.terrain import TERRAIN_TYPES

    jobs = [(t, s) for t in TERRAIN_TYPES for s in SEEDS]
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        runs = list(pool.map(_walk, jobs))
    return {t: [r for r in runs if r["terrain"] == t] for t in TERRAIN_TYPES}


def _median(track, terrain, key="cot_median"):
    return float(np.median([r[key] for r in track[terrain]]))


@pytest.mark.slow
def test_the_robot_finishes_3_m_of_every_terrain(track):
    statuses = [r["status"] for runs in track.values() for r in runs]
    assert statuses.count("ok") / len(statuses) >= 0.9


@pytest.mark.slow
def test_cot_ordering_follows_the_thesis_track(track):
    cot = {t: _median(track, t) for t in track}
    assert cot["black_rough"] == max(cot.values())
    assert cot["black"] > cot["flat"]
    assert cot["grass_rough"] < cot["black_rough"]
    assert abs(cot["flat"] - cot["grass"]) <= 0.25 * min(cot["flat"], cot["grass"])
    assert _median(track, "blocks", "cot_iqr") > _median(track, "flat", "cot_iqr")
