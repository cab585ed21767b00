"""``cotbench benchmark``: a learner x feature grid on one scenario.

Pairs are built once per part (in parallel over parts, cached in ``<out>/cache``); each
cell (learner, feature) runs the protocol (in parallel over cells) and is saved on its
own, so an interrupted benchmark re-run reuses the finished cells and parts.

What is reused is what matches: a part's cache key hashes the content of its episodes
(every file), its features, its sampling seed and the cotbench version; a cell's key
hashes its parts' keys, the learner, the feature and the seed. Anything else is
computed afresh, and cells of another configuration are removed from ``<out>/cells``.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import os
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from cotbench import __version__, features
from cotbench.dataset import read_meta, require_episode
from cotbench.executors import local_pool, run_jobs
from cotbench.scenarios import Part, Plan, plan, run_protocol
from cotbench.streams import Pairs, walk_pairs
from cotbench.versions import software
from models import registry

DEFAULT_LEARNERS = ("igmn", "hoeffding", "svr", "tree", "mean")
CLOUD_FEATURES = ("RGB-M", "Lab-M", "Lab-P", "RGB-M Shape", "Lab-M Shape", "Lab-M Ori", "Lab-M Height",
                  "Shape", "Ori", "Height", "Set")
IMAGE_FEATURES = ("Lab-S", "ab-S", "Lab-S Shape", "Wave")


def default_features(p: Plan) -> tuple[str, ...]:
    """The thesis' grid for the scenario: image features only where walk images exist."""
    return CLOUD_FEATURES + (IMAGE_FEATURES if p.uses_images else ())


def episode_sha1(episode: str | Path) -> str:
    """Hash of an episode's content: every file's name and bytes (wherever it lies)."""
    root = Path(episode)
    digest = hashlib.sha1()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(root)).encode() + b"\0")
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _part_key(part: Part, names: tuple[str, ...], seed: int, content: dict[str, str]) -> str:
    """Cache key of a part's pairs: its episodes' content, terrain, features, seed, version."""
    episodes = [content[e] if e else None for e in (part.walk, part.aerial)]
    text = json.dumps([episodes, part.terrain, sorted(names), seed, __version__])
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _cell_key(part_keys: list[str], learner: str, feature: str, seed: int) -> str:
    return hashlib.sha1(json.dumps([part_keys, learner, feature, seed, __version__]).encode()).hexdigest()[:16]


def _part_features(part: Part, requested: tuple[str, ...]) -> tuple[str, ...]:
    """Features computed for a part: the requested ones plus the default grid of its
    view, so parts shared by several scenarios are computed (and cached) once."""
    base = CLOUD_FEATURES + (IMAGE_FEATURES if part.aerial is None else ())
    return tuple(sorted(set(base) | set(requested)))


def _part_seed(part: Part, seed: int) -> int:
    """Sampling seed of a part: the same part gets the same seed in every scenario, and
    wherever the dataset lies (episode names, not paths)."""
    names = [Path(e).name if e else None for e in (part.walk, part.aerial)]
    return int(hashlib.sha1(f"{names[0]}|{names[1]}|{seed}".encode()).hexdigest()[:8], 16)


class PartJob(NamedTuple):
    """The pairs of one part to compute: its features, sampling seed, cache folder and key."""

    part: Part
    features: tuple[str, ...]
    seed: int
    cache: str
    key: str

    @property
    def path(self) -> Path:
        return Path(self.cache) / f"{self.key}.npz"


def _pairs_job(job: PartJob) -> None:
    part, names, seed, cache, key = job
    path = job.path
    if not path.exists():
        os.environ["LP_NUM_THREADS"] = "1"
        p = walk_pairs(part.walk, list(names), views_from=part.aerial, seed=seed)
        handle, tmp = tempfile.mkstemp(prefix=f".{key}-", suffix=".npz", dir=cache)  # one per writer
        with os.fdopen(handle, "wb") as f:
            np.savez(f, y=p.y, time_s=p.time_s, robot_xy_m=p.robot_xy_m, position_m=p.position_m,
                     terrain=p.terrain.astype(str), **{f"X:{n}": p.X[n] for n in names})
        os.replace(tmp, path)  # atomic; identical parts computed twice write the same content


def _load_pairs(path: Path, names: tuple[str, ...]) -> Pairs:
    d = np.load(path)
    return Pairs({n: d[f"X:{n}"] for n in names}, d["y"], d["time_s"], d["robot_xy_m"], d["position_m"], d["terrain"])


