import json
import re
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cotbench.data.dataset import read_tum_list, validate
from cotbench.data.generate import generate
from cotbench.data.recipe import RecipeError, load_recipe
from cotbench.versions import software
from tests.recipes import RECORDING

TINY = '[dataset]\nname = "tiny"\nseed = 3\n' + RECORDING + """[[walk]]
terrain = "flat"
distance_m = {distance}
[[walk]]
terrain = "blocks"
distance_m = {distance}
[[aerial]]
terrain = "blocks"
speed_m_s = 1.0
"""


@pytest.fixture(scope="module")
def tiny_recipe(tmp_path_factory):
    path = tmp_path_factory.mktemp("recipe") / "tiny.toml"
    path.write_text(TINY.format(distance=0.15))
    return path


@pytest.fixture(scope="module")
def dataset(tiny_recipe, tmp_path_factory):
    out = tmp_path_factory.mktemp("data") / "tiny"
    generate(load_recipe(tiny_recipe), out, workers=2, progress=False)
    return out


def _arrays(root: Path, episode: str) -> tuple[np.ndarray, np.ndarray]:
    poses = np.array([[t, *map(float, r)] for t, r in read_tum_list(root / episode / "groundtruth.txt")])
    power = np.loadtxt(root / episode / "power.csv", delimiter=",", skiprows=1, ndmin=2)
    return poses, power


def test_generated_dataset_validates(dataset):
    assert validate(dataset) == []
    index = json.loads((dataset / "dataset.json").read_text())
    assert index["episodes"] == ["walk-flat-0", "walk-blocks-0", "aerial-blocks-0"]
    meta = json.loads((dataset / "walk-blocks-0" / "meta.json").read_text())
    assert meta["depth_scale"] == 5000.0 and meta["camera"]["width"] == 80 and meta["status"] == "ok"
    assert meta["software"] == index["software"] == software()  # every version that can move a number
    power = np.loadtxt(dataset / "walk-flat-0" / "power.csv", delimiter=",", skiprows=1)
    assert np.mean(np.diff(power[:, 0])) == pytest.approx(1 / 62, rel=0.01)


def test_walk_and_aerial_scans_of_a_track_share_the_terrain(dataset):
    walk = json.loads((dataset / "walk-blocks-0" / "meta.json").read_text())
    aerial = json.loads((dataset / "aerial-blocks-0" / "meta.json").read_text())
    heights = [p["values"]["blocks"]["heights_m"] for p in walk["terrain_record"]["patches"] if p["terrain"] == "blocks"]
    aerial_heights = [p["values"]["blocks"]["heights_m"] for p in aerial["terrain_record"]["patches"]
                      if p["terrain"] == "blocks"]
    assert heights == aerial_heights


def test_one_and_two_workers_give_identical_datasets(tiny_recipe, dataset, tmp_path):
    generate(load_recipe(tiny_recipe), tmp_path / "one", workers=1, progress=False)
    for episode in ("walk-flat-0", "walk-blocks-0", "aerial-blocks-0"):
        a, b = _arrays(dataset, episode), _arrays(tmp_path / "one", episode)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_rerun_skips_complete_episodes(tiny_recipe, dataset):
    before = (dataset / "walk-flat-0" / "meta.json").stat().st_mtime_ns
    assert generate(load_recipe(tiny_recipe), dataset, workers=1, progress=False) == []
    assert (dataset / "walk-flat-0" / "meta.json").stat().st_mtime_ns == before


def test_interrupted_generation_resumes_without_partial_episodes(tmp_path):
    recipe = tmp_path / "slow.toml"
    recipe.write_text(TINY.format(distance=0.6))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cotbench.cli", "generate", str(recipe), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and not any(out.glob(".*.partial-*")):
        time.sleep(0.2)
    time.sleep(1.0)  # mid-episode
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert any(out.glob(".*.partial-*")), "the kill should have caught an episode half-written"
    assert validate(out) != []  # incomplete, and validate says so
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert validate(out) == [] and not list(out.glob(".*.partial-*"))


