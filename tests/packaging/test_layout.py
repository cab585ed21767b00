"""The package's layout: the pipeline's stages as folders, and imports without side effects."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
STAGES = ("data", "perception", "experiments", "maps", "cli")


def _imported_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", f"import sys; {code}; print(' '.join(sys.modules))"],
                         capture_output=True, text=True, check=True, cwd=ROOT).stdout.split()
    return set(out)


def test_the_stages_are_folders_and_no_module_is_left_beside_them():
    folders = {p.name for p in (ROOT / "cotbench").iterdir() if (p / "__init__.py").is_file()}
    assert set(STAGES) <= folders
    loose = {p.stem for p in (ROOT / "cotbench").glob("*.py")} - {"__init__"}
    assert loose == {"executors", "locks", "plugins", "versions"}  # shared by every stage


def test_the_data_layer_imports_no_simulator_environment_and_no_renderer():
    seen = _imported_after("import cotbench.data.dataset, cotbench.data.episode")
    assert not seen & {"gymnasium", "dm_control", "mujoco", "matplotlib"}
    assert {m for m in seen if m.startswith("sim.")} <= {"sim.limits"}  # sim's __init__ sets env defaults only
    seen = _imported_after("import cotbench.data.recipe, cotbench.data.generate, cotbench.perception.pairs")
    assert not seen & {"gymnasium", "dm_control", "sim.envs"}


def test_sim_and_models_import_nothing_of_cotbench():
    for folder in ("sim", "models"):
        for path in (ROOT / folder).rglob("*.py"):
            text = path.read_text()
            assert "import cotbench" not in text and "from cotbench" not in text, path
