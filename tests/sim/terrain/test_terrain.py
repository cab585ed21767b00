import json

import mujoco
import numpy as np
import pytest

from sim.episode import Walk, WalkConfig
from sim.terrain import TERRAIN_TYPES, Course, LayoutError, PatchMap, Segment, build_arena, load_layout
from sim.terrain.layout import label_map, terrain_at, write_label_map


def _geometry(model: mujoco.MjModel) -> np.ndarray:
    return np.concatenate([model.geom_pos.ravel(), model.geom_size.ravel(), model.mesh_vert.ravel()])


@pytest.mark.parametrize("terrain", TERRAIN_TYPES)
def test_same_seed_same_terrain(terrain):
    a, rec_a, _ = build_arena(Course.single(terrain), 3)
    b, rec_b, _ = build_arena(Course.single(terrain), 3)
    assert np.array_equal(_geometry(a.compile()), _geometry(b.compile()))
    assert json.dumps(rec_a) == json.dumps(rec_b)


@pytest.mark.parametrize("terrain", ["blocks", "grass_rough", "black_rough", "black"])
def test_different_seeds_give_different_fields(terrain):
    a = _geometry(build_arena(Course.single(terrain), 1)[0].compile())
    b = _geometry(build_arena(Course.single(terrain), 2)[0].compile())
    assert a.shape != b.shape or not np.array_equal(a, b)


def test_blocks_have_heights_and_slopes_in_their_ranges():
    _, record, _ = build_arena(Course.single("blocks"), 0)
    values = record["patches"][1]["values"]["blocks"]
    heights = np.array(values["heights_m"])
    low, high = values["height_limits_m"]
    pitch = values["pitch_m"]
    assert heights.shape == (round(2.7 / pitch), round(0.8 / pitch))  # the 2.7 m x 0.8 m patch
    assert heights.min() >= low and heights.max() <= high and heights.std() > 0.005


def test_covers_rest_on_the_highest_tops_turf_carrying_the_spans_fabric_hanging_loose():
    from sim.terrain.geometry import block_field, cover_surface_m

    params = {"pitch_m": 0.1, "gap_m": 0.005, "base_height_m": 0.03, "plateau_amplitude_m": 0.01,
              "rugged_amplitude_m": 0.02, "rugged_fraction": 0.5, "height_limits_m": [0.01, 0.07],
              "top_slope_deg": [0.0, 10.0]}
    field = block_field((0.0, 1.0), (0.0, 0.5), params, np.random.default_rng(0))
    x, y = np.meshgrid(np.linspace(0.001, 0.999, 300), np.linspace(0.001, 0.499, 150))
    block = field.top_m(x, y)
    cover = cover_surface_m(field, 0.008, x, y)
    on_block = block > 0
    # a cover's corners sit a gap's half beyond the block's, so over a sloped top it may
    # come a little under its thickness (slope x gap / 2 at most)
    assert np.all(cover[on_block] >= block[on_block] + 0.008 - 0.003)
    assert (cover[on_block] - block[on_block]).max() > 0.02  # it spans steps down to lower blocks
    assert np.all(block[~on_block] == 0.0)  # the gaps go down to the floor
    for terrain, loose in (("grass_rough", False), ("black_rough", True)):
        _, record, (grid,) = build_arena(Course.single(terrain), 0)
        assert record["patches"][1]["values"]["cover"]["loose"] is loose
        depth = grid.z0_m - grid.base_m
        thickness = record["patches"][1]["values"]["cover"]["thickness_m"]
        if loose:  # only the sheet carries: the rest of the depth over the gaps and steps is air
            assert np.allclose(grid.void_m, np.maximum(depth - thickness, 0.0))
            assert (grid.void_m > 0.01).mean() > 0.1
        else:
            assert np.all(grid.void_m == 0.0)
    _, record, (grid,) = build_arena(Course.single("black"), 0)  # the fabric's folds are hollow
    layer = record["patches"][1]["values"]["layer"]
    assert layer["loose"] and layer["folds"] > 0
    assert np.allclose(grid.void_m, grid.z0_m - layer["thickness_m"]) and grid.void_m.max() > 0.004


def test_label_map_is_georeferenced(tmp_path):
    course = Course((Segment("flat", 1.0), Segment("blocks", 2.0)))
    labels, georef = label_map(course)
    assert labels.dtype == np.uint8 and georef["resolution_m"] == 0.01
    assert terrain_at(course, np.array([[0.5, 0.0], [1.5, 0.1], [2.85, 0.0], [-0.3, 0.0], [5.0, 0.0]])) == [
        "flat", "blocks", "flat", "flat", "none"]
    write_label_map(course, tmp_path / "terrain_labels.png")
    meta = json.loads((tmp_path / "terrain_labels.json").read_text())
    assert meta["classes"]["3"] == "blocks" and (tmp_path / "terrain_labels.png").stat().st_size > 0