def _cell_job(args: tuple[str, str, np.ndarray, np.ndarray, np.ndarray, int, str]) -> dict:
    learner, feature, X, y, learn, seed, key = args
    start = time.perf_counter()
    pred, model = run_protocol(learner, X, y, learn, seed)
    wall = time.perf_counter() - start
    infer = ~learn & np.isfinite(pred)
    err = np.abs(pred[infer] - y[infer])
    return {"learner": learner, "feature": feature, "mean_abs_error": float(err.mean()) if err.size else np.nan,
            "var_abs_error": float(err.var()) if err.size else np.nan, "n_learn": int(learn.sum()),
            "n_infer": int(infer.sum()), "leaves": registry.n_leaves(model), "wall_s": round(wall, 3),
            "key": key, "prediction": pred.tolist()}


@dataclass(frozen=True)
class Grid:
    """A benchmark's plan: its parts' jobs and its learner x feature grid."""

    plan: Plan
    learners: tuple[str, ...]
    features: tuple[str, ...]
    jobs: tuple[PartJob, ...]


def plan_grid(dataset: str | Path, scenario: str, cache: str | Path, learners: tuple[str, ...] | None = None,
              feature_names: tuple[str, ...] | None = None, seed: int = 0, in_sample: bool = False) -> Grid:
    """Check the scenario's names and data (one clear error, before any work) and key its parts."""
    p = plan(dataset, scenario, in_sample)
    learners = tuple(learners or DEFAULT_LEARNERS)
    for name in learners:
        registry.make(name)  # unknown names fail here, listing the known ones
    names = tuple(feature_names or default_features(p))
    for name in names:
        features.parse(name)
        if features.needs_image(name) and not p.uses_images:
            raise ValueError(f"feature {name!r} needs walk-scan images; scenario {scenario} uses aerial scans")
    episodes = sorted({e for part in p.learn + p.infer for e in (part.walk, part.aerial) if e})
    for episode in episodes:  # damaged data fails here, in one line, before any work
        require_episode(episode)
    content = {e: episode_sha1(e) for e in episodes}
    jobs = []
    for part in p.learn + p.infer:
        part_names, part_seed = _part_features(part, names), _part_seed(part, seed)
        jobs.append(PartJob(part, part_names, part_seed, str(cache), _part_key(part, part_names, part_seed, content)))
    return Grid(p, learners, names, tuple(jobs))


def compute_pairs(jobs: list[PartJob], workers: int | None = None, scheduler: str | None = None,
                  progress: bool = True, desc: str = "pairs") -> None:
    """Compute (and cache) the parts not cached yet: each once, walk scans (the dearest,
    images and a growing cloud) first, longest first, so the workers finish together."""
    todo = {job.key: job for job in jobs if not job.path.exists()}
    if not todo:
        return
    for cache in {job.cache for job in todo.values()}:
        Path(cache).mkdir(parents=True, exist_ok=True)
    order = sorted(todo.values(), key=lambda job: (job.part.aerial is not None, -read_meta(job.part.walk)["frames"]))
    for result in tqdm(run_jobs(_pairs_job, order, workers or os.cpu_count() or 1, scheduler), total=len(order),
                       desc=desc, disable=not progress):
        result()


