"""Learners by name: ``make("igmn", delta=1.0)``, ``names()``, ``label(name)``.

What a learner can do decides how it learns (``partial_fit``: incremental,
predict-then-learn; else batch, fitted once on the learning part of a scenario), never
its name (``cotbench.experiments.learners.is_incremental``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from sklearn.ensemble import RandomForestRegressor
from sklearn.tree import DecisionTreeRegressor

from models.baseline import RunningMeanRegressor
from models.batch import make_forest, make_hgb, make_svr, make_tree
from models.hoeffding import BinnedHoeffdingTreeRegressor, HoeffdingTreeRegressor
from models.igmn import FastIGMNRegressor


@dataclass(frozen=True)
class RegisteredLearner:
    factory: Callable[..., Any]
    label: str  # as in the thesis' tables


def _adaptive_hoeffding(**params: Any) -> HoeffdingTreeRegressor:
    return HoeffdingTreeRegressor(adaptive=True, **params)


LEARNERS: dict[str, RegisteredLearner] = {
    "igmn": RegisteredLearner(FastIGMNRegressor, "IGMN"),
    "hoeffding": RegisteredLearner(BinnedHoeffdingTreeRegressor, "Hoeffding"),
    "hoeffding-regressor": RegisteredLearner(HoeffdingTreeRegressor, "HT regressor"),
    "hoeffding-adaptive": RegisteredLearner(_adaptive_hoeffding, "HAT regressor"),
    "mean": RegisteredLearner(RunningMeanRegressor, "Mean"),
    "svr": RegisteredLearner(make_svr, "SVR"),
    "tree": RegisteredLearner(make_tree, "Reg Tree"),
    "forest": RegisteredLearner(make_forest, "Random forest"),
    "hgb": RegisteredLearner(make_hgb, "Gradient boosting"),
}


def names() -> list[str]:
    return list(LEARNERS)


def _get(name: str) -> RegisteredLearner:
    try:
        return LEARNERS[name]
    except KeyError:
        raise ValueError(f"unknown learner {name!r}; expected one of {', '.join(LEARNERS)}") from None


def make(name: str, **params: Any) -> Any:
    """A new, unfitted learner ``name`` with ``params``."""
    return _get(name).factory(**params)


def n_leaves(model: Any) -> float | None:
    """Leaves of a fitted tree learner (a forest: per tree, on average); None for a
    learner that is no tree. Shows when a tree stayed a stump."""
    if hasattr(model, "n_leaves_"):
        return float(model.n_leaves_)
    final = model.steps[-1][1] if hasattr(model, "steps") else model
    if isinstance(final, DecisionTreeRegressor):
        return float(final.get_n_leaves())
    if isinstance(final, RandomForestRegressor):
        return float(np.mean([t.get_n_leaves() for t in final.estimators_]))
    return None


def label(name: str) -> str:
    return _get(name).label
