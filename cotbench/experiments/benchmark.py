"""``cotbench benchmark``: a learner x feature grid on one scenario.

Pairs are built once per part (in parallel over parts, cached in ``<out>/cache``); each
cell (learner, feature) runs the protocol (in parallel over cells) and is saved on its
own, so an interrupted benchmark re-run reuses the finished cells and parts.

What is reused is what matches: a part's cache key hashes the content of its episodes
(every file), its terrain, its sampling seed and the code identity of the built-in stack
(the source of the modules that make pairs and the thesis' features, which share one
random stream); each plug-in feature's values are cached apart, under the part's key and
the plug-in's own code identity (:mod:`cotbench.plugins`). A cell's key hashes its parts'
keys, the learner's spec and code identity, the feature, the seed and the protocol's code.
Anything else is computed afresh, and cells of another configuration are removed from
``<out>/cells``.

From Python, :func:`run` takes learner and feature objects as well as specs; they are
pickled to the local workers (or the Dask cluster), which must be able to import their
modules.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import importlib
import io
import json
import math
import os
import sys
import tempfile
import time
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from tqdm import tqdm

from cotbench import plugins
from cotbench.experiments import learners, scenarios
from cotbench.perception import features
from cotbench.data.episode import Episode
from cotbench.executors import check_cluster, local_pool, run_jobs
from cotbench.locks import output_lock
from cotbench.experiments.learners import Learner
from cotbench.experiments.scenarios import Part, Plan, plan, run_protocols
from cotbench.perception.pairs import Pairs, walk_pairs
from cotbench.versions import numeric_versions, software
from models import registry

DEFAULT_LEARNERS = ("igmn", "hoeffding", "svr", "tree", "mean")
CLOUD_FEATURES = ("RGB-M", "Lab-M", "Lab-P", "RGB-M Shape", "Lab-M Shape", "Lab-M Ori", "Lab-M Height",
                  "Shape", "Ori", "Height", "Set")
IMAGE_FEATURES = ("Lab-S", "ab-S", "Lab-S Shape", "Wave")
RESULT_COLUMNS = ("learner", "feature", "mean_abs_error", "var_abs_error", "n_learn", "n_infer", "leaves", "wall_s")


def default_features(p: Plan) -> tuple[str, ...]:
    """The thesis' grid for the scenario: image features only where walk images exist."""
    return CLOUD_FEATURES + (IMAGE_FEATURES if p.uses_images else ())


PAIR_MODULES = ("cotbench.perception.features", "cotbench.perception.features.colour",
                "cotbench.perception.features.context", "cotbench.perception.features.geometric",
                "cotbench.perception.features.image", "cotbench.perception.features.superpixels",
                "cotbench.perception.descriptors", "cotbench.perception.pointcloud", "cotbench.perception.pairs",
                "cotbench.perception.storage", "cotbench.data.dataset", "cotbench.data.episode",
                "cotbench.data.pinhole", "cotbench.data.cot", "sim.energy", "sim.terrain.layout")
"""Every module whose code can move a pair's number: what reads episodes, makes pairs and
the thesis' features, labels the terrain and computes the CoT."""


def builtin_identity() -> str:
    """The code identity of the built-in stack: the modules that read episodes and make
    pairs and the thesis' features (one unit: they share the context's random stream),
    and the versions of the packages that can move a number."""
    code = plugins.file_identity(*map(importlib.import_module, PAIR_MODULES))
    return hashlib.sha1(json.dumps([code, numeric_versions()]).encode()).hexdigest()[:16]


def _part_key(part: Part, names: tuple[str, ...], seed: int, content: dict[str, str]) -> str:
    """Cache key of a part's pairs and built-in features: its episodes' content, terrain,
    features, seed and the built-in stack's code."""
    episodes = [content[e] if e else None for e in (part.walk, part.aerial)]
    text = json.dumps([episodes, part.terrain, sorted(names), seed, builtin_identity()])
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _plugin_key(part_key: str, name: str, given: dict[str, Any] | None) -> str:
    """Cache key of a plug-in feature's values on a part: the part's key and the code
    identity of each plug-in in the (combined) name."""
    ids = [features.identity(p, given) for p in features.plugin_parts(name)]
    return hashlib.sha1(json.dumps([part_key, name, ids]).encode()).hexdigest()[:16]


