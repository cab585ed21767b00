"""``cotbench generate``: a recipe's episodes, in parallel, resumable.

Episodes run in local worker processes (spawned, one llvmpipe thread each) or on a Dask
cluster. Each is written atomically (:class:`cotbench.dataset.EpisodeWriter`); a re-run
of the same command skips the complete episodes and redoes any partial one.
"""

from __future__ import annotations

import functools
import json
import os
import platform
from pathlib import Path
from typing import Any

from tqdm import tqdm

from cotbench import __version__
from cotbench.dataset import DEPTH_SCALE, FORMAT, EpisodeWriter, is_complete
from cotbench.executors import ClusterError, run_jobs
from cotbench.recipe import EpisodeJob, Recipe


class GenerateError(RuntimeError):
    """A user-facing failure of generation (unwritable output, missing extra, ...)."""


def software() -> dict[str, str]:
    """Versions recorded with every dataset, report and benchmark."""
    import mujoco
    import numpy

    return {"cotbench": __version__, "mujoco": mujoco.__version__, "numpy": numpy.__version__,
            "python": platform.python_version()}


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
    from dataclasses import asdict

    from sim.episode import WalkConfig
    from sim.recording import AerialPath, AerialScan, WalkScan
    from sim.servo import AX12A
    from sim.terrain import Course, load_layout

    recording = _recording(job)
    writer = EpisodeWriter(Path(out), job.name)
    try:
        if job.kind == "walk":
            config = WalkConfig(terrain=job.terrain or "flat", course=job.course, distance_m=job.distance_m,
                                seed=job.seed, gait=job.gait, terrain_seed=job.terrain_seed, path=job.path)
            scan = WalkScan(config, recording)
            for frame in scan:
                writer.write(frame)
            layout, record, status = scan.walk.layout, scan.walk.terrain_record, scan.walk.status
            extra = {"robot": {"mass_kg": scan.walk.robot.mass_kg, "servo": asdict(AX12A())},
                     "walk": {"gait": job.gait, "distance_m": scan.walk.distance_m,
                              "path_m": [list(p) for p in job.path] if job.path else None}}
        else:
            layout = load_layout(job.course) if job.course else Course.single(job.terrain)
            scan = AerialScan(layout, job.terrain_seed, job.seed, recording, AerialPath(**job.aerial))
            for frame in scan:
                writer.write(frame)
            record, status = scan.terrain_record, "ok"
            extra = {"aerial": asdict(scan.path)}
        meta = {
            "kind": job.kind, "name": job.name, "seed": job.seed, "terrain_seed": job.terrain_seed,
            "terrain": job.track, "course": job.course,
            "terrain_types": sorted({p.terrain for p in layout.patches()}),
            "camera": {**recording.camera.intrinsics(), "model": "ASUS Xtion Pro Live",
                       "min_range_m": recording.camera.min_range_m, "max_range_m": recording.camera.max_range_m},
            "depth_scale": DEPTH_SCALE, "rate_hz": recording.rate_hz,
            "units": {"time": "s", "length": "m", "angle": "rad", "voltage": "V", "current": "A",
                      "quaternion": "x y z w (TUM)", "depth_png": "1/5000 m, 0 = no data"},
            "localization": asdict(recording.drift), "status": status, "terrain_record": record,
            "software": software(), **extra,
        }
        writer.finish(meta, labels_from=layout)
    except BaseException:
        writer.abort()
        raise
    return {"name": job.name, "status": status, "frames": writer.frames}


def _worker_init() -> None:
    os.environ["LP_NUM_THREADS"] = "1"  # one llvmpipe thread per worker process
    os.environ.setdefault("MUJOCO_GL", "egl")


def _write_index(recipe: Recipe, out: Path) -> None:
    index = {"format": FORMAT, "name": recipe.name, "recipe_file": str(recipe.path), "recipe": recipe.raw,
             "root_seed": recipe.seed, "software": software(),
             "episodes": [j.name for j in recipe.jobs],
             "seeds": {j.name: {"seed": j.seed, "terrain_seed": j.terrain_seed} for j in recipe.jobs}}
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


def generate(recipe: Recipe, out: str | Path, workers: int | None = None, scheduler: str | None = None,
             progress: bool = True) -> list[dict[str, Any]]:
    """Generate the recipe's missing episodes into ``out``; return their summaries."""
    out = Path(out)
    _prepare(out)
    _write_index(recipe, out)
    todo = [j for j in recipe.jobs if not is_complete(out / j.name)]
    if not todo:
        return []
    done = []
    try:
        results = run_jobs(functools.partial(run_episode, out=str(out)), todo, workers, scheduler, _worker_init,
                           ordered=False)
        with tqdm(total=len(todo), desc=f"generate {recipe.name}", unit="episode", disable=not progress) as bar:
            for result in results:
                done.append(result())
                bar.update()
    except ClusterError as exc:
        raise GenerateError(str(exc)) from None
    return done
