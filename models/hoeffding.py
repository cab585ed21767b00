"""Hoeffding trees (river) behind scikit-learn's interface.

- :class:`BinnedHoeffdingTreeRegressor` — the thesis' learner: a Hoeffding tree (VFDT)
  *classifier* over CoT classes, ``n_bins - 1`` even intervals between ``target_bounds`` plus
  one overflow class for anything above; it predicts the class's representative value.
- :class:`HoeffdingTreeRegressor` — river's Hoeffding tree regressor, or with
  ``adaptive=True`` its drift-adaptive variant (HoeffdingAdaptiveTreeRegressor).

river learns from one ``dict`` sample at a time; rows are passed as ``{i: x_i}``.
"""

from __future__ import annotations

import numpy as np
from river import tree
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_is_fitted

from models._validation import validated


class _RiverRegressor(RegressorMixin, BaseEstimator):
    """Streams (X, y) into a river model; subclasses make the model and map targets."""

    def _make_model(self):  # pragma: no cover - abstract
        raise NotImplementedError

    def _encode(self, y: float):
        return y

    def _decode(self, label) -> float:
        return float(label)

    def _start(self, y: np.ndarray) -> None:
        """First call of a stream: subclasses may look at its targets."""

    def fit(self, X, y):
        """Forget everything, then learn the samples in order."""
        for attr in [a for a in vars(self) if a.endswith("_") and not a.startswith("__")]:
            delattr(self, attr)
        return self.partial_fit(X, y)

    def partial_fit(self, X, y):
        """Learn the samples of (X, y) one by one, in order."""
        first = not hasattr(self, "model_")
        X, y = validated(self, X, y, reset=first)
        if first:
            self.model_ = self._make_model()
            self.y_sum_, self.n_samples_seen_ = 0.0, 0
            self._start(y)
        for row, target in zip(X.tolist(), y.tolist()):
            self.model_.learn_one(dict(enumerate(row)), self._encode(target))
        self.y_sum_ += float(y.sum())
        self.n_samples_seen_ += len(y)
        return self

    @property
    def n_leaves_(self) -> int:
        """Leaves of the tree learned so far (1: it has not split)."""
        check_is_fitted(self)
        return int(self.model_.n_leaves)

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = validated(self, X, reset=False)
        fallback = self.y_sum_ / self.n_samples_seen_
        out = np.empty(len(X))
        for k, row in enumerate(X.tolist()):
            label = self.model_.predict_one(dict(enumerate(row)))
            out[k] = fallback if label is None else self._decode(label)
        return out


class BinnedHoeffdingTreeRegressor(_RiverRegressor):
    """Hoeffding tree classifier over CoT bins (thesis section 4.2.2).

    Parameters
    ----------
    n_bins : number of classes: ``n_bins - 1`` even intervals from ``target_bounds[0]``
        to ``target_bounds[1]`` and one overflow class above (values below
        ``target_bounds[0]`` fall in the first class).
    target_bounds : (low, high) of the even intervals; None takes the range of the targets
        of the first ``fit``/``partial_fit`` call (a unit-wide range around a single value).
        The benchmark gives it the learning targets' range (``cotbench.plugins``' hook).
    grace_period, delta, tau, leaf_prediction : river's ``HoeffdingTreeClassifier``.

    A class predicts the centre of its interval; the overflow class predicts the mean of
    the targets it has seen (``high + width / 2`` before any).

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 40).reshape(-1, 1)  # CoT = 3 x + 1
    >>> model = BinnedHoeffdingTreeRegressor(n_bins=4, target_bounds=(1.0, 4.0))
    >>> model.partial_fit(X, 3.0 * X.ravel() + 1.0).predict([[0.1], [0.9]])
    array([1.5, 3.5])
    """

    def __init__(
        self,
        n_bins: int = 10,
        target_bounds: tuple[float, float] | None = None,
        grace_period: int = 200,
        delta: float = 1e-7,
        tau: float = 0.05,
        leaf_prediction: str = "nba",
    ) -> None:
        self.n_bins = n_bins
        self.target_bounds = target_bounds
        self.grace_period = grace_period
        self.delta = delta
        self.tau = tau
        self.leaf_prediction = leaf_prediction

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        # scikit-learn's 200-sample check is about one grace period: one leaf, one class
        tags.regressor_tags.poor_score = True
        return tags

    def _make_model(self):
        return tree.HoeffdingTreeClassifier(
            grace_period=self.grace_period, delta=self.delta, tau=self.tau, leaf_prediction=self.leaf_prediction
        )

    def _start(self, y: np.ndarray) -> None:
        if self.n_bins < 2:
            raise ValueError(f"n_bins must be >= 2, got {self.n_bins}")
        low, high = self.target_bounds if self.target_bounds is not None else (float(y.min()), float(y.max()))
        if not high > low:
            low, high = low - 0.5, low + 0.5
        self.edges_ = np.linspace(low, high, self.n_bins)
        width = self.edges_[1] - self.edges_[0]
        self.centres_ = np.append(self.edges_[:-1] + width / 2.0, high + width / 2.0)
        self.overflow_sum_, self.overflow_n_ = 0.0, 0

    def bin_of(self, y: np.ndarray | float) -> np.ndarray:
        """Class index of targets: 0 .. n_bins - 2 the even intervals, n_bins - 1 overflow."""
        check_is_fitted(self)
        return np.clip(np.searchsorted(self.edges_, y, side="right") - 1, 0, self.n_bins - 1)

    def _encode(self, y: float) -> int:
        k = int(self.bin_of(y))
        if k == self.n_bins - 1:
            self.overflow_sum_ += y
            self.overflow_n_ += 1
            self.centres_[-1] = self.overflow_sum_ / self.overflow_n_
        return k

    def _decode(self, label) -> float:
        return float(self.centres_[int(label)])


class HoeffdingTreeRegressor(_RiverRegressor):
    """river's Hoeffding tree regressor; ``adaptive=True`` for the drift-adaptive variant.

    Parameters
    ----------
    adaptive : use ``HoeffdingAdaptiveTreeRegressor`` (drift detection, alternate trees).
    grace_period, delta, tau, leaf_prediction : river's tree parameters.
    random_state : seed of the adaptive variant's bootstrap sampling.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 40).reshape(-1, 1)  # CoT = 3 x + 1
    >>> model = HoeffdingTreeRegressor(grace_period=10).partial_fit(X, 3.0 * X.ravel() + 1.0)
    >>> model.predict([[0.1], [0.9]]).round(3)
    array([1.346, 3.654])
    """

    def __init__(
        self,
        adaptive: bool = False,
        grace_period: int = 200,
        delta: float = 1e-7,
        tau: float = 0.05,
        leaf_prediction: str = "adaptive",
        random_state: int | None = None,
    ) -> None:
        self.adaptive = adaptive
        self.grace_period = grace_period
        self.delta = delta
        self.tau = tau
        self.leaf_prediction = leaf_prediction
        self.random_state = random_state

    def _make_model(self):
        common = dict(grace_period=self.grace_period, delta=self.delta, tau=self.tau,
                      leaf_prediction=self.leaf_prediction)
        if self.adaptive:
            seed = int(check_random_state(self.random_state).randint(np.iinfo(np.int32).max))
            return tree.HoeffdingAdaptiveTreeRegressor(**common, seed=seed)
        return tree.HoeffdingTreeRegressor(**common)