def test_dask_local_cluster(tiny_recipe, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        done = generate(load_recipe(tiny_recipe), tmp_path / "dask", scheduler=c.scheduler_address, progress=False)
    assert len(done) == 3 and validate(tmp_path / "dask") == []


@pytest.mark.parametrize("text, key", [
    ('[dataset]\nseed = 1\n[[walk]]\nterrian = "flat"\n', "walk[0].terrian"),
    ('[[walk]]\nterrain = "lava"\n', "walk[0].terrain"),
    ('[recording]\nrate_hz = -1\n[[walk]]\nterrain = "flat"\n', "recording.rate_hz"),
    ('[dataset]\nname = "x"\n', "walk"),
    ('[[walk]]\nterrain = "flat"\n[walk.power.battery]\ncapacity_ah = -1\n', "walk[0].power.battery.capacity_ah"),
    ('[[walk]]\nterrain = "flat"\n[walk.power.motor]\nr = 1\n', "walk[0].power.motor"),
    ('[[walk]]\nterrain = "flat"\n[walk.power.battery]\ninitial_soc = 1.5\n', "walk[0].power.battery.initial_soc"),
    ('[dataset]\nmaterials = "none.toml"\n[[walk]]\nterrain = "flat"\n', "dataset.materials"),
    ('[dataset]\nmaterials = 3\n[[walk]]\nterrain = "flat"\n', "dataset.materials"),
    ('[recording]\nrate_hz = 30.0\n[[aerial]]\nterrain = "flat"\nspeed_m_s = 0.01\nlane_spacing_m = 0.1\n', "aerial[0]"),
])
def test_bad_recipes_fail_with_one_clear_message_and_write_nothing(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(RecipeError, match=re.escape(f"'{key}'")):
        load_recipe(path)
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "generate", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and str(path) in proc.stderr
    assert not (tmp_path / "o").exists()


def test_unwritable_out_is_one_message(tiny_recipe, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "generate", str(tiny_recipe), "--out",
                           str(blocker / "data")], capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1 and "not a folder" in proc.stderr


def test_validate_names_the_damage(dataset, tmp_path):
    import shutil

    damaged = tmp_path / "damaged"
    shutil.copytree(dataset, damaged)
    ep = damaged / "walk-blocks-0"
    first_rgb = sorted((ep / "rgb").iterdir())[0]
    first_rgb.write_bytes(b"not a png")
    depth = sorted((ep / "depth").iterdir())[-1]
    import cv2

    cv2.imwrite(str(depth), np.zeros((60, 80), np.uint8))
    lines = (ep / "trajectory.txt").read_text().splitlines()
    (ep / "trajectory.txt").write_text("\n".join(lines[:-1]) + "\n")
    rows = (ep / "rgb.txt").read_text().splitlines()
    (ep / "rgb.txt").write_text("\n".join(rows[:3] + [rows[4], rows[3]] + rows[5:]) + "\n")
    problems = "\n".join(validate(damaged))
    assert "unreadable PNG" in problems and "16-bit" in problems and "poses for" in problems
    assert "out of order" in problems
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "validate", str(damaged)], capture_output=True)
    assert proc.returncode == 1


def test_episode_exports_to_a_ros2_bag(dataset, tmp_path):
    pytest.importorskip("rosbags")
    from rosbags.rosbag2 import Reader

    from cotbench.data.ros.export import export_episode

    export_episode(dataset / "walk-blocks-0", tmp_path / "bag")
    frames = json.loads((dataset / "walk-blocks-0" / "meta.json").read_text())["frames"]
    with Reader(tmp_path / "bag") as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    assert counts["/camera/color/image_raw"] == counts["/camera/depth/image_raw"] == frames
    assert counts["/battery"] > 10 * frames and counts["/joint_states"] == frames


