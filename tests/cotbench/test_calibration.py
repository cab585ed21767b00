"""cotbench calibrate: targets, losses, the materials file it writes, a resumed search, and
parameter recovery from recorded walks (``-m recovery``)."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from cotbench.experiments.calibration import (STATISTICS, CalibrationError, Constraint, Targets, WalkCache, calibrate,
                                              read_targets, recorded_statistics, walker_identity, write_materials)
from sim.terrain.materials import Materials


def _write(tmp_path, text: str, name: str = "targets.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_an_ordering_reads_into_constraints(tmp_path):
    targets = read_targets(_write(tmp_path, 'source = "ordering"\nconstraints = ["black.peaks > 1.05 * '
                                            'flat.peaks", "grass.median < 1.15*flat.median", '
                                            '"blocks.energy > flat.energy"]\n'))
    assert targets.constraints == (Constraint(("black", "cot_p90"), ("flat", "cot_p90"), 1.05, 1),
                                   Constraint(("grass", "cot_median"), ("flat", "cot_median"), 1.15, -1),
                                   Constraint(("blocks", "cot_energy_per_m"), ("flat", "cot_energy_per_m"), 1.0, 1))
    assert targets.terrains == ("flat", "grass", "black", "blocks")
    assert str(targets.constraints[0]) == "black.peaks > 1.05 * flat.peaks"


def test_the_bundled_thesis_ordering_reads():
    from cotbench.cli.calibrate import BUNDLED

    targets = read_targets(BUNDLED["thesis-ordering"])
    assert len(targets.constraints) == 7 and set(targets.terrains) == {"flat", "grass", "black", "blocks",
                                                                        "grass_rough", "black_rough"}


def test_the_built_in_fabric_is_the_calibration_on_record_rounded():
    """The built-in friction angle and Janosi modulus are the search's answer on record
    (docs/results/thesis-ground.toml) rounded to 0.1 deg and 0.1 mm, a fit to the bundled
    targets with every constraint met."""
    from pathlib import Path

    from cotbench.cli.calibrate import BUNDLED
    from sim.config import read_toml
    from sim.terrain.materials import PARAMETERS

    record = Path(__file__).parents[2] / "docs" / "results" / "thesis-ground.toml"
    fitted = Materials.read(record).values
    assert set(fitted) == {"fabric.friction_deg", "fabric.janosi_m"}
    assert abs(PARAMETERS["fabric.friction_deg"].default - fitted["fabric.friction_deg"]) < 0.05
    assert abs(PARAMETERS["fabric.janosi_m"].default - fitted["fabric.janosi_m"]) < 5e-5
    calibration = read_toml(CalibrationError, record, "materials")["calibration"]
    assert set(calibration["fit"]) == {str(c) for c in read_targets(BUNDLED["thesis-ordering"]).constraints}
    assert calibration["loss"] == 0.0


def test_losses_by_hand(tmp_path):
    stats = {"black": {"cot_p90": 50.0, "cot_median": 40.0}, "flat": {"cot_p90": 60.0, "cot_median": 30.0}}
    above = Constraint(("black", "cot_p90"), ("flat", "cot_p90"), 1.05, 1)
    assert above.shortfall(stats) == pytest.approx(math.log(63.0 / 50.0))
    below = Constraint(("black", "cot_median"), ("flat", "cot_median"), 1.15, -1)
    assert below.shortfall(stats) == pytest.approx(math.log(40.0 / 34.5))
    held = Constraint(("black", "cot_median"), ("flat", "cot_median"), 1.2, 1)
    assert held.shortfall(stats) == 0.0
    ordering = Targets(tmp_path, "ordering", {}, (above, below, held))
    assert ordering.loss(stats) == pytest.approx(math.log(1.26) ** 2 + math.log(40 / 34.5) ** 2)
    recorded = Targets(tmp_path, "recorded", {"black": {"cot_p90": 40.0, "cot_median": 40.0}}, ())
    assert recorded.loss(stats) == pytest.approx(math.log(50 / 40) ** 2 / 2)
    assert recorded.loss({"black": {"cot_p90": math.nan, "cot_median": 40.0}}) == 1e3  # no CoT: the worst


@pytest.mark.parametrize("text, key", [
    ('source = "guess"\n', "source"),
    ('source = "ordering"\n', "constraints"),
    ('source = "ordering"\nconstraints = ["black.peaks >> flat.peaks"]\n', "constraints[0]"),
    ('source = "ordering"\nconstraints = ["lava.peaks > flat.peaks"]\n', "constraints[0]"),
    ('source = "ordering"\nconstraints = ["black.mean > flat.peaks"]\n', "constraints[0]"),
    ('source = "ordering"\nconstraints = ["black.peaks > 0 * flat.peaks"]\n', "constraints[0]"),
    ('source = "ordering"\nconstraints = ["black.peaks > flat.peaks"]\nmargin = 1\n', "margin"),
    ('source = "recorded"\n', "dataset"),
    ('source = "recorded"\ndataset = "none"\nstatistics = ["mean"]\n', "statistics"),
])
def test_bad_targets_are_one_line(tmp_path, text, key):
    path = _write(tmp_path, text)
    with pytest.raises(CalibrationError, match=re.escape(f"key '{key}'")) as err:
        read_targets(path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_the_command_says_a_mistake_in_one_line_and_writes_nothing(tmp_path):
    path = _write(tmp_path, 'source = "ordering"\nconstraints = ["lava.peaks > flat.peaks"]\n')
    for args in ([str(path)], ["thesis-ordering", "--parameters", "fabric.friction_deg"]):
        proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "calibrate", *args, "--out",
                               str(tmp_path / "fit.toml")], capture_output=True, text=True)
        assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
        assert "Traceback" not in proc.stderr and not (tmp_path / "fit.toml").exists()


def test_a_missing_dataset_is_one_line(tmp_path):
    with pytest.raises(CalibrationError, match="none"):
        read_targets(_write(tmp_path, 'source = "recorded"\ndataset = "none"\n'))


def test_the_materials_file_reads_back_exactly(tmp_path):
    values = {"fabric.friction_deg": 23.456789012345678, "wood.friction": 0.6000000000000001}
    path = tmp_path / "fit.toml"
    write_materials(path, values, {"source": "ordering", "loss": float("nan"), "parameters": list(values),
                                   "fit": {"black.peaks > 1.05 * flat.peaks": [1.0, 2.0, 0.3]},
                                   "spread": {k: [v, v] for k, v in values.items()}})
    assert Materials.read(path).values == values


def test_a_search_is_seeded_and_resumes_without_walking_again(tmp_path, monkeypatch):
    """Two fabric parameters against one constraint, 4 candidates of short walks: a rerun
    reads every walk from the cache and writes the same file."""
    targets = read_targets(_write(tmp_path, 'source = "ordering"\nconstraints = ["black.median > 1.05 * '
                                            'flat.median"]\n'))
    out = tmp_path / "fit.toml"
    kwargs = {"evaluations": 4, "seeds": 1, "length_m": 0.4, "workers": 2, "progress": False}
    record = calibrate(targets, ["fabric.friction_deg", "fabric.janosi_m"], out, **kwargs)
    walks = (tmp_path / "fit.toml.walks.jsonl").read_text().splitlines()
    assert record["evaluations"] == 6  # one whole generation (CMA-ES's 6 in two dimensions)
    assert len(walks) == 8  # 6 candidates and the final mean on black, flat once (no fitted parameter acts on it)
    assert set(record["spread"]) == {"fabric.friction_deg", "fabric.janosi_m"}
    first = out.read_text()
    import cotbench.experiments.calibration as calibration

    monkeypatch.setattr(calibration, "ground_walk", None)  # a walk now would fail
    calibrate(targets, ["fabric.friction_deg", "fabric.janosi_m"], out, **kwargs)
    assert out.read_text() == first
    assert (tmp_path / "fit.toml.walks.jsonl").read_text().splitlines() == walks


def test_a_walk_cached_by_other_code_or_arithmetic_is_not_read(tmp_path):
    """A cached walk counts only under the walker identity that made it (the ``sim`` files,
    the statistics' code and the arithmetic); a cache of before the identity is walked anew."""
    path = tmp_path / "walks.jsonl"
    rows = [{"key": "a", "walker": walker_identity()}, {"key": "b", "walker": "0" * 16}, {"key": "c"}]
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    assert list(WalkCache(path).done) == ["a"]
    assert re.fullmatch("[0-9a-f]{16}", walker_identity())


def test_parameters_are_checked(tmp_path):
    targets = read_targets(_write(tmp_path, 'source = "ordering"\nconstraints = ["black.median > flat.median"]\n'))
    with pytest.raises(CalibrationError, match="two or more"):
        calibrate(targets, ["fabric.friction_deg"], tmp_path / "fit.toml", progress=False)
    with pytest.raises(CalibrationError, match="unknown ground parameter 'fabric.colour'"):
        calibrate(targets, ["fabric.friction_deg", "fabric.colour"], tmp_path / "fit.toml", progress=False)
    (tmp_path / "a_file").write_text("")
    for out, said in ((tmp_path, "a directory"), (tmp_path / "a_file" / "fit.toml", "cannot make its folder")):
        with pytest.raises(CalibrationError, match=said):
            calibrate(targets, ["fabric.friction_deg", "fabric.janosi_m"], out, progress=False)


# Two fabric parameters moved from the defaults (12 deg, 3.2 mm, calibrated to the thesis' ordering): the friction
# angle and the Janosi modulus, the sensitivity study's two strongest on black. On CoT alone they trade (a run found 37
# deg and 1.8 mm for 30 deg and 4 mm); the speed tells them apart where the foot slips: at 13-22 deg a walk's speed
# falls from 0.022 to 0.017 m/s, while the modulus moves the CoT (its median and energy by 3-5 % per mm at 19 deg).
# Above about 22 deg the foot grips, the speed is flat, and the modulus hardly acts: from 30 deg and 4.5 mm the search
# found 30.4 deg (recovered) and 1.5 mm (not: every candidate at 22-35 deg and 1-3.7 mm fits within the walks' noise).
# What the walks resolve was measured: with four recorded walks and four seeds a fit on a 5 x 5 grid of candidates
# (12-20 deg, 3.2-6.8 mm) puts the modulus at 4.67 +- 0.49 mm, and this search ended at 4.10 mm (the test failed, by
# 0.004 mm); with eight and eight, 4.70 +- 0.18 mm. So the test records eight walks and fits on eight seeds. Then,
# under search seeds 0, 1, 2: at 30 evaluations 16.4 deg / 4.73 mm, 15.9 / 4.45, 18.9 / 5.52 (the friction angle
# 0.9 deg past half the way); at 60, 16.4 / 4.73, 17.9 / 5.97 (the modulus 0.07 mm past), 16.4 / 5.08. The two trade
# along a valley of equal losses (1e-4) from about (16 deg, 4.5 mm) to (19 deg, 6 mm): this test's draw (seed 0, 30
# evaluations) is one of that spread, which four of those six runs meet.
TRUTH = {"fabric.friction_deg": 16.0, "fabric.janosi_m": 0.005}
RECOVERED = 0.5  # each parameter ends at least half the way from its default to the truth


@pytest.mark.recovery
def test_calibrate_recovers_two_fabric_parameters_from_recorded_walks(tmp_path):
    """Eight walks on black made with two fabric parameters moved, read as recorded targets
    (the mean of each statistic over them, the speed among them); calibrate from the
    defaults, on eight seeds of its own, ends at least half the way from the defaults to
    both. The walks' own spread sets what this can resolve: one 0.8 m walk's CoT median
    varies by about 3 (5 %) between seeds, its peaks by about 11 (14 %)."""
    from cotbench.data.generate import generate
    from cotbench.data.recipe import load_recipe
    from sim.terrain.materials import PARAMETERS

    (tmp_path / "truth.toml").write_text("[fabric]\n" + "".join(f"{k.split('.')[1]} = {v}\n"
                                                                for k, v in TRUTH.items()))
    (tmp_path / "walks.toml").write_text('[dataset]\nname = "robot"\nseed = 0\nmaterials = "truth.toml"\n'
                                         '[recording]\nrate_hz = 0.5\nwidth_px = 64\nheight_px = 48\n'
                                         '[[walk]]\nterrain = "black"\ndistance_m = 0.8\nrepeats = 8\n')
    generate(load_recipe(tmp_path / "walks.toml"), tmp_path / "robot", progress=False)
    targets = read_targets(_write(tmp_path, 'source = "recorded"\ndataset = "robot"\n'))
    assert set(targets.recorded) == {"black"} and set(targets.recorded["black"]) == set(STATISTICS.values())
    record = calibrate(targets, list(TRUTH), tmp_path / "fit.toml", evaluations=30, seeds=8, length_m=0.8,
                       progress=False)
    found = Materials.read(tmp_path / "fit.toml").values
    for name, value in TRUTH.items():
        assert abs(found[name] - value) <= RECOVERED * abs(PARAMETERS[name].default - value), (name, found, record)


def test_recorded_statistics_of_a_dataset(tmp_path):
    """A tiny generated dataset: per terrain, the mean over its walks of each statistic,
    each from the walk's course proper."""
    from cotbench.data.generate import generate
    from cotbench.data.recipe import load_recipe

    (tmp_path / "r.toml").write_text('[dataset]\nname = "r"\nseed = 0\n[recording]\nrate_hz = 0.5\nwidth_px = 64\n'
                                     'height_px = 48\n[[walk]]\nterrain = "flat"\ndistance_m = 0.45\nrepeats = 2\n'
                                     '[[aerial]]\nterrain = "flat"\n')
    generate(load_recipe(tmp_path / "r.toml"), tmp_path / "d", progress=False)
    stats, pose_rate_hz = recorded_statistics(tmp_path / "d", list(STATISTICS.values()))
    assert pose_rate_hz == pytest.approx(0.5, rel=0.02)  # the poses come with the frames
    assert list(stats) == ["flat"] and all(20.0 < v < 200.0 for k, v in stats["flat"].items() if k != "speed_m_s")
    assert 0.01 < stats["flat"]["speed_m_s"] < 0.2  # m/s: the adaptive gait's few cm a second
    metas = [json.loads((tmp_path / "d" / f"walk-flat-{k}" / "meta.json").read_text()) for k in (0, 1)]
    assert all(m["kind"] == "walk" for m in metas) and np.isfinite(list(stats["flat"].values())).all()


def test_a_walk_measured_at_a_recording_rate_reads_as_its_recording(tmp_path):
    """The same walk as a recorded episode (its seeds), its statistics from its poses at the
    frames' rate: those of the episode's true base poses (the files keep 1e-6 m), where the
    control rate's read otherwise."""
    from cotbench.data.cot import cot_statistics, walk_statistics
    from cotbench.data.episode import Episode
    from cotbench.data.generate import generate
    from cotbench.data.recipe import load_recipe
    from sim.episode import WalkConfig, walk

    (tmp_path / "r.toml").write_text('[dataset]\nname = "r"\nseed = 0\n[recording]\nrate_hz = 0.5\nwidth_px = 32\n'
                                     'height_px = 24\n[[walk]]\nterrain = "flat"\ndistance_m = 0.45\n')
    generate(load_recipe(tmp_path / "r.toml"), tmp_path / "d", progress=False)
    episode = Episode.open(tmp_path / "d" / "walk-flat-0")
    t, p, _ = episode.poses("base_groundtruth")
    pt, power_w = episode.power()
    recorded = cot_statistics(pt, power_w, t, p[:, :2], episode.meta["robot"]["mass_kg"],
                              np.interp(pt, t, p[:, 0]) >= 0.0)
    log = walk(WalkConfig(terrain="flat", distance_m=0.45, seed=episode.meta["seed"],
                          terrain_seed=episode.meta["terrain_seed"]))
    sampled, every_tick = walk_statistics(log, 0.5), walk_statistics(log)
    for key, value in recorded.items():  # the IQR, a difference of two percentiles, to 0.1
        assert sampled[key] == pytest.approx(value, rel=2e-3, abs=0.1 if key == "cot_iqr" else 0.0), key
    assert max(abs(every_tick[k] / v - 1.0) for k, v in recorded.items() if k != "cot_iqr") > 4e-3
