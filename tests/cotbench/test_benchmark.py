import json
import subprocess
import sys

import numpy as np
import pytest

from cotbench.experiments import scenarios
from cotbench.experiments.learners import Learner
from cotbench.experiments.reproduce import reproduce
from cotbench.experiments.scenarios import plan, run_protocol
from cotbench.perception.storage import FeatureStore
from sim.terrain import TERRAIN_TYPES

# the merge gates (10 mm) need about this resolution: coarser clouds are all "outliers"
CI_RECIPE = """[dataset]
name = "ci"
seed = 2
[recording]
rate_hz = 0.5
width_px = 320
height_px = 240
""" + "".join(f'[[walk]]\nterrain = "{t}"\ndistance_m = 1.0\nrepeats = 2\n[[aerial]]\nterrain = "{t}"\n'
              for t in ("flat", "grass", "black", "blocks", "grass_rough", "black_rough"))


pytestmark = pytest.mark.slow  # one end-to-end reproduce (about 3 minutes on 2 cores) serves every test here


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    root = tmp_path_factory.mktemp("reproduce")
    recipe = root / "ci.toml"
    recipe.write_text(CI_RECIPE)
    report = reproduce(root / "out", quick=True, workers=2, progress=False, recipe=recipe)
    return root / "out", report


class Spy:
    """A learner that checks it is always asked to predict a pair before learning it."""

    def __init__(self):
        self.learned: list[float] = []
        self.asked = 0

    def predict(self, X):
        self.asked += 1
        assert len(self.learned) == self.asked  # it has learned exactly the pairs before this one
        return np.zeros(len(X))

    def partial_fit(self, X, y):
        self.learned.extend(y.tolist())
        return self


def test_incremental_learners_predict_each_pair_before_learning_it():
    spy = Spy()
    y = np.arange(50.0)
    pred, _ = run_protocol(Learner("spy", lambda: spy), np.zeros((50, 2)), y, np.arange(50) < 25)
    assert spy.asked == 49 and spy.learned == y.tolist() and np.isnan(pred[0])


def test_batch_learners_learn_only_the_learning_part():
    X = np.linspace(0, 1, 100)[:, None]
    y = np.where(np.arange(100) < 50, 10.0, 90.0)  # the inference part is unlike anything learned
    pred, _ = run_protocol("tree", X, y, np.arange(100) < 50)
    assert np.allclose(pred[50:], 10.0)


@pytest.mark.parametrize("learner", ["igmn", "hoeffding", "svr", "tree", "mean"])
def test_streams_that_learn_alike_learn_once_and_predict_what_each_alone_predicts(learner):
    rng = np.random.default_rng(3)
    X_learn, y_learn = rng.normal(size=(120, 3)), 40.0 + 10.0 * rng.normal(size=120)
    inferences = [(rng.normal(size=(n, 3)), 40.0 + 10.0 * rng.normal(size=n)) for n in (60, 45, 1)]
    shared = scenarios.run_protocols(learner, X_learn, y_learn, inferences, seed=2)
    for (X, y), (pred, _) in zip(inferences, shared):
        alone, _ = run_protocol(learner, np.vstack([X_learn, X]), np.concatenate([y_learn, y]),
                                np.arange(len(y_learn) + len(y)) < len(y_learn), seed=2)
        assert np.array_equal(pred, alone, equal_nan=True)


def test_the_protocol_refuses_learning_pairs_after_inference_pairs():
    with pytest.raises(ValueError, match="learning pairs must come first"):
        run_protocol("mean", np.zeros((6, 1)), np.arange(6.0), np.array([True, True, False, True, False, False]))