def _same_files(a: Path, b: Path) -> None:
    """Poses, power and every PNG byte for byte (meta.json holds wall times)."""
    for episode in ("walk-flat-0", "walk-blocks-0", "aerial-blocks-0"):
        files = sorted(p.relative_to(a / episode) for p in (a / episode).rglob("*") if p.is_file())
        assert files == sorted(p.relative_to(b / episode) for p in (b / episode).rglob("*") if p.is_file())
        for f in files:
            if f.name != "meta.json":
                assert (a / episode / f).read_bytes() == (b / episode / f).read_bytes(), f


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        return (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_another_seed_into_the_same_folder_is_refused_and_overwrite_replaces(dataset, tmp_path):
    import shutil

    out = tmp_path / "tiny"
    shutil.copytree(dataset, out)
    other = tmp_path / "other.toml"
    other.write_text(TINY.format(distance=0.15).replace("seed = 3", "seed = 4"))
    cmd = [sys.executable, "-m", "cotbench.cli", "generate", str(other), "--out", str(out), "--workers", "2"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 2 and "already holds a different dataset" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    _same_files(dataset, out)  # nothing touched
    assert subprocess.run([*cmd, "--overwrite"], capture_output=True).returncode == 0
    fresh = tmp_path / "fresh"
    generate(load_recipe(other), fresh, workers=2, progress=False)
    _same_files(fresh, out)
    seeds = json.loads((out / "dataset.json").read_text())["seeds"]
    assert all(json.loads((out / n / "meta.json").read_text())["seed"] == s["seed"] for n, s in seeds.items())


@pytest.mark.parametrize("sig", [pytest.param(signal.SIGKILL, marks=pytest.mark.stress), signal.SIGTERM,
                                 pytest.param(signal.SIGINT, marks=pytest.mark.stress)])  # SIGINT: as SIGTERM
def test_a_killed_generate_takes_its_workers_and_the_rerun_matches_a_clean_run(tiny_recipe, dataset, tmp_path, sig):
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "cotbench.cli", "generate", str(tiny_recipe), "--out", str(out), "--workers", "2"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not any(out.glob(".*.partial-*")):
        time.sleep(0.1)
    workers = _children(proc.pid)
    assert workers, "the run should have started its workers"
    os.kill(proc.pid, sig)  # the main process only, not its group
    if sig != signal.SIGKILL:  # and again while it stops its workers: still one line, exit 130
        time.sleep(0.02)
        try:
            os.kill(proc.pid, sig)
        except ProcessLookupError:
            pass
    proc.wait(timeout=30)
    if sig != signal.SIGKILL:  # SIGINT or SIGTERM to the main process alone: one line, exit 130
        message = proc.stderr.read()
        assert proc.returncode == 130 and "interrupted" in message and "Traceback" not in message
    time.sleep(10)
    assert not [w for w in workers if _alive(w)], "a worker outlived the run"
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    assert validate(out) == []
    _same_files(dataset, out)


def _edit_lines(path: Path, edit) -> None:
    lines = path.read_text().splitlines()
    head = [line for line in lines if line.startswith("#")]
    body = [line for line in lines if not line.startswith("#")]
    path.write_text("\n".join(head + edit(body)) + "\n")


def _edit_meta(ep: Path, edit) -> None:
    meta = json.loads((ep / "meta.json").read_text())
    edit(meta)
    (ep / "meta.json").write_text(json.dumps(meta))


def _nan_pose(body):
    t, *rest = body[1].split()
    return [body[0], " ".join([t, "nan", *rest[1:]]), *body[2:]]


def _zero_quaternion(body):
    t, x, y, z, *_ = body[0].split()
    return [" ".join([t, x, y, z, "0", "0", "0", "0"]), *body[1:]]


def _shifted(body):  # every timestamp 0.3 s later: no frame pairs within the readers' 0.02 s
    return [" ".join([f"{float(line.split()[0]) + 0.3:.6f}", *line.split()[1:]]) for line in body]


CORRUPTIONS = {
    "depth 0.3 s late": (lambda ep: _edit_lines(ep / "depth.txt", _shifted), "depth.txt", "within"),
    "poses 0.3 s late": (lambda ep: _edit_lines(ep / "groundtruth.txt", _shifted), "groundtruth.txt", "within"),
    "rgb from another episode": (lambda ep: _edit_lines(ep / "rgb.txt", lambda b: [
        b[0].replace(" rgb/", " ../walk-blocks-0/rgb/"), *b[1:]]), "rgb.txt", "outside the episode"),
    "NaN in groundtruth": (lambda ep: _edit_lines(ep / "groundtruth.txt", _nan_pose), "groundtruth.txt", "finite"),
    "NaN in trajectory": (lambda ep: _edit_lines(ep / "trajectory.txt", _nan_pose), "trajectory.txt", "finite"),
    "NaN in power": (lambda ep: _edit_lines(ep / "power.csv", lambda b: [b[0], "0.5,nan,0.3", *b[2:]]),
                     "power.csv", "line 2"),
    "zero quaternion": (lambda ep: _edit_lines(ep / "groundtruth.txt", _zero_quaternion), "groundtruth.txt",
                        "unit length"),
    "shuffled poses": (lambda ep: _edit_lines(ep / "trajectory.txt", lambda b: b[::-1]), "trajectory.txt",
                       "out of order"),
    "header-only power": (lambda ep: _edit_lines(ep / "power.csv", lambda b: b[:1]), "power.csv", "needs power"),
    "garbage power": (lambda ep: (ep / "power.csv").write_bytes(b"\x00\xffgarbage\n1,2\n"), "power.csv", "header"),
    "wrong type in meta": (lambda ep: _edit_meta(ep, lambda m: m["camera"].update(cx="a")), "meta.json",
                           "camera.cx"),
    "changed kind": (lambda ep: _edit_meta(ep, lambda m: m.update(kind="flight")), "meta.json", "kind"),
    "another terrain named": (lambda ep: _edit_meta(ep, lambda m: m.update(terrain="blocks")), "meta.json",
                              "holds only"),
    "other terrain types": (lambda ep: _edit_meta(ep, lambda m: m.update(terrain_types=["blocks", "flat"])),
                            "meta.json", "terrain_types"),
    "mass 0": (lambda ep: _edit_meta(ep, lambda m: m["robot"].update(mass_kg=0)), "meta.json", "mass_kg"),
    "frames not the row count": (lambda ep: _edit_meta(ep, lambda m: m.update(frames=m["frames"] + 3)), "meta.json",
                                 "frames"),
    "rgb of the wrong size": (lambda ep: __import__("cv2").imwrite(str(sorted((ep / "rgb").iterdir())[0]),
                                                                   np.zeros((30, 40, 3), np.uint8)), ".png",
                              "pixels"),
    "no label map": (lambda ep: (ep / "terrain_labels.png").unlink(), "terrain_labels.png", "label map"),
}


@pytest.mark.parametrize("corruption", list(CORRUPTIONS))
def test_validate_and_the_readers_refuse_each_corruption_naming_the_file(dataset, tmp_path, corruption):
    import shutil

    from cotbench.data.dataset import DatasetError
    from cotbench.perception.pairs import walk_pairs

    damage, file, word = CORRUPTIONS[corruption]
    damaged = tmp_path / "damaged"
    shutil.copytree(dataset, damaged)
    damage(damaged / "walk-flat-0")
    problems = validate(damaged)
    assert any(file in p and word in p for p in problems), problems
    with pytest.raises(DatasetError, match=word):
        list(walk_pairs(damaged / "walk-flat-0", ["Lab-M"]))


def test_validate_refuses_an_episode_listed_twice(dataset, tmp_path):
    import shutil

    twice = tmp_path / "twice"
    shutil.copytree(dataset, twice)
    index = json.loads((twice / "dataset.json").read_text())
    index["episodes"].append(index["episodes"][0])
    (twice / "dataset.json").write_text(json.dumps(index))
    assert any("listed 2 times" in p for p in validate(twice))


def _to_folder(path: Path) -> None:
    path.unlink()
    path.mkdir()


@pytest.mark.parametrize("file, damage, word", [
    ("dataset.json", lambda p: p.write_bytes(b"\xff\xfe{}"), "not UTF-8"),
    ("dataset.json", _to_folder, "a folder"),
    ("walk-flat-0/meta.json", _to_folder, "a folder"),
])
def test_validate_says_what_is_wrong_with_a_json_file_that_is_no_text(dataset, tmp_path, file, damage, word):
    import shutil

    damaged = tmp_path / "damaged"
    shutil.copytree(dataset, damaged)
    damage(damaged / file)
    assert any(file.split("/")[-1] in p and word in p for p in validate(damaged)), validate(damaged)


def test_features_refuses_damaged_data_with_validate_s_words(dataset, tmp_path):
    import shutil

    damaged = tmp_path / "damaged"
    shutil.copytree(dataset, damaged)
    _edit_meta(damaged / "walk-blocks-0", lambda m: m["camera"].pop("cx"))
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "features", str(damaged / "walk-blocks-0"),
                           "--features", "Lab-M", "--out", str(tmp_path / "f.csv")], capture_output=True, text=True)
    assert proc.returncode == 2 and "camera.cx" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "f.csv").exists()
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "validate", str(damaged)], capture_output=True,
                          text=True)
    assert proc.returncode == 1 and "camera.cx" in proc.stderr and "WARN" not in proc.stderr


