"""``cotbench reproduce``: the thesis' experiments end to end on simulated data."""

from __future__ import annotations

import contextlib
import json
import sys
import time
from pathlib import Path

from cotbench.data import recipes
from cotbench.experiments.benchmark import compute_pairs, plan_grid, run_benchmark
from cotbench.executors import local_pool
from cotbench.locks import output_lock
from cotbench.data.generate import generate, worker_init
from cotbench.data.recipe import load_recipe
from cotbench.experiments.report import write_report
from cotbench.experiments.scenarios import SCENARIOS
from cotbench.versions import drift_line, software

QUICK_FEATURES = ("Lab-M", "RGB-M", "Lab-M Ori", "RGB-M Shape", "Shape", "Lab-S")


def reproduce(out: str | Path, quick: bool = False, workers: int | None = None, progress: bool = True,
              recipe: str | Path | None = None, scheduler: str | None = None, overwrite: bool = False) -> Path:
    """Generate the dataset into ``out/dataset``, run every scenario into ``out/<scenario>``
    and write ``out/REPORT.md``; on the local cores, or on the Dask cluster at
    ``scheduler``. Re-running resumes; ``overwrite`` replaces a dataset of another recipe
    found in ``out/dataset`` (as ``generate --overwrite``). Says first, on stderr, where the installed versions
    differ from the lock's (the report says it too)."""
    out = Path(out)
    if (moved := drift_line()) is not None:
        print(f"cotbench reproduce: {moved}", file=sys.stderr)
    recipe = Path(recipe) if recipe else recipes.folder() / ("reproduce-quick.toml" if quick else "thesis-lab.toml")
    with output_lock(out, "cotbench reproduce"), \
            local_pool(workers, worker_init) if scheduler is None else contextlib.nullcontext():  # workers start once
        return _reproduce(out, quick, workers, progress, recipe, scheduler, overwrite)


def _reproduce(out: Path, quick: bool, workers: int | None, progress: bool, recipe: Path, scheduler: str | None,
               overwrite: bool) -> Path:
    start = time.perf_counter()
    resumed = (out / "dataset" / "dataset.json").exists()  # earlier work here: this run's wall time is not the whole
    generate(load_recipe(recipe), out / "dataset", workers=workers, scheduler=scheduler, progress=progress,
             overwrite=overwrite)
    stages = {"generate_s": round(time.perf_counter() - start, 1)}
    on = f" --scheduler {scheduler}" if scheduler else ""
    commands = [f"cotbench generate {recipe} --out {out / 'dataset'}{on}"]
    feature_grid = {s: _features(s, quick) for s in SCENARIOS}
    paired = time.perf_counter()  # every scenario's parts in one pool: the workers stay busy
    compute_pairs([job for s in SCENARIOS for job in plan_grid(out / "dataset", s, out / "cache",
                                                               feature_names=feature_grid[s]).jobs],
                  workers, scheduler, progress)
    stages["pairs_s"] = round(time.perf_counter() - paired, 1)
    for scenario in SCENARIOS:
        names = feature_grid[scenario]
        run_benchmark(out / "dataset", scenario, out / scenario, feature_names=names, workers=workers,
                      progress=progress, cache=out / "cache", scheduler=scheduler)
        stages[scenario] = json.loads((out / scenario / "timing.json").read_text())
        grid = f" --features {' '.join(repr(n) for n in names)}" if names else ""
        commands.append(f"cotbench benchmark {out / 'dataset'} --scenario {scenario}{grid} --out {out / scenario}{on}")
    (out / "run.json").write_text(json.dumps({
        "commands": [f"cotbench reproduce --out {out}{' --quick' if quick else ''}{on}", "# which runs:", *commands],
        "software": software(), "wall_s": round(time.perf_counter() - start, 1), "resumed": resumed, "stages": stages,
        "recipe": str(recipe)}, indent=1))
    return write_report(out)


def _features(scenario: str, quick: bool) -> tuple[str, ...] | None:
    """The scenario's feature grid: the quick run's few, or the thesis' (None: the default)."""
    if not quick:
        return None
    images = not scenario.endswith("flight")
    return tuple(n for n in QUICK_FEATURES if images or n != "Lab-S")
