"""Cost of Transport from a power log and a trajectory: CoT = P / (m g v).

``P = V I`` comes from the 62 Hz current sensor, ``v`` from the (estimated) trajectory as
the planar displacement over a centred window of ``speed_window_s`` seconds. Where the
robot is (nearly) not moving, ``v < min_speed_m_s``, CoT is undefined: those samples are
marked invalid (``valid`` False, ``cot`` NaN) instead of becoming huge or infinite. The
valid CoT is then median-filtered over ``median_window_s`` (about one stride period, as
in the thesis) to remove the periodicity of the gait.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.energy import G_M_S2, walk_cot



@dataclass(frozen=True)
class CotSeries:
    time_s: np.ndarray  # (n,) at the power samples
    power_w: np.ndarray  # (n,)
    speed_m_s: np.ndarray  # (n,)
    cot: np.ndarray  # (n,) smoothed, dimensionless; NaN where not valid
    valid: np.ndarray  # (n,) bool: speed above min_speed_m_s

    @property
    def median(self) -> float:
        """Median of the valid CoT; NaN when the robot never moved."""
        return float(np.median(self.cot[self.valid])) if self.valid.any() else float("nan")


def planar_speed(time_s: np.ndarray, xy_m: np.ndarray, at_s: np.ndarray, window_s: float) -> np.ndarray:
    """Speed (m/s) at times ``at_s``: displacement of the trajectory over ``[t - w/2, t + w/2]``
    (clipped to the trajectory's span) divided by that span."""
    lo = np.clip(at_s - window_s / 2.0, time_s[0], time_s[-1])
    hi = np.clip(at_s + window_s / 2.0, time_s[0], time_s[-1])
    p_lo = np.column_stack([np.interp(lo, time_s, xy_m[:, k]) for k in range(2)])
    p_hi = np.column_stack([np.interp(hi, time_s, xy_m[:, k]) for k in range(2)])
    span = np.maximum(hi - lo, 1e-9)
    return np.linalg.norm(p_hi - p_lo, axis=1) / span


def cot_series(
    power_time_s: np.ndarray,
    power_w: np.ndarray,
    pose_time_s: np.ndarray,
    xy_m: np.ndarray,
    mass_kg: float,
    speed_window_s: float = 2.0,
    median_window_s: float = 6.0,
    min_speed_m_s: float = 0.002,
) -> CotSeries:
    """CoT along a walk (see module docstring). Arrays are 1-D except ``xy_m`` (n, 2)."""
    speed = planar_speed(pose_time_s, xy_m, power_time_s, speed_window_s)
    valid = speed >= min_speed_m_s
    raw = np.full(power_w.shape, np.nan)
    raw[valid] = power_w[valid] / (mass_kg * G_M_S2 * speed[valid])
    return CotSeries(power_time_s, power_w, speed, _nan_median_filter(power_time_s, raw, median_window_s), valid)


def cot_statistics(power_time_s: np.ndarray, power_w: np.ndarray, pose_time_s: np.ndarray, xy_m: np.ndarray,
                   mass_kg: float, section: np.ndarray | None = None) -> dict[str, float | None]:
    """A walk's CoT on three statistics over ``section`` (bool at the power samples; the
    whole walk where None or never true): the median (the non-peak level), inter-quartile
    range and 90th percentile (the peaks) of the valid smoothed CoT, and the energy per
    metre as a CoT, ``E / (m g d)`` (what a planner pays: the battery energy, trapezoid
    over the power log, over the planar distance made good); and the speed over the
    section, ``d / t`` (m/s). None where there is none."""
    cot = cot_series(power_time_s, power_w, pose_time_s, xy_m, mass_kg)
    section = np.ones(power_w.shape, bool) if section is None or not section.any() else section
    on_section = cot.valid & section
    values = cot.cot[on_section] if on_section.any() else cot.cot[cot.valid]
    q1, median, q3, peaks = np.percentile(values, [25, 50, 75, 90]) if values.size else (np.nan,) * 4
    return {"cot_median": round(float(median), 3) if values.size else None,
            "cot_iqr": round(float(q3 - q1), 3) if values.size else None,
            "cot_p90": round(float(peaks), 3) if values.size else None,
            **_made_good(power_time_s, power_w, pose_time_s, xy_m, mass_kg, section)}


def walk_statistics(log, pose_rate_hz: float | None = None) -> dict[str, float | None]:
    """:func:`cot_statistics` of a simulated walk (``sim.episode.WalkLog``) over the course
    proper: the torso at x >= 0, past the flat start pad (the whole walk if it never got
    there, or if it followed a path). ``pose_rate_hz``: its poses as a recording at that
    rate keeps them (each frame at the first tick at or after its time), so the walk is
    measured as a recorded one is; None: every control tick's."""
    time_s, position_m = log.time_s, log.position_m
    if pose_rate_hz is not None:
        kept = np.unique(np.searchsorted(time_s + 1e-9, np.arange(0.0, time_s[-1], 1.0 / pose_rate_hz)))
        kept = kept[kept < time_s.size]  # the recorder's rule (``sim.recording.WalkScan``), 1e-9 s of slack
        time_s, position_m = time_s[kept], position_m[kept]
    x_at_power = np.interp(log.power_time_s, time_s, position_m[:, 0])
    course = (x_at_power >= 0.0) & (log.config.path is None)
    return cot_statistics(log.power_time_s, log.power_w, time_s, position_m[:, :2], log.mass_kg, course)


def _made_good(power_time_s: np.ndarray, power_w: np.ndarray, pose_time_s: np.ndarray, xy_m: np.ndarray,
               mass_kg: float, section: np.ndarray) -> dict[str, float | None]:
    """Over the section's span of power samples: the energy per metre as a CoT and the
    speed, from the planar distance made good between its ends (None without progress)."""
    first, last = np.flatnonzero(section)[[0, -1]]
    t = power_time_s[first:last + 1]
    ends = np.column_stack([np.interp(t[[0, -1]], pose_time_s, xy_m[:, j]) for j in range(2)])
    distance = float(np.linalg.norm(ends[1] - ends[0]))
    if distance <= 0.0:  # one sample, or no progress
        return {"cot_energy_per_m": None, "speed_m_s": None}
    energy_j = float(np.trapezoid(power_w[first:last + 1], t))
    return {"cot_energy_per_m": round(walk_cot(energy_j, mass_kg, distance), 3),
            "speed_m_s": round(distance / float(t[-1] - t[0]), 4)}


def _nan_median_filter(t: np.ndarray, x: np.ndarray, window_s: float) -> np.ndarray:
    """Median over the valid samples within +-window/2 of each valid sample."""
    out = np.full_like(x, np.nan)
    lo = np.searchsorted(t, t - window_s / 2.0, side="left")
    hi = np.searchsorted(t, t + window_s / 2.0, side="right")
    for k in np.flatnonzero(np.isfinite(x)):
        out[k] = np.nanmedian(x[lo[k] : hi[k]])
    return out
