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


def _module_imports() -> dict[str, set[str]]:
    """Each module of sim, models and cotbench -> the modules of theirs it imports where it
    is loaded (module level, ``TYPE_CHECKING`` blocks included; imports inside functions
    are lazy and left out)."""
    import ast

    files = {}
    for root in ("sim", "models", "cotbench"):
        for path in (ROOT / root).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in files.items():
        found = set()
        for node in ast.parse(path.read_text()).body:
            for n in [node, *(node.body if isinstance(node, ast.If) else [])]:
                if isinstance(n, ast.Import):
                    found |= {a.name for a in n.names}
                elif isinstance(n, ast.ImportFrom) and n.module and not n.level:
                    found |= {n.module, *(f"{n.module}.{a.name}" for a in n.names)}
        graph[name] = {m for m in found if m in files and m != name}
    return graph


def _unit(module: str) -> str:
    """A module's unit of layering: its subpackage (``sim.terrain``), or itself."""
    head = ".".join(module.split(".")[:2])
    return head if module.count(".") >= 2 or (ROOT / head.replace(".", "/") / "__init__.py").is_file() else module


def test_no_import_circle_between_modules_or_subpackages():
    """Drawn from the code: ``sim.terrain`` once held a circle (ground <-> sheet) and ran
    back up to ``sim.scene`` (its preview)."""
    from graphlib import CycleError, TopologicalSorter

    modules = _module_imports()
    units: dict[str, set[str]] = {}
    for module, imported in modules.items():
        units.setdefault(_unit(module), set()).update(_unit(m) for m in imported if _unit(m) != _unit(module))
    for graph in (modules, units):
        try:
            tuple(TopologicalSorter(graph).static_order())
        except CycleError as exc:
            raise AssertionError(f"an import circle: {' -> '.join(exc.args[1])}") from None
    assert len(modules) > 80 and {"sim.terrain", "sim.scene", "cotbench.data"} <= set(units)


def test_no_stage_imports_a_later_one():
    """data -> perception -> experiments -> maps -> cli: an import, lazy ones too, only runs back."""
    import ast

    late = []
    for path in (ROOT / "cotbench").rglob("*.py"):
        stage = path.relative_to(ROOT / "cotbench").parts[0]
        if stage not in STAGES:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.module else [])
            late += [f"{path.relative_to(ROOT)}:{node.lineno} imports {n}" for n in names
                     if n.startswith("cotbench.") and n.split(".")[1] in STAGES
                     and STAGES.index(n.split(".")[1]) > STAGES.index(stage)]
    assert late == []
