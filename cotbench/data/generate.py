"""``cotbench generate``: a recipe's episodes, in parallel, resumable.

Episodes run in local worker processes (spawned, one llvmpipe thread each) or on a Dask
cluster. Each is written atomically (:class:`cotbench.data.dataset.EpisodeWriter`); a re-run
of the same command skips the complete episodes and redoes any partial one.

Provenance: every episode's ``meta.json`` carries the hash of what made it (its recipe
entry, seeds, recording settings, the course file's content and the cotbench version),
and ``dataset.json`` the hash of all of them. A run into a folder that holds another
dataset (another recipe, seed or version) is refused, unless ``overwrite``: then the
episodes that do not match are deleted and made anew, the matching ones kept.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
from dataclasses import asdict
from pathlib import Path
from typing import Any

from tqdm import tqdm

from cotbench import __version__
from cotbench.data.dataset import (DEPTH_SCALE, FORMAT, UNITS, EpisodeWriter, is_complete, provenance_of,
                                   remove_partials)
from cotbench.executors import ClusterError, TaskTimeout, check_cluster, run_jobs
from cotbench.locks import output_lock
from cotbench.data.recipe import EpisodeJob, Recipe
from cotbench.plugins import terrain_identities
from cotbench.versions import software


class GenerateError(RuntimeError):
    """A user-facing failure of generation (unwritable output, missing extra, ...)."""


def job_sha1(job: EpisodeJob) -> str:
    """The hash of everything that makes an episode (a moved recipe folder keeps it)."""
    fields = asdict(job)
    for chosen in ("power", "materials"):  # the defaults: the hash of the episodes made before they could be chosen
        if not fields[chosen]:
            del fields[chosen]
    if job.course is not None:
        fields["course"] = hashlib.sha1(Path(job.course).read_bytes()).hexdigest()
    plugins = terrain_identities(_terrains(job))
    if plugins:  # an edited plug-in terrain makes another episode
        fields["terrain_plugins"] = plugins
    return hashlib.sha1(json.dumps([fields, __version__], sort_keys=True).encode()).hexdigest()


def _terrains(job: EpisodeJob) -> list[str]:
    """The terrain references of every patch ``job`` lays."""
    if job.course is None:
        return [job.terrain]
    from sim.terrain import load_layout

    return [p.terrain for p in load_layout(job.course).patches()]


def dataset_sha1(recipe: Recipe) -> str:
    return hashlib.sha1(" ".join(job_sha1(j) for j in recipe.jobs).encode()).hexdigest()


def _recording(job: EpisodeJob):
    from sim.recording import Recording
    from sim.sensors import DriftSpec, XtionSpec

    r = job.recording
    camera = XtionSpec(**{k: r[k] for k in ("width_px", "height_px") if k in r})
    drift = DriftSpec(**{k: r[k] for k in ("drift_m_per_m", "yaw_drift_rad_per_m", "jitter_m") if k in r})
    return Recording(rate_hz=r.get("rate_hz", Recording.rate_hz), camera=camera, drift=drift,
                     depth_noise=r.get("depth_noise", True))


def run_episode(job: EpisodeJob, out: str) -> dict[str, Any]:
    """Record one episode into ``out`` (runs in a worker). Returns a short summary."""
    from sim.episode import WalkConfig
    from sim.power import PowerSpec
    from sim.recording import AerialPath, AerialScan, WalkScan
    from sim.servo import AX12A
    from sim.terrain import Course, load_layout
    from sim.terrain.materials import Materials

    recording = _recording(job)
    writer = EpisodeWriter(Path(out), job.name)
    try:
        if job.kind == "walk":
            config = WalkConfig(terrain=job.terrain or "flat", course=job.course, distance_m=job.distance_m,
                                seed=job.seed, gait=job.gait, terrain_seed=job.terrain_seed, path=job.path,
                                power=PowerSpec().replaced(job.power), materials=Materials(job.materials))
            scan = WalkScan(config, recording)
            for frame in scan:
                writer.write(frame)
            writer.write_power(scan.power_after_last_frame())  # the whole log, to the walk's end
            layout, record, status = scan.walk.layout, scan.walk.terrain_record, scan.walk.status
            extra = {"robot": {"mass_kg": scan.walk.robot.mass_kg, "servo": asdict(AX12A()),
                               "power": asdict(scan.walk.plant.power.spec)},  # what this walk's electrics were
                     "walk": {"gait": job.gait, "distance_m": scan.walk.distance_m,
                              "path_m": [list(p) for p in job.path] if job.path else None}}
        else:
            layout = load_layout(job.course) if job.course else Course.single(job.terrain)
            scan = AerialScan(layout, job.terrain_seed, job.seed, recording, AerialPath(**job.aerial),
                              Materials(job.materials))
            for frame in scan:
                writer.write(frame)
            record, status = scan.terrain_record, "ok"
            extra = {"aerial": asdict(scan.path)}
        meta = {
            "kind": job.kind, "name": job.name, "seed": job.seed, "terrain_seed": job.terrain_seed,
            "terrain": job.terrain or job.track, "course": job.course,  # a terrain's reference, or the course
            "terrain_types": sorted({p.terrain for p in layout.patches()}),
            "camera": {**recording.camera.intrinsics(), "model": "ASUS Xtion Pro Live",
                       "min_range_m": recording.camera.min_range_m, "max_range_m": recording.camera.max_range_m},
            "depth_scale": DEPTH_SCALE, "rate_hz": recording.rate_hz,
            "units": UNITS, "source": "simulated",
            "localization": asdict(recording.drift), "status": status, "terrain_record": record,
            "software": software(), "provenance": {"job_sha1": job_sha1(job)}, **extra,
        }
        plugins = terrain_identities(meta["terrain_types"])
        if plugins:
            meta["terrain_plugins"] = plugins  # name, label id and code identity of each plug-in terrain
        writer.finish(meta, labels_from=layout)
    except BaseException:
        writer.abort()
        raise
    return {"name": job.name, "status": status, "frames": writer.frames}


def worker_init() -> None:
    """A worker process's set-up for rendering (every cotbench job runs after it)."""
    os.environ["LP_NUM_THREADS"] = "1"  # one llvmpipe thread per worker process
    os.environ.setdefault("MUJOCO_GL", "egl")


