"""Learners by name: ``make("igmn", delta=1.0)``, ``names()``, ``is_incremental(name)``.

Incremental learners have ``partial_fit`` and follow predict-then-learn; batch learners
are fitted once on the learning part of a scenario.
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
class Learner:
    factory: Callable[..., Any]
    incremental: bool
    label: str  # as in the thesis' tables


def _adaptive_hoeffding(**params: Any) -> HoeffdingTreeRegressor:
    return HoeffdingTreeRegressor(adaptive=True, **params)


LEARNERS: dict[str, Learner] = {
    "igmn": Learner(FastIGMNRegressor, True, "IGMN"),
    "hoeffding": Learner(BinnedHoeffdingTreeRegressor, True, "Hoeffding"),
    "hoeffding-regressor": Learner(HoeffdingTreeRegressor, True, "HT regressor"),
    "hoeffding-adaptive": Learner(_adaptive_hoeffding, True, "HAT regressor"),
    "mean": Learner(RunningMeanRegressor, True, "Mean"),
    "svr": Learner(make_svr, False, "SVR"),
    "tree": Learner(make_tree, False, "Reg Tree"),
    "forest": Learner(make_forest, False, "Random forest"),
    "hgb": Learner(make_hgb, False, "Gradient boosting"),
}


def names() -> list[str]:
    return list(LEARNERS)


def _get(name: str) -> Learner:
    try:
        return LEARNERS[name]
    except KeyError:
        raise ValueError(f"unknown learner {name!r}; expected one of {', '.join(LEARNERS)}") from None


def make(name: str, **params: Any) -> Any:
    """A new, unfitted learner ``name`` with ``params``."""
    return _get(name).factory(**params)


def is_incremental(name: str) -> bool:
    return _get(name).incremental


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