def run_benchmark(dataset: str | Path, scenario: str, out: str | Path, learners: tuple[str, ...] | None = None,
                  feature_names: tuple[str, ...] | None = None, workers: int | None = None, seed: int = 0,
                  progress: bool = True, cache: str | Path | None = None, scheduler: str | None = None,
                  in_sample: bool = False) -> list[dict]:
    """Run the grid; write results.csv, predictions.csv, tables.md and figures to ``out``,
    and where its wall time went to ``timing.json`` (pairs, cells, report; cell time by
    learner, summed over the workers). Parts and cells run on the local cores
    (``workers``), or as tasks on the Dask cluster at ``scheduler`` (same results)."""
    from cotbench.report import write_scenario_report

    out = Path(out)
    cache = Path(cache) if cache is not None else out / "cache"
    grid = plan_grid(dataset, scenario, cache, learners, feature_names, seed, in_sample)
    p, learners, names = grid.plan, grid.learners, grid.features
    (out / "cells").mkdir(parents=True, exist_ok=True)
    workers = workers or os.cpu_count() or 1
    where = {"workers": workers, "scheduler": scheduler}
    part_keys = [job.key for job in grid.jobs]
    with local_pool(workers) if scheduler is None else contextlib.nullcontext():  # pairs and cells: one start-up
        started = time.perf_counter()
        compute_pairs(list(grid.jobs), progress=progress, desc=f"{scenario}: pairs", **where)
        loaded = [_load_pairs(job.path, names) for job in grid.jobs]
        stream = Pairs.concatenate(loaded)
        if len(stream) == 0:
            raise ValueError(f"{dataset}: scenario {scenario} gave no (descriptor, CoT) pairs; walks too short?")
        learn = np.concatenate([np.full(len(lp), i < len(p.learn)) for i, lp in enumerate(loaded)])
        part_index = np.concatenate([np.full(len(lp), i) for i, lp in enumerate(loaded)])
        paired = time.perf_counter()
        cells, todo, wanted = [], [], set()
        for learner in learners:
            for feature in names:
                cell, key = _cell_path(out, learner, feature), _cell_key(part_keys, learner, feature, seed)
                wanted.add(cell)
                saved = _read_cell(cell)
                if saved is not None and saved.get("key") == key:
                    cells.append(saved)
                else:
                    todo.append((learner, feature, stream.X[feature], stream.y, learn, seed, key))
        for stale in set((out / "cells").glob("*.json")) - wanted:  # another configuration's
            stale.unlink()
        for result in tqdm(run_jobs(_cell_job, todo, **where), total=len(todo), desc=f"{scenario}: cells",
                           disable=not progress):
            result = result()
            path = _cell_path(out, result["learner"], result["feature"])
            handle, tmp = tempfile.mkstemp(prefix=f".{path.stem}-", suffix=".partial", dir=path.parent)
            with os.fdopen(handle, "w") as f:
                f.write(json.dumps(result))
            os.replace(tmp, path)
            cells.append(result)
    learned = time.perf_counter()
    _write_results(out, scenario, p, cells, stream, learn, part_index)
    write_scenario_report(out)
    by_learner = {name: round(sum(c["wall_s"] for c in cells if c["learner"] == name), 1) for name in learners}
    (out / "timing.json").write_text(json.dumps({
        "pairs_s": round(paired - started, 1), "cells_s": round(learned - paired, 1),
        "report_s": round(time.perf_counter() - learned, 1), "cell_cpu_s_by_learner": by_learner,
        "workers": scheduler or workers}, indent=1))
    return cells


def _cell_path(out: Path, learner: str, feature: str) -> Path:
    return out / "cells" / f"{learner}__{feature.replace(' ', '_')}.json"


def _read_cell(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def _write_results(out: Path, scenario: str, p: Plan, cells: list[dict], stream: Pairs, learn: np.ndarray,
                   part_index: np.ndarray) -> None:
    keys = ("learner", "feature", "mean_abs_error", "var_abs_error", "n_learn", "n_infer", "leaves", "wall_s")
    with open(out / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, keys, extrasaction="ignore")
        writer.writeheader()
        for cell in sorted(cells, key=lambda c: (c["learner"], c["feature"])):
            writer.writerow(cell)
    with open(out / "predictions.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["learner", "feature", "pair", "part", "phase", "terrain", "time_s", "robot_x_m", "robot_y_m",
                         "seen_x_m", "seen_y_m", "truth_cot", "predicted_cot"])
        for cell in cells:
            for i, pred in enumerate(cell["prediction"]):
                writer.writerow([cell["learner"], cell["feature"], i, int(part_index[i]),
                                 "learn" if learn[i] else "infer", stream.terrain[i], f"{stream.time_s[i]:.3f}",
                                 f"{stream.robot_xy_m[i, 0]:.4f}", f"{stream.robot_xy_m[i, 1]:.4f}",
                                 f"{stream.position_m[i, 0]:.4f}", f"{stream.position_m[i, 1]:.4f}",
                                 f"{stream.y[i]:.4f}", "" if not np.isfinite(pred) else f"{pred:.4f}"])
    (out / "scenario.json").write_text(json.dumps({
        "scenario": scenario, "learn": [asdict(x) for x in p.learn], "infer": [asdict(x) for x in p.infer],
        "in_sample": p.in_sample, "pairs": len(stream), "learn_pairs": int(learn.sum()),
        "software": software()}, indent=1))