def test_the_power_log_is_written_to_the_walks_end(tmp_path):
    """Every 62 Hz sample of the walk, also those after its last frame: a walk shorter
    than one frame period (one frame, at its start) still has its whole log."""
    recipe = tmp_path / "short.toml"
    recipe.write_text('[dataset]\nname = "short"\nseed = 0\n[recording]\nrate_hz = 0.05\nwidth_px = 80\n'
                      'height_px = 60\n[[walk]]\nterrain = "flat"\ndistance_m = 0.04\n')
    generate(load_recipe(recipe), tmp_path / "out", workers=1, progress=False)
    episode = tmp_path / "out" / "walk-flat-0"
    assert json.loads((episode / "meta.json").read_text())["frames"] == 1
    t = np.loadtxt(episode / "power.csv", delimiter=",", skiprows=1, ndmin=2)[:, 0]
    assert t[-1] > 1.0  # the walk lasted seconds after its one frame
    assert np.diff(t).max() <= 1 / 62 + 0.002 + 1e-9  # no sample missing: one each 62 Hz period, on a 2 ms step


def test_a_walks_electrics_are_chosen_in_its_recipe_and_recorded(tmp_path):
    """A bigger battery and a hungrier computer for one walk: recorded in its meta.json, and
    its power log draws the 5 W more (behind the 85 % converter); the other walk keeps the
    defaults."""
    recipe = tmp_path / "power.toml"
    recipe.write_text('[dataset]\nname = "power"\nseed = 0\n[recording]\nrate_hz = 0.05\nwidth_px = 80\n'
                      'height_px = 60\n[[walk]]\nterrain = "flat"\ndistance_m = 0.04\n'
                      '[[walk]]\nterrain = "flat"\ndistance_m = 0.04\n[walk.power.battery]\ncapacity_ah = 5.0\n'
                      '[walk.power.electronics]\ncomputer_w = 7.5\n')
    generate(load_recipe(recipe), tmp_path / "out", workers=2, progress=False)
    metas = [json.loads((tmp_path / "out" / f"walk-flat-{k}" / "meta.json").read_text()) for k in (0, 1)]
    assert [m["robot"]["power"]["battery"]["capacity_ah"] for m in metas] == [2.2, 5.0]
    assert [m["robot"]["power"]["electronics"]["computer_w"] for m in metas] == [2.5, 7.5]
    power = [np.loadtxt(tmp_path / "out" / f"walk-flat-{k}" / "power.csv", delimiter=",", skiprows=1)
             for k in (0, 1)]
    mean_w = [float(np.mean(p[:, 1] * p[:, 2])) for p in power]
    assert 4.5 < mean_w[1] - mean_w[0] < 7.5  # 5 W / 0.85, give or take the two walks' motions


