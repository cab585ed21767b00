"""One run at a time per output folder; the second is refused in one line naming the first."""

import subprocess
import sys

import pytest

from cotbench.locks import FolderBusy, output_lock
from tests.recipes import flat_tripod_walk

HOLD = ("import sys, time; from cotbench.locks import output_lock\n"
        "with output_lock(sys.argv[1], 'cotbench generate other'):\n"
        "    print('held', flush=True); time.sleep(60)\n")


@pytest.fixture
def held(tmp_path):
    """``tmp_path / "out"`` held by another process, which is killed afterwards."""
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(tmp_path / "out")], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    yield tmp_path / "out", holder
    holder.kill()
    holder.wait()


def test_a_held_folder_is_refused_naming_its_holder_and_freed_when_the_holder_dies(held):
    out, holder = held
    with pytest.raises(FolderBusy, match=rf"in use by another run \(cotbench generate other, pid {holder.pid}\)"):
        with output_lock(out, "me"):
            pass
    holder.kill()  # killed, not cleaned up: the kernel frees the lock
    holder.wait()
    with output_lock(out, "me"):
        pass


@pytest.mark.parametrize("command", ["generate", "benchmark"])
def test_a_second_run_into_the_same_out_ends_in_one_line(held, tmp_path, command):
    out, holder = held
    (tmp_path / "tiny.toml").write_text(flat_tripod_walk("tiny", 0.2))
    args = (["generate", str(tmp_path / "tiny.toml")] if command == "generate" else
            ["benchmark", str(tmp_path / "dataset"), "--scenario", "walk-to-walk", "--in-sample"])
    if command == "benchmark":
        subprocess.run([sys.executable, "-m", "cotbench.cli", "generate", str(tmp_path / "tiny.toml"), "--out",
                        str(tmp_path / "dataset"), "--workers", "1"], check=True, capture_output=True)
    proc = subprocess.run([sys.executable, "-m", "cotbench.cli", *args, "--out", str(out)], capture_output=True,
                          text=True)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1 and f"pid {holder.pid}" in lines[0], proc.stderr
    assert sorted(p.name for p in out.iterdir()) == [".cotbench.lock"]  # nothing written beside the lock
