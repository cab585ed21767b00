"""One-line summaries of walks, as printed by ``cotbench walk``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cotbench.data.cot import walk_statistics
from sim.episode import WalkLog
from sim.steering import Route


def walk_summary(log: WalkLog) -> dict[str, Any]:
    """Figures of one walk: progress, time, energy, power, speed, and CoT on the course
    proper on its three statistics (:func:`cotbench.data.cot.walk_statistics`)."""
    c = log.config
    sim_time = float(log.time_s[-1] - log.time_s[0])
    statistics = walk_statistics(log)
    rate = (len(log.power_time_s) - 1) / float(log.power_time_s[-1] - log.power_time_s[0])
    return {
        "terrain": c.terrain if c.course is None else None,  # a course walk: its course's terrains, not one
        "course": None if c.course is None else Path(c.course).stem,
        "terrain_types": sorted({p.terrain for p in c.layout().patches()}),
        "gait": c.gait,
        "seed": c.seed,
        "status": "too_short" if log.status == "ok" and statistics["cot_median"] is None else log.status,  # no CoT
        "distance_m": round(log.distance_m, 4),
        "lateral_drift_m": round(log.lateral_drift_m, 4),
        "sim_time_s": round(sim_time, 3),
        "wall_time_s": round(log.wall_time_s, 3),
        "real_time_factor": round(sim_time / log.wall_time_s, 1),
        "energy_j": round(sum(log.energy_j.values()), 2),
        "mean_power_w": round(float(np.mean(log.power_w)), 3),
        "mean_speed_m_s": round(log.mean_speed_m_s, 4),
        **statistics,
        "mass_kg": round(log.mass_kg, 4),
        "power_rate_hz": round(rate, 3),
        **({"path": {"waypoints": len(c.path), "length_m": round(Route(np.array(c.path)).length_m, 4)}} if c.path else {}),
        "mujoco_warnings": log.warnings,
        "energy_budget": _budget(log.energy_j),
        "footing": {k: (None if isinstance(v, float) and np.isnan(v) else round(v, 4)) for k, v in log.footing.items()},
        "sheet_peak_mm": None if log.sheet_peak_m is None else round(1e3 * log.sheet_peak_m, 3),
    }


def _budget(terms_j: dict[str, float]) -> dict[str, float]:
    """Each energy term in J (``<term>_j``) and as a share of their sum (``<term>_share``)."""
    total = sum(terms_j.values())
    out: dict[str, float] = {}
    for k, v in terms_j.items():
        out[f"{k}_j"], out[f"{k}_share"] = round(v, 2), (round(v / total, 4) if total > 0 else 0.0)
    return out
