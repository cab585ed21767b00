"""The "no skill" baseline: predict the running mean of the targets seen."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from models._validation import validated


class RunningMeanRegressor(RegressorMixin, BaseEstimator):
    """Predicts the mean of every target learned so far, whatever the input.

    Attributes
    ----------
    mean_ : running mean of the targets.  n_samples_seen_ : number of targets.

    Examples
    --------
    >>> RunningMeanRegressor().partial_fit([[0.0], [1.0]], [2.0, 4.0]).predict([[5.0]])
    array([3.])
    """

    def fit(self, X, y) -> RunningMeanRegressor:
        for attr in ("mean_", "n_samples_seen_"):
            self.__dict__.pop(attr, None)
        return self.partial_fit(X, y)

    def partial_fit(self, X, y) -> RunningMeanRegressor:
        first = not hasattr(self, "mean_")
        X, y = validated(self, X, y, reset=first)
        n0 = 0 if first else self.n_samples_seen_
        total = (0.0 if first else self.mean_ * n0) + float(y.sum())
        self.n_samples_seen_ = n0 + len(y)
        self.mean_ = total / self.n_samples_seen_
        return self

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.regressor_tags.poor_score = True  # it is the no-skill reference
        return tags

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = validated(self, X, reset=False)
        return np.full(len(X), self.mean_)