def _cell_key(part_keys: list[str], learner: Learner, feature: str, seed: int) -> str:
    text = json.dumps([part_keys, learner.spec, learner.identity, feature, seed,
                       plugins.file_identity(scenarios, learners), numeric_versions()])
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _part_features(part: Part, requested: tuple[str, ...]) -> tuple[str, ...]:
    """Built-in features computed for a part: the requested ones plus the default grid of
    its view, so parts shared by several scenarios are computed (and cached) once."""
    base = CLOUD_FEATURES + (IMAGE_FEATURES if part.aerial is None else ())
    return tuple(sorted(set(base) | {n for n in requested if features.is_builtin(n)}))


def _part_seed(part: Part, seed: int) -> int:
    """Sampling seed of a part: the same part gets the same seed in every scenario, and
    wherever the dataset lies and whatever its folders are called (the names the episodes
    were recorded under)."""
    names = [Episode.open(e).name if e else None for e in (part.walk, part.aerial)]
    return int(hashlib.sha1(f"{names[0]}|{names[1]}|{seed}".encode()).hexdigest()[:8], 16)


class PartJob(NamedTuple):
    """The pairs of one part to compute: its built-in features, plug-in features (name,
    cache key), sampling seed, cache folder, key, and feature objects given from Python."""

    part: Part
    features: tuple[str, ...]
    plugins: tuple[tuple[str, str], ...]
    seed: int
    cache: str
    key: str
    given: dict[str, Any] | None = None

    @property
    def path(self) -> Path:
        return Path(self.cache) / f"{self.key}.npz"

    def plugin_path(self, key: str) -> Path:
        return Path(self.cache) / f"{self.key}-{key}.npz"

    def missing(self) -> bool:
        return not self.path.exists() or any(not self.plugin_path(k).exists() for _, k in self.plugins)


def _save_npz(path: Path, **arrays: np.ndarray) -> None:
    handle, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=".npz", dir=path.parent)  # one per writer
    with os.fdopen(handle, "wb") as f:
        np.savez(f, **arrays)
    os.replace(tmp, path)  # atomic; identical parts computed twice write the same content


def _pairs_job(job: PartJob) -> None:
    if not job.missing():
        return
    os.environ["LP_NUM_THREADS"] = "1"
    part, names = job.part, job.features
    extra = [n for n, k in job.plugins if not job.plugin_path(k).exists()]  # after the built-ins: theirs unchanged
    p = walk_pairs(part.walk, [*names, *extra], views_from=part.aerial, seed=job.seed, given=job.given)
    if not job.path.exists():
        _save_npz(job.path, y=p.y, time_s=p.time_s, robot_xy_m=p.robot_xy_m, position_m=p.position_m,
                  terrain=p.terrain.astype(str), **{f"X:{n}": p.X[n] for n in names})
    for name, key in job.plugins:
        if name in extra:
            _save_npz(job.plugin_path(key), X=p.X[name])


def _readable(path: Path) -> bool:
    """The cache entry opens as an archive (a truncated or empty one has no central
    directory); its arrays are read only when used."""
    try:
        with np.load(path) as d:
            return bool(d.files)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile):
        return False


def _load_pairs(job: PartJob, names: tuple[str, ...]) -> Pairs:
    d = np.load(job.path)
    plugin = dict(job.plugins)
    X = {n: np.load(job.plugin_path(plugin[n]))["X"] if n in plugin else d[f"X:{n}"] for n in names}
    return Pairs(X, d["y"], d["time_s"], d["robot_xy_m"], d["position_m"], d["terrain"])