def _write_index(recipe: Recipe, out: Path) -> None:
    """``dataset.json`` for the recipe, keeping the episodes listed there that the recipe
    does not make (a robot's imported walks) and their ``imported`` records."""
    try:
        held = json.loads((out / "dataset.json").read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        held = {}
    made = {j.name for j in recipe.jobs}
    held = held if isinstance(held, dict) else {}
    kept = [n for n in held.get("episodes", []) if isinstance(n, str) and n not in made and is_complete(out / n)]
    index = {"format": FORMAT, "name": recipe.name, "recipe_file": str(recipe.path), "recipe": recipe.raw,
             "root_seed": recipe.seed, "software": software(), "provenance": {"dataset_sha1": dataset_sha1(recipe)},
             "episodes": [j.name for j in recipe.jobs] + kept,
             "seeds": {j.name: {"seed": j.seed, "terrain_seed": j.terrain_seed} for j in recipe.jobs}}
    imported = {n: r for n, r in (held.get("imported") or {}).items() if n in kept}
    if imported:
        index["imported"] = imported
    tmp = out / ".dataset.json.partial"
    tmp.write_text(json.dumps(index, indent=1))
    tmp.rename(out / "dataset.json")


def _prepare(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise GenerateError(f"{out}: cannot write the dataset here ({exc.strerror or exc})") from None


def _claim(recipe: Recipe, out: Path, overwrite: bool) -> None:
    """Refuse a folder holding another dataset; with ``overwrite``, delete what does not match."""
    try:
        index = json.loads((out / "dataset.json").read_text())
    except FileNotFoundError:
        index = None
    except json.JSONDecodeError:
        index = {}
    wanted = {j.name: job_sha1(j) for j in recipe.jobs}
    held = sorted(p.name for p in out.iterdir() if p.is_dir() and is_complete(p))
    same = isinstance(index, dict) and (index.get("provenance") or {}).get("dataset_sha1") == dataset_sha1(recipe)
    stale = [n for n in held if provenance_of(out / n) != wanted.get(n)]
    if (index is not None and not same) or stale:
        if not overwrite:
            what = (f"recipe {index.get('recipe_file', '?')}, seed {index.get('root_seed', '?')}"
                    if isinstance(index, dict) and index else "episodes of another recipe")
            raise GenerateError(f"{out}: already holds a different dataset ({what}); choose another --out "
                                "or pass --overwrite")
        for name in stale:
            shutil.rmtree(out / name)


def generate(recipe: Recipe, out: str | Path, workers: int | None = None, scheduler: str | None = None,
             progress: bool = True, overwrite: bool = False) -> list[dict[str, Any]]:
    """Generate the recipe's missing episodes into ``out``; return their summaries. One
    run at a time per folder (:func:`cotbench.locks.output_lock`)."""
    return generate_many([(recipe, Path(out))], workers, scheduler, progress, overwrite)


def generate_many(datasets: list[tuple[Recipe, Path]], workers: int | None = None, scheduler: str | None = None,
                  progress: bool = True, overwrite: bool = False,
                  task_timeout_s: float | None = None) -> list[dict[str, Any]]:
    """Generate several datasets (``(recipe, folder)``; replicates, say) as one set of
    tasks on one pool or cluster, so no dataset waits for another's last episode. An
    episode running past ``task_timeout_s`` ends the run, naming it (local workers; what
    it wrote is removed, the finished episodes stay)."""
    if scheduler is not None:
        try:
            check_cluster(scheduler)  # a cluster that cannot serve the run refuses it before a file is written
        except ClusterError as exc:
            raise GenerateError(str(exc)) from None
    for _, out in datasets:
        _prepare(out)
    with contextlib.ExitStack() as locks:
        for recipe, out in datasets:
            locks.enter_context(output_lock(out, f"cotbench generate {recipe.name}"))
        for recipe, out in datasets:
            _claim(recipe, out, overwrite)  # every folder checked before any is touched
        todo = []
        for recipe, out in datasets:
            remove_partials(out)
            _write_index(recipe, out)
            todo += [(j, str(out)) for j in recipe.jobs if not is_complete(out / j.name)]
        return _run_episodes(todo, workers, scheduler, progress, ", ".join(sorted({r.name for r, _ in datasets})),
                             task_timeout_s)


def _episode_task(task: tuple[EpisodeJob, str]) -> dict[str, Any]:
    return run_episode(*task)


def _episode_name(task: tuple[EpisodeJob, str]) -> str:
    return f"episode {task[0].name} of {task[1]}"


def _run_episodes(todo: list[tuple[EpisodeJob, str]], workers: int | None, scheduler: str | None, progress: bool,
                  desc: str, task_timeout_s: float | None = None) -> list[dict[str, Any]]:
    if not todo:
        return []
    done = []
    try:
        results = run_jobs(_episode_task, todo, workers, scheduler, worker_init, ordered=False,
                           timeout_s=task_timeout_s, describe=_episode_name)
        with tqdm(total=len(todo), desc=f"generate {desc}", unit="episode", disable=not progress) as bar:
            for result in results:
                done.append(result())
                bar.update()
    except (ClusterError, TaskTimeout) as exc:
        raise GenerateError(str(exc)) from None
    return done