def test_a_recipes_materials_make_other_episodes_and_are_recorded(tmp_path):
    """A materials file named in ``[dataset]``: every episode is built of it (the walk and
    the aerial scan record its values and hash), its jobs hash otherwise than the built-in
    ground's, and the same values in another file (comments, key order) hash alike."""
    from cotbench.data.generate import job_sha1

    (tmp_path / "ground.toml").write_text("[pvc]\nfriction = 0.65\n")
    (tmp_path / "same.toml").write_text("# the same ground\n[pvc]\nfriction = 0.650\n")
    body = RECORDING + '[[walk]]\nterrain = "flat"\ndistance_m = 0.04\n[[aerial]]\nterrain = "flat"\n'
    for name, line in (("plain", ""), ("ground", 'materials = "ground.toml"\n'), ("same", 'materials = "same.toml"\n')):
        (tmp_path / f"{name}.recipe.toml").write_text(f'[dataset]\nname = "m"\nseed = 0\n{line}' + body)
    plain, ground, same = (load_recipe(tmp_path / f"{n}.recipe.toml") for n in ("plain", "ground", "same"))
    assert [job_sha1(j) for j in ground.jobs] == [job_sha1(j) for j in same.jobs]
    assert not {job_sha1(j) for j in ground.jobs} & {job_sha1(j) for j in plain.jobs}
    generate(ground, tmp_path / "out", workers=2, progress=False)
    assert validate(tmp_path / "out") == []
    for episode in ("walk-flat-0", "aerial-flat-0"):
        record = json.loads((tmp_path / "out" / episode / "meta.json").read_text())["terrain_record"]
        assert record["materials"]["values"] == {"pvc.friction": 0.65}
        assert 0.65 * 0.75 / 0.8 <= record["floor"]["friction"] <= 0.65 * 0.85 / 0.8


