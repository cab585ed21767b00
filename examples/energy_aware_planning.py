"""Energy-aware paths, closed loop: does planning on a predicted CoT map save energy?

    python examples/energy_aware_planning.py --seeds 5 --out datasets/out/planning

Per seed, a 3 x 3 patch map of 0.8 m cells is drawn: the outer rows from all six
terrains, the middle row (where the straight path runs) from the terrains of the outer
rows, with blocks or black_rough in it. The robot walks the two outer rows (walk scans,
the learning walks) and a UAV surveys the whole map (three lanes); ``cotbench costmap``'s
code learns CoT from the walks and predicts it over the aerial cloud. Then three paths
from the start pad (-0.3, 0) to (2.1, 0) are walked on the same terrain, no camera:

- ``straight``: the line from start to goal;
- ``planned``: the minimum-energy path over the predicted costmap;
- ``oracle``: the minimum-energy path over the *true* map, each cell costing the median
  CoT measured on its terrain in the learning walks (not walked, marked n/a, when a
  learning walk ended before it measured every terrain of the map).

Prints per seed: energy (J), time (s) and path length (m) of each walk, and the
costmap's mean absolute error against the CoT walked on all three paths; then the mean
savings of the planned path and of the oracle's against the straight one. Writes one
figure per seed (the costmap, the terrain outlines and the three paths) and
``results.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import sim  # noqa: F401  first: it pins numpy's arithmetic (BLAS kernels, SIMD loops) before numpy loads
import numpy as np

CELL_M = 0.8
START_M, GOAL_M = (-0.3, 0.0), (2.1, 0.0)
COSTLY = ("blocks", "black_rough")
LEARN_ROWS_Y_M = (-0.8, 0.8)


def draw_rows(seed: int) -> list[list[str]]:
    """Rows (lowest y first): outer rows from every terrain, the middle row from the outer
    rows' terrains with at least one costly one."""
    from sim.terrain import TERRAIN_TYPES

    rng = np.random.default_rng(seed)
    while True:
        outer = rng.choice(TERRAIN_TYPES, size=(2, 3)).tolist()
        seen = sorted({t for row in outer for t in row})
        costly = [t for t in seen if t in COSTLY]
        if not costly:
            continue
        middle = rng.choice(seen, size=3).tolist()
        if any(t in COSTLY for t in middle):
            return [outer[0], middle, outer[1]]


def write_inputs(folder: Path, seed: int, rows: list[list[str]]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "map.toml").write_text(f"[patch_map]\ncell_m = {CELL_M}\nrows = {json.dumps(rows)}\n")
    walks = "".join(f'[[walk]]\ncourse = "map.toml"\npath = [[{START_M[0]}, {y}], [{GOAL_M[0]}, {y}]]\n'
                    for y in LEARN_ROWS_Y_M)
    recipe = folder / "recipe.toml"
    recipe.write_text(f'[dataset]\nname = "planning-{seed}"\nseed = {seed}\n\n'
                      f'[recording]\nrate_hz = 2.0\nwidth_px = 320\nheight_px = 240\n\n{walks}\n'
                      f'[[aerial]]\ncourse = "map.toml"\nlane_spacing_m = {CELL_M}\n')
    return recipe


def measured_cot_by_terrain(dataset: Path) -> dict[str, float]:
    """Median valid CoT per terrain under the robot over the dataset's walks."""
    from cotbench.data.cot import cot_series
    from cotbench.data.dataset import episode_names
    from cotbench.data.episode import Episode

    values: dict[str, list[float]] = {}
    for name in episode_names(dataset):
        walk = Episode.open(dataset / name)
        if walk.kind != "walk":
            continue
        t, p, _ = walk.poses("trajectory")
        pt, power_w = walk.power()
        cot = cot_series(pt, power_w, t, p[:, :2], walk.meta["robot"]["mass_kg"])
        xy = np.column_stack([np.interp(pt, t, p[:, k]) for k in range(2)])
        for terrain, c, ok in zip(walk.terrain_at(xy), cot.cot, cot.valid):
            if ok:
                values.setdefault(terrain, []).append(float(c))
    return {k: float(np.median(v)) for k, v in values.items()}


def oracle_costmap(costmap, layout, cot_by_terrain: dict[str, float]):
    """The costmap's grid with each cell costing its true terrain's measured CoT."""
    from dataclasses import replace

    from sim.terrain.layout import terrain_at

    rc = np.argwhere(np.ones(costmap.grid.shape, bool))
    names = terrain_at(layout, costmap.grid.centres_m(rc))
    cot = np.array([cot_by_terrain.get(n, np.nan) for n in names], np.float32).reshape(costmap.grid.shape)
    return replace(costmap, cot=cot, std=None)


