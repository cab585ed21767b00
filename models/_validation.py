"""Input validation with a fast path for streams.

Predict-then-learn calls ``predict`` and ``partial_fit`` once per sample; scikit-learn's
``validate_data`` costs about 0.1 ms per call, more than a Fast-IGMN update. Inputs that
are already what ``validate_data`` would return (2-D float64 arrays of the fitted width,
finite; 1-D float64 finite targets of matching length) skip it; everything else, the
first call included, goes through ``validate_data`` unchanged.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import validate_data


def _ready(a, ndim: int) -> bool:
    return type(a) is np.ndarray and a.dtype == np.float64 and a.ndim == ndim and a.size > 0 and np.isfinite(a).all()


_NO_Y = "no_validation"  # scikit-learn's marker for "X only"


def validated(estimator, X, y=_NO_Y, *, reset: bool):
    """``validate_data(estimator, X[, y], reset=reset, dtype=float64)``, fast when possible."""
    fast = not reset and _ready(X, 2) and X.shape[1] == estimator.n_features_in_
    if isinstance(y, str) and y == _NO_Y:
        return X if fast else validate_data(estimator, X, reset=reset, dtype=np.float64)
    if fast and _ready(y, 1) and len(y) == len(X):
        return X, y
    return validate_data(estimator, X, y, reset=reset, y_numeric=True, dtype=np.float64)