def test_predictions_csv_encodes_every_field_as_the_csv_module_does(tmp_path):
    import csv

    from cotbench.experiments.benchmark import _write_results
    from cotbench.perception.pairs import Pairs

    n = 4
    stream = Pairs({"f": np.zeros((n, 1))}, np.array([1.0, 2.5, 3.25, 4.0]), np.arange(n, dtype=float),
                   np.zeros((n, 2)), np.zeros((n, 3)), np.array(["flat", 'odd, "named"', "flat", "x\ty"]))
    learn, parts = np.arange(n) < 2, np.array([0, 0, 1, 1])
    cells = [{"learner": 'pkg.mod:Model(a=1, b="two")', "feature": "Lab-M Shape", "prediction": [np.nan, 1.5, -0.0, 7.0],
              "mean_abs_error": 1.0}]
    p = scenarios.Plan("walk-to-walk", (), ())
    _write_results(tmp_path, "walk-to-walk", p, cells, stream, learn, parts)
    with open(tmp_path / "predictions.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[1][:6] == ['pkg.mod:Model(a=1, b="two")', "Lab-M Shape", "0", "0", "learn", "flat"]
    assert [r[5] for r in rows[1:]] == ["flat", 'odd, "named"', "flat", "x\ty"]
    assert [r[-1] for r in rows[1:]] == ["", "1.5000", "-0.0000", "7.0000"]
    assert (tmp_path / "predictions.csv").read_bytes().count(b"\r\n") == n + 1


def test_storage_pairs_only_within_0_2_m_and_keeps_its_capacity():
    store = FeatureStore(dim=1, capacity=100, rng=np.random.default_rng(0))
    rng = np.random.default_rng(1)
    points = np.column_stack([rng.uniform(0, 2, 60), rng.uniform(-0.5, 0.5, 60), np.zeros(60)])
    store.add(points, np.arange(60.0)[:, None], seen_s=0.0)
    here = np.array([1.0, 0.0, 0.0])
    batch = store.pair(here)
    paired = batch.values[:, 0].astype(int)
    distance = np.linalg.norm(points[:, :2] - here[:2], axis=1)
    assert np.all(distance[paired] <= 0.2) and len(paired) == int((distance <= 0.2).sum()) > 0
    assert len(store.pair(here).values) == 0  # paired once, then gone
    assert len(store) == 60 - len(paired)
    store.add(np.zeros((500, 3)), np.zeros((500, 1)), seen_s=1.0)
    assert len(store) == 100


def test_pairs_of_all_features_stay_aligned_when_the_store_prunes(reproduced):
    from cotbench.perception.pairs import walk_pairs

    out, _ = reproduced
    pairs = walk_pairs(out / "dataset" / "walk-blocks-0", ["Lab-M", "Shape", "Lab-M Ori"], capacity=200)
    assert len(pairs) > 0
    assert all(len(v) == len(pairs) for v in pairs.X.values())
    assert np.array_equal(pairs.X["Lab-M Ori"][:, :3], pairs.X["Lab-M"])  # the same descriptors, row by row


def test_exploration_learns_on_four_terrains_and_tests_on_three(reproduced):
    out, _ = reproduced
    p = plan(out / "dataset", "exploration-walk")
    assert [x.terrain for x in p.learn] == ["flat", "grass", "black", "blocks"]
    assert [x.terrain for x in p.infer] == ["grass_rough", "black_rough", "flat"]
    assert p.infer[-1].walk != p.learn[0].walk  # the second flat walk
    meta = json.loads((out / "exploration-walk" / "scenario.json").read_text())
    assert [x["terrain"] for x in meta["learn"]] == ["flat", "grass", "black", "blocks"]


def test_the_robot_finishes_its_metre_of_every_terrain(reproduced):
    out, _ = reproduced
    index = json.loads((out / "dataset" / "dataset.json").read_text())
    walks = [json.loads((out / "dataset" / e / "meta.json").read_text())
             for e in index["episodes"] if e.startswith("walk")]
    assert sorted({m["terrain"] for m in walks}) == sorted(TERRAIN_TYPES) and len(walks) == 12
    assert [m["name"] for m in walks if m["status"] != "ok"] == []


def test_reproduce_quick_writes_every_table_and_figure(reproduced):
    out, report = reproduced
    text = report.read_text()
    for scenario in scenarios.SCENARIOS:
        assert f"## {scenario}" in text
        assert (out / scenario / "results.csv").exists() and (out / scenario / "heatmap.png").exists()
        rows = (out / scenario / "results.csv").read_text().splitlines()
        assert len(rows) > 10 and "igmn" in text.lower()
        header = rows[0].split(",")
        for row in (dict(zip(header, r.split(","))) for r in rows[1:]):  # tree learners say how far they split
            assert (row["leaves"] != "") == (row["learner"] in ("hoeffding", "tree"))
    assert "cotbench reproduce" in text and "**" in text  # commands, best rows marked


def test_report_rebuilds_from_saved_results(reproduced):
    out, report = reproduced
    report.unlink()
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "report", str(out)], capture_output=True, text=True)
    assert proc.returncode == 0 and report.exists()


