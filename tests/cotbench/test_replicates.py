"""Replicates: a recipe under other dataset seeds, run as one set of tasks, resumable, the
same on a Dask cluster, and each replicate what a run of its seed alone gives."""

import json
import subprocess
import sys

import pytest

from cotbench.data.generate import generate_many
from cotbench.data.recipe import load_recipe
from cotbench.experiments import replicates
from tests.recipes import PAIRING_RECORDING

RECIPE = f'[dataset]\nname = "replicated"\nseed = 0\n{PAIRING_RECORDING}' + \
    "".join(f'[[walk]]\nterrain = "{t}"\ndistance_m = 1.0\ngait = "tripod"\nrepeats = 2\n' for t in ("flat", "grass"))
GRID = ["--scenario", "walk-to-walk", "--learners", "igmn", "mean", "--features", "Lab-M", "--workers", "2"]


def _results(folder):  # every column but the wall time
    return [",".join(r.split(",")[:-1]) for r in (folder / "results.csv").read_text().splitlines()]


def _benchmark(dataset, out, *extra):
    return subprocess.run([sys.executable, "-m", "cotbench.cli", "benchmark", str(dataset), *GRID, "--out", str(out),
                           *extra], capture_output=True, text=True)


def test_replicate_s_is_the_recipe_with_its_dataset_seed_s(tmp_path):
    path = tmp_path / "r.toml"
    path.write_text(RECIPE)
    written, zero, one = load_recipe(path), load_recipe(path, seed=0), load_recipe(path, seed=1)
    assert zero.jobs == written.jobs  # replicate 0 is the recipe as written
    assert one.seed == 1 and one.raw["dataset"]["seed"] == 1 and written.raw["dataset"]["seed"] == 0
    assert all(a.seed != b.seed and a.terrain_seed != b.terrain_seed for a, b in zip(zero.jobs, one.jobs))




@pytest.fixture(scope="module")
def replicated(tmp_path_factory):
    root = tmp_path_factory.mktemp("replicated")
    (root / "r.toml").write_text(RECIPE)
    data = root / "data"
    generate_many([(load_recipe(root / "r.toml", seed=s), replicates.folder(data, s)) for s in (0, 1)], workers=2,
                  progress=False)
    done = _benchmark(data, root / "out", "--replicates", "2")
    assert done.returncode == 0, done.stderr
    return data, root / "out"


@pytest.mark.slow
def test_each_replicate_is_its_own_seeds_benchmark_and_a_rerun_computes_nothing(replicated, tmp_path):
    from cotbench.experiments.benchmark import run_benchmark

    data, out = replicated
    assert replicates.seeds_in(out) == (0, 1)
    for seed in (0, 1):
        index = json.loads((replicates.folder(data, seed) / "dataset.json").read_text())
        assert index["root_seed"] == seed
    run_benchmark(replicates.folder(data, 1), "walk-to-walk", tmp_path / "alone", learners=("igmn", "mean"),
                  feature_names=("Lab-M",), workers=2, seed=1, progress=False, cache=out / "cache")  # its cells anew
    assert _results(tmp_path / "alone") == _results(replicates.folder(out, 1))
    assert (tmp_path / "alone" / "predictions.csv").read_bytes() == \
        (replicates.folder(out, 1) / "predictions.csv").read_bytes()
    verdicts = json.loads((out / "verdicts.json").read_text())
    assert verdicts["seeds"] == [0, 1] and "walk-to-walk" in verdicts["scenarios"]
    assert "## The thesis' claims" in (out / "REPORT.md").read_text()
    made = {p: p.stat().st_mtime_ns for p in [*out.glob("cache/*.npz"), *out.glob("seed-*/cells/*.json")]}
    again = _benchmark(data, out, "--replicates", "2")
    assert again.returncode == 0, again.stderr
    assert {p: p.stat().st_mtime_ns for p in [*out.glob("cache/*.npz"), *out.glob("seed-*/cells/*.json")]} == made


@pytest.mark.slow
def test_a_dask_cluster_gives_the_local_replicates(replicated, tmp_path):
    distributed = pytest.importorskip("distributed")
    from cotbench.experiments.benchmark import plan_grid, run_grids

    data, out = replicated
    grids = [(plan_grid(replicates.folder(data, s), "walk-to-walk", out / "cache", ("igmn", "mean"), ("Lab-M",), s),
              replicates.folder(tmp_path, s)) for s in (0, 1)]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        run_grids(grids, progress=False, scheduler=c.scheduler_address)
    for s in (0, 1):
        assert _results(replicates.folder(tmp_path, s)) == _results(replicates.folder(out, s))


@pytest.mark.slow
def test_a_killed_replicated_run_resumes_to_the_clean_results(replicated, tmp_path):
    import os
    import signal
    import time

    import shutil

    data, out = replicated
    cmd = [sys.executable, "-m", "cotbench.cli", "benchmark", str(data), *GRID, "--out", str(tmp_path / "killed"),
           "--replicates", "2"]
    cache = tmp_path / "killed" / "cache"
    cache.mkdir(parents=True)
    held = sorted(out.glob("cache/*.npz"))
    for part in held[: len(held) // 2]:  # some parts done before, the others to compute
        shutil.copy(part, cache)
    proc = subprocess.Popen(cmd, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(cache.glob("*.npz"))) <= len(held) // 2:
        time.sleep(0.1)  # one more part is done, the rest under way
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "killed" / "verdicts.json").exists()
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    for s in (0, 1):
        assert _results(replicates.folder(tmp_path / "killed", s)) == _results(replicates.folder(out, s))
    assert json.loads((tmp_path / "killed" / "verdicts.json").read_text())["scenarios"] == \
        json.loads((out / "verdicts.json").read_text())["scenarios"]
