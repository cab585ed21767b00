"""(descriptor, CoT) pairs along a walk (thesis 4.2.2).

At every step of a walk the descriptors sampled in view go into the feature store; the
robot's location at that time (the localization's estimate) pairs the stored
descriptors within 0.2 m with the CoT measured there. Descriptors come from the walk's
own scan, or from an aerial scan of the same track seen along the walk.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cotbench.data.cot import cot_series
from cotbench.data.episode import Episode
from cotbench.perception.descriptors import episode_descriptors
from cotbench.perception.storage import FeatureStore


@dataclass(frozen=True)
class Pairs:
    """Pairs of one part of a scenario, in the order the robot met them."""

    X: dict[str, np.ndarray]  # feature name -> (n, dim)
    y: np.ndarray  # (n,) CoT at the robot's location when paired
    time_s: np.ndarray  # (n,) when paired
    robot_xy_m: np.ndarray  # (n, 2) where the robot was
    position_m: np.ndarray  # (n, 3) where the descriptor was seen
    terrain: np.ndarray  # (n,) terrain under the robot (str)

    def __post_init__(self) -> None:
        n = len(self.y)
        rows = [len(v) for v in self.X.values()] + [len(self.time_s), len(self.robot_xy_m), len(self.position_m),
                                                      len(self.terrain)]
        if any(r != n for r in rows):
            raise ValueError(f"pairs misaligned: {rows} rows for {n} targets")

    def __len__(self) -> int:
        return len(self.y)

    @classmethod
    def concatenate(cls, parts: list[Pairs]) -> Pairs:
        names = parts[0].X.keys()
        return cls({n: np.vstack([p.X[n] for p in parts]) for n in names},
                   *(np.concatenate([getattr(p, f) for p in parts]) for f in
                     ("y", "time_s", "robot_xy_m", "position_m", "terrain")))


def walk_pairs(walk: str | Path, names: list[str], views_from: str | Path | None = None, seed: int = 0,
               samples: int = 30, capacity: int = 5000, given: dict[str, Any] | None = None) -> Pairs:
    """Pairs of one walk; descriptors from the walk's scan, or from the aerial scan
    ``views_from`` seen along this walk (``given``: feature objects by name)."""
    walk = Episode.open(walk)
    t_traj, p_traj, _ = walk.poses("trajectory")
    pt, power_w = walk.power()
    cot = cot_series(pt, power_w, t_traj, p_traj[:, :2], walk.meta["robot"]["mass_kg"])
    store: FeatureStore | None = None  # one store for all features: they are paired (and pruned) together
    dims: dict[str, int] = {}
    out: dict[str, list] = {k: [] for k in ("y", "t", "robot", "pos", "values")}
    source = views_from if views_from is not None else walk.path
    for step in episode_descriptors(source, names, seed=seed, samples=samples,
                                    views=walk.path if views_from is not None else None, given=given):
        if store is None:
            dims = {n: step.values[n].shape[1] for n in names}
            store = FeatureStore(sum(dims.values()), capacity, rng=np.random.default_rng(seed))
        store.add(step.points_m, np.hstack([step.values[n] for n in names]), step.time_s)
        robot = np.array([np.interp(step.time_s, t_traj, p_traj[:, k]) for k in range(3)])
        k = int(np.clip(np.searchsorted(pt, step.time_s), 0, len(pt) - 1))
        batch = store.pair(robot)
        if not cot.valid[k]:  # not moving: no CoT here, the paired descriptors are dropped
            continue
        m = len(batch.values)
        out["y"].append(np.full(m, cot.cot[k]))
        out["t"].append(np.full(m, step.time_s))
        out["robot"].append(np.tile(robot[:2], (m, 1)))
        out["pos"].append(batch.positions_m)
        out["values"].append(batch.values)
    values = np.vstack(out["values"]) if out["values"] else np.empty((0, sum(dims.values())))
    splits = np.cumsum([0, *dims.values()]) if dims else np.zeros(len(names) + 1, int)
    robot_xy = np.vstack(out["robot"]) if out["robot"] else np.empty((0, 2))
    return Pairs(
        {n: values[:, splits[i]:splits[i + 1]] for i, n in enumerate(names)},
        np.concatenate(out["y"]) if out["y"] else np.empty(0),
        np.concatenate(out["t"]) if out["t"] else np.empty(0),
        robot_xy,
        np.vstack(out["pos"]) if out["pos"] else np.empty((0, 3)),
        walk.terrain_at(robot_xy) if len(robot_xy) else np.empty(0, str),
    )
