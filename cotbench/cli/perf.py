"""``cotbench perf`` (alias ``bench``): the performance benchmark, one section per subsystem.

Each section is a function returning a flat dict of measurements. Sections run in this
process, on one core (set the BLAS/llvmpipe thread variables yourself to pin threads).
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from cotbench.cli.common import print_result
from sim.episode import Walk, WalkConfig

PHYSICS_SIM_S = 20.0  # simulated seconds per measured walk


def _walk_rtf(terrain: str, gait: str, max_time_s: float | None = None, deformable_ground: bool = True,
              sheet_mechanics: bool = True) -> dict[str, float]:
    """A 3 m walk onto and over ``terrain`` (or its first ``max_time_s`` simulated seconds)."""
    walk = Walk(WalkConfig(terrain=terrain, gait=gait, distance_m=3.0, max_time_s=max_time_s,
                           deformable_ground=deformable_ground, sheet_mechanics=sheet_mechanics))
    start = time.perf_counter()
    for _ in walk:
        pass
    wall = time.perf_counter() - start
    steps = round(walk.robot.time_s / walk.robot.timestep_s)
    return {"sim_s": walk.robot.time_s, "wall_s": wall, "rtf": walk.robot.time_s / wall, "steps": steps}


def _bare_rtf(steps: int) -> dict[str, float]:
    """``mj_step`` alone on the same scene: the robot standing, its joint torques frozen at
    the servos' holding torques (so the contacts are those of a standing robot)."""
    import mujoco  # after sim: its headless GL default comes first

    walk = Walk(WalkConfig())
    walk.plant.advance(walk.robot.home_joint_angles_rad, 250)
    model, data = walk.robot.model, walk.robot.data
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    wall = time.perf_counter() - start
    return {"wall_s": wall, "rtf": steps * model.opt.timestep / wall}


def bench_physics() -> dict[str, Any]:
    """Real-time factor (simulated s per wall s) of an adaptive walk vs bare ``mj_step``,
    after a short walk that loads the compiled kernels (once per process, about 0.2 s)."""
    _walk_rtf("black_rough", "adaptive", 0.1)
    walk = _walk_rtf("flat", "adaptive", PHYSICS_SIM_S)
    bare = _bare_rtf(walk["steps"])
    out = {
        "timestep_s": Walk(WalkConfig()).robot.timestep_s,
        "sim_s_per_walk": PHYSICS_SIM_S,
        "walk_flat_adaptive_rtf": round(walk["rtf"], 1),
        "bare_mj_step_rtf": round(bare["rtf"], 1),
        "walk_over_bare": round(walk["rtf"] / bare["rtf"], 3),
        "walk_steps_per_s": round(walk["steps"] / walk["wall_s"]),
        "bare_steps_per_s": round(walk["steps"] / bare["wall_s"]),
    }
    for terrain in ("blocks", "black_rough"):  # whole 3 m walks: mostly on the terrain
        out[f"walk_{terrain}_adaptive_rtf"] = round(_walk_rtf(terrain, "adaptive")["rtf"], 1)
    # the same black_rough walk time-limited, with and without the deformable layer, and with
    # the loose sheet pinned to its floor (no in-plane solve)
    soft = _walk_rtf("black_rough", "adaptive", 3 * PHYSICS_SIM_S)["rtf"]
    rigid = _walk_rtf("black_rough", "adaptive", 3 * PHYSICS_SIM_S, deformable_ground=False)["rtf"]
    pinned = _walk_rtf("black_rough", "adaptive", 3 * PHYSICS_SIM_S, sheet_mechanics=False)["rtf"]
    out["walk_black_rough_first_60s_rtf"] = round(soft, 1)
    out["walk_black_rough_first_60s_rigid_rtf"] = round(rigid, 1)
    out["walk_black_rough_first_60s_sheet_pinned_rtf"] = round(pinned, 1)
    out["deformable_over_rigid"] = round(soft / rigid, 3)
    out["sheet_over_pinned"] = round(soft / pinned, 3)
    return out


