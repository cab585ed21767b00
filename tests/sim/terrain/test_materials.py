"""Materials: the ground's uncertain parameters set by name, wherever their material lies."""

from __future__ import annotations

import numpy as np
import pytest

from sim.terrain import TERRAIN_TYPES, spec_for, terrain_type
from sim.terrain.materials import (BUILT_IN, GROUND_PARAMETERS, PARAMETERS, Materials, MaterialsError, acts_on,
                                   as_materials)

SPECS = tuple(terrain_type(t).spec for t in TERRAIN_TYPES)


def _drawn(terrain: str, materials: Materials, seed: int = 4) -> dict:
    return spec_for(terrain, materials=materials).draw(np.random.default_rng(seed))


def test_built_in_materials_are_the_catalogue():
    for spec in SPECS:
        assert BUILT_IN.apply(spec) is spec
        assert spec_for(spec.name) == spec


def test_each_default_is_the_built_in_ground():
    """Every parameter at its default draws the built-in values (up to round-off of the scaling)."""
    for p in GROUND_PARAMETERS:
        at_default = Materials({p.name: p.default})
        for t in TERRAIN_TYPES:
            a, b = _drawn(t, BUILT_IN), _drawn(t, at_default)
            assert np.allclose(_numbers(a), _numbers(b), rtol=1e-12, atol=0), (p.name, t)
        assert p.accepts[0] <= p.low <= p.default <= p.high <= p.accepts[1], p.name


def _numbers(tree) -> list[float]:
    if isinstance(tree, dict):
        return [x for k in sorted(tree) for x in _numbers(tree[k])]
    if isinstance(tree, list):
        return [x for v in tree for x in _numbers(v)]
    return [float(tree)] if isinstance(tree, int | float) and not isinstance(tree, bool) else []


def test_a_drawn_range_keeps_its_quantile_and_relative_width():
    """Common random numbers: the same seed draws the same quantile of the moved range."""
    doubled = {name: 2.0 * PARAMETERS[name].default for name in ("fabric.friction_deg", "fabric.underside_friction")}
    base = _drawn("black", BUILT_IN)["layer"]
    moved = _drawn("black", Materials(doubled))["layer"]
    assert moved["soil"]["friction_deg"] == pytest.approx(base["soil"]["friction_deg"] * 2.0)
    assert moved["underside"]["friction"] == pytest.approx(base["underside"]["friction"] * 2.0)
    cover = _drawn("black_rough", Materials({"fabric.friction_deg": doubled["fabric.friction_deg"]}))["cover"]
    assert cover["soil"]["friction_deg"] == pytest.approx(_drawn("black_rough", BUILT_IN)["cover"]["soil"]
                                                         ["friction_deg"] * 2.0)


def test_where_each_parameter_acts():
    where = {p.name: acts_on(p.name, SPECS) for p in GROUND_PARAMETERS}
    assert where["fabric.friction_deg"] == ("black", "black_rough")
    assert where["fabric.layer_thickness_m"] == ("black",)
    assert where["fabric.cover_thickness_m"] == ("black_rough",)
    assert where["fabric.fold_height_m"] == ("black",)
    assert where["turf.cohesion_pa"] == ("grass", "grass_rough")
    assert where["wood.friction"] == ("blocks",)  # covered blocks: the cover's underside grips the wood
    assert where["pvc.friction"] == TERRAIN_TYPES
    assert all(where.values()), "a parameter that moves no terrain"


@pytest.mark.parametrize("material", ["fabric", "turf"])
def test_the_unloading_stiffness_stays_above_every_loading_slope(material):
    """K_e follows k_phi at a fixed plastic share, and the lowest accepted share keeps it
    above every k_phi drawn (SCM's requirement)."""
    terrain = "black" if material == "fabric" else "grass"
    low = PARAMETERS[f"{material}.plastic_share"].accepts[0]
    for values in ({f"{material}.bekker_kphi": PARAMETERS[f"{material}.bekker_kphi"].high},
                   {f"{material}.plastic_share": low}):
        spec = spec_for(terrain, materials=Materials(values))
        soil = spec.layer.soil
        assert soil.elastic_k_pa_m > soil.bekker_kphi.high
    stiffer = spec_for(terrain, materials=Materials({f"{material}.bekker_kphi": 2 * PARAMETERS[
        f"{material}.bekker_kphi"].default})).layer.soil
    assert stiffer.elastic_k_pa_m == pytest.approx(2 * terrain_type(terrain).spec.layer.soil.elastic_k_pa_m)


