"""Costmaps: the files read back by their users' rules, the planner's optimum, the CLI."""

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from cotbench.data.dataset import DatasetError
from cotbench.maps import mapfiles
from cotbench.maps.costmap import Costmap, CellGrid
from cotbench.maps.planning import PlanError, plan_path, read_waypoints, write_waypoints
from tests.recipes import PAIRING_RECORDING


def synthetic(shape=(12, 16), cell_m=0.05, origin=(-0.6, -0.3), seed=0, unknown=0.1) -> Costmap:
    rng = np.random.default_rng(seed)
    cot = rng.uniform(40.0, 80.0, shape).astype(np.float32)
    cot[rng.random(shape) < unknown] = np.nan
    std = np.where(np.isfinite(cot), rng.uniform(1, 5, shape), np.nan).astype(np.float32)
    count = np.where(np.isfinite(cot), 50, 3).astype(np.int32)
    elevation = rng.uniform(0, 0.1, shape).astype(np.float32)
    return Costmap(CellGrid(origin, cell_m, shape), cot, std, count, elevation, np.ones((*shape, 3), np.float32),
                   {"learner": "igmn"})


def read_nav2(yaml_path: Path) -> tuple[np.ndarray, dict]:
    """nav2 map_server's loadMapFromFile (mode scale), as documented in its map_io.cpp:
    shade = mean of R, G, B / 255; occ = 1 - shade (negate 0); alpha not opaque -> -1;
    occ > occupied_thresh -> 100; occ < free_thresh -> 0; else rint((occ - free) /
    (occupied - free) * 100). Image row 0 is the map's highest row."""
    doc = yaml.safe_load(yaml_path.read_text())
    assert doc["mode"] == "scale" and doc["negate"] == 0
    image = cv2.imread(str(yaml_path.parent / doc["image"]), cv2.IMREAD_UNCHANGED)
    if image.ndim == 2:
        gray, alpha = image.astype(float), np.full(image.shape, 255)
    else:
        gray, alpha = image[..., :3].astype(float).mean(axis=2), image[..., 3]
    occ = 1.0 - gray / 255.0
    free, occupied = doc["free_thresh"], doc["occupied_thresh"]
    cells = np.rint((occ - free) / (occupied - free) * 100.0)
    cells = np.where(occ > occupied, 100, np.where(occ < free, 0, cells))
    cells = np.where(alpha != 255, -1, cells)
    return cells[::-1].astype(int), doc


def test_nav2_maps_give_back_the_cot_within_one_level(tmp_path):
    costmap = synthetic()
    mapfiles.write_nav2(costmap, tmp_path)
    scale = mapfiles.CostScale.of(costmap)
    known = costmap.known
    for name, unknown_level in (("nav2.yaml", -1), ("nav2_pgm.yaml", 100)):
        cells, doc = read_nav2(tmp_path / name)
        assert cells.shape == costmap.grid.shape
        assert doc["resolution"] == pytest.approx(0.05) and doc["origin"][:2] == pytest.approx([-0.6, -0.3])
        assert (cells[~known] == unknown_level).all()
        assert np.abs(scale.cot(cells[known]) - costmap.cot[known]).max() <= scale.level_width
    assert (tmp_path / "nav2.pgm").read_bytes().startswith(b"P5")