def test_a_walk_on_a_loose_sheet_records_its_displacement_per_frame(tmp_path):
    recipe = tmp_path / "sheet.toml"
    recipe.write_text('[dataset]\nname = "sheet"\nseed = 0\n' + RECORDING + '[[walk]]\nterrain = "black"\n'
                      'distance_m = 0.15\n[[walk]]\nterrain = "flat"\ndistance_m = 0.05\n')
    out = tmp_path / "out"
    generate(load_recipe(recipe), out, workers=1, progress=False)
    assert validate(out) == []
    assert not (out / "walk-flat-0" / "sheet.npz").exists()  # no sheet, no file
    ep = out / "walk-black-0"
    rgb_t = [t for t, _ in read_tum_list(ep / "rgb.txt")]
    with np.load(ep / "sheet.npz") as sheet:
        assert np.array_equal(sheet["t"], rgb_t)
        u = sheet["sheet_0_u_m"]
        x0, x1, y0, y1 = sheet["sheet_0_bounds_m"]
    assert u.shape[0] == len(rgb_t) and u.shape[3] == 2 and x0 < x1 and y0 < y1
    assert np.abs(u[0]).max() < np.abs(u[-1]).max() < 0.02  # the feet moved it, by mm
    (ep / "sheet.npz").write_bytes(b"PK\x03\x04 damaged")
    assert any("sheet.npz" in p and "readable" in p for p in validate(out))


def test_an_episode_past_the_task_timeout_ends_the_run_in_one_line_naming_it(tmp_path):
    recipe = tmp_path / "slow.toml"
    recipe.write_text('[dataset]\nname = "slow"\nseed = 0\n[recording]\nrate_hz = 0.5\nwidth_px = 80\n'
                      'height_px = 60\n[[walk]]\nterrain = "blocks"\ndistance_m = 1.0\n')
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "generate", str(recipe), "--out", str(tmp_path / "o"),
                           "--workers", "1", "--task-timeout", "0.5"], capture_output=True, text=True)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "episode walk-blocks-0" in lines[0] and "task timeout of 0.5 s" in lines[0]
    assert not (tmp_path / "o" / "walk-blocks-0").exists() and not list((tmp_path / "o").glob(".*partial*"))
