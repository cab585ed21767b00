import numpy as np
import pytest

from models import registry


def test_every_learner_learns_a_line():
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (600, 3))
    y = 20.0 + 30.0 * X[:, 0]
    for name in registry.names():
        model = registry.make(name)
        if hasattr(model, "partial_fit"):
            model.partial_fit(X[:300], y[:300]).partial_fit(X[300:], y[300:])
        else:
            model.fit(X, y)
        pred = model.predict(X)
        assert pred.shape == (600,) and np.isfinite(pred).all(), name
        assert np.abs(pred - y).mean() <= np.abs(y - y.mean()).mean() + 1e-9, name


def test_parameters_pass_through():
    assert registry.make("igmn", delta=0.7).delta == 0.7
    assert hasattr(registry.make("igmn"), "partial_fit") and not hasattr(registry.make("svr"), "partial_fit")
    assert registry.label("tree") == "Reg Tree"


def test_unknown_name_lists_the_known_ones():
    with pytest.raises(ValueError, match="igmn.*svr"):
        registry.make("perceptron")
