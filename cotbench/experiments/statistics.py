"""Statistics over replicates: intervals, paired tests, Holm, the probability of ranking first.

The unit is the replicate (one dataset seed's score), never the time steps of a walk,
which are autocorrelated. Scores are errors (lower is better). Comparisons are paired:
every method is scored on the same replicates (Demšar, JMLR 2006; Benavoli et al.,
JMLR 2016, 2017), so each takes the per-replicate differences. Nothing here ranks by
mean rank (Nemenyi): at a few replicates its critical difference separates nothing.
Everything random takes a seed: the same seed gives the same numbers.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from scipy import stats

CONFIDENCE = 0.95  # every interval
ALPHA = 0.05  # every test, after Holm's correction
RESAMPLES = 9999  # bootstrap resamples (scipy's default)
POWER_Z = 7.85  # (z_{1 - alpha/2} + z_{0.8})^2 at alpha 0.05: 80 % power for a paired test


def t_interval(x: np.ndarray, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Student's t interval of the mean of ``x`` (NaN, NaN with fewer than two values)."""
    x = np.asarray(x, float)
    if x.size < 2:
        return math.nan, math.nan
    half = stats.t.ppf(0.5 + confidence / 2, x.size - 1) * x.std(ddof=1) / math.sqrt(x.size)
    return float(x.mean() - half), float(x.mean() + half)


def bca_interval(x: np.ndarray, seed: int, confidence: float = CONFIDENCE,
                 resamples: int = RESAMPLES) -> tuple[float, float]:
    """The BCa bootstrap interval of the mean of ``x`` (scipy), over whole values (one a
    replicate); a point where every value is the same, NaN with fewer than two."""
    x = np.asarray(x, float)
    if x.size < 2:
        return math.nan, math.nan
    if np.all(x == x[0]):
        return float(x[0]), float(x[0])
    with warnings.catch_warnings():  # few values: scipy warns where BCa's acceleration is unstable
        warnings.simplefilter("ignore")
        ci = stats.bootstrap((x,), np.mean, method="BCa", confidence_level=confidence, n_resamples=resamples,
                             rng=np.random.default_rng(seed)).confidence_interval
    return float(ci.low), float(ci.high)


def holm(p: np.ndarray) -> np.ndarray:
    """Holm's step-down adjusted p-values (Holm 1979), in the order given; NaN stays NaN
    and counts as no test."""
    p = np.asarray(p, float)
    adjusted = np.full(p.shape, np.nan)
    tested = np.flatnonzero(np.isfinite(p))
    order = tested[np.argsort(p[tested], kind="stable")]
    m = order.size
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        adjusted[i] = running
    return adjusted


def paired_p(d: np.ndarray) -> tuple[float, float]:
    """Two-sided p-values that the paired differences ``d`` centre on 0: the paired t-test
    and the Wilcoxon signed-rank test (exact where scipy can). 1.0 where every difference
    is 0; NaN with fewer than two."""
    d = np.asarray(d, float)
    if d.size < 2:
        return math.nan, math.nan
    if np.all(d == 0):
        return 1.0, 1.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = stats.ttest_1samp(d, 0.0).pvalue if np.ptp(d) > 0 else 0.0  # every pair moved alike: no spread
        w = stats.wilcoxon(d).pvalue
    return float(t), float(w)


def prob_first(scores: np.ndarray, seed: int, resamples: int = RESAMPLES) -> np.ndarray:
    """Each method's probability of the lowest mean score, from a bootstrap over whole
    replicates (rows of ``scores``: replicates x methods). A tie goes to each tied method
    in equal shares."""
    scores = np.asarray(scores, float)
    n, k = scores.shape
    rows = np.random.default_rng(seed).integers(0, n, size=(resamples, n))
    means = scores[rows].mean(axis=1)  # resamples x methods
    best = means == means.min(axis=1, keepdims=True)
    return (best / best.sum(axis=1, keepdims=True)).mean(axis=0)


def friedman_p(scores: np.ndarray) -> float:
    """The Friedman test's p-value that all methods (columns) score alike over the
    replicates (rows): the omnibus only. NaN with fewer than three methods or two rows."""
    scores = np.asarray(scores, float)
    if scores.shape[1] < 3 or scores.shape[0] < 2:
        return math.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return float(stats.friedmanchisquare(*scores.T).pvalue)


def replicates_needed(d: np.ndarray) -> float:
    """Replicates a paired test needs for 80 % power at alpha 0.05 to separate the observed
    mean difference: n ~ 7.85 (sd_d / gap)^2 + 2, rounded up (inf for no gap)."""
    d = np.asarray(d, float)
    gap, sd = abs(float(d.mean())), float(d.std(ddof=1)) if d.size > 1 else math.nan
    if not np.isfinite(sd):
        return math.nan
    if gap == 0:
        return math.inf
    return float(math.ceil(POWER_Z * (sd / gap) ** 2 + 2))


def interquartile_mean(x: np.ndarray) -> float:
    """The mean of the middle half (25 % trimmed each side; Agarwal et al., NeurIPS 2021)."""
    return float(stats.trim_mean(np.asarray(x, float), 0.25))


def stratified_bootstrap(groups: list[np.ndarray], statistic, seed: int, confidence: float = CONFIDENCE,
                         resamples: int = RESAMPLES) -> tuple[float, float]:
    """Percentile interval of ``statistic`` over the values of every group together, each
    group (a task) resampled within itself (rliable's stratified bootstrap)."""
    rng = np.random.default_rng(seed)
    draws = np.empty(resamples)
    for b in range(resamples):
        draws[b] = statistic(np.concatenate([g[rng.integers(0, g.size, g.size)] for g in map(np.asarray, groups)]))
    low, high = np.quantile(draws, [0.5 - confidence / 2, 0.5 + confidence / 2])
    return float(low), float(high)


def json_ready(value: Any) -> Any:
    """``value`` for strict JSON: a NaN or infinite number (no number to give: an interval
    of one replicate, a gap that needs infinitely many) is null."""
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
