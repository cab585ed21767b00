"""``cotbench reproduce``: the thesis' experiments end to end on simulated data, for one
dataset seed or over replicates (:mod:`cotbench.experiments.replicates`)."""

from __future__ import annotations

import contextlib
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from cotbench.data import recipes
from cotbench.data.generate import generate_many, worker_init
from cotbench.data.recipe import Recipe, load_recipe
from cotbench.executors import local_pool
from cotbench.experiments import replicates
from cotbench.experiments.benchmark import Grid, plan_grid, run_grids
from cotbench.experiments.report import write_report
from cotbench.experiments.scenarios import SCENARIOS
from cotbench.locks import output_lock
from cotbench.versions import drift_line, software

QUICK_FEATURES = ("Lab-M", "RGB-M", "Lab-M Ori", "RGB-M Shape", "Shape", "Lab-S")


def reproduce(out: str | Path, quick: bool = False, workers: int | None = None, progress: bool = True,
              recipe: str | Path | None = None, scheduler: str | None = None, overwrite: bool = False,
              seeds: Sequence[int] | None = None, task_timeout_s: float | None = None) -> Path:
    """Generate the dataset into ``out/dataset``, run every scenario into ``out/<scenario>``
    and write ``out/REPORT.md``; on the local cores, or on the Dask cluster at
    ``scheduler``. ``seeds``: replicates instead, each such a run in ``out/seed-<s>``
    (one pool for all of them, one cache ``out/cache``), and ``out/REPORT.md`` their
    verdicts. Re-running resumes; ``overwrite`` replaces a dataset of another recipe
    found in a dataset folder (as ``generate --overwrite``). Says first, on stderr, where
    the installed versions differ from the lock's (the report says it too). An episode,
    part or cell running past ``task_timeout_s`` ends the run, naming it."""
    out = Path(out)
    if (moved := drift_line()) is not None:
        print(f"cotbench reproduce: {moved}", file=sys.stderr)
    recipe = Path(recipe) if recipe else recipes.folder() / ("reproduce-quick.toml" if quick else "thesis-lab.toml")
    runs = ([(load_recipe(recipe), out)] if seeds is None else
            [(load_recipe(recipe, seed=s), replicates.folder(out, s)) for s in seeds])
    with output_lock(out, "cotbench reproduce"), \
            local_pool(workers, worker_init) if scheduler is None else contextlib.nullcontext():  # workers start once
        _reproduce(out, quick, workers, progress, runs, scheduler, overwrite, seeds is not None, task_timeout_s)
    return write_report(out)  # and, over replicates, each one's and the verdicts


def _reproduce(out: Path, quick: bool, workers: int | None, progress: bool, runs: list[tuple[Recipe, Path]],
               scheduler: str | None, overwrite: bool, replicated: bool, task_timeout_s: float | None) -> None:
    """Every run's episodes in one pool, then every part, then every cell; each run's
    ``run.json``."""
    start = time.perf_counter()
    resumed = any((root / "dataset" / "dataset.json").exists() for _, root in runs)  # not the whole wall time
    generate_many([(recipe, root / "dataset") for recipe, root in runs], workers=workers, scheduler=scheduler,
                  progress=progress, overwrite=overwrite, task_timeout_s=task_timeout_s)
    stages = {"generate_s": round(time.perf_counter() - start, 1)}
    grids: list[tuple[Grid, Path]] = [
        (plan_grid(root / "dataset", s, out / "cache", feature_names=_features(s, quick), seed=recipe.seed),
         root / s) for recipe, root in runs for s in SCENARIOS]
    run_grids(grids, workers, progress, scheduler, task_timeout_s)
    stages["pairs_s"] = json.loads((grids[0][1] / "timing.json").read_text())["pairs_s"]  # one stage for all
    wall = round(time.perf_counter() - start, 1)
    on = f" --scheduler {scheduler}" if scheduler else ""
    for recipe, root in runs:
        run_stages = {**stages, **{s: json.loads((root / s / "timing.json").read_text()) for s in SCENARIOS}}
        (root / "run.json").write_text(json.dumps({
            "commands": _commands(out, root, recipe, quick, replicated, on), "software": software(), "wall_s": wall,
            "resumed": resumed, "stages": run_stages, "recipe": str(recipe.path), "seed": recipe.seed,
            "replicates": len(runs)}, indent=1))
    if replicated:
        (out / "run.json").write_text(json.dumps({
            "commands": [f"cotbench reproduce --out {out}{' --quick' if quick else ''} --seeds "
                         f"{','.join(str(r.seed) for r, _ in runs)}{on}"], "software": software(), "wall_s": wall,
            "resumed": resumed, "stages": stages, "seeds": [r.seed for r, _ in runs]}, indent=1))


def _commands(out: Path, root: Path, recipe: Recipe, quick: bool, replicated: bool, on: str) -> list[str]:
    """The command that made a run, and the commands of one seed that it runs."""
    mode = " --quick" if quick else ""
    whole = f"cotbench reproduce --out {out}{mode}{f' --seeds {recipe.seed}' if replicated else ''}{on}"
    commands = [whole, "# which runs:",
                f"cotbench generate {recipe.path}{f' --seeds {recipe.seed}' if replicated else ''} "
                f"--out {out if replicated else root / 'dataset'}{on}"]
    for s in SCENARIOS:
        names = _features(s, quick)
        grid = f" --features {' '.join(repr(n) for n in names)}" if names else ""
        seed = f" --seed {recipe.seed}" if recipe.seed else ""
        commands.append(f"cotbench benchmark {root / 'dataset'} --scenario {s}{grid}{seed} --out {root / s}{on}")
    return commands


def _features(scenario: str, quick: bool) -> tuple[str, ...] | None:
    """The scenario's feature grid: the quick run's few, or the thesis' (None: the default)."""
    if not quick:
        return None
    images = not scenario.endswith("flight")
    return tuple(n for n in QUICK_FEATURES if images or n != "Lab-S")