def test_interrupted_benchmark_reuses_finished_cells(reproduced):
    out, _ = reproduced
    from cotbench.experiments.benchmark import run_benchmark

    cells = sorted((out / "walk-to-walk" / "cells").glob("*.json"))
    stamps = {c.name: c.stat().st_mtime_ns for c in cells}
    cells[0].unlink()  # as if killed before this cell finished
    run_benchmark(out / "dataset", "walk-to-walk", out / "walk-to-walk", progress=False, cache=out / "cache",
                  feature_names=("Lab-M", "RGB-M", "Lab-M Ori", "RGB-M Shape", "Shape", "Lab-S"),
                  seed=2)  # reproduce's: the recipe's dataset seed
    again = {c.name: c.stat().st_mtime_ns for c in (out / "walk-to-walk" / "cells").glob("*.json")}
    assert again.keys() == stamps.keys()
    assert all(again[n] == stamps[n] for n in stamps if n != cells[0].name)


@pytest.mark.parametrize("args, word", [
    (["--scenario", "walk-to-mars"], "scenario"),
    (["--scenario", "walk-to-walk", "--learners", "perceptron"], "learner"),
    (["--scenario", "walk-to-walk", "--features", "Lab-X"], "feature"),
    (["--scenario", "walk-to-flight", "--features", "Wave"], "images"),
])
def test_bad_benchmark_requests_fail_with_one_line(reproduced, tmp_path, args, word):
    out, _ = reproduced
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "benchmark", str(out / "dataset"), *args,
                           "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and word in proc.stderr


def test_missing_or_damaged_data_fails_with_one_line(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    for dataset in (empty, tmp_path / "nowhere"):
        proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "benchmark", str(dataset), "--scenario",
                               "walk-to-walk", "--out", str(tmp_path / "r")], capture_output=True, text=True)
        assert proc.returncode == 2 and "dataset.json" in proc.stderr and "Traceback" not in proc.stderr


def test_scenario_without_aerial_scans_is_refused(tmp_path, reproduced):
    import shutil

    out, _ = reproduced
    walks_only = tmp_path / "walks"
    shutil.copytree(out / "dataset", walks_only)
    index = json.loads((walks_only / "dataset.json").read_text())
    index["episodes"] = [e for e in index["episodes"] if e.startswith("walk")]
    (walks_only / "dataset.json").write_text(json.dumps(index))
    with pytest.raises(Exception, match="aerial scan"):
        plan(walks_only, "walk-to-flight")


@pytest.mark.long  # CI: test_replicates' Dask run of the same grids, test_plugins' of plug-ins
def test_a_dask_cluster_gives_the_local_results(reproduced, tmp_path):
    distributed = pytest.importorskip("distributed")
    from cotbench.experiments.benchmark import run_benchmark

    out, _ = reproduced
    grid = {"learners": ("igmn", "hoeffding"), "feature_names": ("Lab-M", "RGB-M Shape"),
            "progress": False, "cache": out / "cache"}
    run_benchmark(out / "dataset", "walk-to-walk", tmp_path / "local", workers=2, **grid)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        run_benchmark(out / "dataset", "walk-to-walk", tmp_path / "dask", scheduler=c.scheduler_address, **grid)

    def results(folder):  # every column but the wall time
        rows = (folder / "results.csv").read_text().splitlines()
        return [",".join(r.split(",")[:-1]) for r in rows]

    assert results(tmp_path / "dask") == results(tmp_path / "local")
    assert (tmp_path / "dask" / "predictions.csv").read_bytes() == (tmp_path / "local" / "predictions.csv").read_bytes()


def test_the_same_grid_in_another_order_writes_the_same_files(reproduced, tmp_path):
    from cotbench.experiments.benchmark import run_benchmark

    out, _ = reproduced
    for name, order in (("ab", 1), ("ba", -1)):
        run_benchmark(out / "dataset", "walk-to-walk", tmp_path / name, learners=("mean", "tree")[::order],
                      feature_names=("Lab-M", "RGB-M Shape")[::order], workers=1, progress=False, cache=out / "cache")
    assert _results(tmp_path / "ab") == _results(tmp_path / "ba")
    assert (tmp_path / "ab" / "predictions.csv").read_bytes() == (tmp_path / "ba" / "predictions.csv").read_bytes()


