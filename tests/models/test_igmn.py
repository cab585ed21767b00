import numpy as np
import pytest

from models.batch import make_svr
from models.igmn import FastIGMNRegressor


def _clustered_smooth(rng, n, centres, offsets):
    """Six Gaussian clusters in 6-D (std 0.4) — the shape of terrain descriptors — and a
    smooth target: a per-cluster level plus 0.5 sin(x0) + 0.3 x1, noise std 0.05."""
    k = rng.integers(0, len(centres), n)
    X = centres[k] + 0.4 * rng.standard_normal((n, centres.shape[1]))
    y = offsets[k] + 0.5 * np.sin(X[:, 0]) + 0.3 * X[:, 1] + 0.05 * rng.standard_normal(n)
    return X, y


def test_error_within_1_2_of_svr_on_a_smooth_clustered_problem():
    rng = np.random.default_rng(0)
    centres, offsets = rng.uniform(-2, 2, (6, 6)), rng.uniform(-1, 1, 6)
    X, y = _clustered_smooth(rng, 5000, centres, offsets)
    Xt, yt = _clustered_smooth(rng, 1000, centres, offsets)
    igmn = np.abs(FastIGMNRegressor().fit(X, y).predict(Xt) - yt).mean()
    svr = np.abs(make_svr().fit(X, y).predict(Xt) - yt).mean()
    assert igmn <= 1.2 * svr
    assert igmn < 0.2 * np.abs(yt - y.mean()).mean()  # far from the no-skill error


@pytest.mark.parametrize("forgetting", [0.0, 0.02])
def test_a_20000_sample_stream_stays_finite_and_positive_definite(forgetting):
    rng = np.random.default_rng(1)
    X = rng.standard_normal((20000, 6))
    y = np.where(np.arange(20000) < 10000, 0.0, 3.0) + np.sin(X[:, 0]) + 0.1 * rng.standard_normal(20000)
    model = FastIGMNRegressor(delta=0.5, forgetting=forgetting)
    for start in range(0, 20000, 1000):  # in chunks, as a stream arrives
        model.partial_fit(X[start : start + 1000], y[start : start + 1000])
    assert np.isfinite(model.precisions_).all() and np.isfinite(model.log_dets_).all()
    assert np.linalg.eigvalsh(model.precisions_).min() > 0
    assert np.array_equal(model.precisions_, model.precisions_.transpose(0, 2, 1))
    sign, logdet = np.linalg.slogdet(model.precisions_)
    assert np.all(sign > 0) and np.allclose(-logdet, model.log_dets_, atol=1e-6)
    assert np.isfinite(model.predict(X[:100])).all()


DRIFT_N = 1000  # samples after the change within which the error falls back (measured: 2x at ~500)


def _drift_errors(forgetting):
    """Predict-then-learn over y = sin(x0) + 0.5 x1 (+2 from sample 4000 on), x in [-2, 2]^3;
    returns the 200-sample moving mean of the absolute error."""
    rng = np.random.default_rng(2)
    X = rng.uniform(-2, 2, (8000, 3))
    y = np.sin(X[:, 0]) + 0.5 * X[:, 1] + np.where(np.arange(8000) < 4000, 0.0, 2.0)
    y += 0.05 * rng.standard_normal(8000)
    model = FastIGMNRegressor(forgetting=forgetting).partial_fit(X[:1], y[:1])
    errors = []
    for i in range(1, 8000):
        errors.append(abs(model.predict(X[i : i + 1])[0] - y[i]))
        model.partial_fit(X[i : i + 1], y[i : i + 1])
    return np.convolve(errors, np.ones(200) / 200, "valid")  # index i: samples i+1 .. i+200


def test_adapts_to_a_change_half_way_with_local_forgetting():
    ma = _drift_errors(forgetting=0.02)
    before = ma[3000:3799].mean()
    assert ma[3999] > 5 * before  # the change is felt (the first 200 samples after it)
    assert ma[3999 + DRIFT_N] < 2 * before  # and learned within DRIFT_N samples


def test_without_forgetting_the_old_function_lingers():
    ma = _drift_errors(forgetting=0.0)
    assert ma[3999 + DRIFT_N] > 5 * ma[3000:3799].mean()


def test_predictive_std_grows_away_from_the_data():
    rng = np.random.default_rng(3)
    X = rng.uniform(-1, 1, (2000, 2))
    model = FastIGMNRegressor().fit(X, X[:, 0] + 0.1 * rng.standard_normal(2000))
    ray = np.linspace(0.0, 10.0, 11)[:, None] * np.ones((1, 2))
    mean, std = model.predict(ray, return_std=True)
    assert np.all(np.diff(std[1:]) > 0) and std[-1] > 1.1 * std[0]
    assert std[0] == pytest.approx(0.1, rel=0.2)  # the noise level inside the data
    assert mean[-1] == pytest.approx(10.0, abs=0.1)  # the linear trend extrapolates


def test_separate_clusters_get_their_own_components_and_weak_ones_are_pruned():
    rng = np.random.default_rng(4)
    X = np.concatenate([rng.normal(-5, 0.3, (500, 2)), rng.normal(5, 0.3, (500, 2))])
    y = np.concatenate([np.full(500, 10.0), np.full(500, 50.0)]) + rng.standard_normal(1000)
    order = rng.permutation(1000)
    model = FastIGMNRegressor().fit(X[order], y[order])
    assert 2 <= model.n_components_ <= 8
    assert np.all((model.v_ <= model.v_min) | (model.sp_ >= model.sp_min))
    pred = model.predict(np.array([[-5.0, -5.0], [5.0, 5.0]]))
    assert pred == pytest.approx([10.0, 50.0], abs=1.0)