def test_a_materials_file(tmp_path):
    path = tmp_path / "ground.toml"
    path.write_text("[fabric]\nfriction_deg = 30\nunderside_friction = 0.5\n\n[wood]\nfriction = 0.6\n\n"
                    "[calibration]\nnote = 'read by no walk'\n")
    m = as_materials(path)
    assert m.values == {"fabric.friction_deg": 30.0, "fabric.underside_friction": 0.5, "wood.friction": 0.6}
    assert m.record() == {"values": m.values, "sha1": m.digest()}
    path.write_text("[wood]\nfriction = 0.6\n[fabric]\nunderside_friction = 0.5\nfriction_deg = 30.0 # same\n")
    assert as_materials(path).digest() == m.digest()


@pytest.mark.parametrize("text, message", [
    ("[lava]\nfriction = 1\n", "key 'lava': expected one of the keys"),
    ("[fabric]\ncohesion_pa = 5\n", "key 'fabric.cohesion_pa': expected one of the keys"),
    ("[fabric]\nfriction_deg = 90\n", "key 'fabric.friction_deg': expected a number in [1, 60] deg, got 90"),
    ("[turf]\nplastic_share = 0.05\n", "key 'turf.plastic_share': expected a number in"),
    ("[pvc]\nfriction = 'high'\n", "key 'pvc.friction': expected a number"),
    ("[pvc]\nfriction = nan\n", "key 'pvc.friction': expected a number"),
    ("[pvc\n", "not valid TOML"),
])
def test_a_bad_materials_file_is_one_line(tmp_path, text, message):
    path = tmp_path / "ground.toml"
    path.write_text(text)
    with pytest.raises(MaterialsError, match=None) as err:
        Materials.read(path)
    assert message in str(err.value) and str(path) in str(err.value) and "\n" not in str(err.value)


def test_unknown_or_bad_values():
    with pytest.raises(MaterialsError, match="unknown ground parameter 'fabric.colour'"):
        Materials({"fabric.colour": 1.0})
    with pytest.raises(MaterialsError, match="expected a number in"):
        Materials({"wood.friction": True})
    with pytest.raises(MaterialsError, match="materials must be"):
        as_materials(3)


def test_a_plug_in_terrain_keeps_its_own_materials():
    from examples.plugin.cotbench_example_plugin.gravel import GRAVEL

    moved = Materials({p.name: p.high for p in GROUND_PARAMETERS if p.name != "pvc.friction"})
    assert moved.apply(GRAVEL.spec) == GRAVEL.spec


def test_environments_and_scenes_take_materials(tmp_path):
    import gymnasium as gym

    import sim.envs  # noqa: F401  (registers the environments)
    from sim.envs import suite

    path = tmp_path / "ground.toml"
    path.write_text("[pvc]\nfriction = 0.62\n")
    env = gym.make("HexapodTerrain-v0", terrains=("flat",), segment_length_m=1.0, materials=str(path))
    env.reset(seed=0)
    floor = env.unwrapped.task.terrain_record["floor"]["friction"]
    env.close()
    assert 0.62 * 0.75 / 0.8 <= floor <= 0.62 * 0.85 / 0.8
    physics = suite.load("walk", terrain="flat", random=0, segment_length_m=1.0, materials=str(path)).physics
    assert physics.scene.record["materials"]["values"] == {"pvc.friction": 0.62}


def test_the_readme_states_every_parameter_and_its_range():
    from pathlib import Path

    text = (Path(__file__).parents[3] / "sim" / "terrain" / "README.md").read_text()
    for p in GROUND_PARAMETERS:
        row = next((line for line in text.splitlines() if line.startswith(f"| {p.name} |")), None)
        assert row is not None, p.name
        cells = [c.strip() for c in row.split("|")[1:-1]]
        low, high = (float(v) for v in cells[2].split(" - "))
        assert (float(cells[1]), low, high, cells[3]) == (pytest.approx(p.default), p.low, p.high, p.unit), p.name
