"""``cotbench plan``: the minimum-energy path over a costmap's CoT layer.

The cost of a move is CoT x length (scikit-image's ``MCP_Geometric``: half of each move
through either cell, diagonals sqrt(2) long), so a path's cost is its predicted energy
divided by m g. Optionally ``std_weight`` x the predictive std is added to the CoT (a
cautious planner). Unknown cells are impassable, or cost ``unknown_cot``. The path is
simplified to the waypoints where it turns (Douglas-Peucker, ``simplify_m`` tolerance:
by default a quarter of the robot's width, so that the 45-degree steps of an
8-connected grid path do not become corners for the gait to turn at).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from skimage.graph import route_through_array
from skimage.measure import approximate_polygon

from cotbench.maps.costmap import Costmap

SIMPLIFY_M = 0.1


class PlanError(ValueError):
    """No path: start or goal off the map or in an impassable cell, or walled in."""


@dataclass(frozen=True)
class PlannedPath:
    waypoints_m: np.ndarray  # (n, 2) x, y, start first
    cells: np.ndarray  # (k, 2) row, column of every cell passed
    cost_m: float  # sum of CoT x length: predicted energy / (m g), m

    @property
    def length_m(self) -> float:
        return float(np.linalg.norm(np.diff(self.waypoints_m, axis=0), axis=1).sum())


def cost_layer(costmap: Costmap, std_weight: float = 0.0, unknown_cot: float | None = None) -> np.ndarray:
    """CoT per unit length per cell for the planner; inf where impassable."""
    if std_weight < 0 or not np.isfinite(std_weight):
        raise PlanError(f"std weight must be a finite number >= 0, got {std_weight}")
    if std_weight > 0 and costmap.std is None:
        raise PlanError(f"the costmap's learner ({costmap.meta.get('learner', '?')}) gives no std to weigh")
    cost = costmap.cot.astype(float)
    if std_weight > 0:
        cost = cost + std_weight * costmap.std
    if unknown_cot is not None:
        if not unknown_cot > 0 or not np.isfinite(unknown_cot):
            raise PlanError(f"unknown-cell CoT must be a positive number, got {unknown_cot}")
        cost = np.where(costmap.known, cost, unknown_cot)
    return np.where(np.isfinite(cost) & (cost > 0), cost, np.inf)


def plan_path(costmap: Costmap, start_m: tuple[float, float], goal_m: tuple[float, float], std_weight: float = 0.0,
              unknown_cot: float | None = None, simplify_m: float = SIMPLIFY_M) -> PlannedPath:
    grid = costmap.grid
    if np.allclose(np.asarray(start_m, float), np.asarray(goal_m, float)):
        raise PlanError(f"start and goal are the same point ({start_m[0]:g}, {start_m[1]:g}) m: nothing to plan")
    cost = cost_layer(costmap, std_weight, unknown_cot)
    ends = []
    for name, xy in (("start", start_m), ("goal", goal_m)):
        rc = grid.cell_of(np.asarray(xy, float))[0]
        if not grid.contains(rc)[0]:
            (x0, x1, y0, y1) = grid.extent_m()
            raise PlanError(f"{name} ({xy[0]:g}, {xy[1]:g}) m is outside the costmap (x {x0:g}..{x1:g}, "
                            f"y {y0:g}..{y1:g} m)")
        if not np.isfinite(cost[rc[0], rc[1]]):
            raise PlanError(f"{name} ({xy[0]:g}, {xy[1]:g}) m is in an unknown or impassable cell "
                            "(give --unknown-cot to cross unknown cells)")
        ends.append((int(rc[0]), int(rc[1])))
    try:
        cells, cost_cells = route_through_array(cost, ends[0], ends[1], fully_connected=True, geometric=True)
    except ValueError:
        raise PlanError("no path from start to goal: impassable cells wall the goal off") from None
    cells = np.asarray(cells)
    inner = grid.centres_m(cells)[1:-1]  # the path runs from the start point itself to the goal point
    polyline = np.vstack([np.asarray(start_m, float), *inner, np.asarray(goal_m, float)])
    if not simplify_m >= 0 or not np.isfinite(simplify_m):
        raise PlanError(f"simplify tolerance must be a finite number of metres >= 0, got {simplify_m}")
    waypoints = approximate_polygon(polyline, tolerance=simplify_m) if simplify_m > 0 else polyline
    return PlannedPath(waypoints, cells, float(cost_cells) * grid.cell_m)


def write_waypoints(path: str | Path, waypoints_m: np.ndarray) -> Path:
    path = Path(path)
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["x_m", "y_m"])
        writer.writerows([f"{x:.4f}", f"{y:.4f}"] for x, y in waypoints_m)
    return path


def read_waypoints(path: str | Path) -> tuple[tuple[float, float], ...]:
    """Waypoints from a CSV with header ``x_m,y_m``; a bad file raises ``ValueError``
    naming the file and the line."""
    path = Path(path)
    try:
        rows = list(csv.reader(path.read_text().splitlines()))
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read waypoints ({getattr(exc, 'strerror', None) or exc})") from None
    if not rows or [c.strip() for c in rows[0]] != ["x_m", "y_m"]:
        raise ValueError(f"{path}: line 1: expected the header x_m,y_m")
    out = []
    for line, row in enumerate(rows[1:], start=2):
        try:
            x, y = (float(c) for c in row)
        except ValueError:
            raise ValueError(f"{path}: line {line}: expected two numbers x_m,y_m, got {','.join(row)!r}") from None
        if not (np.isfinite(x) and np.isfinite(y)):
            raise ValueError(f"{path}: line {line}: waypoints must be finite, got {x}, {y}")
        out.append((x, y))
    if len(out) < 2:
        raise ValueError(f"{path}: a path needs two or more waypoints, got {len(out)}")
    return tuple(out)
