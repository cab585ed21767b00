"""The fourth reliability pass's silently-wrong findings (issue 34): each case here gave a
number, or dropped data, without a word on the landed code."""

import json
import shutil

import numpy as np
import pytest

from cotbench import plugins
from cotbench.data.dataset import DatasetError, validate
from cotbench.data.generate import generate
from cotbench.data.recipe import load_recipe
from cotbench.experiments import learners
from cotbench.experiments.scenarios import plan
from cotbench.perception import descriptors, features
from cotbench.perception.features.context import FeatureContext
from tests.recipes import RECORDING

TWO_WALKS = '[dataset]\nname = "two"\nseed = 1\n' + RECORDING + \
    '[[walk]]\nterrain = "flat"\ndistance_m = 0.15\ngait = "tripod"\nrepeats = 2\n'


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("two")
    (root / "two.toml").write_text(TWO_WALKS)
    generate(load_recipe(root / "two.toml"), root / "data", workers=2, progress=False)
    return root


class Mutator:
    """A plug-in feature that writes into what it is given."""

    name, dim, needs_image = "mutator", 1, False

    def extract(self, context, centres):
        context.points[:] += 1.0
        return np.zeros((len(centres), 1))


class Reader:
    name, dim, needs_image = "reader", 1, False

    def extract(self, context, centres):
        return context.local_points[: len(centres), 2:3].copy()


def test_a_plug_in_cannot_change_what_the_built_in_features_see():
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(0, 0.5, (3000, 2)), rng.normal(0, 0.01, 3000)])
    centres, colours = points[:6], rng.uniform(0, 1, (3000, 3))

    def context():
        return FeatureContext(points.copy(), colours.copy(), np.random.default_rng(1),
                              ground=descriptors.TRACK_GROUND)

    alone = features.extract("Height Lab-M", context(), centres)
    ctx = context()
    features.extract("Height", ctx, centres)
    with pytest.raises(plugins.PluginError, match="mutator.*read-only"):
        features.extract("mutator", ctx, centres, given={"mutator": Mutator()}, plugin_rngs={})
    features.extract("reader", ctx, centres, given={"reader": Reader()}, plugin_rngs={})  # reading is fine
    np.testing.assert_array_equal(features.extract("Height Lab-M", ctx, centres), alone)
    with pytest.raises(ValueError):
        descriptors.TRACK_GROUND.origin[2] = 1.0  # no module-level mutable state