def _stream(n: int, d_in: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Six Gaussian clusters in ``d_in`` dimensions with a smooth target (CoT-like scale)."""
    rng = np.random.default_rng(seed)
    centres, levels = rng.uniform(-2, 2, (6, d_in)), rng.uniform(10, 60, 6)
    k = rng.integers(0, 6, n)
    X = centres[k] + 0.4 * rng.standard_normal((n, d_in))
    return X, levels[k] + 3.0 * np.sin(X[:, 0]) + rng.standard_normal(n)


def _predict_then_learn_rate(model: Any, X: np.ndarray, y: np.ndarray) -> float:
    """Samples per second of predict(x_i) then partial_fit(x_i, y_i), one at a time."""
    model.partial_fit(X[:1], y[:1])
    start = time.perf_counter()
    for i in range(1, len(X)):
        model.predict(X[i : i + 1])
        model.partial_fit(X[i : i + 1], y[i : i + 1])
    return (len(X) - 1) / (time.perf_counter() - start)


def bench_learners() -> dict[str, Any]:
    """Every built-in learner as the benchmark makes it, timed by what it can do: the
    predict+learn rate of an incremental one at D = 7 and 8 (IGMN's cost grows with D),
    the fit and predict times of a batch one."""
    from cotbench.experiments import learners
    from models import registry

    out: dict[str, Any] = {}
    X, y = _stream(5000, 6)
    for name in registry.names():
        learner = learners.resolve(name)
        if learners.is_incremental(learner.new(y)):
            for d_in in (6, 7):
                Xd, yd = _stream(5000, d_in)
                out[f"{name}_D{d_in + 1}_samples_per_s"] = round(_predict_then_learn_rate(learner.new(yd), Xd, yd))
            continue
        for n in (5000, 20000):
            Xn, yn = _stream(n, 6)
            model = learner.new(yn)
            start = time.perf_counter()
            model.fit(Xn, yn)
            fitted = time.perf_counter()
            model.predict(Xn)
            out[f"{name}_fit_s_n{n}"] = round(fitted - start, 3)
            out[f"{name}_predict_s_n{n}"] = round(time.perf_counter() - fitted, 3)
    return out


def _env_rate(steps: int = 500, **kwargs: Any) -> float:
    import gymnasium as gym

    import sim.envs  # noqa: F401  registers the env

    env = gym.make("HexapodTerrain-v0", terrains=("flat",), max_episode_steps=10 * steps, **kwargs)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, np.float32)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def _physics_and_resets(env_id: str, steps: int = 2500, resets: int = 50, **kwargs: Any) -> dict[str, float]:
    """Physics steps per CPU second under random actions, and the mean reset time (ms) over
    ``resets`` seeded resets after 20 warm-up resets (a pool's scenes are built by then)."""
    import gymnasium as gym

    env = gym.make(env_id, max_episode_steps=10 * steps, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    start = time.process_time()  # CPU time of this process: the other core's load does not count
    for action in actions:
        env.step(action)
    wall = time.process_time() - start
    for seed in range(20):  # warm-up: a pool builds its scenes on first use
        env.reset(seed=seed)
    start = time.perf_counter()
    for seed in range(resets):
        env.reset(seed=seed)
    reset_ms = (time.perf_counter() - start) / resets * 1e3
    unwrapped = env.unwrapped
    frame_skip = unwrapped.frame_skip if hasattr(unwrapped, "frame_skip") else unwrapped.task.config.frame_skip
    env.close()
    return {"physics_steps_per_s": steps * frame_skip / wall, "reset_ms": reset_ms}


def bench_env() -> dict[str, Any]:
    """HexapodTerrain-v0 steps per second (10 physics steps each), one process; on blocks
    beside Gymnasium's Ant-v5 in the same run: physics steps per second and reset time
    (the median of three alternated rounds), with a fresh terrain per reset and with a
    scene pool of 3."""
    import sim.envs  # noqa: F401  registers the env

    rounds = [(_physics_and_resets("Ant-v5"), _physics_and_resets("HexapodTerrain-v0", terrains=("blocks",)))
              for _ in range(3)]  # alternated: this machine's speed drifts within a run
    ratios = [f["physics_steps_per_s"] / a["physics_steps_per_s"] for a, f in rounds]
    ant, fresh = rounds[int(np.argsort(ratios)[1])]  # the median round
    pooled = _physics_and_resets("HexapodTerrain-v0", terrains=("blocks",), scene_pool_size=3)
    return {
        "env_steps_per_s": round(_env_rate()),
        "env_gait_action_steps_per_s": round(_env_rate(action_type="gait")),
        "env_depth_160x120_steps_per_s": round(_env_rate(200, depth_observation=True)),
        "env_height_scan_steps_per_s": round(_env_rate(height_scan=True)),
        "ant_v5_physics_steps_per_s": round(ant["physics_steps_per_s"]),
        "blocks_physics_steps_per_s": round(fresh["physics_steps_per_s"]),
        "blocks_over_ant_v5": round(fresh["physics_steps_per_s"] / ant["physics_steps_per_s"], 3),
        "blocks_over_ant_v5_all_rounds": [round(r, 3) for r in ratios],
        "ant_v5_reset_ms": round(ant["reset_ms"], 2),
        "blocks_reset_ms": round(fresh["reset_ms"], 1),
        "blocks_reset_ms_pool_3": round(pooled["reset_ms"], 2),
    }


def _render_pairs(n: int) -> float:
    """Seconds to capture ``n`` VGA RGB + depth pairs of a walk on blocks (one process)."""
    from sim.sensors import RGBDCamera

    walk = Walk(WalkConfig(terrain="blocks"))
    rng = np.random.default_rng(0)
    with RGBDCamera(walk.robot.model, "rgbd") as camera:
        camera.capture(walk.robot.data, rng)  # warm-up: context and textures
        start = time.perf_counter()
        for _ in range(n):
            camera.capture(walk.robot.data, rng)
        return time.perf_counter() - start


def _vga_frame() -> np.ndarray:
    """The walking robot's VGA colour image at the start of a walk on blocks."""
    from sim.sensors import RGBDCamera

    walk = Walk(WalkConfig(terrain="blocks"))
    with RGBDCamera(walk.robot.model, "rgbd") as camera:
        return camera.capture(walk.robot.data, np.random.default_rng(0))[0]


def bench_render() -> dict[str, Any]:
    """VGA RGB + depth pairs per second: one process, and one process per core."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from cotbench.data.generate import worker_init

    n, workers = 40, os.cpu_count() or 1
    single = n / _render_pairs(n)
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), initializer=worker_init) as pool:
        list(pool.map(_render_pairs, [1] * workers))  # start the workers
        start = time.perf_counter()
        list(pool.map(_render_pairs, [n] * workers))
        parallel = n * workers / (time.perf_counter() - start)
    return {"vga_pairs_per_s_1_process": round(single, 1), f"vga_pairs_per_s_{workers}_processes": round(parallel, 1)}


def bench_generate() -> dict[str, Any]:
    """The bundled ``quick`` recipe end to end on the local cores: simulated seconds recorded
    per wall second (at the recipe's recording rate)."""
    import json
    import tempfile
    from pathlib import Path

    from cotbench.data import recipes
    from cotbench.data.generate import generate
    from cotbench.data.recipe import load_recipe

    recipe = load_recipe(recipes.folder() / "quick.toml")
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        generate(recipe, tmp, progress=False)
        wall = time.perf_counter() - start
        sim_s = 0.0
        for job in recipe.jobs:
            meta = json.loads((Path(tmp) / job.name / "meta.json").read_text())
            sim_s += meta["frames"] / meta["rate_hz"]
        size = sum(f.stat().st_size for f in Path(tmp).rglob("*") if f.is_file())
    return {"recipe": "quick.toml", "episodes": len(recipe.jobs), "wall_s": round(wall, 1),
            "recorded_sim_s": round(sim_s, 1), "sim_s_per_wall_s": round(sim_s / wall, 2),
            "dataset_mb": round(size / 1e6, 1), "workers": os.cpu_count()}


ROSBAG_RECIPE = """[dataset]
name = "bench-rosbag"
seed = 0
[recording]
rate_hz = 4.0
[[walk]]
terrain = "grass"
distance_m = 0.3
"""  # VGA (the Xtion's default): one short walk, rendered, then exported and imported


def bench_rosbag() -> dict[str, Any]:
    """``export-rosbag`` and ``import-rosbag`` of a VGA walk scan (rgb8 + 32FC1 depth, tf,
    62 Hz battery): frames per wall second, the local cores encoding the PNGs."""
    import tempfile
    from pathlib import Path

    from cotbench.data.generate import generate
    from cotbench.data.recipe import load_recipe
    from cotbench.data.ros.bags import import_bag
    from cotbench.data.ros.export import export_episode

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "recipe.toml").write_text(ROSBAG_RECIPE)
        generate(load_recipe(root / "recipe.toml"), root / "sim", progress=False)
        start = time.perf_counter()
        export_episode(root / "sim" / "walk-grass-0", root / "bag")
        exported = time.perf_counter() - start
        start = time.perf_counter()
        summary = import_bag(root / "bag", root / "imported", progress=False)
        imported = time.perf_counter() - start
        frames = summary["written"]
        size = sum(f.stat().st_size for f in (root / "bag").rglob("*") if f.is_file())
    return {"frames": frames, "resolution": "640x480", "bag_mb": round(size / 1e6, 1),
            "export_frames_per_s": round(frames / exported, 1), "import_frames_per_s": round(frames / imported, 1),
            "import_threads": os.cpu_count()}


CAMERA_HEIGHT_M = 0.172  # the Xtion above the ground in the home stance (sim/assets/hexapod/README.md)
CAMERA_PITCH_DEG = 25.0  # and its downward pitch (the rgbd camera's xyaxes in hexapod.xml)
WALK_FRAME_STEP_M = 0.01  # the camera's advance between frames of a walk scan (0.017 m/s at 2 Hz)


def _camera_quat() -> np.ndarray:
    """The walking robot's camera orientation (optical frame to world, xyzw): looking
    along +x, pitched down."""
    from scipy.spatial.transform import Rotation

    pitch = np.deg2rad(CAMERA_PITCH_DEG)
    forward = np.array([np.cos(pitch), 0.0, -np.sin(pitch)])  # optical z
    right = np.array([0.0, -1.0, 0.0])  # optical x
    return Rotation.from_matrix(np.column_stack([right, np.cross(forward, right), forward])).as_quat()


@functools.cache
def _ground_view() -> np.ndarray:
    """Camera-frame points of the Xtion's VGA view of flat ground from the walking
    robot's camera, in the walk scans' range (0.8-2.0 m)."""
    from scipy.spatial.transform import Rotation

    from cotbench.perception.descriptors import WALK_RANGE_M
    from cotbench.perception.pointcloud import back_project
    from sim.sensors import XtionSpec

    spec = XtionSpec()
    k, rotation = spec.intrinsics(), Rotation.from_quat(_camera_quat()).as_matrix()
    v, u = np.mgrid[0:spec.height_px, 0:spec.width_px]
    rays = np.stack([(u - k["cx"]) / k["fx"], (v - k["cy"]) / k["fy"], np.ones(u.shape)], axis=-1) @ rotation.T
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(rays[..., 2] < 0, CAMERA_HEIGHT_M / -rays[..., 2], 0.0)  # planar depth to z = 0
    depth[(depth < spec.min_range_m)] = 0.0
    return back_project(depth, k, WALK_RANGE_M)[0]


def _ground_frame(x_m: float, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """World points and colours of that view from the camera at ``x_m``, the ground
    bumpy by +-1 cm."""
    from cotbench.perception.pointcloud import to_world

    points = to_world(_ground_view(), np.array([x_m, 0.0, CAMERA_HEIGHT_M]), _camera_quat())
    points[:, 2] = 0.01 * np.sin(20 * points[:, 0]) * np.cos(15 * points[:, 1])
    return points, rng.uniform(0, 1, (len(points), 3)).astype(np.float32)


def bench_features(cloud_points: int = 500_000, warm_frames: int = 30, frames: int = 5) -> dict[str, Any]:
    """One walk-scan step on a ``cloud_points`` cloud, one core: merging a VGA frame of
    ground the cloud mostly holds already, then sampling 30 points in view and each
    cloud feature group for them. The cloud is built with the merge rules from frames
    1.2 m apart until it holds ``cloud_points``; then the camera walks on 1 cm a frame,
    ``warm_frames`` frames (the walk's steady state) and ``frames`` timed ones (the
    median reported)."""
    from cotbench.perception import features
    from cotbench.perception.descriptors import TRACK_GROUND, sample_in_view
    from cotbench.perception.features import FeatureContext
    from cotbench.perception.features.colour import to_lab
    from cotbench.perception.pointcloud import MergedCloud
    from sim.sensors import XtionSpec

    to_lab(np.zeros((1, 3)))  # OpenCV's first conversion initialises tables: not a step's cost
    rng = np.random.default_rng(0)
    cloud, x = MergedCloud(rng=rng), -1.2
    while len(cloud) < cloud_points:
        x += 1.2
        cloud.add(*_ground_frame(x, rng))
    for _ in range(warm_frames):
        x += WALK_FRAME_STEP_M
        cloud.add(*_ground_frame(x, rng))
    frame_points, kept, merge_s = 0, 0, []
    for _ in range(frames):
        x += WALK_FRAME_STEP_M
        frame = _ground_frame(x, rng)
        frame_points += len(frame[0])
        start = time.perf_counter()
        kept += cloud.add(*frame)
        merge_s.append(time.perf_counter() - start)
    out: dict[str, Any] = {"cloud_points": len(cloud), "frame_points": frame_points // frames,
                           "kept_points": kept // frames, "merge_frame_ms": round(1000 * float(np.median(merge_s)), 1)}
    pose = (np.array([x, 0.0, CAMERA_HEIGHT_M]), _camera_quat())
    sample_in_view(cloud.points, None, *pose, XtionSpec().intrinsics(), 30, rng)  # compiled code loaded: not a step's
    names = ("RGB-P", "Lab-P", "RGB-M", "Lab-M", "Height", "Shape", "Ori")
    warm = FeatureContext(cloud.points[:2000], cloud.colours[:2000], np.random.default_rng(1), ground=TRACK_GROUND)
    for name in names:  # the same: compiled code loaded on a context of its own
        features.extract(features.feature_set(name), warm, cloud.points[:3])
    start = time.perf_counter()
    points, colours, subset = cloud.points, cloud.colours, cloud.feature_subset()
    index = sample_in_view(points, subset, *pose, XtionSpec().intrinsics(), 30, rng)
    out["sample_30_in_view_ms"] = round(1000 * (time.perf_counter() - start), 1)
    start = time.perf_counter()
    ctx = FeatureContext(points, colours, rng, ground=TRACK_GROUND, centre_colours=colours[index], subset=subset)
    ctx.tree  # noqa: B018  built once per step
    out["context_ms"] = round(1000 * (time.perf_counter() - start), 1)
    total = out["merge_frame_ms"] + out["sample_30_in_view_ms"] + out["context_ms"]
    for name in names:
        chosen = features.feature_set(name)
        start = time.perf_counter()
        features.extract(chosen, ctx, points[index])
        out[f"{name}_ms"] = round(1000 * (time.perf_counter() - start), 1)
        total += out[f"{name}_ms"]
    out["step_ms_merge_sampling_all_cloud_features"] = round(total, 1)
    return {**out, **_slic_ms(frames)}


def _slic_ms(rounds: int) -> dict[str, float]:
    """SLIC of a rendered VGA frame (the image features' segments), ms, median of
    ``rounds`` alternated with the anchor, scikit-image's own."""
    from skimage.segmentation import slic as anchor

    from cotbench.perception.features.colour import to_lab
    from cotbench.perception.features.image import SLIC_COMPACTNESS, SLIC_SEGMENTS
    from cotbench.perception.features.superpixels import slic

    rgb = _vga_frame().astype(np.float32) / 255.0
    lab = to_lab(rgb.reshape(-1, 3)).reshape(rgb.shape)
    runs = {"slic_vga_ms": lambda: slic(lab, SLIC_SEGMENTS, SLIC_COMPACTNESS),
            "slic_vga_ms_scikit_image": lambda: anchor(lab, n_segments=SLIC_SEGMENTS, compactness=SLIC_COMPACTNESS,
                                                       convert2lab=False, start_label=0, channel_axis=-1)}
    runs["slic_vga_ms"]()  # compiled code loaded: not a frame's cost
    times: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(rounds):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(1000 * (time.perf_counter() - start))
    return {name: round(float(np.median(t)), 1) for name, t in times.items()}


_DASK_RECIPE = """[dataset]
name = "bench-dask"
seed = 0
[recording]
rate_hz = 0.5
width_px = 320
height_px = 240
""" + "".join(f'[[walk]]\nterrain = "{t}"\ndistance_m = 1.0\nrepeats = 2\n' for t in ("flat", "grass", "blocks"))


def bench_dask() -> dict[str, Any]:
    """``cotbench benchmark`` (walk-to-walk, 5 learners x 3 features, pairs computed
    afresh) on a Dask LocalCluster of 1 and of 2 single-threaded worker processes, over a
    small dataset generated first: wall times and the parallel efficiency t1 / (2 t2)."""
    import tempfile
    from pathlib import Path

    try:
        import distributed
    except ImportError:
        return {"skipped": "needs Dask: pip install 'cotbench[dask]'"}

    from cotbench.experiments.benchmark import run_benchmark
    from cotbench.data.generate import generate
    from cotbench.data.recipe import load_recipe

    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "recipe.toml").write_text(_DASK_RECIPE)
        generate(load_recipe(root / "recipe.toml"), root / "dataset", progress=False)
        for workers in (1, 2):
            with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                          dashboard_address=None) as cluster:
                start = time.perf_counter()
                run_benchmark(root / "dataset", "walk-to-walk", root / f"w{workers}", progress=False,
                              feature_names=("Lab-M", "RGB-M Shape", "Height"), scheduler=cluster.scheduler_address)
                out[f"benchmark_{workers}_workers_s"] = round(time.perf_counter() - start, 1)
    out["parallel_efficiency_2_workers"] = round(out["benchmark_1_workers_s"] / (2 * out["benchmark_2_workers_s"]), 3)
    return out


SECTIONS: dict[str, Callable[[], dict[str, Any]]] = {
    "physics": bench_physics,
    "learners": bench_learners,
    "env": bench_env,
    "render": bench_render,
    "generate": bench_generate,
    "features": bench_features,
    "dask": bench_dask,
    "rosbag": bench_rosbag,
}


def machine() -> dict[str, Any]:
    from cotbench.versions import software

    return {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(), **software()}


def measure(only: list[str] | None = None) -> dict[str, Any]:
    """The machine and each section's figures (``only``: those sections)."""
    names = only or list(SECTIONS)
    unknown = [n for n in names if n not in SECTIONS]
    if unknown:
        raise ValueError(f"unknown bench section {unknown[0]!r}; expected one of {', '.join(SECTIONS)}")
    return {"machine": machine(), **{name: SECTIONS[name]() for name in names}}


def add(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("perf", aliases=["bench"], help="performance benchmark (alias: bench); the benchmark of "
                       "learners and features is `benchmark`")
    p.add_argument("--only", help="comma-separated sections (default: all)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=handle, parser=p)


def handle(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    only = [s.strip() for s in args.only.split(",")] if args.only else None
    try:
        result = measure(only)
    except ValueError as exc:
        parser.error(str(exc))
    print_result(result, args.json)
    return 0
