"""The replicate statistics against hand-computed cases, and the verdicts' error rates on
synthetic benchmarks of known gap and spread."""

import math

import numpy as np
import pytest
from scipy import stats

from cotbench.experiments import statistics
from cotbench.experiments.verdicts import compare


def test_t_interval_is_the_textbook_one():
    # mean 3, sd sqrt(2.5), se 0.70711, t(0.975, 4) = 2.776445: half-width 1.963243
    low, high = statistics.t_interval(np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    assert low == pytest.approx(3 - 1.963243, abs=1e-6) and high == pytest.approx(3 + 1.963243, abs=1e-6)
    assert all(math.isnan(v) for v in statistics.t_interval(np.array([1.0])))


def test_holm_on_a_textbook_example():
    # sorted 0.005, 0.01, 0.03, 0.04 -> x4, x3, x2, x1 = 0.02, 0.03, 0.06, 0.04 -> running max
    adjusted = statistics.holm(np.array([0.01, 0.04, 0.03, 0.005]))
    np.testing.assert_allclose(adjusted, [0.03, 0.06, 0.06, 0.02])
    np.testing.assert_allclose(statistics.holm(np.array([0.5, np.nan, 0.01])), [0.5, np.nan, 0.02])
    assert statistics.holm(np.array([0.9, 0.8]))[0] <= 1.0


def test_bootstrap_is_deterministic_under_its_seed_and_brackets_the_mean():
    x = np.random.default_rng(3).normal(5.0, 1.0, 10)
    first, again, other = (statistics.bca_interval(x, seed) for seed in (0, 0, 1))
    assert first == again and first != other
    assert first[0] < x.mean() < first[1]
    assert statistics.bca_interval(np.full(5, 2.5), 0) == (2.5, 2.5)
    groups = [np.arange(5.0), np.arange(5.0) + 10]
    assert statistics.stratified_bootstrap(groups, statistics.interquartile_mean, 0, resamples=500) == \
        statistics.stratified_bootstrap(groups, statistics.interquartile_mean, 0, resamples=500)


def test_paired_tests_probability_first_and_the_replicates_a_gap_needs():
    d = np.array([0.3, 0.5, 0.1, 0.4, 0.2, 0.6])
    p_t, p_w = statistics.paired_p(d)
    assert p_t == pytest.approx(2 * stats.t.sf(4.582576, 5), rel=1e-5)  # t = 0.35 / (0.187083 / sqrt 6), 5 df
    assert p_w == pytest.approx(2 / 64)  # exact: every difference positive
    assert statistics.paired_p(np.zeros(4)) == (1.0, 1.0)
    assert statistics.replicates_needed(np.array([0.2, 0.4])) == math.ceil(7.85 * (0.141421 / 0.3) ** 2 + 2)
    assert statistics.replicates_needed(np.array([-1.0, 1.0])) == math.inf
    scores = np.column_stack([np.arange(8.0), np.arange(8.0) + 5.0])
    np.testing.assert_allclose(statistics.prob_first(scores, 0, resamples=200), [1.0, 0.0])
    tied = statistics.prob_first(np.ones((4, 2)), 0, resamples=50)
    np.testing.assert_allclose(tied, [0.5, 0.5])
    assert statistics.interquartile_mean(np.array([0.0, 1, 2, 3, 4, 5, 6, 100])) == pytest.approx(3.5)


def _separation_rate(gap: float, n: int, runs: int, seed: int) -> tuple[float, float]:
    """How often the report separates the two (Holm t p < alpha), and does so with A the
    better, over
    synthetic benchmarks: per replicate a shared draw (correlation 0.5) plus each
    learner's own, sd 0.5 each learner."""
    rng = np.random.default_rng(seed)
    hits = right = 0
    for _ in range(runs):
        shared = rng.normal(0, 0.5 * math.sqrt(0.5), n)
        a = 5.0 + shared + rng.normal(0, 0.5 * math.sqrt(0.5), n)
        b = 5.0 + gap + shared + rng.normal(0, 0.5 * math.sqrt(0.5), n)
        result = compare(np.column_stack([a, b]), resamples=200)  # the tests need no bootstrap
        loser = result["rows"][1 - result["best"]]["diff"]
        hits += loser["holm_t"] < statistics.ALPHA
        right += loser["holm_t"] < statistics.ALPHA and result["best"] == 0
    return hits / runs, right / runs


def test_the_report_separates_a_known_gap_at_the_power_it_was_sized_for_and_equal_learners_at_alpha():
    # gap 0.3, sd 0.5 per replicate, correlation 0.5: sd of the difference 0.5, so
    # n = 7.85 (0.5 / 0.3)^2 + 2 = 23.8 -> 24 replicates give 80 % power
    runs = 200
    _, power = _separation_rate(0.3, 24, runs, seed=1)
    assert 0.70 <= power <= 0.90, power  # the binomial sd of 200 runs at 0.8: 2.8 %
    # equal learners: separated at most alpha of the time, with the spread of 200 runs (1.5 %)
    false, _ = _separation_rate(0.0, 24, runs, seed=2)
    assert false <= statistics.ALPHA + 0.03, false