def test_a_rerun_of_generate_keeps_a_robots_imported_walk_in_the_index(dataset, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(dataset / "data", data)
    shutil.copytree(data / "walk-flat-1", data / "robot-walk")  # as import-rosbag adds one: recorded, no provenance
    meta = json.loads((data / "robot-walk" / "meta.json").read_text())
    meta = {k: v for k, v in meta.items() if k != "provenance"} | {"source": "recorded", "seed": None}
    (data / "robot-walk" / "meta.json").write_text(json.dumps(meta))
    index = json.loads((data / "dataset.json").read_text())
    index["episodes"].append("robot-walk")
    index["imported"] = {"robot-walk": {"bag": "/bags/robot.bag", "sha256": "0" * 64}}
    (data / "dataset.json").write_text(json.dumps(index))
    for overwrite in (False, True):
        assert generate(load_recipe(dataset / "two.toml"), data, workers=1, progress=False, overwrite=overwrite) == []
        index = json.loads((data / "dataset.json").read_text())
        assert index["episodes"][-1] == "robot-walk" and "robot-walk" in index["imported"]
    assert (data / "robot-walk" / "meta.json").is_file()


@pytest.mark.parametrize("listing", [["walk-flat-0", "../../other/walk-flat-1"], ["walk-flat-0", "walk-flat-0"],
                                     ["walk-flat-0", ".."]])
def test_every_reader_refuses_the_episode_lists_that_validate_refuses(dataset, tmp_path, listing):
    data = tmp_path / "data"
    shutil.copytree(dataset / "data", data)
    index = json.loads((data / "dataset.json").read_text())
    (data / "dataset.json").write_text(json.dumps({**index, "episodes": listing}))
    assert validate(data)
    with pytest.raises(DatasetError, match="dataset.json: key 'episodes'"):
        plan(data, "walk-to-walk")


class Predicts:
    def __init__(self, values):
        self.values = values

    def predict(self, X):
        return self.values


@pytest.mark.parametrize("values", [np.array([1.0, np.nan, 2.0]), np.full(3, np.inf), np.array([1 + 2j, 2, 3])])
def test_a_prediction_that_is_not_a_finite_real_is_an_error_naming_the_learner(values):
    learner = learners.resolve("mean")
    with pytest.raises(plugins.PluginError, match="learner 'mean'"):
        learners.predictions(learner, Predicts(values), np.zeros((3, 2)))


@pytest.mark.parametrize("spec, word", [("igmn(delta=0.7, delta=0.8)", "twice"), ("igmn(delta=1e999)", "finite"),
                                        ("igmn(delta=[1, float('nan')])", "literal"),
                                        ("igmn(**{'delta': 1})", "key=literal"),
                                        ("x(a=" + "-" * 60_000 + "1)", "characters")])
def test_specs_that_parse_but_mean_something_else_are_refused(spec, word):
    with pytest.raises(plugins.PluginError, match=word):
        plugins.split_params(spec)


def test_a_string_parameter_may_hold_parentheses_and_spaces():
    assert plugins.split_combined('Lab-M evil:feature(mode=") (") Ori') == ["Lab-M", 'evil:feature(mode=") (")', "Ori"]
    assert plugins.split_params('evil:feature(mode=")")') == ("evil:feature", {"mode": ")"})


@pytest.mark.parametrize("grid", [{"learners": ("mean", "mean")}, {"feature_names": ("Lab-M", "Lab-M")}])
def test_a_grid_that_names_a_learner_or_feature_twice_is_refused(dataset, tmp_path, grid):
    from cotbench.experiments.benchmark import plan_grid

    with pytest.raises(ValueError, match="given twice"):
        plan_grid(dataset / "data", "walk-to-walk", tmp_path / "cache", **{"learners": ("mean",), **grid})


def test_editing_a_plug_ins_helper_module_changes_its_code_identity(tmp_path, monkeypatch):
    import importlib
    import sys

    package = tmp_path / "myplug"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "helpers.py").write_text("SCALE = 1.0\n")
    (package / "learner.py").write_text("from myplug.helpers import SCALE\n\nclass Learner:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    learner = importlib.import_module("myplug.learner").Learner
    before = plugins.code_identity(learner)
    (package / "helpers.py").write_text("SCALE = 2.0\n")
    assert plugins.code_identity(learner) != before
    for name in [n for n in sys.modules if n.startswith("myplug")]:
        del sys.modules[name]


@pytest.mark.parametrize("change, word", [({"depth_scale": 1000}, "depth_scale"), ({"terrain": "lava"}, "lava"),
                                          ({"kind": "aerial"}, "kind")])
def test_meta_fields_the_code_would_ignore_or_misread_are_refused(dataset, tmp_path, change, word):
    data = tmp_path / "data"
    shutil.copytree(dataset / "data", data)
    meta_path = data / "walk-flat-0" / "meta.json"
    meta_path.write_text(json.dumps({**json.loads(meta_path.read_text()), **change}))
    problems = validate(data)
    assert any("walk-flat-0" in p and word in p for p in problems), problems


def test_editing_a_top_level_plug_ins_helper_beside_it_changes_its_identity_and_no_other(tmp_path, monkeypatch):
    import importlib
    import sys

    (tmp_path / "rough_helpers.py").write_text("SCALE = 1.0\n")
    (tmp_path / "rough.py").write_text("import rough_helpers\n\nclass Feature:\n    pass\n")
    (tmp_path / "other.py").write_text("class Feature:\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    rough, other = (importlib.import_module(n).Feature for n in ("rough", "other"))
    before = plugins.code_identity(rough), plugins.code_identity(other)
    (tmp_path / "rough_helpers.py").write_text("SCALE = 2.0\n")
    after = plugins.code_identity(rough), plugins.code_identity(other)
    assert after[0] != before[0] and after[1] == before[1]
    for name in ("rough", "rough_helpers", "other"):
        sys.modules.pop(name, None)


class FailsToLearn:
    def get_params(self, deep=True):
        return {}

    def fit(self, X, y):  # the probe's 8 pairs pass; the run's do not
        if len(X) > 8:
            raise RuntimeError("singular matrix")
        return self

    def predict(self, X):
        return np.zeros(len(X))


def test_a_learner_that_fails_while_learning_and_results_inside_the_dataset_are_one_error(dataset, tmp_path):
    from cotbench.experiments.benchmark import run
    from cotbench.experiments.scenarios import run_protocol

    X, y, learn = np.zeros((20, 2)), np.arange(20.0), np.arange(20) < 10
    with pytest.raises(plugins.PluginError, match="learner .*FailsToLearn.*fit fails: RuntimeError: singular"):
        run_protocol(learners.resolve(FailsToLearn()), X, y, learn)
    for out in (dataset / "data", dataset / "data" / "walk-flat-0" / "results"):
        with pytest.raises(ValueError, match="inside the dataset"):
            run(dataset / "data", "walk-to-walk", out, learners=["mean"], features=["Lab-M"], progress=False)
    assert not (dataset / "data" / "results.csv").exists()


@pytest.fixture(scope="module")
def sheet_walk(tmp_path_factory):
    root = tmp_path_factory.mktemp("sheet")
    (root / "sheet.toml").write_text('[dataset]\nname = "sheet"\nseed = 2\n' + RECORDING +
                                     '[[walk]]\nterrain = "black"\ndistance_m = 0.1\ngait = "tripod"\n')
    generate(load_recipe(root / "sheet.toml"), root / "data", workers=1, progress=False)
    return root / "data"


def _cut_rows(arrays):
    return {k: (v[:, :5] if k.endswith("_u_m") else v) for k, v in arrays.items()}


def _moved_bounds(arrays):
    return {k: (v + 0.1 if k.endswith("_bounds_m") else v) for k, v in arrays.items()}


@pytest.mark.parametrize("damage, word", [(None, "missing"), (_cut_rows, "nodes"), (_moved_bounds, "lays it over")])
def test_a_loose_sheets_record_must_be_the_one_its_terrain_lays(sheet_walk, tmp_path, damage, word):
    data = tmp_path / "data"
    shutil.copytree(sheet_walk, data)
    assert validate(data) == []
    (path,) = data.glob("walk-black-*/sheet.npz")
    if damage is None:
        path.unlink()
    else:
        with np.load(path) as archive:
            arrays = damage({k: archive[k] for k in archive.files})
        np.savez(path, **arrays)
    problems = validate(data)
    assert len(problems) == 1 and "sheet.npz" in problems[0] and word in problems[0], problems


def test_a_file_validate_may_not_read_is_one_problem_naming_it(dataset, monkeypatch):
    import pathlib

    read_text = pathlib.Path.read_text
    meta = dataset / "data" / "walk-flat-0" / "meta.json"

    def denied(self, *args, **kwargs):  # what a file without read permission raises (the tests run as root)
        if self == meta:
            raise PermissionError(13, "Permission denied", str(self))
        return read_text(self, *args, **kwargs)

    monkeypatch.setattr(pathlib.Path, "read_text", denied)
    assert validate(dataset / "data") == [f"{meta}: cannot be read (Permission denied)"]



def _composed(base_p, base_q, mount_p, mount_q):
    from scipy.spatial.transform import Rotation

    base = Rotation.from_quat(base_q)
    return base_p + base.apply(mount_p), (base * Rotation.from_quat(mount_q))


def test_the_camera_and_the_base_ground_truth_are_one_state_through_the_mount(dataset):
    """The image, the camera's pose and the base's come from the state at the frame's time:
    groundtruth = base_groundtruth x mount, to the files' 1 um rounding (on the landed code
    the camera was one 2 ms physics step behind: up to 0.385 mm and 2.65 mrad apart)."""
    from scipy.spatial.transform import Rotation

    from cotbench.data.dataset import read_poses
    from cotbench.data.ros.export import robot_camera_mount

    mount_p, mount_q = robot_camera_mount()
    for ep in sorted((dataset / "data").glob("walk-*")):
        t_cam, cam_p, cam_q = read_poses(ep / "groundtruth.txt")
        t_base, base_p, base_q = read_poses(ep / "base_groundtruth.txt")
        assert len(t_cam) > 1 and np.array_equal(t_cam, t_base)
        want_p, want_r = _composed(base_p, base_q, mount_p, mount_q)
        assert np.abs(cam_p - want_p).max() < 2e-6, ep.name
        assert (want_r.inv() * Rotation.from_quat(cam_q)).magnitude().max() < 1e-5, ep.name


def test_a_walk_scans_frames_are_one_state_to_round_off():
    from scipy.spatial.transform import Rotation

    from sim.episode import WalkConfig
    from sim.recording import Recording, WalkScan
    from sim.sensors import XtionSpec, camera_mount

    scan = WalkScan(WalkConfig("blocks", gait="tripod", distance_m=0.1),
                    Recording(rate_hz=5.0, camera=XtionSpec(width_px=160, height_px=120)))
    _, mount_p, mount_q = camera_mount(scan.walk.robot.model, "rgbd")
    frames = [f for _, f in zip(range(6), scan)]
    for f in frames[1:]:  # the first is the start, before any step
        want_p, want_r = _composed(f.base_position_m, f.base_quat_xyzw, mount_p, mount_q)
        assert np.abs(f.camera_position_m - want_p).max() < 1e-12
        assert (want_r.inv() * Rotation.from_quat(f.camera_quat_xyzw)).magnitude() < 1e-9