def test_a_scenario_alone_gives_what_it_gave_learning_alongside_another(reproduced, tmp_path):
    """reproduce learns walk-to-flight's cells once with walk-to-walk's (the same walk
    scans); alone, walk-to-flight learns its own and predicts the same, bit for bit."""
    from cotbench.experiments.benchmark import run_benchmark

    out, _ = reproduced
    grid = {"learners": ("igmn", "svr"), "feature_names": ("Lab-M", "Shape")}
    seed = json.loads((out / "run.json").read_text())["seed"]
    run_benchmark(out / "dataset", "walk-to-flight", tmp_path, **grid, seed=seed, workers=2, progress=False,
                  cache=out / "cache")
    for learner in grid["learners"]:
        for feature in grid["feature_names"]:
            cell = f"cells/{learner}__{feature}.json"
            alone, together = (json.loads((folder / cell).read_text()) for folder in (tmp_path, out / "walk-to-flight"))
            assert alone["key"] == together["key"]
            assert np.array_equal(alone["prediction"], together["prediction"], equal_nan=True)


def _results(folder):  # every column but the wall time
    return [",".join(r.split(",")[:-1]) for r in (folder / "results.csv").read_text().splitlines()]


SMALL = {"learners": ("igmn", "mean"), "feature_names": ("Lab-M", "RGB-M Shape"), "progress": False, "workers": 2}


@pytest.mark.stress  # half a minute; the cache keys' seed is also covered by the interrupted-benchmark test
def test_a_rerun_with_another_seed_gives_what_a_fresh_folder_gives(reproduced, tmp_path):
    import shutil

    from cotbench.experiments.benchmark import run_benchmark

    out, _ = reproduced
    reused = tmp_path / "reused"
    shutil.copytree(out / "exploration-walk", reused)  # the seed-0 run's cells, full grid
    run_benchmark(out / "dataset", "exploration-walk", reused, seed=5, cache=out / "cache", **SMALL)
    run_benchmark(out / "dataset", "exploration-walk", tmp_path / "fresh", seed=5, cache=out / "cache", **SMALL)
    assert _results(reused) == _results(tmp_path / "fresh")
    assert (reused / "predictions.csv").read_bytes() == (tmp_path / "fresh" / "predictions.csv").read_bytes()
    assert len(list((reused / "cells").glob("*.json"))) == 4 and not list(reused.glob("best_svr.png"))


def test_frames_pair_by_timestamp_and_shuffled_lists_are_refused(reproduced, tmp_path):
    """Depth stamped 5 ms after its colour frame (as in TUM's own recordings) pairs by
    timestamp and changes nothing; a shuffled frame list is refused as validate refuses it."""
    import shutil

    from cotbench.experiments.benchmark import run_benchmark
    from cotbench.data.dataset import DatasetError, validate

    out, _ = reproduced
    data = tmp_path / "dataset"
    shutil.copytree(out / "dataset", data)
    depth = data / "walk-blocks-1" / "depth.txt"
    lines = depth.read_text().splitlines()
    depth.write_text("\n".join(line if line.startswith("#") else f"{float(line.split()[0]) + 0.005:.6f} "
                               f"{line.split()[1]}" for line in lines) + "\n")
    run_benchmark(data, "walk-to-walk", tmp_path / "offset", cache=out / "cache", **SMALL)
    run_benchmark(out / "dataset", "walk-to-walk", tmp_path / "ordered", cache=out / "cache", **SMALL)
    assert _results(tmp_path / "offset") == _results(tmp_path / "ordered")
    rgb = data / "walk-blocks-1" / "rgb.txt"
    header, rows = [], []
    for line in rgb.read_text().splitlines():
        (header if line.startswith("#") else rows).append(line)
    rgb.write_text("\n".join(header + rows[::-1]) + "\n")
    problem = next(p for p in validate(data) if "rgb.txt" in p)
    with pytest.raises(DatasetError, match="out of order"):
        run_benchmark(data, "walk-to-walk", tmp_path / "shuffled", cache=out / "cache", **SMALL)
    assert "out of order" in problem


def test_an_episode_stripped_of_its_data_is_refused_not_reused(reproduced, tmp_path):
    import shutil

    out, _ = reproduced
    damaged = tmp_path / "dataset"
    shutil.copytree(out / "dataset", damaged)
    for name in ("rgb", "depth"):
        shutil.rmtree(damaged / "walk-grass-1" / name)
    (damaged / "walk-grass-1" / "power.csv").unlink()
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "benchmark", str(damaged), "--scenario",
                           "walk-to-walk", "--learners", "mean", "--features", "Lab-M", "--out", str(tmp_path / "r")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "walk-grass-1" in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def _one_walk_per_terrain(dataset, into):
    """A copy of ``dataset`` that lists only each terrain's first walk and scan."""
    import shutil

    shutil.copytree(dataset, into)
    index = json.loads((into / "dataset.json").read_text())
    index["episodes"] = [e for e in index["episodes"] if not e.endswith("-1")]
    (into / "dataset.json").write_text(json.dumps(index))
    return into