def _part_name(job: PartJob) -> str:
    seen = f" seen from {job.part.aerial}" if job.part.aerial else ""
    return f"the pairs of {job.part.walk}{seen} (features {', '.join([*job.features, *(n for n, _ in job.plugins)])})"


def _cell_name(args: tuple) -> str:
    item, feature, *_, streams = args
    shared = f" ({len(streams)} scenarios learning alike)" if len(streams) > 1 else ""
    return f"the cell of learner {getattr(item, 'spec', item)!r} on {feature!r}{shared}"


def _cells_job(args: tuple[str | Any, str, np.ndarray, np.ndarray, int, tuple[tuple[np.ndarray, np.ndarray, str], ...]]
               ) -> list[dict]:
    """The cells of one learner and feature whose streams share their learning part: the
    learning done once (:func:`cotbench.experiments.scenarios.run_protocols`), each cell
    scored on its own inference part. Each cell's ``wall_s`` is its share of the time."""
    item, feature, X_learn, y_learn, seed, streams = args
    learner = learners.resolve(item)  # in the worker: a spec resolves here, an object arrives pickled
    start = time.perf_counter()
    runs = run_protocols(learner, X_learn, y_learn, [(X, y) for X, y, _ in streams], seed)
    wall = (time.perf_counter() - start) / len(streams)
    return [_scored(learner, feature, pred, model, y_learn, y, key, wall)
            for (pred, model), (_, y, key) in zip(runs, streams)]


def _scored(learner: Learner, feature: str, pred: np.ndarray, model: Any, y_learn: np.ndarray, y_infer: np.ndarray,
            key: str, wall_s: float) -> dict:
    """A cell's record: its score over every inference pair and its predictions."""
    infer = pred[len(y_learn):]
    if not np.isfinite(infer).all():  # learners.predictions refuses such a prediction; this is the protocol's
        raise ValueError(f"learner {learner.spec!r} on {feature!r}: {int((~np.isfinite(infer)).sum())} "
                         f"inference pairs have no prediction")
    err = np.abs(infer - y_infer)
    return {"learner": learner.spec, "feature": feature,
            "mean_abs_error": float(err.mean()) if err.size else np.nan,
            "var_abs_error": float(err.var()) if err.size else np.nan, "n_learn": len(y_learn),
            "n_infer": len(y_infer), "leaves": registry.n_leaves(model), "wall_s": round(wall_s, 3),
            "key": key, "prediction": pred.tolist()}


def _shared_learning(cells: list[tuple]) -> list[list[int]]:
    """The cells (``(item, feature, X, y, n_learn, seed, key)``) grouped by what they learn:
    the same learner, feature and seed on the same learning pairs, bit for bit (walk-to-walk
    and walk-to-flight learn from the same walk scans), in the order of their first cell."""
    groups: dict[tuple, list[int]] = {}
    for i, (item, feature, X, y, n, seed, _) in enumerate(cells):
        learned = hashlib.sha1(np.ascontiguousarray(X[:n]).tobytes() + np.ascontiguousarray(y[:n]).tobytes())
        same = (item if isinstance(item, str) else id(item), feature, seed, X.shape[1:], X.dtype.str, n,
                learned.hexdigest())
        groups.setdefault(same, []).append(i)
    return list(groups.values())


def _group_job(cells: list[tuple]) -> tuple:
    """The task of cells that learn alike: the learning part once, each cell's inference
    part and key."""
    item, feature, X, y, n, seed, _ = cells[0]
    return item, feature, X[:n], y[:n], seed, tuple((c[2][n:], c[3][n:], c[6]) for c in cells)


@dataclass(frozen=True)
class Grid:
    """A benchmark's plan: its parts' jobs and its learner x feature grid (the learners as
    given, spec or object, and resolved)."""

    plan: Plan
    learners: tuple[tuple[str | Any, Learner], ...]
    features: tuple[str, ...]
    jobs: tuple[PartJob, ...]
    seed: int = 0  # the learners' and the parts' sampling seed
    dataset: str = ""