def test_geotiff_reads_back_with_rasterio(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    costmap = synthetic()
    mapfiles.write_geotiff(costmap, tmp_path / "c.tif")
    with rasterio.open(tmp_path / "c.tif") as src:
        assert src.count == 4 and src.dtypes[0] == "float32" and src.nodata == mapfiles.NODATA
        assert list(src.descriptions) == ["cot", "std", "count", "elevation"]
        x0, x1, y0, y1 = costmap.grid.extent_m()
        assert (src.bounds.left, src.bounds.bottom, src.bounds.right, src.bounds.top) == pytest.approx((x0, y0, x1, y1))
        cot = src.read(1, masked=True)[::-1]
    assert np.array_equal(cot.mask, ~costmap.known)
    assert np.array_equal(cot.filled(np.nan), costmap.cot, equal_nan=True)


def corridor() -> Costmap:
    """Three rows: the middle one (start and goal) costs 5, the top one 1, the bottom 9."""
    cot = np.array([[9.0] * 21, [5.0] * 21, [1.0] * 21], np.float32)
    shape = cot.shape
    return Costmap(CellGrid((0.0, 0.0), 0.1, shape), cot, None, np.full(shape, 50, np.int32),
                   np.zeros(shape, np.float32), np.ones((*shape, 3), np.float32))


def test_plan_finds_the_known_optimal_path():
    planned = plan_path(corridor(), (0.05, 0.15), (2.05, 0.15), simplify_m=0.0)
    # straight up, 20 cells along the cheap row, straight down: 3 + 20 + 3 cells' worth, where
    # the middle row would cost 100 and the diagonals in and out 2 sqrt(2) 3 + 18 = 26.5
    assert planned.cells.tolist() == [[1, 0], *([2, c] for c in range(21)), [1, 20]]
    optimum = 3.0 + 20.0 + 3.0
    assert planned.cost_m == pytest.approx(optimum * 0.1)


def test_plan_refuses_what_it_cannot_do():
    costmap = synthetic(unknown=0.0)
    with pytest.raises(PlanError, match="outside"):
        plan_path(costmap, (5.0, 0.0), (0.0, 0.0))
    costmap.cot[0, 0] = np.nan
    with pytest.raises(PlanError, match="unknown"):
        plan_path(costmap, (-0.3, 0.0), (-0.58, -0.28))
    assert len(plan_path(costmap, (-0.3, 0.0), (-0.58, -0.28), unknown_cot=100.0).waypoints_m) >= 2
    costmap.cot[:, 5] = np.nan
    with pytest.raises(PlanError, match="no path"):
        plan_path(costmap, (-0.5, 0.0), (0.1, 0.0))
    with pytest.raises(PlanError, match="same point"):
        plan_path(costmap, (-0.3, 0.0), (-0.3, 0.0))


@pytest.mark.parametrize("damage, word", [
    (lambda doc, layers: doc.update(cell_m=0.0), "positive cell"),
    (lambda doc, layers: doc.update(cell_m=-0.1), "positive cell"),
    (lambda doc, layers: doc.update(origin_m=[float("nan"), 0.0]), "finite origin"),
    (lambda doc, layers: layers["cot"].__setitem__((0, 0), -5.0), "negative or infinite"),
    (lambda doc, layers: layers["std"].__setitem__((0, 0), float("inf")), "negative or infinite"),
])
def test_a_costmap_with_impossible_values_is_damaged(tmp_path, damage, word):
    import json

    folder = synthetic().save(tmp_path / "c")
    doc = json.loads((folder / "costmap.json").read_text())
    with np.load(folder / "layers.npz") as z:
        layers = {k: z[k].copy() for k in z.files}
    damage(doc, layers)
    (folder / "costmap.json").write_text(json.dumps(doc))
    np.savez(folder / "layers.npz", **layers)
    with pytest.raises(DatasetError, match=word):
        Costmap.load(folder)


def test_waypoints_round_trip_and_bad_files_name_the_line(tmp_path):
    path = write_waypoints(tmp_path / "w.csv", np.array([[0.0, 1.0], [2.5, -1.25]]))
    assert read_waypoints(path) == ((0.0, 1.0), (2.5, -1.25))
    path.write_text("x_m,y_m\n0,1\n2,nan\n")
    with pytest.raises(ValueError, match="line 3"):
        read_waypoints(path)


def test_a_saved_costmap_loads_as_it_was(tmp_path):
    costmap = synthetic()
    loaded = Costmap.load(costmap.save(tmp_path / "c"))
    assert loaded.grid == costmap.grid and loaded.meta == costmap.meta
    for name, layer in costmap.layers().items():
        assert np.array_equal(loaded.layers()[name], layer, equal_nan=True)


# --------------------------------------------------------------------------- from data, through the CLI

RECIPE = f"""[dataset]
name = "costmap-ci"
seed = 3
{PAIRING_RECORDING}[[walk]]
course = "map.toml"
path = [[-0.3, 0.25], [0.8, 0.25]]
[[aerial]]
course = "map.toml"
lane_spacing_m = 0.5
speed_m_s = 0.5
"""


@pytest.fixture(scope="module")
def mapped(tmp_path_factory):
    root = tmp_path_factory.mktemp("costmap")
    (root / "map.toml").write_text('[patch_map]\ncell_m = 0.5\nrows = [["flat", "blocks"], ["grass", "flat"]]\n')
    (root / "recipe.toml").write_text(RECIPE)
    run = [sys.executable, "-m", "cotbench.cli"]
    subprocess.run([*run, "generate", str(root / "recipe.toml"), "--out", str(root / "data"), "--workers", "2"],
                   check=True, capture_output=True)
    proc = subprocess.run([*run, "costmap", str(root / "data"), "--out", str(root / "map"), "--cell", "0.1"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return root


def test_costmap_writes_every_file_from_a_dataset(mapped):
    out = mapped / "map"
    for name in ("layers.npz", "costmap.json", "nav2.yaml", "nav2.png", "nav2.pgm", "nav2_pgm.yaml",
                 "nav2_scale.json", "costmap.png"):
        assert (out / name).is_file(), name
    pytest.importorskip("rasterio")
    assert (out / "costmap.tif").is_file()
    costmap = Costmap.load(out)
    assert costmap.std is not None and costmap.meta["learning_pairs"] > 0
    assert costmap.known.mean() > 0.5 and (costmap.count[~costmap.known] < 20).all()
    assert np.isfinite(costmap.cot[costmap.known]).all() and (costmap.std[costmap.known] >= 0).all()


def test_plan_writes_waypoints_a_walk_can_follow(mapped, tmp_path):
    run = [sys.executable, "-m", "cotbench.cli"]
    proc = subprocess.run([*run, "plan", str(mapped / "map"), "--start=-0.3,0.25", "--goal=0.75,-0.25",
                           "--out", str(tmp_path / "p")], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    waypoints = read_waypoints(tmp_path / "p.csv")
    assert waypoints[0] == (-0.3, 0.25) and waypoints[-1] == (0.75, -0.25)
    assert (tmp_path / "p.png").is_file()
    walked = subprocess.run([*run, "walk", "--costmap", str(mapped / "map"), "--path", str(tmp_path / "p.csv"),
                             "--json"], capture_output=True, text=True)
    summary = json.loads(walked.stdout)  # the mapped terrain: the aerial scan's patch map, its terrain seed
    assert summary["course"] == "map" and summary["terrain_types"] == ["blocks", "flat", "grass"], walked.stderr


@pytest.mark.parametrize("args, word", [
    (["plan", "{map}", "--start=9,9", "--goal=0,0", "--out", "{tmp}/p"], "outside"),
    (["plan", "{map}", "--start=0,0", "--goal=x", "--out", "{tmp}/p"], "X,Y"),
    (["plan", "{tmp}", "--start=0,0", "--goal=0.5,0", "--out", "{tmp}/p"], "costmap"),
    (["costmap", "{data}", "--learner", "oracle", "--out", "{tmp}/m"], "learner"),
    (["costmap", "{data}", "--feature", "Wave", "--out", "{tmp}/m"], "images"),
    (["costmap", "{tmp}", "--out", "{tmp}/m"], "dataset.json"),
    (["costmap", "{data}", "--min-points", "1000000", "--out", "{tmp}/m"], "lower --min-points"),
    (["walk", "--path", "{tmp}/none.csv"], "none.csv"),
    (["plan", "{map}", "--start=0,0", "--goal=0.5,0", "--out", "{map}/costmap"], "own picture"),
])
def test_bad_costmap_and_plan_requests_give_one_line(mapped, tmp_path, args, word):
    fill = {"map": str(mapped / "map"), "data": str(mapped / "data"), "tmp": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", *(a.format(**fill) for a in args)],
                          capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and "Traceback" not in proc.stderr


def test_walks_over_another_terrain_are_refused(mapped, tmp_path):
    import json
    import shutil

    from cotbench.maps.costmap import build_costmap
    from cotbench.data.dataset import DatasetError

    data = tmp_path / "data"
    shutil.copytree(mapped / "data", data)
    meta_path = data / "walk-map-0" / "meta.json"
    meta = json.loads(meta_path.read_text())
    meta["terrain_seed"] += 1  # as if it had walked another build of the map
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(DatasetError, match="no walk over the terrain"):
        build_costmap(data)
    with pytest.raises(DatasetError, match="cannot pair"):
        build_costmap(data, walks=["walk-map-0"])
