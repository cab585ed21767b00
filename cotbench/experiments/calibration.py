"""Fit the ground to targets (``cotbench calibrate``): a seeded CMA-ES over ground parameters.

A targets file (TOML) is one of::

    source = "recorded"                  # a dataset's walks, per terrain type
    dataset = "robot-walks"              # relative to this file
    statistics = ["median", "peaks"]     # optional: of median, peaks, energy, speed (default all)

    source = "ordering"                  # ordinal constraints with margins
    constraints = ["black.peaks > 1.05 * flat.peaks", "grass.median < 1.15 * flat.median"]

The statistics are a walk's (:func:`cotbench.data.cot.cot_statistics`): ``median`` (the
non-peak level of its CoT), ``peaks`` (the 90th percentile), ``energy`` (the energy per
metre as a CoT) and ``speed`` (the distance made good over the time, m/s: CoT alone
cannot tell a ground that slows the robot from one that costs it power). A recorded
target is the mean over the dataset's walks on that terrain (simulated walks over the
course proper, a robot's over the whole walk), as a candidate's is the mean over its
seeds: a median on one side and a mean on the other would bias a skewed statistic (over
64 walks on black the peaks' median is 3.4 % below their mean).

Every evaluation walks each target terrain on the same ``seeds`` (common random numbers)
with the candidate's materials (``sim.terrain.materials``), ``length_m`` from the start
pad, and is measured as the recorded walks were: from its poses at their rate (a walk's
peaks depend on it: at the 0.5 Hz of a test's frames they read 4-9 % above the control
rate's). The loss is the mean squared log ratio to the recorded targets, or the sum of the
squared log shortfalls of the constraints (0 where all hold). The search is CMA-ES
(``cma``, the ``baselines`` extra) on the parameters' search ranges scaled to [0, 1],
starting at the built-in values. Every walk is kept in a JSON-lines cache beside the
output: a rerun asks the same candidates in the same order and walks only what is
missing (a walk counts only for the code and arithmetic that walked it,
:func:`walker_identity`). The output is a materials file: the search distribution's
final mean, walked once more on the same seeds, or the candidate of least loss where its
loss is lower (a search cut off after a few generations can leave its mean far behind
its best candidates: in a recovery test at 30 evaluations the mean's loss was 140 times
the least), and a ``calibration`` table with the targets, the fit, which point was
taken and the spread of the best tenth of the candidates.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from sim.config import ConfigError, check_keys, key_error, read_toml

STATISTICS = {"median": "cot_median", "peaks": "cot_p90", "energy": "cot_energy_per_m",
              "speed": "speed_m_s"}  # name -> summary key
_CONSTRAINT = re.compile(r"^\s*(\w+)\.(\w+)\s*([<>])\s*(?:([0-9.]+(?:[eE][-+]?\d+)?)\s*\*\s*)?(\w+)\.(\w+)\s*$")
BEST_SHARE = 0.1  # the spread of the best points: this share of the evaluations, at least 3
FAILED_LOSS = 1e3  # a candidate whose walks give no CoT on a target terrain


class CalibrationError(ConfigError):
    """A targets file or a calibration setting is wrong; one line naming the file and the key."""


@dataclass(frozen=True)
class Constraint:
    """``left > margin * right`` (``sign`` +1) or ``left < margin * right`` (``sign`` -1), on
    (terrain, statistic) pairs."""

    left: tuple[str, str]
    right: tuple[str, str]
    margin: float
    sign: int

    def shortfall(self, stats: dict[str, dict[str, float]]) -> float:
        """How far the constraint misses, in log units (0 where it holds; nan without a value)."""
        a, b = stats[self.left[0]][self.left[1]], stats[self.right[0]][self.right[1]]
        if not (a > 0 and b > 0):
            return math.nan
        return max(0.0, self.sign * (math.log(self.margin * b) - math.log(a)))

    def __str__(self) -> str:
        names = {v: k for k, v in STATISTICS.items()}
        return (f"{self.left[0]}.{names[self.left[1]]} {'>' if self.sign > 0 else '<'} {self.margin:g} * "
                f"{self.right[0]}.{names[self.right[1]]}")


@dataclass(frozen=True)
class Targets:
    """What the ground is fitted to: recorded per-terrain statistics, or constraints."""

    path: Path
    source: str  # "recorded" or "ordering"
    recorded: dict[str, dict[str, float]]  # terrain -> statistic key -> target (recorded)
    constraints: tuple[Constraint, ...]  # (ordering)
    pose_rate_hz: float | None = None  # the recorded walks' pose rate (median), which the fit's walks keep

    @property
    def terrains(self) -> tuple[str, ...]:
        from sim.terrain import TERRAIN_TYPES

        used = set(self.recorded) | {t for c in self.constraints for t in (c.left[0], c.right[0])}
        return tuple(t for t in TERRAIN_TYPES if t in used) + tuple(sorted(used - set(TERRAIN_TYPES)))

    def loss(self, stats: dict[str, dict[str, float]]) -> float:
        """The loss of simulated statistics (terrain -> statistic key -> mean over seeds)."""
        if self.source == "recorded":
            terms = [math.log(stats[t][k] / target) if stats[t][k] > 0 else math.nan
                     for t, row in self.recorded.items() for k, target in row.items()]
            value = float(np.mean(np.square(terms)))
        else:
            value = float(sum(c.shortfall(stats) ** 2 for c in self.constraints))
        return FAILED_LOSS if not math.isfinite(value) else value

    def fit(self, stats: dict[str, dict[str, float]]) -> dict[str, list[float]]:
        """Per target, what the simulation gives beside it: [simulated, target] (recorded), or
        [left, right, shortfall] (constraints)."""
        names = {v: k for k, v in STATISTICS.items()}
        if self.source == "recorded":
            return {f"{t}.{names[k]}": [stats[t][k], target] for t, row in self.recorded.items()
                    for k, target in row.items()}
        return {str(c): [stats[c.left[0]][c.left[1]], stats[c.right[0]][c.right[1]], c.shortfall(stats)]
                for c in self.constraints}


def read_targets(path: str | Path) -> Targets:
    """The targets in ``path``, checked (one-line ``CalibrationError`` otherwise)."""
    from sim.terrain import terrain_type

    path = Path(path)
    raw = read_toml(CalibrationError, path, "targets")
    source = raw.get("source")
    if source not in ("recorded", "ordering"):
        raise key_error(CalibrationError, path, "source", "'recorded' or 'ordering'", source)
    if source == "ordering":
        check_keys(CalibrationError, path, "", raw, {"source", "constraints"})
        given = raw.get("constraints")
        if not isinstance(given, list) or not given:
            raise key_error(CalibrationError, path, "constraints", "a list of one or more constraints such as "
                            "'black.peaks > 1.05 * flat.peaks'", given)
        constraints = []
        for i, text in enumerate(given):
            match = _CONSTRAINT.match(text) if isinstance(text, str) else None
            problem = None if match else "a constraint 'terrain.statistic > margin * terrain.statistic' (or <)"
            if match:
                left_t, left_s, op, margin, right_t, right_s = match.groups()
                for terrain in (left_t, right_t):
                    try:
                        terrain_type(terrain)
                    except ValueError as exc:
                        problem = str(exc)
                if {left_s, right_s} - set(STATISTICS):
                    problem = f"statistics of {', '.join(STATISTICS)}"
                if margin is not None and not float(margin) > 0:
                    problem = "a positive margin"
            if problem:
                raise key_error(CalibrationError, path, f"constraints[{i}]", problem, text)
            constraints.append(Constraint((left_t, STATISTICS[left_s]), (right_t, STATISTICS[right_s]),
                                          float(margin or 1.0), 1 if op == ">" else -1))
        return Targets(path, source, {}, tuple(constraints))
    check_keys(CalibrationError, path, "", raw, {"source", "dataset", "statistics"})
    chosen = raw.get("statistics", list(STATISTICS))
    if not isinstance(chosen, list) or not chosen or any(s not in STATISTICS for s in chosen):
        raise key_error(CalibrationError, path, "statistics", f"a list of {', '.join(STATISTICS)}", chosen)
    if not isinstance(raw.get("dataset"), str):
        raise key_error(CalibrationError, path, "dataset", "a dataset folder (relative to this file)",
                        raw.get("dataset"))
    recorded, pose_rate_hz = recorded_statistics(path.parent / raw["dataset"], [STATISTICS[s] for s in chosen])
    if not recorded:
        raise key_error(CalibrationError, path, "dataset", "a dataset with walks on terrain types (none has one)",
                        raw["dataset"])
    return Targets(path, source, recorded, (), pose_rate_hz)


def recorded_statistics(root: Path, keys: Sequence[str]) -> tuple[dict[str, dict[str, float]], float | None]:
    """Per terrain type, the mean over the dataset's single-terrain walks of each statistic
    (a simulated walk over its course proper, x >= 0 of its trajectory; a robot's whole
    walk), and the median pose rate of those walks' trajectories (Hz; None without walks)."""
    from cotbench.data.cot import cot_statistics
    from cotbench.data.dataset import DatasetError, episode_names
    from cotbench.data.episode import Episode
    from sim.terrain import terrain_type

    try:
        names = episode_names(root)
    except DatasetError as exc:
        raise CalibrationError(str(exc)) from None
    by_terrain: dict[str, list[dict[str, Any]]] = {}
    rates = []
    for name in names:
        try:
            episode = Episode.open(root / name)
        except DatasetError as exc:
            raise CalibrationError(str(exc)) from None
        meta = episode.meta
        if meta["kind"] != "walk" or meta.get("course") is not None:
            continue
        try:
            terrain = terrain_type(meta["terrain"]).name
        except ValueError:
            continue  # a robot's walk on ground that is no terrain type
        t_traj, p_traj, _ = episode.poses("trajectory")
        if t_traj.size > 1 and t_traj[-1] > t_traj[0]:
            rates.append((t_traj.size - 1) / float(t_traj[-1] - t_traj[0]))
        pt, power_w = episode.power()
        section = None if episode.recorded else np.interp(pt, t_traj, p_traj[:, 0]) >= 0.0
        by_terrain.setdefault(terrain, []).append(
            cot_statistics(pt, power_w, t_traj, p_traj[:, :2], meta["robot"]["mass_kg"], section))
    out = {}
    for terrain, walks in by_terrain.items():
        row = {k: float(np.mean([w[k] for w in walks if w[k] is not None]))
               for k in keys if any(w[k] is not None for w in walks)}
        if len(row) == len(keys):
            out[terrain] = row
    return out, float(np.median(rates)) if rates else None


