import numpy as np
import pytest

from models.hoeffding import BinnedHoeffdingTreeRegressor


def test_bins_follow_the_thesis_rule_nine_even_intervals_and_overflow():
    model = BinnedHoeffdingTreeRegressor(target_bounds=(0.0, 90.0)).fit(np.zeros((3, 1)), [5.0, 50.0, 200.0])
    assert np.allclose(model.edges_, np.arange(0, 91, 10))
    assert list(model.bin_of(np.array([-3.0, 0.0, 9.99, 10.0, 89.9, 90.0, 1e6]))) == [0, 0, 0, 1, 8, 9, 9]
    assert np.allclose(model.centres_[:9], np.arange(5, 90, 10))
    assert model.centres_[9] == 200.0  # the overflow class predicts the mean of its targets


def test_learns_a_step_function():
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (5000, 2))
    y = np.where(X[:, 0] < 0.5, 12.0, 47.0) + rng.normal(0, 1.0, 5000)
    model = BinnedHoeffdingTreeRegressor(target_bounds=(0.0, 90.0))
    for start in range(0, 5000, 100):
        model.partial_fit(X[start : start + 100], y[start : start + 100])
    pred = model.predict(np.array([[0.2, 0.5], [0.8, 0.5]]))
    assert pred == pytest.approx([15.0, 45.0])  # the centres of the classes 10-20 and 40-50


def test_default_bounds_come_from_the_first_call():
    model = BinnedHoeffdingTreeRegressor().fit(np.zeros((4, 1)), [2.0, 4.0, 6.0, 20.0])
    assert model.edges_[0] == 2.0 and model.edges_[-1] == 20.0
    single = BinnedHoeffdingTreeRegressor().partial_fit(np.zeros((1, 1)), [7.0])
    assert single.edges_[0] < 7.0 < single.edges_[-1]


def test_splits_where_one_feature_decides_the_cot_class():
    """MOA-like VFDT behaviour at the thesis' 10 classes: one informative feature among
    noise gives a split within 1,000 samples and beats the running mean by 2x there."""
    from models.baseline import RunningMeanRegressor

    rng = np.random.default_rng(0)
    n = 1000
    decides = rng.uniform(0.0, 1.0, n)
    X = np.column_stack([rng.normal(size=n), decides, rng.normal(size=n)])
    y = 45.0 + 30.0 * (decides > 0.5) + rng.normal(0.0, 2.0, n)  # two CoT levels, 30 apart
    tree = BinnedHoeffdingTreeRegressor(target_bounds=(40.0, 80.0))
    mean = RunningMeanRegressor()
    errors = {"tree": [], "mean": []}
    for i in range(n):
        if i >= n // 2:
            errors["tree"].append(abs(tree.predict(X[i:i + 1])[0] - y[i]))
            errors["mean"].append(abs(mean.predict(X[i:i + 1])[0] - y[i]))
        tree.partial_fit(X[i:i + 1], y[i:i + 1])
        mean.partial_fit(X[i:i + 1], y[i:i + 1])
    assert tree.n_leaves_ >= 2
    assert np.mean(errors["tree"]) <= 0.5 * np.mean(errors["mean"])
