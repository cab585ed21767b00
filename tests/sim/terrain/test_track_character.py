"""The thesis track's character comes out of the physics (nothing sets a CoT per terrain).

Eighteen 3 m walks and five across a fabric-blocks boundary, so opt in: ``-m long``
asserts what the deformable ground gives (turf costs what PVC costs, the blocks more;
CI checks that every 1 m walk of its reproduce dataset finishes, ``test_benchmark``, and
that soft ground takes energy, ``test_ground``); the thesis' ordering, on the statistic each of its sentences names
(the black the costliest flat setup on the peaks, black_rough the costliest of the six
on the peaks and the median), is checked by ``-m thesis_targets``: the fabric's grip is
calibrated to it (the README's terrain table has the intervals over ten seeds).
"""

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

SEEDS = (0, 1, 2)


def _walk(job):
    from cotbench.cli.summary import walk_summary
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


@pytest.mark.long
def test_the_robot_finishes_3_m_of_every_terrain(track):
    assert all(r["status"] == "ok" for runs in track.values() for r in runs)


@pytest.mark.long
def test_turf_costs_what_pvc_costs_and_rough_ground_costs_more(track):
    cot = {t: _median(track, t) for t in track}
    assert abs(cot["grass"] / cot["flat"] - 1) <= 0.10  # compliant blades: the stance legs do not lock
    assert abs(cot["grass_rough"] / cot["flat"] - 1) <= 0.15  # the turf carries the robot over the blocks
    assert cot["blocks"] > cot["flat"] and cot["black_rough"] > cot["flat"]  # rough ground costs more
    iqr = {t: _median(track, t, "cot_iqr") for t in track}
    assert iqr["blocks"] > iqr["flat"] and iqr["blocks"] > iqr["grass"]


@pytest.mark.long
def test_soft_ground_leaves_prints_and_takes_energy(track):
    for terrain in ("grass", "black", "grass_rough", "black_rough"):
        for r in track[terrain]:
            assert r["footing"]["sinkage_per_stance_mm"] > 0.5 and r["energy_budget"]["ground_j"] > 0
    sink = {t: _median_footing(track, t) for t in ("grass", "black")}
    assert sink["black"] > sink["grass"]  # fabric is not firm enough to support the robot; turf is
    assert all(r["energy_budget"]["ground_j"] == 0 for r in track["flat"] + track["blocks"])


def _median_footing(track, terrain):
    return float(np.median([r["footing"]["sinkage_per_stance_mm"] for r in track[terrain]]))


@pytest.mark.thesis_targets
def test_fabric_costs_most_as_on_the_thesis_track(track):
    """The thesis (5.3.1), on the statistic each sentence names: "the black, and black rough
    datasets are the most costly with the high-cost peaks, which makes the black the most
    costly flat setup" (peaks); "the black rough dataset is the most costly terrain in
    total, with the highest CoT peaks and the highest non-peak areas" (peaks, median)."""
    peaks = {t: _median(track, t, "cot_p90") for t in track}
    level = {t: _median(track, t) for t in track}
    assert peaks["black"] == max(peaks[t] for t in ("flat", "grass", "black"))
    assert peaks["black_rough"] == max(peaks.values()) and level["black_rough"] == max(level.values())


BOUNDARY_COURSE = """[course]
width_m = 0.8
end_strip_m = 0.0
[[course.segment]]
terrain = "black"
length_m = 1.0
[[course.segment]]
terrain = "blocks"
length_m = 1.0
[[course.segment]]
terrain = "black"
length_m = 1.0
"""


def _course_walk(job):
    from cotbench.cli.summary import walk_summary
    from sim.episode import WalkConfig, walk

    course, seed = job
    return walk_summary(walk(WalkConfig(course=course, distance_m=None, seed=seed)))


@pytest.mark.long
def test_no_walk_sticks_where_fabric_meets_blocks(tmp_path):
    """Fabric straight onto blocks and back (no flat strip between): where the stance feet
    slide on the sheet, the swing foot held by a block face is seen stalled over the ground,
    and the elevator reflex lifts it over."""
    course = tmp_path / "fabric-blocks-fabric.toml"
    course.write_text(BOUNDARY_COURSE)
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        runs = list(pool.map(_course_walk, [(str(course), seed) for seed in range(5)]))
    assert [r["status"] for r in runs] == ["ok"] * 5
