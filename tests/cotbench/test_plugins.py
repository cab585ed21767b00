"""The open benchmark: learners and features by import path, entry point or object."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from cotbench import plugins
from cotbench.experiments import learners
from cotbench.perception import features
from cotbench.cli import main
from cotbench.data.generate import generate
from cotbench.data.recipe import load_recipe
from tests.golden.measure import CELL_RECIPE

ROOT = Path(__file__).resolve().parents[2]

PLUGIN = '''
import numpy as np
from dataclasses import dataclass
from sklearn.neighbors import KNeighborsRegressor


def knn(n_neighbors=3):
    return KNeighborsRegressor(n_neighbors=n_neighbors)


@dataclass(frozen=True)
class Height:
    name: str = "height"
    dim: int = 1
    needs_image: bool = False

    def extract(self, context, centres):
        return np.sin(40.0 * SCALE * (centres[:, 2:3] - context.points[:, 2].mean()))


SCALE = 1.0
HEIGHT = Height()
'''

BAD = '''
import time
import numpy as np
from dataclasses import dataclass


@dataclass(frozen=True)
class Feature:
    name: str
    dim: int
    values: float
    needs_image: bool = False

    def extract(self, context, centres):
        return np.full((len(centres), 2), self.values)


class Hangs(Feature):
    def extract(self, context, centres):
        while len(centres) > 5:  # the probe's five points pass; a walk's never return
            time.sleep(0.05)
        return np.zeros((len(centres), self.dim))


HANGS = Hangs("hangs", 1, 0.0)
WRONG_DIM = Feature("wrong", 3, 1.0)
NAN = Feature("nan", 2, float("nan"))


class NoFit:
    def predict(self, X):
        return np.zeros(len(X))


class WrongLength:
    def fit(self, X, y):
        return self

    def predict(self, X):
        return np.zeros(len(X) + 1)
'''


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """One 1 m walk (the golden cell's): seconds to make; benchmarked in sample."""
    root = tmp_path_factory.mktemp("plugins")
    (root / "one.toml").write_text(CELL_RECIPE)
    generate(load_recipe(root / "one.toml"), root / "dataset", workers=1, progress=False)
    return root / "dataset"


def _module(folder: Path, name: str, text: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.py").write_text(textwrap.dedent(text))
    return folder


def _cli(*args: str, pythonpath: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": f"{pythonpath}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    return subprocess.run([sys.executable, "-m", "cotbench.cli", *args], capture_output=True, text=True, env=env)


def _rows(folder: Path) -> list[str]:  # every column but the wall time
    return [",".join(r.split(",")[:-1]) for r in (folder / "results.csv").read_text().splitlines()]


def test_specs_take_parameters_and_name_the_learner():
    assert plugins.split_params("pkg.mod:make(k=3, w='x')") == ("pkg.mod:make", {"k": 3, "w": "x"})
    assert plugins.spec_text("igmn", {"delta": 0.7, "beta": 0.2}) == "igmn(beta=0.2, delta=0.7)"
    assert plugins.split_combined("Lab-M pkg:f(a=1, b=2) Ori") == ["Lab-M", "pkg:f(a=1, b=2)", "Ori"]
    assert learners.label("igmn(delta=0.7)") == "IGMN(delta=0.7)" and learners.label("pkg.mod:KNN") == "KNN"
    with pytest.raises(plugins.PluginError, match="key=literal"):
        plugins.split_params("igmn(0.7)")


class _Incremental:
    def __init__(self, random_state=None, target_bounds=None, scale=1.0):
        self.random_state, self.target_bounds, self.scale = random_state, target_bounds, scale

    def partial_fit(self, X, y):
        return self

    def fit(self, X, y):
        return self

    def predict(self, X):
        return np.zeros(len(X))


def test_what_a_learner_gets_depends_on_what_it_can_do():
    y = np.arange(100.0)
    made = learners.Learner("t", _Incremental).new(y, seed=7)
    assert made.random_state == 7 and made.target_bounds == plugins.target_bounds(y) == (0.0, 94.05)
    assert learners.is_incremental(made) and not learners.is_incremental(learners.resolve("svr").new(y))
    assert learners.Learner("t", _Incremental, {"random_state": 1}).new(y, 7).random_state == 1  # the spec wins
    assert learners.resolve("hoeffding").new(y).target_bounds == (0.0, 94.05)  # the binned tree: the same hook
    assert learners.resolve("tree").new(y, 5).steps[-1][1].random_state == 5
    assert learners.resolve("igmn(delta=0.5)").new(y).delta == 0.5


def test_a_plugin_feature_has_its_own_random_stream_and_changes_no_builtin(dataset, tmp_path, monkeypatch):
    from cotbench.perception.descriptors import episode_descriptors

    monkeypatch.syspath_prepend(str(_module(tmp_path / "mods", "streamy", '''
        from dataclasses import dataclass

        @dataclass(frozen=True)
        class Noisy:
            name: str = "noisy"
            dim: int = 1
            needs_image: bool = False

            def extract(self, context, centres):
                return context.rng.normal(size=(len(centres), 1))

        NOISY = Noisy()
    ''')))
    walk = next(dataset.glob("walk-*"))
    alone = [s.values["Ori"] for s in episode_descriptors(walk, ["Ori", "Shape"], seed=1)]
    beside = list(episode_descriptors(walk, ["Ori", "Shape", "streamy:NOISY"], seed=1))
    assert all(np.array_equal(a, s.values["Ori"]) for a, s in zip(alone, beside))
    assert np.isfinite(np.vstack([s.values["streamy:NOISY"] for s in beside])).all()


@pytest.mark.slow
def test_import_path_plugins_run_alike_on_two_workers_and_on_dask(dataset, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    from cotbench.experiments.benchmark import run

    mods = _module(tmp_path / "mods", "myplugin", PLUGIN)
    grid = ["--learners", "igmn", "myplugin:knn(n_neighbors=4)", "--features", "Lab-M", "myplugin:HEIGHT",
            "Lab-M myplugin:HEIGHT"]
    proc = _cli("benchmark", str(dataset), "--scenario", "walk-to-walk", "--in-sample", *grid, "--workers", "2",
                "--out", str(tmp_path / "local"), pythonpath=mods)
    assert proc.returncode == 0, proc.stderr
    monkeypatch.setenv("PYTHONPATH", str(mods))  # the cluster's worker processes import the plug-in too
    monkeypatch.syspath_prepend(str(mods))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        table = run(dataset, "walk-to-walk", tmp_path / "dask", learners=["igmn", "myplugin:knn(n_neighbors=4)"],
                    features=["Lab-M", "myplugin:HEIGHT", "Lab-M myplugin:HEIGHT"], scheduler=c.scheduler_address,
                    in_sample=True, progress=False)
    assert _rows(tmp_path / "dask") == _rows(tmp_path / "local")
    assert {r["learner"] for r in table} == {"igmn", "myplugin:knn(n_neighbors=4)"} and len(table) == 6
    assert "| knn(n_neighbors=4) | myplugin:HEIGHT |" in (tmp_path / "local" / "tables.md").read_text()


@pytest.mark.slow
def test_the_example_package_is_found_through_its_entry_points(dataset, tmp_path):
    target = tmp_path / "site"
    install = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                              "--target", str(target), str(ROOT / "examples" / "plugin")], capture_output=True,
                             text=True)
    assert install.returncode == 0, install.stderr
    found = _cli_python("import importlib.metadata as m; print(sorted(e.name for g in ('cotbench.learners', "
                        "'cotbench.features') for e in m.entry_points(group=g)))", target)
    assert found == "['knn', 'roughness']"
    proc = _cli("benchmark", str(dataset), "--scenario", "walk-to-walk", "--in-sample", "--learners", "knn",
                "hoeffding", "--features", "roughness", "Lab-M roughness", "--out", str(tmp_path / "out"),
                "--workers", "2", pythonpath=target)
    assert proc.returncode == 0, proc.stderr
    rows = _rows(tmp_path / "out")
    assert len(rows) == 5 and any(r.startswith("knn,Lab-M roughness,") for r in rows)


def _cli_python(code: str, pythonpath: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                          check=True).stdout.strip()


@pytest.mark.slow
def test_editing_a_plugin_feature_recomputes_its_pairs_and_no_other(dataset, tmp_path):
    mods = tmp_path / "mods"
    for name in ("one", "two", "lrn"):
        _module(mods, name, PLUGIN)
    out = tmp_path / "out"
    args = ("benchmark", str(dataset), "--scenario", "walk-to-walk", "--in-sample", "--learners", "lrn:knn",
            "--features", "one:HEIGHT", "two:HEIGHT", "--out", str(out), "--workers", "1")

    def run_and_cache() -> tuple[dict[str, list[str]], dict[str, int]]:
        proc = _cli(*args, pythonpath=mods)
        assert proc.returncode == 0, proc.stderr
        predicted: dict[str, list[str]] = {}
        for line in (out / "predictions.csv").read_text().splitlines()[1:]:
            row = line.split(",")
            predicted.setdefault(row[1], []).append(row[-1])
        return predicted, {p.name: p.stat().st_mtime_ns for p in (out / "cache").glob("*.npz")}

    rows, cache = run_and_cache()
    assert len(cache) == 3  # the part (pairs and built-ins) and one file per plug-in
    _module(mods, "one", PLUGIN.replace("return np.sin(", "return 0.0 * np.sin("))  # one carries no information now
    edited, after = run_and_cache()
    assert edited["one:HEIGHT"] != rows["one:HEIGHT"] and edited["two:HEIGHT"] == rows["two:HEIGHT"]
    assert all(after[k] == cache[k] for k in cache)  # nothing rewritten: the part and two's values reused
    (new,) = set(after) - set(cache)  # one's values, recomputed under its new code identity
    _module(mods, "two", PLUGIN.replace("SCALE = 1.0", "SCALE = 2.0"))
    _, last = run_and_cache()
    assert last[new] == after[new]  # editing two leaves one's cache in use


@pytest.mark.parametrize("spec, option, says", [
    ("missing_module:thing", "--learners", "cannot import missing_module"),
    ("badplug:Nothing", "--learners", "has no attribute 'Nothing'"),
    ("badplug:NoFit", "--learners", "has no fit"),
    ("badplug:WrongLength", "--learners", "predict gave shape (9,) for 8 rows"),
    ("badplug:WRONG_DIM", "--features", "extract gave shape (5, 2) for 5 points; expected (5, 3)"),
    ("badplug:NAN", "--features", "non-finite values"),
    ("brokenplug:X", "--features", "cannot import brokenplug: ZeroDivisionError"),
])
def test_a_bad_plugin_ends_in_one_line_naming_it(dataset, tmp_path, monkeypatch, capsys, spec, option, says):
    mods = _module(tmp_path / "mods", "badplug", BAD)
    _module(mods, "brokenplug", "X = 1 / 0\n")
    monkeypatch.syspath_prepend(str(mods))
    other = ["--features", "Lab-M"] if option == "--learners" else ["--learners", "igmn"]
    with pytest.raises(SystemExit) as exit_:
        main(["benchmark", str(dataset), "--scenario", "walk-to-walk", "--in-sample", option, spec, *other,
              "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2 and len(err) == 1 and spec in err[0] and says in err[0], err
    assert not (tmp_path / "out").exists()  # nothing half-written


def test_a_renamed_episode_folder_benchmarks_the_same(dataset, tmp_path):
    import shutil

    from cotbench.experiments.benchmark import run

    moved = tmp_path / "moved"
    shutil.copytree(dataset, moved)
    (walk,) = [p.name for p in moved.glob("walk-*")]
    (moved / walk).rename(moved / "my-robot-walk")
    index = (moved / "dataset.json").read_text().replace(f'"{walk}"', '"my-robot-walk"')
    (moved / "dataset.json").write_text(index)
    grid = {"learners": ["igmn"], "features": ["Lab-M"], "in_sample": True, "progress": False, "workers": 1}
    assert ([{k: v for k, v in r.items() if k != "wall_s"} for r in run(moved, "walk-to-walk", tmp_path / "b", **grid)]
            == [{k: v for k, v in r.items() if k != "wall_s"} for r in run(dataset, "walk-to-walk", tmp_path / "a",
                                                                          **grid)])


def test_a_damaged_cache_entry_is_recomputed_with_one_warning(dataset, tmp_path, capsys):
    from cotbench.experiments.benchmark import run

    grid = {"learners": ["igmn"], "features": ["Lab-M"], "in_sample": True, "progress": False, "workers": 1}
    first = run(dataset, "walk-to-walk", tmp_path / "out", **grid)
    (entry,) = (tmp_path / "out" / "cache").glob("*.npz")
    entry.write_bytes(entry.read_bytes()[:100])  # truncated
    capsys.readouterr()
    again = run(dataset, "walk-to-walk", tmp_path / "again", cache=tmp_path / "out" / "cache", **grid)
    warned = capsys.readouterr().err.strip().splitlines()
    assert len(warned) == 1 and "damaged cache entry" in warned[0]
    assert [r["mean_abs_error"] for r in again] == [r["mean_abs_error"] for r in first]


def test_a_learner_without_finite_predictions_ends_in_one_line_naming_it(dataset, tmp_path, monkeypatch, capsys):
    mods = _module(tmp_path / "mods", "nanlearner", '''
        import numpy as np

        class Never:
            def fit(self, X, y):
                return self

            def predict(self, X):
                return np.full(len(X), np.nan)
    ''')
    monkeypatch.syspath_prepend(str(mods))
    with pytest.raises(SystemExit) as ended:  # a NaN is no score: refused, never dropped from the error
        main(["benchmark", str(dataset), "--scenario", "walk-to-walk", "--in-sample", "--learners",
              "nanlearner:Never", "--features", "Lab-M", "--out", str(tmp_path / "out"), "--workers", "1"])
    said = capsys.readouterr().err.strip().splitlines()
    assert ended.value.code == 2 and len(said) == 1 and "'nanlearner:Never'" in said[0] and "NaN" in said[0]
    assert not (tmp_path / "out" / "results.csv").exists()


@pytest.mark.parametrize("on", ["local", "dask"])
def test_a_plugin_that_never_returns_ends_at_the_task_timeout_naming_it(dataset, tmp_path, monkeypatch, on):
    mods = _module(tmp_path / "mods", "badplug", BAD)
    args = ("benchmark", str(dataset), "--scenario", "walk-to-walk", "--in-sample", "--learners", "mean",
            "--features", "badplug:HANGS", "--out", str(tmp_path / "out"), "--task-timeout", "3")
    if on == "local":
        proc = _cli(*args, "--workers", "1", pythonpath=mods)
    else:  # a worker thread in this process: it imports the plug-in from here
        distributed = pytest.importorskip("distributed")
        monkeypatch.syspath_prepend(str(mods))
        with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                                      dashboard_address=None) as cluster:
            proc = _cli(*args, "--scheduler", cluster.scheduler_address, pythonpath=mods)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "badplug:HANGS" in lines[0] and "task timeout of 3 s" in lines[0], lines[0]
    assert not (tmp_path / "out" / "results.csv").exists()


GRAVEL = "cotbench_example_plugin.gravel:GRAVEL"


def test_a_plugin_terrain_is_drawn_labelled_recorded_and_benchmarked_beside_a_builtin(tmp_path):
    """The example package's gravel by import path, from outside the tree: a walk and an
    aerial scan generate, validate and benchmark walk-to-walk beside flat ones; the same
    package in a renamed folder changes no episode, no cell and no number."""
    import json
    import shutil

    from tests.recipes import PAIRING_RECORDING

    first, renamed = tmp_path / "a" / "site", tmp_path / "b" / "elsewhere"
    for folder in (first, renamed):
        shutil.copytree(ROOT / "examples" / "plugin" / "cotbench_example_plugin", folder / "cotbench_example_plugin")
    recipe = tmp_path / "gravel.toml"
    recipe.write_text(f'[dataset]\nname = "gravel"\nseed = 1\n{PAIRING_RECORDING}'
                      + "".join(f'[[walk]]\nterrain = "{t}"\ndistance_m = 1.0\ngait = "tripod"\n'
                                for t in ("flat", GRAVEL))
                      + f'[[aerial]]\nterrain = "{GRAVEL}"\n')
    data, out = tmp_path / "dataset", tmp_path / "out"
    bench = ("benchmark", str(data), "--scenario", "walk-to-walk", "--in-sample", "--learners", "mean", "igmn",
             "--features", "Lab-M", "--out", str(out), "--workers", "2")
    for folder in (first, renamed):
        made = _cli("generate", str(recipe), "--out", str(data), "--workers", "2", pythonpath=folder)
        assert made.returncode == 0, made.stderr
        assert _cli("validate", str(data), pythonpath=folder).returncode == 0
        ran = _cli(*bench, pythonpath=folder)
        assert ran.returncode == 0, ran.stderr
        if folder == first:
            rows, stamps = _rows(out), {p.name: p.stat().st_mtime_ns for p in (out / "cells").glob("*.json")}
    assert "0 episodes generated" in made.stdout + made.stderr  # the renamed folder: the same episodes
    assert _rows(out) == rows and {p.name: p.stat().st_mtime_ns for p in (out / "cells").glob("*.json")} == stamps
    assert [r.split(",")[:2] for r in rows[1:]] == [["igmn", "Lab-M"], ["mean", "Lab-M"]]
    meta = json.loads((data / "walk-gravel-0" / "meta.json").read_text())
    assert meta["terrain"] == GRAVEL and meta["status"] == "ok" and GRAVEL in meta["terrain_types"]
    assert meta["terrain_plugins"][GRAVEL]["label"] == 64 and len(meta["terrain_plugins"][GRAVEL]["code"]) == 16
    assert "terrain_plugins" not in json.loads((data / "walk-flat-0" / "meta.json").read_text())
    labels = json.loads((data / "aerial-gravel-0" / "meta.json").read_text())
    assert GRAVEL in json.dumps(labels)


def test_a_plugin_terrain_may_not_take_a_builtin_name_or_label(tmp_path):
    from sim.terrain import terrain_type

    _module(tmp_path, "bad_terrains", """
        from dataclasses import replace
        from sim.terrain import TerrainType, terrain_type

        GRASS = terrain_type("grass")
        LOW = replace(GRASS, name="low", label=7, spec=replace(GRASS.spec, name="low"))
        NOT_A_TERRAIN = 3
    """)
    sys.path.insert(0, str(tmp_path))
    try:
        for attr, says in (("GRASS", "built-in terrain's"), ("LOW", "64-254"), ("NOT_A_TERRAIN", "TerrainType"),
                           ("MISSING", "no attribute")):
            with pytest.raises(ValueError, match=says):
                terrain_type(f"bad_terrains:{attr}")
    finally:
        sys.path.remove(str(tmp_path))
