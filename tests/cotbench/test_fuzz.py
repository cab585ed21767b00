"""Property-based fuzzing (Hypothesis) of what users type and feed: CLI arguments, recipes,
datasets. Whatever the input: a non-zero exit with one line, or a valid bounded result;
never a traceback, never a run past its time, never a half-written output. Bounded
examples here (30 per test); ``pytest -m stress`` runs 3,000 of each together."""

import json
import shutil
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cotbench.cli import main
from cotbench.data.dataset import DatasetError, validate
from cotbench.data.recipe import RecipeError, load_recipe
from tests.recipes import flat_tripod_walk

NASTY_NUMBERS = ["-1", "0", "nan", "inf", "-inf", "1e9", "1e-12", "", "x", "3.5", "99999999999999999999"]
# the suite's draws are the same every run (a failure reproduces, and the suite does not pass or fail by the
# draw); the stress run (-m stress) explores at random
CI = settings(max_examples=30, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.function_scoped_fixture])
LONG = settings(max_examples=3000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
TIME_LIMIT_S = 30.0


def run_cli(argv: list[str], capsys) -> tuple[int, str]:
    start = time.perf_counter()
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse and parser.error
        code = exc.code if isinstance(exc.code, int) else 1
    assert time.perf_counter() - start < TIME_LIMIT_S, argv
    err = capsys.readouterr().err
    return code, err


def _paths(tmp: Path) -> dict[str, str]:
    (tmp / "a_file.txt").write_text("not a recipe")
    (tmp / "dir").mkdir(exist_ok=True)
    return {"file": str(tmp / "a_file.txt"), "dir": str(tmp / "dir"), "missing": str(tmp / "none" / "x"),
            "png": str(tmp / "out.png"), "jpg": str(tmp / "out.jpg"), "csv": str(tmp / "out.csv"),
            "under_file": str(tmp / "a_file.txt" / "x.png")}


COMMANDS = {  # argument -> values drawn from; every combination must end cleanly
    "walk": {"distance": NASTY_NUMBERS[:9] + ["0.05"], "--seed": NASTY_NUMBERS, "--terrain-seed": NASTY_NUMBERS,
             "--terrain": ["flat", "lava", ""],
             "--gait": ["tripod", "moonwalk"], "--course": ["@file", "@dir", "@missing"],
             "--path": ["@file", "@dir", "@missing"], "--materials": ["@file", "@dir", "@missing"]},
    "terrain labels": {"--length": NASTY_NUMBERS, "--terrain": ["flat", "lava"],
                       "--out": ["@png", "@jpg", "@dir", "@under_file"]},
    "generate": {"recipe": ["@file", "@dir", "@missing", "nonexistent"], "--workers": NASTY_NUMBERS,
                 "--out": ["@dir", "@file", "@under_file"]},
    "features": {"episode": ["@dir", "@file", "@missing"], "--features": ["Lab-M", "Lab-X", "Wave"],
                 "--samples": NASTY_NUMBERS, "--seed": NASTY_NUMBERS, "--out": ["@csv", "@dir", "@under_file"]},
    "benchmark": {"dataset": ["@dir", "@file", "@missing"], "--scenario": ["walk-to-walk", "walk-to-mars"],
                  "--workers": NASTY_NUMBERS, "--seed": NASTY_NUMBERS, "--out": ["@dir", "@file"]},
    "costmap": {"dataset": ["@dir", "@file", "@missing"], "--cell": NASTY_NUMBERS, "--min-points": NASTY_NUMBERS,
                "--learner": ["igmn", "oracle"], "--out": ["@dir", "@file"]},
    "plan": {"costmap": ["@dir", "@file", "@missing"], "--start": ["0,0", "nan,0", "x", "1e9,1e9"],
             "--goal": ["1,0", "inf,0"], "--std-weight": NASTY_NUMBERS, "--out": ["@csv", "@dir"]},
    "validate": {"dataset": ["@dir", "@file", "@missing"]},
    "report": {"results": ["@dir", "@file", "@missing"]},
    "calibrate": {"targets": ["@file", "@dir", "@missing", "guess"], "--out": ["@dir", "@file", "@under_file"],
                  "--evaluations": NASTY_NUMBERS, "--seeds": NASTY_NUMBERS, "--length": NASTY_NUMBERS,
                  "--parameters": ["fabric.friction_deg", "lava"]},
}


@st.composite
def command_lines(draw):
    name = draw(st.sampled_from(sorted(COMMANDS)))
    argv = name.split()
    for arg, values in COMMANDS[name].items():
        if arg.startswith("-") and not draw(st.booleans()):
            continue
        value = draw(st.sampled_from(values))
        if arg == "distance":  # always given: a valid walk is 5 cm, not the default metre
            argv += ["--distance", value]
        else:
            argv += [value] if not arg.startswith("-") else [arg, value]
    return argv


def _fill(argv: list[str], paths: dict[str, str]) -> list[str]:
    return [paths[a[1:]] if a.startswith("@") else a for a in argv]


def _check_cli(argv, tmp_path, capsys):
    paths = _paths(tmp_path)
    before = {p for p in tmp_path.rglob("*")}
    code, err = run_cli(_fill(argv, paths), capsys)
    assert "Traceback" not in err
    if code != 0:
        assert len(err.strip().splitlines()) == 1, err
        after = {p for p in tmp_path.rglob("*")}
        assert not [p for p in after - before if p.suffix in (".png", ".csv", ".json")], "half-written output"


@CI
@given(argv=command_lines())
def test_cli_arguments_end_in_one_line_or_a_result(argv, tmp_path, capsys):
    _check_cli(argv, tmp_path, capsys)


# --------------------------------------------------------------------------- recipes

RECIPE = {"dataset": {"name": "fuzz", "seed": 1}, "recording": {"rate_hz": 1.0, "width_px": 80, "height_px": 60},
          "walk": [{"terrain": "flat", "distance_m": 0.1, "repeats": 2}],
          "aerial": [{"terrain": "flat", "speed_m_s": 1.0, "height_m": 1.35}]}
VALUES = st.one_of(st.sampled_from([-1, 0, 1e9, 1e-12, True, "flat", [], {}, [1, 2]]),
                   st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12), st.text(max_size=5))


