"""One-line summaries of walks, as printed by ``cotbench walk``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from cotbench.data.cot import cot_series
from sim.energy import walk_cot
from sim.episode import WalkLog
from sim.steering import Route


def walk_summary(log: WalkLog) -> dict[str, Any]:
    """Figures of one walk: progress, time, energy, power, speed, and CoT on the course
    proper (the torso at x >= 0, i.e. past the flat start pad; the whole walk if it never
    got there, or if it followed a path): the median, inter-quartile range and 90th
    percentile (the peaks) of the valid smoothed CoT, and the energy per metre as a CoT,
    E / (m g d) with d the distance made good there (what a planner pays)."""
    c = log.config
    sim_time = float(log.time_s[-1] - log.time_s[0])
    cot = cot_series(log.power_time_s, log.power_w, log.time_s, log.position_m[:, :2], log.mass_kg)
    x_at_power = np.interp(log.power_time_s, log.time_s, log.position_m[:, 0])
    course = (x_at_power >= 0.0) & (c.path is None)
    on_course = cot.valid & course
    values = cot.cot[on_course] if on_course.any() else cot.cot[cot.valid]
    q1, median, q3, peaks = np.percentile(values, [25, 50, 75, 90]) if values.size else (np.nan,) * 4
    rate = (len(log.power_time_s) - 1) / float(log.power_time_s[-1] - log.power_time_s[0])
    return {
        "terrain": c.terrain if c.course is None else None,  # a course walk: its course's terrains, not one
        "course": None if c.course is None else Path(c.course).stem,
        "terrain_types": sorted({p.terrain for p in c.layout().patches()}),
        "gait": c.gait,
        "seed": c.seed,
        "status": "too_short" if log.status == "ok" and not values.size else log.status,  # no CoT to give
        "distance_m": round(log.distance_m, 4),
        "lateral_drift_m": round(log.lateral_drift_m, 4),
        "sim_time_s": round(sim_time, 3),
        "wall_time_s": round(log.wall_time_s, 3),
        "real_time_factor": round(sim_time / log.wall_time_s, 1),
        "energy_j": round(sum(log.energy_j.values()), 2),
        "mean_power_w": round(float(np.mean(log.power_w)), 3),
        "mean_speed_m_s": round(log.distance_m / sim_time, 4),
        "cot_median": round(float(median), 3) if values.size else None,
        "cot_iqr": round(float(q3 - q1), 3) if values.size else None,
        "cot_p90": round(float(peaks), 3) if values.size else None,
        "cot_energy_per_m": _energy_per_m_cot(log, course if course.any() else np.ones_like(course)),
        "mass_kg": round(log.mass_kg, 4),
        "power_rate_hz": round(rate, 3),
        **({"path": {"waypoints": len(c.path), "length_m": round(Route(np.array(c.path)).length_m, 4)}} if c.path else {}),
        "mujoco_warnings": log.warnings,
        "energy_budget": _budget(log.energy_j),
        "footing": {k: (None if isinstance(v, float) and np.isnan(v) else round(v, 4)) for k, v in log.footing.items()},
        "sheet_peak_mm": None if log.sheet_peak_m is None else round(1e3 * log.sheet_peak_m, 3),
    }


def _energy_per_m_cot(log: WalkLog, section: np.ndarray) -> float | None:
    """E / (m g d) from the first to the last power sample of ``section``: the battery
    energy (trapezoid over the power log), d the planar distance made good; None where
    the robot made none."""
    first, last = np.flatnonzero(section)[[0, -1]]
    t = log.power_time_s[first:last + 1]
    ends = np.column_stack([np.interp(t[[0, -1]], log.time_s, log.position_m[:, j]) for j in range(2)])
    distance = float(np.linalg.norm(ends[1] - ends[0]))
    if distance <= 0.0:  # one sample, or no progress
        return None
    return round(walk_cot(float(np.trapezoid(log.power_w[first:last + 1], t)), log.mass_kg, distance), 3)


def _budget(terms_j: dict[str, float]) -> dict[str, float]:
    """Each energy term in J (``<term>_j``) and as a share of their sum (``<term>_share``)."""
    total = sum(terms_j.values())
    out: dict[str, float] = {}
    for k, v in terms_j.items():
        out[f"{k}_j"], out[f"{k}_share"] = round(v, 2), (round(v / total, 4) if total > 0 else 0.0)
    return out