def test_patch_map_from_toml(tmp_path):
    path = tmp_path / "map.toml"
    path.write_text('[patch_map]\ncell_m = 0.5\nrows = [["flat", "grass"], ["black", "blocks"]]\n')
    layout = load_layout(path)
    assert isinstance(layout, PatchMap) and len(layout.patches()) == 5
    assert terrain_at(layout, np.array([[0.75, 0.25]])) == ["blocks"]


@pytest.mark.parametrize(
    "text, key",
    [('[course]\n[[course.segment]]\nterrain = "lava"\n', "course.segment[0].terrain"),
     ('[course]\n[[course.segment]]\nterrain = "flat"\nlength_m = -1\n', "course.segment[0].length_m"),
     ('[course]\n[[course.segment]]\nlength_m = 2\n', "course.segment[0].terrain"),
     ('[course]\nwidth_m = 0.8\n', "course.segment"),
     ('[course]\nwdth_m = 0.8\n[[course.segment]]\nterrain = "flat"\n', "course.wdth_m"),
     ('[patch_map]\nrows = [["flat", "mud"]]\n', "patch_map.rows[0][1]"),
     ('[patch_map]\ncell_m = 0\nrows = [["flat"]]\n', "patch_map.cell_m"),
     ("[track]\n", "course")],
)
def test_bad_layout_files_name_file_key_and_expectation(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(LayoutError) as err:
        load_layout(path)
    message = str(err.value)
    assert str(path) in message and f"'{key}'" in message and "expected" in message
    assert "\n" not in message


def test_no_foot_penetrates_blocks_or_floor_by_more_than_5_mm():
    walk = Walk(WalkConfig(terrain="blocks", distance_m=0.8, seed=0))
    model, data = walk.robot.model, walk.robot.data
    feet = {model.geom(f"{leg}_foot").id for leg in ("lf", "lm", "lr", "rf", "rm", "rr")}
    rigid = {i for i in range(model.ngeom) if model.geom(i).name.startswith("block") or model.geom(i).name == "floor"}
    deepest = 0.0
    on_blocks = 0
    for _ in walk:
        for c in data.contact[: data.ncon]:
            pair = {int(c.geom1), int(c.geom2)}
            if pair & feet and pair & rigid:
                deepest = min(deepest, float(c.dist))
                on_blocks += int(bool(pair & (rigid - {model.geom("floor").id})))
    assert walk.status == "ok" and on_blocks > 100
    assert deepest > -0.005


def _block_heights(difficulty: float) -> np.ndarray:
    _, record, _ = build_arena(Course.single("blocks", 3.0, difficulty), 5)
    patch = next(p for p in record["patches"] if p["terrain"] == "blocks")
    return np.array(patch["values"]["blocks"]["heights_m"])


def test_difficulty_scales_the_blocks_from_level_to_the_full_spread():
    assert np.ptp(_block_heights(0.0)) < 0.005
    full = _block_heights(1.0)
    _, default, _ = build_arena(Course.single("blocks", 3.0), 5)
    assert np.array_equal(full, np.array(next(p for p in default["patches"]
                                               if p["terrain"] == "blocks")["values"]["blocks"]["heights_m"]))
    assert np.ptp(_block_heights(0.0)) < np.ptp(_block_heights(0.5)) < np.ptp(full)


def test_difficulty_thins_soft_layers_and_moves_their_friction_toward_the_bare_floor():
    layers = []
    for d in (0.0, 1.0):
        _, record, _ = build_arena(Course.single("black", 3.0, d), 2)
        layers.append(next(p for p in record["patches"] if p["terrain"] == "black")["values"]["layer"])
    assert layers[0]["thickness_m"] == 0.0 and layers[0]["folds"] == 0 and layers[1]["thickness_m"] == 0.005
    assert layers[0]["underside"]["friction"] > 0.75 > 0.4 > layers[1]["underside"]["friction"]


def test_a_course_file_takes_a_difficulty_per_segment(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('[course]\n[[course.segment]]\nterrain = "blocks"\ndifficulty = 0.25\n')
    assert load_layout(path).segments[0].difficulty == 0.25
    path.write_text('[course]\n[[course.segment]]\nterrain = "blocks"\ndifficulty = 2\n')
    with pytest.raises(LayoutError, match=r"course.segment\[0\].difficulty': expected a number in \[0, 1\], got 2"):
        load_layout(path)


def test_a_walks_terrain_seed_is_the_previews():
    """`walk --terrain-seed 5` walks the terrain `terrain preview --terrain-seed 5` shows."""
    walked = Walk(WalkConfig(terrain="blocks", terrain_seed=5, distance_m=0.1, seed=9)).terrain_record
    shown = build_arena(Course.single("blocks", 3.0), 5)[1]
    assert walked["patches"] == shown["patches"] and walked["seed_entropy"] == shown["seed_entropy"]