def plan_grid(dataset: str | Path, scenario: str, cache: str | Path, learners: tuple[str | Any, ...] | None = None,
              feature_names: tuple[str, ...] | None = None, seed: int = 0, in_sample: bool = False,
              given: dict[str, Any] | None = None) -> Grid:
    """Check the scenario's names, plug-ins and data (one clear error, before any work) and
    key its parts. ``given``: feature objects by name (from Python)."""
    p = plan(dataset, scenario, in_sample)
    resolved = tuple((item, _resolve_learner(item)) for item in (learners or DEFAULT_LEARNERS))
    names = tuple(feature_names or default_features(p))
    for what, given_names in (("learner", [learner.spec for _, learner in resolved]), ("feature", names)):
        if twice := sorted({n for n in given_names if given_names.count(n) > 1}):
            raise ValueError(f"{what} {twice[0]!r} given twice; each {what} once (a grid's rows would repeat)")
    for name in names:
        chosen = features.feature_set(name, given)  # unknown names fail here
        features.probe(chosen)  # and bad plug-ins
        if chosen.needs_image and not p.uses_images:
            raise ValueError(f"feature {name!r} needs walk-scan images; scenario {scenario} uses aerial scans")
    episodes = sorted({e for part in p.learn + p.infer for e in (part.walk, part.aerial) if e})
    opened = {e: Episode.open(e) for e in episodes}  # damaged data fails here, in one line, before any work
    content = {e: ep.sha1 for e, ep in opened.items()}
    plugin_names = sorted(n for n in set(names) if not features.is_builtin(n))
    jobs = []
    for part in p.learn + p.infer:
        part_names, part_seed = _part_features(part, names), _part_seed(part, seed)
        key = _part_key(part, part_names, part_seed, content)
        keyed = tuple((n, _plugin_key(key, n, given)) for n in plugin_names)
        jobs.append(PartJob(part, part_names, keyed, part_seed, str(cache), key, given or None))
    return Grid(p, resolved, names, tuple(jobs), seed, str(dataset))


def _resolve_learner(item: str | Any) -> Learner:
    if isinstance(item, str) and not item.strip():
        raise plugins.PluginError("an empty learner name")
    return learners.resolve(item)


def compute_pairs(jobs: list[PartJob], workers: int | None = None, scheduler: str | None = None,
                  progress: bool = True, desc: str = "pairs", task_timeout_s: float | None = None) -> None:
    """Compute (and cache) the parts not cached yet: each once, walk scans (the dearest,
    images and a growing cloud) first, longest first, so the workers finish together. A
    damaged cache entry (truncated, empty) is recomputed, with one warning line. A part
    running past ``task_timeout_s`` ends the run with a ``TaskTimeout`` naming it."""
    for job in jobs:
        for path in (job.path, *(job.plugin_path(k) for _, k in job.plugins)):
            if path.exists() and not _readable(path):
                print(f"cotbench: {path}: damaged cache entry; recomputing it", file=sys.stderr)
                path.unlink(missing_ok=True)
    todo = {(job.key, job.plugins): job for job in jobs if job.missing()}
    if not todo:
        return
    for cache in {job.cache for job in todo.values()}:
        Path(cache).mkdir(parents=True, exist_ok=True)
    order = sorted(todo.values(), key=lambda job: (job.part.aerial is not None, -Episode.open(job.part.walk).meta["frames"]))
    results = run_jobs(_pairs_job, order, workers or os.cpu_count() or 1, scheduler, timeout_s=task_timeout_s,
                       describe=_part_name)
    for _ in _awaited(results, order, _part_label, desc, progress):
        pass


