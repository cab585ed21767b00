"""Batch learners from scikit-learn, each behind input (and, for SVR, target) scaling.

CoT is of order 10-100 while features are of order 1-100: SVR's epsilon and C are only
meaningful on standardised targets, so SVR learns them standardised.
"""

from __future__ import annotations

from sklearn.compose import TransformedTargetRegressor
from sklearn.ensemble import HistGradientBoostingRegressor, RandomForestRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVR
from sklearn.tree import DecisionTreeRegressor


SVR_CACHE_MB = 1000  # libsvm's kernel cache: 1 GB fits ~14k pairs 20 % faster than the 200 MB default, same model


def make_svr(C: float = 1.0, epsilon: float = 0.1, gamma: str | float = "scale") -> TransformedTargetRegressor:
    """RBF support vector regression on standardised inputs and targets.

    Parameters
    ----------
    C : regularisation (scikit-learn's ``SVR``), on standardised targets.
    epsilon : width of the loss' insensitive tube, in target standard deviations.
    gamma : RBF kernel coefficient, or ``"scale"`` (1 / (features x input variance)).

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 40).reshape(-1, 1)  # CoT = 3 x + 1
    >>> make_svr().fit(X, 3.0 * X.ravel() + 1.0).predict([[0.1], [0.9]]).round(3)
    array([1.277, 3.723])
    """
    return TransformedTargetRegressor(
        regressor=make_pipeline(StandardScaler(), SVR(kernel="rbf", C=C, epsilon=epsilon, gamma=gamma,
                                                      cache_size=SVR_CACHE_MB)),
        transformer=StandardScaler(),
    )


def make_tree(min_samples_leaf: int = 5, max_depth: int | None = None, random_state: int = 0) -> Pipeline:
    """CART regression tree.

    Parameters
    ----------
    min_samples_leaf : fewest training pairs in a leaf.
    max_depth : deepest split; None: grown until the leaves are that small.
    random_state : seed of the tie-breaking between equal splits.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 40).reshape(-1, 1)  # CoT = 3 x + 1
    >>> make_tree().fit(X, 3.0 * X.ravel() + 1.0).predict([[0.1], [0.9]]).round(3)
    array([1.154, 3.846])
    """
    return make_pipeline(
        StandardScaler(),
        DecisionTreeRegressor(min_samples_leaf=min_samples_leaf, max_depth=max_depth, random_state=random_state),
    )


def make_forest(n_estimators: int = 100, min_samples_leaf: int = 5, random_state: int = 0) -> Pipeline:
    """Random forest of regression trees.

    Parameters
    ----------
    n_estimators : trees.
    min_samples_leaf : fewest training pairs in a leaf.
    random_state : seed of the bootstrap samples and the features each split tries.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 40).reshape(-1, 1)  # CoT = 3 x + 1
    >>> make_forest().fit(X, 3.0 * X.ravel() + 1.0).predict([[0.1], [0.9]]).round(3)
    array([1.35 , 3.634])
    """
    return make_pipeline(
        StandardScaler(),
        RandomForestRegressor(n_estimators=n_estimators, min_samples_leaf=min_samples_leaf,
                              random_state=random_state, n_jobs=1),
    )


def make_hgb(max_iter: int = 200, learning_rate: float = 0.1, random_state: int = 0) -> Pipeline:
    """Histogram gradient boosting.

    Parameters
    ----------
    max_iter : boosting rounds.
    learning_rate : shrinkage of each round's tree.
    random_state : seed of the binning's subsample and of early stopping's split.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0.0, 1.0, 40).reshape(-1, 1)  # CoT = 3 x + 1
    >>> make_hgb().fit(X, 3.0 * X.ravel() + 1.0).predict([[0.1], [0.9]]).round(3)
    array([1.731, 3.269])
    """
    return make_pipeline(
        StandardScaler(),
        HistGradientBoostingRegressor(max_iter=max_iter, learning_rate=learning_rate, random_state=random_state),
    )
