"""The package as users install it: a wheel, in a fresh environment, outside the source tree."""

import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

from tests.recipes import flat_tripod_walk

ROOT = Path(__file__).resolve().parents[2]
TINY = flat_tripod_walk("wheel", 0.2)


def _see_the_dependencies_of_this_interpreter(python: Path) -> None:
    """Let the new venv import the packages this test runs with (from a venv or the system
    Python alike: ``--system-site-packages`` would see the base Python's, not a venv's), by a
    ``.pth`` file that lists their folders. Folders listed so come after the venv's own
    site-packages, and their own ``.pth`` files (the source tree's editable install) are
    not read, so ``import cotbench`` finds the wheel."""
    theirs = {sysconfig.get_paths()[k] for k in ("purelib", "platlib")}
    ours = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (Path(ours) / "_test_dependencies.pth").write_text("\n".join(sorted(theirs)) + "\n")


@pytest.mark.slow
def test_the_wheel_installs_cleanly_and_runs_outside_the_source_tree(tmp_path):
    build = subprocess.run([sys.executable, "-m", "pip", "wheel", "-v", "--no-deps", "-w", str(tmp_path / "dist"),
                            str(ROOT)], capture_output=True, text=True)  # -v: the build backend's warnings too
    assert build.returncode == 0, build.stderr
    assert "SetuptoolsDeprecationWarning" not in build.stdout + build.stderr
    wheel = next((tmp_path / "dist").glob("cotbench-*.whl"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python, cotbench = venv / "bin" / "python", venv / "bin" / "cotbench"
    _see_the_dependencies_of_this_interpreter(python)
    subprocess.run([str(python), "-m", "pip", "install", "--no-deps", "-q", str(wheel)], check=True)
    work = tmp_path / "elsewhere"
    work.mkdir()
    (work / "tiny.toml").write_text(TINY)

    def run(*args: str) -> str:
        proc = subprocess.run([*args], cwd=work, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stderr
        return proc.stdout

    where = run(str(python), "-c", "import cotbench, cotbench.data.recipes as r; print(cotbench.__file__); "
                                   "print(r.resolve('reproduce-quick'))").split()
    assert all(str(venv) in w for w in where), where  # the wheel's files, not the source tree's
    assert run(str(cotbench), "--version").startswith("cotbench ")
    assert run(str(python), "-c", "from cotbench.versions import locked; print(locked()['mujoco'])").strip()  # the lock
    run(str(cotbench), "generate", "tiny.toml", "--out", "data", "--workers", "1")
    assert run(str(cotbench), "validate", "data").strip().endswith("valid")
    license_files = [p.name for p in (venv / "lib").rglob("cotbench-*.dist-info/licenses/*")]
    assert license_files == ["LICENSE"]