def run_benchmark(dataset: str | Path, scenario: str, out: str | Path, learners: tuple[str | Any, ...] | None = None,
                  feature_names: tuple[str, ...] | None = None, workers: int | None = None, seed: int = 0,
                  progress: bool = True, cache: str | Path | None = None, scheduler: str | None = None,
                  in_sample: bool = False, given: dict[str, Any] | None = None,
                  task_timeout_s: float | None = None) -> list[dict]:
    """Run the grid; write results.csv, predictions.csv, tables.md and figures to ``out``,
    and where its wall time went to ``timing.json`` (pairs, cells, report; cell time by
    learner, summed over the workers). Parts and cells run on the local cores
    (``workers``), or as tasks on the Dask cluster at ``scheduler`` (same results).
    ``learners``: specs or estimator objects; ``given``: feature objects by name; a part
    or cell running past ``task_timeout_s`` ends the run, naming it."""
    out = Path(out)
    cache = Path(cache) if cache is not None else out / "cache"
    grid = plan_grid(dataset, scenario, cache, learners, feature_names, seed, in_sample, given)  # writes nothing
    return run_grids([(grid, out)], workers, progress, scheduler, task_timeout_s)[0]


def run_grids(grids: list[tuple[Grid, Path]], workers: int | None = None, progress: bool = True,
              scheduler: str | None = None, task_timeout_s: float | None = None) -> list[list[dict]]:
    """Run several planned grids (``(grid, out)``: scenarios, replicates) as one set of
    tasks: every part in one pool, then every cell in one pool, so no grid waits for
    another's last task. One run at a time into each ``out``. Returns each grid's cells."""
    for grid, out in grids:
        inside = Path(out).resolve()
        if inside == Path(grid.dataset).resolve() or Path(grid.dataset).resolve() in inside.parents:
            raise ValueError(f"{out}: inside the dataset {grid.dataset}; give results a folder of their own")
    if scheduler is not None:
        check_cluster(scheduler)  # before a lock or a result is written
    workers = workers or os.cpu_count() or 1
    where = {"workers": workers, "scheduler": scheduler}
    with contextlib.ExitStack() as held:
        for grid, out in grids:
            held.enter_context(output_lock(out, f"cotbench benchmark {grid.plan.scenario}"))
        if scheduler is None:
            held.enter_context(local_pool(workers))  # pairs and cells: one start-up
        started = time.perf_counter()
        compute_pairs([job for grid, _ in grids for job in grid.jobs], progress=progress,
                      desc=_desc(grids, "pairs"), task_timeout_s=task_timeout_s, **where)
        runs = [_open_run(grid, out) for grid, out in grids]
        paired = time.perf_counter()
        todo = [(i, args) for i, r in enumerate(runs) for args in r.todo]
        groups = _shared_learning([args for _, args in todo])
        jobs = [_group_job([todo[i][1] for i in group]) for group in groups]
        cells = run_jobs(_cells_job, jobs, timeout_s=task_timeout_s, describe=_cell_name, **where)
        for group, results in zip(groups, _awaited(cells, jobs, _cell_label, _desc(grids, "cells"), progress)):
            for i, result in zip(group, results):
                runs[todo[i][0]].save(result)
        learned = time.perf_counter()
        for r in runs:
            r.close()
        # the reports (figures, most of their time) side by side on the local workers; a cluster's
        # workers may not see these folders, so with a scheduler they are written here
        report_s = ([f() for f in run_jobs(_timed_report, [r.out for r in runs], workers=workers)]
                    if scheduler is None else [_timed_report(r.out) for r in runs])
    for r, seconds in zip(runs, report_s):
        r.timing(workers if scheduler is None else str(scheduler), paired - started, learned - paired, seconds)
    return [r.cells for r in runs]


def _awaited(results: Iterator[Callable[[], Any]], jobs: list, label: Callable[[Any], str], desc: str,
             progress: bool) -> Iterator[Any]:
    """Each task's result in order, the progress bar naming the task it waits on (the one
    a hung task leaves it at) and when it began to wait."""
    named = iter(jobs)
    with tqdm(total=len(jobs), desc=desc, disable=not progress) as bar:
        for result in results:  # to its end: a task runner left suspended would stop its pool when collected
            bar.set_postfix_str(f"waiting on {label(next(named))} since {time.strftime('%H:%M:%S')}", refresh=True)
            yield result()
            bar.update()


def _part_label(job: PartJob) -> str:
    return Path(job.part.walk).name + (f" x {Path(job.part.aerial).name}" if job.part.aerial else "")


