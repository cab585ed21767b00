"""The numbers the drift check pins: a short walk and a tiny benchmark cell.

Regenerate the fixture, when a change is *meant* to move numbers (in the same commit as
the README's new tables), under the lock::

    python -m tests.golden.measure --write
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from tests.recipes import PAIRING_RECORDING

FIXTURE = Path(__file__).with_name("golden.json")
WALK = {"terrain": "black_rough", "distance_m": 0.15, "seed": 0}  # adaptive gait, soil under a loose sheet
CELL_RECIPE = f"""[dataset]
name = "golden"
seed = 3
{PAIRING_RECORDING}[[walk]]
terrain = "grass"
distance_m = 1.0
gait = "tripod"
"""
CELL = {"scenario": "walk-to-walk", "learners": ("igmn", "hoeffding"), "features": ("Lab-M",)}


def _sha256(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def walk_figures() -> dict:
    """A short walk's distance, power, energy and CoT, and the hashes of its poses and power."""
    from cotbench.cli.summary import walk_summary
    from sim.episode import Walk, WalkConfig

    log = Walk(WalkConfig(**WALK)).run()
    s = walk_summary(log)
    return {"status": s["status"], "distance_m": float(log.distance_m), "energy_j": sum(log.energy_j.values()),
            "mean_power_w": float(np.mean(log.power_w)), "cot_median": s["cot_median"],
            "poses_sha256": _sha256(log.time_s, log.position_m, log.quat_wxyz, log.joint_angles_rad),
            "power_sha256": _sha256(log.power_time_s, log.voltage_v, log.current_a)}


def cell_figures(work: Path) -> dict:
    """A one-walk dataset's rendered frames' hash and the benchmark cells' MAE on it (in sample)."""
    from cotbench.experiments.benchmark import run_benchmark
    from cotbench.data.generate import generate
    from cotbench.data.recipe import load_recipe

    (work / "golden.toml").write_text(CELL_RECIPE)
    generate(load_recipe(work / "golden.toml"), work / "dataset", workers=1, progress=False)
    episode = next((work / "dataset").glob("walk-*"))
    frames = hashlib.sha256()
    for png in sorted([*episode.glob("rgb/*.png"), *episode.glob("depth/*.png")]):
        frames.update(png.read_bytes())
    rows = run_benchmark(work / "dataset", CELL["scenario"], work / "results", learners=CELL["learners"],
                         feature_names=CELL["features"], workers=1, progress=False, in_sample=True)
    return {"frames_sha256": frames.hexdigest(),
            "mean_abs_error": {f"{r['learner']} {r['feature']}": float(r["mean_abs_error"]) for r in rows}}


def measure() -> dict:
    with tempfile.TemporaryDirectory() as work:
        return {"walk": walk_figures(), "cell": cell_figures(Path(work))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help=f"write {FIXTURE.name} (else print)")
    args = parser.parse_args()
    from cotbench.versions import drift_line

    if (moved := drift_line()) is not None:
        print(f"refusing to pin numbers {moved}", file=sys.stderr)
        return 2
    figures = json.dumps(measure(), indent=1, sort_keys=True) + "\n"
    if args.write:
        FIXTURE.write_text(figures)
    print(figures, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
