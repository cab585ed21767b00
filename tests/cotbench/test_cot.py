import numpy as np
import pytest

from cotbench.data.cot import G_M_S2, cot_series


def test_constant_power_and_speed_give_the_analytic_cot():
    t = np.arange(0, 20, 1 / 62)
    pose_t = np.arange(0, 20, 0.02)
    xy = np.column_stack([0.02 * pose_t, np.zeros_like(pose_t)])
    series = cot_series(t, np.full_like(t, 25.0), pose_t, xy, mass_kg=2.8)
    assert series.valid.all()
    assert series.median == pytest.approx(25.0 / (2.8 * G_M_S2 * 0.02), rel=1e-6)


def test_standing_still_is_marked_not_infinite():
    t = np.arange(0, 20, 1 / 62)
    pose_t = np.arange(0, 20, 0.02)
    x = np.where(pose_t < 10, 0.02 * pose_t, 0.2)  # walks 10 s, then stops
    series = cot_series(t, np.full_like(t, 25.0), pose_t, np.column_stack([x, 0 * x]), 2.8)
    assert not series.valid[t > 12].any() and series.valid[t < 9].all()
    assert np.isnan(series.cot[~series.valid]).all() and np.isfinite(series.cot[series.valid]).all()


def test_median_filter_removes_gait_periodicity():
    t = np.arange(0, 30, 1 / 62)
    pose_t = np.arange(0, 30, 0.02)
    xy = np.column_stack([0.02 * pose_t, 0 * pose_t])
    power = 25.0 + 10.0 * (np.sin(2 * np.pi * t / 3.0) > 0.5)  # a peak a third of each 3 s cycle
    series = cot_series(t, power, pose_t, xy, 2.8, median_window_s=6.0)
    inner = (t > 5) & (t < 25)
    raw_spread = np.ptp(power / (2.8 * G_M_S2 * 0.02))
    assert np.ptp(series.cot[inner]) < 0.05 * raw_spread