def _toml(doc: dict) -> str:
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, float):
            return {True: "nan"}.get(v != v) or ("inf" if v == float("inf") else "-inf" if v == -float("inf")
                                                  else repr(v))
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        return str(v)

    out = []
    for table in ("dataset", "recording"):
        out += [f"[{table}]", *(f"{k} = {value(v)}" for k, v in doc[table].items())]
    for kind in ("walk", "aerial"):
        for entry in doc[kind]:
            out += [f"[[{kind}]]", *(f"{k} = {value(v)}" for k, v in entry.items())]
    return "\n".join(out) + "\n"


@st.composite
def mutated_recipes(draw):
    doc = json.loads(json.dumps(RECIPE))
    table = draw(st.sampled_from(["dataset", "recording", "walk", "aerial"]))
    target = doc[table][0] if isinstance(doc[table], list) else doc[table]
    keys = sorted(target) + ["unknown_key", "gait", "path", "lane_spacing_m", "drift_m_per_m", "jitter_m"]
    target[draw(st.sampled_from(keys))] = draw(VALUES)
    return doc


def _check_recipe(doc, tmp_path):
    path = tmp_path / "r.toml"
    path.write_text(_toml(doc))
    try:
        recipe = load_recipe(path)
    except RecipeError as exc:
        assert "\n" not in str(exc) and str(path) in str(exc)
        return
    for job in recipe.jobs:  # accepted: every number the episode will use is finite and bounded
        assert job.distance_m is None or 0 < job.distance_m <= 100
        assert all(np.isfinite(v) for v in job.aerial.values())
        assert all(np.isfinite(v) for v in job.recording.values() if not isinstance(v, bool))
    assert len(recipe.jobs) <= 2000


@CI
@given(doc=mutated_recipes())
def test_mutated_recipes_are_refused_in_one_line_or_bounded(doc, tmp_path):
    _check_recipe(doc, tmp_path)


# --------------------------------------------------------------------------- datasets

TINY = flat_tripod_walk("fuzz", 0.1, seed=5)


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory):
    from cotbench.data.generate import generate

    root = tmp_path_factory.mktemp("fuzz")
    (root / "tiny.toml").write_text(TINY)
    generate(load_recipe(root / "tiny.toml"), root / "data", workers=1, progress=False)
    return root / "data"


MUTATIONS = ("delete", "truncate", "nan", "shuffle", "wrong_type", "huge", "garbage")