def test_one_walk_per_terrain_is_refused_unless_in_sample(reproduced, tmp_path):

    out, _ = reproduced
    single = _one_walk_per_terrain(out / "dataset", tmp_path / "single")
    for scenario in ("walk-to-walk", "walk-to-flight", "exploration-walk"):
        with pytest.raises(Exception, match="same walk"):
            plan(single, scenario)
    assert plan(single, "walk-to-walk", in_sample=True).in_sample
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "benchmark", str(single), "--scenario",
                           "walk-to-walk", "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert proc.returncode == 2 and "--in-sample" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.long  # CI: test_replicates' killed benchmark, test_generate's killed generation
def test_a_killed_benchmark_takes_its_workers_and_the_rerun_matches_a_clean_run(reproduced, tmp_path):
    import os
    import signal
    import time

    from tests.cotbench.test_generate import _alive, _children

    out, _ = reproduced
    cmd = [sys.executable, "-m", "cotbench.cli", "benchmark", str(out / "dataset"), "--scenario", "exploration-walk",
           "--learners", "igmn", "mean", "--features", "Lab-M", "--workers", "2", "--seed", "2",  # reproduce's seed
           "--out", str(tmp_path / "killed")]
    proc = subprocess.Popen(cmd, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    cache = tmp_path / "killed" / "cache"
    while time.time() < deadline and not (cache.is_dir() and any(cache.iterdir())):
        time.sleep(0.1)  # the first part is done, the others under way
    workers = _children(proc.pid)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(10)
    assert workers and not [w for w in workers if _alive(w)], "a worker outlived the run"
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    def cells(folder):  # (learner, feature) -> its row, wall time aside
        return {tuple(row.split(",")[:2]): row for row in _results(folder)[1:]}

    killed, clean = cells(tmp_path / "killed"), cells(out / "exploration-walk")  # the reproduce run: clean, seed 2
    assert len(killed) == 2 and killed == {cell: clean[cell] for cell in killed}


@pytest.mark.stress
def test_twenty_parallel_benchmarks_on_one_walk_per_terrain_never_race(reproduced, tmp_path):
    """Opt in: ``pytest -m stress``. One walk per terrain, in-sample: the learning and the
    inference part are the same part, computed by two workers at once."""

    out, _ = reproduced
    single = _one_walk_per_terrain(out / "dataset", tmp_path / "single")
    for k in range(20):
        proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "benchmark", str(single), "--scenario",
                               "walk-to-walk", "--in-sample", "--learners", "mean", "--features", "Lab-M",
                               "--workers", "2", "--out", str(tmp_path / f"r{k}")], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr


def test_the_progress_bar_names_the_task_it_waits_on(capsys):
    """A part or cell that hangs leaves the bar at its name (issue 34: the display names what
    runs); the task runner is read to its end (left suspended, it stops its pool when
    collected: the shared pool of pairs and cells)."""
    from cotbench.experiments.benchmark import _awaited

    said, ended = [], []

    def result(k):
        def wait():
            said.append(capsys.readouterr().err)  # the bar before this wait
            return k
        return wait

    def runner():
        try:
            yield result(0)
            yield result(1)
            ended.append("to its end")
        except GeneratorExit:
            ended.append("closed early")
            raise

    assert list(_awaited(runner(), ["walk-a", "walk-b"], str.upper, "pairs", True)) == [0, 1]
    assert ended == ["to its end"]
    assert "waiting on WALK-A since" in said[0] and "waiting on WALK-B since" in said[1]
    assert "WALK-B" not in said[0]


def test_the_pair_cache_key_covers_every_module_the_pair_modules_import():
    """A change to any code that makes a pair's number must change the cache key: each
    project module of perception and data that a pair module imports is a pair module."""
    import ast
    import importlib

    from cotbench.experiments.benchmark import PAIR_MODULES

    missing = set()
    for name in PAIR_MODULES:
        tree = ast.parse(open(importlib.import_module(name).__file__).read())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            for target in targets:
                if target.startswith(("cotbench.perception.", "cotbench.data.")) and _is_module(target):
                    missing |= {target} - set(PAIR_MODULES)
    assert not missing, f"modules that make pairs but not the cache key: {sorted(missing)}"


def _is_module(name: str) -> bool:
    import importlib.util

    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False
