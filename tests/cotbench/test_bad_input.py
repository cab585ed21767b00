"""Bad inputs, one by one: each ends in one line naming what was wrong,
a non-zero exit, and nothing written."""

from pathlib import Path

import pytest

from cotbench.cli import main

WALK = '[[walk]]\nterrain = "flat"\n'
RECIPES = {  # recipe text -> the key its message names
    f'[recording]\njitter_m = nan\n{WALK}': "recording.jitter_m",
    f'[recording]\njitter_m = inf\n{WALK}': "recording.jitter_m",
    f'[recording]\ndrift_m_per_m = -5\n{WALK}': "recording.drift_m_per_m",
    f'[recording]\nrate_hz = inf\n{WALK}': "recording.rate_hz",
    f'[recording]\nwidth_px = 100000\n{WALK}': "recording.width_px",
    f'[recording]\nheight_px = 100000\n{WALK}': "recording.height_px",
    '[[walk]]\nterrain = "flat"\ndistance_m = inf\n': "walk[0].distance_m",
    '[[walk]]\nterrain = "flat"\ndistance_m = 1e9\n': "walk[0].distance_m",
    '[[walk]]\nterrain = "flat"\nrepeats = 100000000\n': "walk[0].repeats",
    '[[aerial]]\nterrain = "flat"\nspeed_m_s = 1e-9\n': "aerial[0].speed_m_s",
}
COURSES = {
    '[course]\n[[course.segment]]\nterrain = "flat"\nlength_m = 1e9\n': "course.segment[0].length_m",
    '[course]\n[[course.segment]]\nterrain = "flat"\nlength_m = inf\n': "course.segment[0].length_m",
    '[patch_map]\ncell_m = 1e5\nrows = [["flat"]]\n': "patch_map.cell_m",
    '[course]\n[[course.segment]]\nterrain = "flat"\n[patch_map]\nrows = [["flat"]]\n': "not both",
}


def _run(argv: list[str], capsys) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


def _one_line(code: int, err: str, word: str) -> None:
    assert code != 0 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], err


@pytest.mark.parametrize("text", list(RECIPES))
def test_bad_recipes(tmp_path, capsys, text):
    (tmp_path / "r.toml").write_text(text)
    _one_line(*_run(["generate", str(tmp_path / "r.toml"), "--out", str(tmp_path / "out")], capsys), RECIPES[text])
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("text", list(COURSES))
def test_bad_courses(tmp_path, capsys, text):
    (tmp_path / "c.toml").write_text(text)
    for argv in (["walk", "--course", str(tmp_path / "c.toml")],
                 ["terrain", "labels", "--course", str(tmp_path / "c.toml"), "--out", str(tmp_path / "l.png")]):
        _one_line(*_run(argv, capsys), COURSES[text])
    assert not (tmp_path / "l.png").exists()


def _args(tmp: Path) -> list[tuple[list[str], str]]:
    (tmp / "file").write_text("")
    (tmp / "dir").mkdir()
    ro = tmp / "read-only"
    ro.mkdir(mode=0o500)
    png = str(tmp / "x.png")
    return [
        (["walk", "--course", str(tmp / "dir")], "directory"),
        (["generate", str(tmp / "dir"), "--out", str(tmp / "o")], "directory"),
        (["terrain", "preview", "--terrain", "flat", "--length", "-1", "--out", png], "--length"),
        (["terrain", "labels", "--terrain", "flat", "--length", "nan", "--out", png], "--length"),
        (["terrain", "labels", "--terrain", "flat", "--length", "1e6", "--out", png], "--length"),
        (["terrain", "labels", "--terrain", "flat", "--seed", "-1", "--out", png], "--seed"),
        (["terrain", "labels", "--terrain", "flat", "--out", str(tmp / "x.jpg")], ".png"),
        (["terrain", "labels", "--terrain", "flat", "--out", str(tmp / "dir")], ".png"),
        (["terrain", "labels", "--terrain", "flat", "--out", str(tmp / "file" / "x.png")], "not a folder"),
        (["generate", "quick", "--workers", "-1", "--out", str(tmp / "o")], "--workers"),
        (["generate", "quick", "--workers", "0", "--out", str(tmp / "o")], "--workers"),
        (["generate", "quick", "--out", str(tmp / "file" / "o")], "not a folder"),
        (["features", str(tmp / "dir"), "--features", "Lab-M", "--out", str(tmp / "dir")], "--out"),
        (["features", str(tmp / "dir"), "--features", "Lab-M", "--samples", "0", "--out", str(tmp / "f.csv")],
         "--samples"),
        (["features", str(tmp / "dir"), "--features", "Lab-M", "--samples", "-5", "--out", str(tmp / "f.csv")],
         "--samples"),
        (["walk", "--distance", "inf"], "--distance"),
        (["walk", "--distance", "1e9"], "--distance"),
        (["walk", "--terrain", "grass", "--course", "thesis-track"], "not allowed"),
        (["validate", str(tmp / "file")], "not a dataset folder"),
        (["report", str(tmp / "dir")], "no scenario results"),
        (["benchmark", str(tmp / "dir"), "--scenario", "walk-to-walk", "--seed", "-1", "--out", str(tmp / "r")],
         "--seed"),
    ] + ([(["generate", "quick", "--out", str(ro / "o")], "not writable")] if not _root() else [])


def _root() -> bool:
    import os

    return os.geteuid() == 0  # root writes anywhere: the read-only case cannot be made


@pytest.mark.parametrize("case", range(22))
def test_bad_arguments(tmp_path, capsys, case):
    cases = _args(tmp_path)
    if case >= len(cases):
        pytest.skip("a read-only folder is writable for root")
    argv, word = cases[case]
    _one_line(*_run(argv, capsys), word)
    assert not (tmp_path / "o").exists() and not (tmp_path / "x.png").exists()


def test_datasets_json_that_is_a_list_or_lists_numbers(tmp_path, capsys):
    for text, word in (("[1, 2]", "JSON object"), ('{"format": "cotbench-dataset/1", "episodes": [5]}', "episodes")):
        (tmp_path / "dataset.json").write_text(text)
        code, err = _run(["validate", str(tmp_path)], capsys)
        assert code == 1 and word in err and len(err.strip().splitlines()) == 1