def walk_path(job: tuple[str, int, int, list]) -> dict:
    from cotbench.cli.summary import walk_summary
    from sim.episode import WalkConfig, walk

    course, terrain_seed, seed, path = job
    log = walk(WalkConfig(course=course, terrain_seed=terrain_seed, seed=seed, distance_m=None,
                          path=tuple(map(tuple, path))))
    s = walk_summary(log)
    return {"status": s["status"], "energy_j": s["energy_j"], "time_s": s["sim_time_s"],
            "length_m": s["path"]["length_m"], "wall_s": s["wall_time_s"],
            "track": {"t": log.time_s.tolist(), "xy": log.position_m[:, :2].tolist(),
                      "power_t": log.power_time_s.tolist(), "power_w": log.power_w.tolist(), "mass_kg": log.mass_kg}}


def costmap_error(costmap, walks: list[dict]) -> float:
    """Mean absolute error of the predicted CoT at the robot's cell against the CoT walked."""
    from cotbench.data.cot import cot_series

    errors = []
    for w in walks:
        tr = w["track"]
        t, xy = np.array(tr["t"]), np.array(tr["xy"])
        cot = cot_series(np.array(tr["power_t"]), np.array(tr["power_w"]), t, xy, tr["mass_kg"])
        at = np.column_stack([np.interp(cot.time_s, t, xy[:, k]) for k in range(2)])
        rc = costmap.grid.cell_of(at)
        inside = costmap.grid.contains(rc)
        pred = np.full(len(at), np.nan)
        pred[inside] = costmap.cot[rc[inside, 0], rc[inside, 1]]
        ok = cot.valid & np.isfinite(pred)
        errors.append(np.abs(pred[ok] - cot.cot[ok]))
    return float(np.mean(np.concatenate(errors)))


def run_seed(seed: int, out: Path, workers: int) -> dict:
    from cotbench.maps import mapfiles
    from cotbench.maps.costmap import build_costmap
    from cotbench.data.dataset import read_meta
    from cotbench.executors import run_jobs
    from cotbench.data.generate import generate
    from cotbench.maps.planning import plan_path
    from cotbench.data.recipe import load_recipe
    from sim.terrain import load_layout

    folder = out / f"seed-{seed}"
    rows = draw_rows(seed)
    recipe = load_recipe(write_inputs(folder, seed, rows))
    dataset = folder / "dataset"
    generate(recipe, dataset, workers=workers, progress=False)
    costmap = build_costmap(dataset, seed=seed)
    costmap.save(folder / "costmap")
    mapfiles.write_nav2(costmap, folder / "costmap")
    layout = load_layout(folder / "map.toml")
    truth = measured_cot_by_terrain(dataset)
    paths = {"straight": np.array([START_M, GOAL_M]), "planned": plan_path(costmap, START_M, GOAL_M).waypoints_m}
    unmeasured = sorted({t for row in rows for t in row} - set(truth))
    if not unmeasured:
        paths["oracle"] = plan_path(oracle_costmap(costmap, layout, truth), START_M, GOAL_M).waypoints_m
    terrain_seed = read_meta(dataset / "aerial-map-0")["terrain_seed"]
    jobs = [(str(folder / "map.toml"), terrain_seed, 1000 + seed, p.tolist()) for p in paths.values()]
    walked = dict(zip(paths, (r() for r in run_jobs(walk_path, jobs, workers, None, None, ordered=True))))
    error = costmap_error(costmap, list(walked.values()))
    mapfiles.write_picture(costmap, folder / "paths.png", paths=paths,
                           title=f"seed {seed}: predicted CoT and the three paths")
    for w in walked.values():
        del w["track"]
    learning = {w: read_meta(dataset / w)["status"] for w in ("walk-map-0", "walk-map-1")}
    return {"seed": seed, "rows": rows, "measured_cot": truth, "unmeasured": unmeasured, "learning_walks": learning,
            "costmap_mae": error, "paths": {k: v.tolist() for k, v in paths.items()}, "walks": walked}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", default="datasets/out/planning")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    args = parser.parse_args()
    out = Path(args.out)
    start = time.perf_counter()
    results = [run_seed(s, out, args.workers) for s in range(args.seeds)]
    (out / "results.json").write_text(json.dumps(results, indent=1))
    print("| seed | middle row | learning walks | straight J / s / m | planned J / s / m | oracle J / s / m "
          "| costmap MAE |")
    print("|---|---|---|---|---|---|---|")
    savings = {"planned": [], "oracle": []}
    for r in results:
        w = r["walks"]
        cols = [f"{w[k]['energy_j']:.0f} / {w[k]['time_s']:.0f} / {w[k]['length_m']:.2f}"
                + ("" if w[k]["status"] == "ok" else f" ({w[k]['status']})") if k in w
                else f"n/a ({', '.join(r['unmeasured'])} not walked)" for k in ("straight", "planned", "oracle")]
        learning = ", ".join(r["learning_walks"].values())
        print(f"| {r['seed']} | {' '.join(r['rows'][1])} | {learning} | {' | '.join(cols)} | {r['costmap_mae']:.2f} |")
        for k, saved in savings.items():
            if k in w:
                saved.append(1.0 - w[k]["energy_j"] / w["straight"]["energy_j"])
    print("\nmean saving against the straight line: "
          + "; ".join(f"{k} {100 * np.mean(saved):.1f} %" for k, saved in savings.items())
          + f"; wall time {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