def _cell_label(args: tuple) -> str:
    return f"{getattr(args[0], 'spec', args[0])} on {args[1]}" + (f" x{len(args[-1])}" if len(args[-1]) > 1 else "")


def _desc(grids: list[tuple[Grid, Path]], stage: str) -> str:
    names = sorted({grid.plan.scenario for grid, _ in grids})
    return f"{names[0] if len(names) == 1 else f'{len(grids)} benchmarks'}: {stage}"


@dataclass
class _Run:
    """One grid between its stages: where it writes, its pairs, its cells so far and
    those to compute."""

    grid: Grid
    out: Path
    stream: Pairs
    learn: np.ndarray
    part_index: np.ndarray
    cells: list[dict]
    todo: list[tuple]

    def save(self, result: dict) -> None:
        """Write a computed cell to its file (atomically) and keep it."""
        path = _cell_path(self.out, result["learner"], result["feature"])
        handle, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=".partial", dir=path.parent)
        with os.fdopen(handle, "w") as f:
            f.write(json.dumps(result))
        os.replace(tmp, path)
        self.cells.append(result)

    def close(self) -> None:
        """results.csv, predictions.csv and scenario.json: what the report reads."""
        _write_results(self.out, self.grid.plan.scenario, self.grid.plan, self.cells, self.stream, self.learn,
                       self.part_index)

    def timing(self, workers: int | str, pairs_s: float, cells_s: float, report_s: float) -> None:
        """timing.json: the stages' wall times (s) and each learner's cell time."""
        by_learner = {spec: round(sum(c["wall_s"] for c in self.cells if c["learner"] == spec), 1)
                      for spec in (learner.spec for _, learner in self.grid.learners)}
        (self.out / "timing.json").write_text(json.dumps({
            "pairs_s": round(pairs_s, 1), "cells_s": round(cells_s, 1), "report_s": round(report_s, 1),
            "cell_cpu_s_by_learner": by_learner, "workers": workers}, indent=1))


def _timed_report(out: Path) -> float:
    """Write a scenario folder's report (its tables and figures); return its wall time, s."""
    from cotbench.experiments.report import write_scenario_report

    started = time.perf_counter()
    write_scenario_report(out)
    return time.perf_counter() - started


def _open_run(grid: Grid, out: Path) -> _Run:
    """Load a grid's pairs (computed), reuse its saved cells that match, list the rest and
    remove the cells of another configuration."""
    p, names, seed = grid.plan, grid.features, grid.seed
    (out / "cells").mkdir(parents=True, exist_ok=True)
    part_keys = {n: [job.key for job in grid.jobs] + [dict(job.plugins)[n] for job in grid.jobs if n in dict(job.plugins)]
                 for n in names}  # a feature's values: its parts' pairs, and its own where it is a plug-in
    loaded = [_load_pairs(job, names) for job in grid.jobs]
    for i, (job, lp) in enumerate(zip(grid.jobs, loaded)):
        if len(lp) == 0:  # a walk without labels would silently leave the scenario
            seen = f" seen from {job.part.aerial}" if job.part.aerial else ""
            raise ValueError(f"{job.part.walk}{seen}: gave no (descriptor, CoT) pairs for scenario {p.scenario}'s "
                             f"{'learning' if i < len(p.learn) else 'inference'} part (a walk too short, or power "
                             "and poses that do not overlap in time?)")
    stream = Pairs.concatenate(loaded)
    learn = np.concatenate([np.full(len(lp), i < len(p.learn)) for i, lp in enumerate(loaded)])
    part_index = np.concatenate([np.full(len(lp), i) for i, lp in enumerate(loaded)])
    cells, todo, wanted = [], [], set()
    for item, learner in grid.learners:
        for feature in names:
            cell, key = _cell_path(out, learner.spec, feature), _cell_key(part_keys[feature], learner, feature, seed)
            wanted.add(cell)
            saved = _read_cell(cell)
            if saved is not None and saved.get("key") == key:
                cells.append(saved)
            else:
                todo.append((item, feature, stream.X[feature], stream.y, int(learn.sum()), seed, key))
    for stale in set((out / "cells").glob("*.json")) - wanted:  # another configuration's
        stale.unlink()
    return _Run(grid, out, stream, learn, part_index, cells, todo)


