"""``cotbench reproduce``: the thesis' experiments end to end on simulated data."""

from __future__ import annotations

import json
import time
from pathlib import Path

from cotbench import recipes
from cotbench.benchmark import run_benchmark
from cotbench.generate import software, generate
from cotbench.recipe import load_recipe
from cotbench.report import write_report
from cotbench.scenarios import SCENARIOS

QUICK_FEATURES = ("Lab-M", "RGB-M", "Lab-M Ori", "RGB-M Shape", "Shape", "Lab-S")


def reproduce(out: str | Path, quick: bool = False, workers: int | None = None, progress: bool = True,
              recipe: str | Path | None = None, scheduler: str | None = None) -> Path:
    """Generate the dataset into ``out/dataset``, run every scenario into ``out/<scenario>``
    and write ``out/REPORT.md``; on the local cores, or on the Dask cluster at
    ``scheduler``. Re-running resumes."""
    out = Path(out)
    recipe = Path(recipe) if recipe else recipes.folder() / ("reproduce-quick.toml" if quick else "thesis-lab.toml")
    start = time.perf_counter()
    generate(load_recipe(recipe), out / "dataset", workers=workers, scheduler=scheduler, progress=progress)
    stages = {"generate_s": round(time.perf_counter() - start, 1)}
    on = f" --scheduler {scheduler}" if scheduler else ""
    commands = [f"cotbench generate {recipe} --out {out / 'dataset'}{on}"]
    for scenario in SCENARIOS:
        names = None
        if quick:
            images = not scenario.endswith("flight")
            names = tuple(n for n in QUICK_FEATURES if images or n != "Lab-S")
        run_benchmark(out / "dataset", scenario, out / scenario, feature_names=names, workers=workers,
                      progress=progress, cache=out / "cache", scheduler=scheduler)
        stages[scenario] = json.loads((out / scenario / "timing.json").read_text())
        grid = f" --features {' '.join(repr(n) for n in names)}" if names else ""
        commands.append(f"cotbench benchmark {out / 'dataset'} --scenario {scenario}{grid} --out {out / scenario}{on}")
    (out / "run.json").write_text(json.dumps({
        "commands": [f"cotbench reproduce --out {out}{' --quick' if quick else ''}{on}", "# which runs:", *commands],
        "software": software(), "wall_s": round(time.perf_counter() - start, 1), "stages": stages,
        "recipe": str(recipe)}, indent=1))
    return write_report(out)