@st.composite
def mutations(draw, files: list[str]):
    return draw(st.sampled_from(files)), draw(st.sampled_from(MUTATIONS)), draw(st.integers(0, 10**6))


def _mutate(path: Path, how: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    if how == "delete":
        shutil.rmtree(path) if path.is_dir() else path.unlink()
        return
    if path.is_dir():
        return
    data = path.read_bytes()
    if how == "truncate":
        path.write_bytes(data[: int(rng.integers(0, max(len(data), 1)))])
    elif how == "garbage":
        path.write_bytes(rng.integers(0, 256, 64, dtype=np.uint8).tobytes())
    elif path.suffix == ".json":
        doc = json.loads(data)
        key = sorted(doc)[int(rng.integers(len(doc)))]
        doc[key] = {"nan": float("nan"), "wrong_type": [1, "x"], "huge": 1e300, "shuffle": None}.get(how, "x")
        path.write_text(json.dumps(doc))
    elif path.suffix in (".txt", ".csv"):
        lines = data.decode(errors="replace").splitlines()
        if len(lines) < 2:
            return
        k = int(rng.integers(1, len(lines)))
        if how == "shuffle":
            rng.shuffle(lines)
        elif how == "nan":
            lines[k] = " ".join("nan" if i == 1 else f for i, f in enumerate(lines[k].replace(",", " , ").split()))
        elif how == "huge":
            lines[k] = lines[k].replace("0", "9e300", 1)
        elif how == "wrong_type":
            lines[k] = "x y z"
        path.write_text("\n".join(lines) + "\n")


EPISODE_FILES = ["meta.json", "rgb.txt", "depth.txt", "groundtruth.txt", "trajectory.txt", "power.csv",
                 "terrain_labels.png", "terrain_labels.json", "rgb", "depth"]


def _fresh_copy(tiny_dataset, tmp_path):
    data = tmp_path / "data"
    if data.exists():
        shutil.rmtree(data)
    shutil.copytree(tiny_dataset, data)
    return data


def _check_dataset(tiny_dataset, tmp_path, mutation):
    data = _fresh_copy(tiny_dataset, tmp_path)
    name, how, seed = mutation
    _mutate(data / "walk-flat-0" / name, how, seed)
    _refused_or_finite(data)


def _refused_or_finite(data):
    """validate names every problem in one line each, and the reader refuses in one line
    what validate names, or reads finite numbers."""
    from cotbench.perception.pairs import walk_pairs

    problems = validate(data)
    assert all(isinstance(p, str) and "\n" not in p for p in problems)
    try:
        pairs = walk_pairs(data / "walk-flat-0", ["Lab-M"])
    except DatasetError as exc:
        assert "\n" not in str(exc)
        assert problems, f"the reader refused what validate passed: {exc}"
        return
    assert np.isfinite(pairs.y).all() and np.isfinite(pairs.X["Lab-M"]).all()


@CI
@given(mutation=mutations(EPISODE_FILES))
def test_mutated_datasets_are_refused_or_read_to_finite_numbers(tiny_dataset, tmp_path, mutation):
    _check_dataset(tiny_dataset, tmp_path, mutation)


@pytest.mark.parametrize("value", [float("nan"), [1, "x"]], ids=["nan", "wrong_type"])
def test_every_meta_key_made_nan_or_of_the_wrong_type_is_refused_or_read_to_finite_numbers(tiny_dataset, tmp_path,
                                                                                          value):
    """Each key of a walk's meta.json in turn (the random search above found terrain_types
    = NaN giving a traceback)."""
    meta = json.loads((tiny_dataset / "walk-flat-0" / "meta.json").read_text())
    for key in sorted(meta):
        data = _fresh_copy(tiny_dataset, tmp_path)
        (data / "walk-flat-0" / "meta.json").write_text(json.dumps({**meta, key: value}))
        _refused_or_finite(data)


@pytest.mark.stress
@LONG
@given(argv=command_lines(), doc=mutated_recipes(), mutation=mutations(EPISODE_FILES))
def test_fuzz_long(argv, doc, mutation, tiny_dataset, tmp_path, capsys):
    """Opt in: ``pytest -m stress`` (several minutes)."""
    _check_cli(argv, tmp_path, capsys)
    _check_recipe(doc, tmp_path)
    _check_dataset(tiny_dataset, tmp_path, mutation)
