"""A learner: k-nearest-neighbours regression on standardised descriptors (a batch learner:
no ``partial_fit``, so the benchmark fits it once on the learning part)."""

from __future__ import annotations

from sklearn.neighbors import KNeighborsRegressor
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler


def KNeighbours(n_neighbors: int = 7, weights: str = "distance") -> Pipeline:  # noqa: N802  a learner's name
    """The CoT of the ``n_neighbors`` nearest learned descriptors, ``weights`` as in scikit-learn."""
    return make_pipeline(StandardScaler(), KNeighborsRegressor(n_neighbors=n_neighbors, weights=weights))