def run(dataset: str | Path, scenario: str, out: str | Path, learners: list[str | Any] | None = None,
        features: list[str | Any] | None = None, **options: Any) -> list[dict]:
    """The benchmark from Python: the results table (one row per learner x feature, as in
    ``results.csv``). ``learners``: built-in names, import paths or entry points (with
    parameters), or unfitted estimators; ``features``: names (combinations with spaces) or
    feature objects (``name``, ``dim``, ``needs_image``, ``extract``). ``options``: those
    of :func:`run_benchmark` (``workers``, ``seed``, ``scheduler``, ``cache``, ...). Objects
    run in the workers too, pickled: their classes must be importable there."""
    given = {f.name: f for f in features or () if not isinstance(f, str)}
    names = tuple(f if isinstance(f, str) else f.name for f in features) if features else None
    cells = run_benchmark(dataset, scenario, out, tuple(learners) if learners else None, names,
                          given=given or None, **options)
    return [{k: c[k] for k in RESULT_COLUMNS} for c in sorted(cells, key=lambda c: (c["learner"], c["feature"]))]


CSV_LINE_END = "\r\n"  # the csv module's (its writer's default lineterminator)


def _csv_fields(fields: list[Any]) -> str:
    """``fields`` as the csv module's writer encodes them in a row, without the line end."""
    line = io.StringIO()
    csv.writer(line, lineterminator="").writerow(fields)
    return line.getvalue()


def _cell_path(out: Path, learner: str, feature: str) -> Path:
    """A cell's file: its names, made safe for a file name."""
    return out / "cells" / f"{plugins.file_name(learner + '__' + feature.replace(' ', '_'))}.json"


def _read_cell(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _write_results(out: Path, scenario: str, p: Plan, cells: list[dict], stream: Pairs, learn: np.ndarray,
                   part_index: np.ndarray) -> None:
    cells = sorted(cells, key=lambda c: (c["learner"], c["feature"]))  # the grid's order is not the files'
    with open(out / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, RESULT_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for cell in cells:
            writer.writerow(cell)
    with open(out / "predictions.csv", "w", newline="") as f:
        f.write(_csv_fields(["learner", "feature", "pair", "part", "phase", "terrain", "time_s", "robot_x_m",
                             "robot_y_m", "seen_x_m", "seen_y_m", "truth_cot", "predicted_cot"]) + CSV_LINE_END)
        pair_columns = [_csv_fields([i, int(part_index[i]), "learn" if learn[i] else "infer", stream.terrain[i],
                                     f"{stream.time_s[i]:.3f}", f"{stream.robot_xy_m[i, 0]:.4f}",
                                     f"{stream.robot_xy_m[i, 1]:.4f}", f"{stream.position_m[i, 0]:.4f}",
                                     f"{stream.position_m[i, 1]:.4f}", f"{stream.y[i]:.4f}"])
                        for i in range(len(stream))]  # the same in every cell's rows: encoded once
        for cell in cells:
            head = _csv_fields([cell["learner"], cell["feature"]])
            f.write("".join(f"{head},{columns},{f'{pred:.4f}' if math.isfinite(pred) else ''}{CSV_LINE_END}"
                            for columns, pred in zip(pair_columns, cell["prediction"])))
    (out / "scenario.json").write_text(json.dumps({
        "scenario": scenario, "learn": [asdict(x) for x in p.learn], "infer": [asdict(x) for x in p.infer],
        "in_sample": p.in_sample, "pairs": len(stream), "learn_pairs": int(learn.sum()),
        "pairs_by_part": np.bincount(part_index, minlength=len(p.learn) + len(p.infer)).tolist(),
        "software": software()}, indent=1))
