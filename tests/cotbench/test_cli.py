import json
import subprocess
import sys

import numpy as np
import pytest

from cotbench.cli import main

KEYS = {"terrain", "gait", "seed", "distance_m", "sim_time_s", "wall_time_s", "mean_power_w",
        "mean_speed_m_s", "cot_median", "status"}


def test_walk_prints_one_json_object(capsys):
    assert main(["walk", "--terrain", "flat", "--distance", "0.2", "--gait", "tripod", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert KEYS <= out.keys()
    assert out["status"] == "ok" and out["distance_m"] >= 0.2 and out["cot_median"] > 0


def test_a_walk_gives_its_cot_on_three_statistics():
    from cotbench.cli.summary import walk_summary
    from sim.energy import walk_cot
    from sim.episode import WalkConfig, walk

    log = walk(WalkConfig(terrain="flat", distance_m=0.8, gait="tripod", seed=1))
    s = walk_summary(log)
    assert 0 < s["cot_median"] <= s["cot_p90"]  # the peaks above the non-peak level
    on = np.interp(log.power_time_s, log.time_s, log.position_m[:, 0]) >= 0.0
    t, watts = log.power_time_s[on], log.power_w[on]
    made_good = np.interp(t[-1], log.time_s, log.position_m[:, 0]) - np.interp(t[0], log.time_s, log.position_m[:, 0])
    mean_power_cot = walk_cot(float(np.mean(watts)) * (t[-1] - t[0]), log.mass_kg, made_good)
    assert s["cot_energy_per_m"] == pytest.approx(mean_power_cot, rel=0.02)  # E / (m g d) over the course proper


def test_walk_prints_a_readable_summary(capsys):
    main(["walk", "--distance", "0.1", "--gait", "tripod"])
    out = capsys.readouterr().out
    assert "cot_median" in out and "{" not in out


@pytest.mark.parametrize(
    "args, word",
    [(["--terrain", "lava"], "terrain"), (["--gait", "moonwalk"], "gait"), (["--distance", "-1"], "distance"),
     (["--distance", "x"], "distance")],
)
def test_bad_walk_arguments_give_one_line_and_exit_2(args, word):
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "walk", *args], capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0] and "Traceback" not in proc.stderr


def test_unknown_bench_section_is_one_line():
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", "bench", "--only", "nope"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1


def test_json_output_is_strict_json_where_a_number_is_missing():
    import json

    from cotbench.experiments.statistics import json_ready

    text = json.dumps(json_ready({"cot_median": float("nan"), "x": [1.0, float("inf")], "ok": {"n": 2}}), allow_nan=False)
    assert json.loads(text) == {"cot_median": None, "x": [1.0, None], "ok": {"n": 2}}