@cache
def walker_identity() -> str:
    """What a cached walk stands on: every file of the ``sim`` package (its code, the robot
    and the terrains' specs), the statistics' code and the arithmetic
    (:func:`cotbench.versions.numeric_versions`)."""
    import sim
    from cotbench.data import cot
    from cotbench.versions import numeric_versions

    root = Path(sim.__file__).parent
    digest = hashlib.sha1(json.dumps(numeric_versions()).encode())
    for path in sorted(root.rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".md":
            digest.update(str(path.relative_to(root)).encode() + path.read_bytes())
    digest.update(Path(cot.__file__).read_bytes())
    return digest.hexdigest()[:16]


class WalkCache:
    """Walk summaries by job in a JSON-lines file (appended as they come; a rerun reads those
    that :func:`walker_identity` made as it is now)."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.walker = walker_identity()
        self.done: dict[str, dict[str, Any]] = {}
        if path.exists():
            for line in path.read_text().splitlines():
                if line.strip():
                    row = json.loads(line)
                    if row.get("walker") == self.walker:
                        self.done[row["key"]] = row

    def run(self, jobs: Sequence[tuple], workers: int | None = None, scheduler: str | None = None,
            progress: Callable[[int], None] | None = None) -> None:
        """Walk every job not yet done (local workers or the Dask cluster at ``scheduler``)."""
        from cotbench.data.generate import worker_init
        from cotbench.executors import run_jobs

        todo = list({walk_key(j): j for j in jobs if walk_key(j) not in self.done}.values())
        if not todo:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.path, "a") as log:
            for result in run_jobs(ground_walk, todo, workers, scheduler, initializer=worker_init, ordered=False):
                row = {**result(), "walker": self.walker}
                self.done[row["key"]] = row
                log.write(json.dumps(row) + "\n")
                log.flush()
                if progress:
                    progress(1)

    def __getitem__(self, job: tuple) -> dict[str, Any]:
        return self.done[walk_key(job)]


def walk_job(terrain: str, seed: int, length_m: float, values: dict[str, float],
             pose_rate_hz: float | None = None) -> tuple:
    """A walk on ``terrain`` with the ground ``values`` that act on it (sorted, exact), its
    statistics from its poses at ``pose_rate_hz`` (None: the control rate's)."""
    return (terrain, int(seed), float(length_m), tuple(sorted((k, float(v)) for k, v in values.items())),
            None if pose_rate_hz is None else float(pose_rate_hz))


def walk_key(job: tuple) -> str:
    return json.dumps(job)


def ground_walk(job: tuple) -> dict[str, Any]:
    """One walk of ``job`` (adaptive gait): its status, speed and CoT statistics (runs in a worker)."""
    from cotbench.data.cot import walk_statistics
    from sim.episode import WalkConfig, walk
    from sim.terrain.materials import Materials

    terrain, seed, length_m, values, pose_rate_hz = job
    log = walk(WalkConfig(terrain=terrain, distance_m=length_m, seed=seed, materials=Materials(dict(values))))
    statistics = walk_statistics(log, pose_rate_hz)
    return {"key": walk_key(job), "status": log.status, "wall_time_s": round(log.wall_time_s, 3),
            "mean_speed_m_s": round(log.mean_speed_m_s, 4),
            **{k: statistics[k] for k in STATISTICS.values()}}


def acting(terrains: Sequence[str], names: Sequence[str]) -> dict[str, list[str]]:
    """Per terrain, which of the parameters ``names`` act on it."""
    from sim.terrain import terrain_type
    from sim.terrain.materials import acts_on

    specs = tuple(terrain_type(t).spec for t in terrains)
    where = {n: acts_on(n, specs) for n in names}  # each parameter's terrains, drawn once
    return {t: [n for n in names if t in where[n]] for t in terrains}


def mean_statistics(cache: WalkCache, jobs: dict[str, list[tuple]]) -> dict[str, dict[str, float]]:
    """Per terrain, each statistic and the speed as the mean over its seeds' walks (nan where none gave one)."""
    out = {}
    for terrain, runs in jobs.items():
        rows = [cache[j] for j in runs]
        out[terrain] = {k: float(np.nanmean([np.nan if r[k] is None else r[k] for r in rows]))
                        if any(r[k] is not None for r in rows) else math.nan
                        for k in (*STATISTICS.values(), "mean_speed_m_s")}
    return out


def calibrate(targets: Targets, parameters: Sequence[str], out: Path, evaluations: int = 48, seeds: int = 2,
              length_m: float = 1.0, seed: int = 0, workers: int | None = None, scheduler: str | None = None,
              progress: bool = True) -> dict[str, Any]:
    """Fit ``parameters`` to ``targets`` with at least ``evaluations`` candidates (whole
    generations); write the materials file ``out`` (walks cached in ``<out>.walks.jsonl``).
    Returns the calibration record."""
    from tqdm import tqdm

    from sim.terrain.materials import PARAMETERS

    if len(parameters) < 2:
        raise CalibrationError("calibrate: give two or more parameters to fit (CMA-ES searches a plane or more)")
    unknown = [p for p in parameters if p not in PARAMETERS]
    if unknown:
        raise CalibrationError(f"calibrate: unknown ground parameter {unknown[0]!r}; expected one of "
                               f"{', '.join(PARAMETERS)}")
    if out.is_dir():
        raise CalibrationError(f"{out}: a directory; give the materials file to write")
    if scheduler is not None:
        from cotbench.executors import check_cluster

        check_cluster(scheduler)  # before the cache or its folder is written
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CalibrationError(f"{out}: cannot make its folder ({exc.strerror or exc})") from None
    import cma  # the baselines extra (the command says so in one line)

    ranges = np.array([[PARAMETERS[p].low, PARAMETERS[p].high] for p in parameters])
    terrains = targets.terrains
    acts = acting(terrains, parameters)
    cache = WalkCache(out.with_name(out.name + ".walks.jsonl"))

    def values_of(x: np.ndarray) -> dict[str, float]:
        return {p: float(low + xi * (high - low)) for p, xi, (low, high) in zip(parameters, x, ranges)}

    def jobs_of(values: dict[str, float]) -> dict[str, list[tuple]]:
        return {t: [walk_job(t, s, length_m, {p: values[p] for p in acts[t]}, targets.pose_rate_hz)
                    for s in range(seeds)]
                for t in terrains}

    x0 = [(PARAMETERS[p].default - low) / (high - low) for p, (low, high) in zip(parameters, ranges)]
    es = cma.CMAEvolutionStrategy(x0, 0.25, {"bounds": [0.0, 1.0], "seed": seed + 1,  # cma: seed 0 is the clock
                                             "maxfevals": evaluations, "verbose": -9})
    history: list[tuple[dict[str, float], float, dict[str, dict[str, float]]]] = []
    bar = tqdm(total=evaluations * len(terrains) * seeds, desc="calibrate walks", disable=not progress)
    while not es.stop() and len(history) < evaluations:
        xs = es.ask()
        candidates = [values_of(np.asarray(x)) for x in xs]
        cache.run([j for c in candidates for runs in jobs_of(c).values() for j in runs], workers, scheduler,
                  bar.update)
        losses = []
        for values in candidates:
            stats = mean_statistics(cache, jobs_of(values))
            losses.append(targets.loss(stats))
            history.append((values, losses[-1], stats))
        es.tell(xs, losses)
    bar.close()
    # the search distribution's mean (Hansen's xfavorite), walked once more on the same seeds, unless a
    # candidate's loss is lower: the mean is what a converged search points at, but not one cut off early
    favourite = values_of(np.clip(es.result.xfavorite, 0.0, 1.0))
    cache.run([j for runs in jobs_of(favourite).values() for j in runs], workers, scheduler)
    stats = mean_statistics(cache, jobs_of(favourite))
    order = sorted(range(len(history)), key=lambda i: history[i][1])
    answer, chosen, favourite_loss = "search mean", favourite, targets.loss(stats)
    best_values, best_loss, best_stats = history[order[0]]
    if best_loss < favourite_loss:
        answer, chosen, stats = "least loss walked", best_values, best_stats
    top = [history[i][0] for i in order[:max(3, math.ceil(BEST_SHARE * len(history)))]]
    record = {"targets": str(targets.path.resolve()), "source": targets.source, "parameters": list(parameters),
              "seeds": seeds, "length_m": length_m, "seed": seed, "evaluations": len(history),
              **({"pose_rate_hz": targets.pose_rate_hz} if targets.pose_rate_hz is not None else {}),
              "answer": answer, "loss": targets.loss(stats), "search_mean_loss": favourite_loss,
              "lowest_loss_seen": best_loss, "fit": targets.fit(stats),
              "spread": {p: [min(v[p] for v in top), max(v[p] for v in top)] for p in parameters}}
    write_materials(out, chosen, record)
    return record


def write_materials(path: Path, values: dict[str, float], calibration: dict[str, Any]) -> None:
    """A materials file: one table per material, then ``[calibration]`` (what made it)."""
    tables: dict[str, list[str]] = {}
    for name, value in sorted(values.items()):
        material, field = name.split(".", 1)
        tables.setdefault(material, []).append(f"{field} = {value!r}")
    lines = ["# written by cotbench calibrate: the ground's parameters fitted to the targets below", ""]
    for material, rows in tables.items():
        lines += [f"[{material}]", *rows, ""]
    scalars = {k: v for k, v in calibration.items() if not isinstance(v, dict)}
    lines.append("[calibration]")
    lines += [f"{k} = {_toml(v)}" for k, v in scalars.items()]
    for table in ("fit", "spread"):
        lines += ["", f"[calibration.{table}]"]
        lines += [f"{json.dumps(k)} = {_toml(v)}" for k, v in calibration[table].items()]
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def _toml(value: Any) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return repr(value)
