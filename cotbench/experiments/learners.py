"""A learner as the benchmark uses it: resolved from a spec or an object, made by what it can do.

See :mod:`cotbench.plugins` for the specs and the contract.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from sklearn.base import clone

from cotbench import plugins
from models import registry


@dataclass(frozen=True)
class Learner:
    """A resolved learner: its canonical spec, what makes it, and its code identity."""

    spec: str
    make: Any  # a class or factory taking the parameters, or a template estimator (cloned)
    params: dict[str, Any] = field(default_factory=dict)
    identity: str = ""

    def new(self, y_learn: np.ndarray, seed: int = 0) -> Any:
        """An unfitted model: seeded (``random_state``) and given the learning targets'
        range (``target_bounds``) where its constructor (or, behind a ``**kwargs``
        factory, the model's ``get_params``) takes them; the spec's parameters win."""
        hooks = {plugins.TARGET_BOUNDS: lambda: plugins.target_bounds(y_learn), "random_state": lambda: seed}

        def wanted(names: set[str]) -> dict[str, Any]:
            return {k: make() for k, make in hooks.items() if k in names and k not in self.params}

        early = wanted(plugins.accepted_params(self.make))
        params = {**self.params, **early}
        try:
            if not (inspect.isclass(self.make) or inspect.isfunction(self.make)):  # a template estimator
                model = clone(self.make).set_params(**params) if params else clone(self.make)
            else:
                model = self.make(**params)
            late = {k: v for k, v in wanted(set(model.get_params()) if hasattr(model, "get_params") else set()).items()
                    if k not in early}
            return model.set_params(**late) if late else model
        except Exception as exc:  # noqa: BLE001  a plug-in's constructor can fail in any way
            raise plugins.PluginError(f"learner {self.spec!r}: cannot be made with {params}: "
                                      f"{type(exc).__name__}: {exc}") from None


def resolve(learner: str | Any) -> Learner:
    """The learner a spec (or a given estimator) stands for; its interface is checked."""
    if not isinstance(learner, str):
        spec = f"{type(learner).__module__}:{type(learner).__qualname__}"
        return _checked(Learner(spec, learner, {}, plugins.code_identity(learner)))
    head, params = plugins.split_params(learner)
    make = plugins.locate(head, plugins.LEARNER_GROUP, {n: registry.LEARNERS[n].factory for n in registry.names()})
    return _checked(Learner(plugins.spec_text(head, params), make, params, plugins.code_identity(make, params)))


PROBE_PAIRS = 8  # a learner is tried on this many synthetic pairs before any work


def _checked(learner: Learner) -> Learner:
    """``learner`` if it is made, fits and predicts one value per row on a small probe."""
    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(PROBE_PAIRS, 3)), 50.0 + 10.0 * rng.normal(size=PROBE_PAIRS)
    model = learner.new(y)
    missing = [m for m in ("fit", "predict") if not callable(getattr(model, m, None))]
    if missing:
        raise plugins.PluginError(f"learner {learner.spec!r}: {type(model).__name__} has no {' or '.join(missing)} "
                                  "(a learner is a scikit-learn-style regressor: fit, predict, optionally partial_fit)")
    try:
        model.partial_fit(X, y) if is_incremental(model) else model.fit(X, y)
    except Exception as exc:  # noqa: BLE001
        raise plugins.PluginError(f"learner {learner.spec!r}: fit fails on {PROBE_PAIRS} probe pairs: "
                                  f"{type(exc).__name__}: {exc}") from None
    predictions(learner, model, X)
    return learner


def is_incremental(model: Any) -> bool:
    """Predict-then-learn, pair by pair, if the model can learn one pair at a time."""
    return callable(getattr(model, "partial_fit", None))


def predictions(learner: Learner, model: Any, X: np.ndarray) -> np.ndarray:
    """``model.predict(X)`` as a finite real vector of len(X), or one error naming the
    learner (a NaN, infinite or complex prediction is no score: it is refused, not dropped)."""
    try:
        out = np.asarray(model.predict(X))
    except Exception as exc:  # noqa: BLE001
        raise plugins.PluginError(f"learner {learner.spec!r}: predict fails: {type(exc).__name__}: {exc}") from None
    if out.shape not in ((len(X),), (len(X), 1)):
        raise plugins.PluginError(f"learner {learner.spec!r}: predict gave shape {out.shape} for {len(X)} rows; "
                                  f"expected ({len(X)},)")
    if np.iscomplexobj(out) or not (np.issubdtype(out.dtype, np.number) or out.dtype == bool):
        raise plugins.PluginError(f"learner {learner.spec!r}: predict gave {out.dtype} values; expected real numbers")
    out = out.astype(float).reshape(len(X))
    if not np.isfinite(out).all():
        raise plugins.PluginError(f"learner {learner.spec!r}: predict gave NaN or infinite values for "
                                  f"{int((~np.isfinite(out)).sum())} of {len(X)} rows")
    return out


def label(spec: str) -> str:
    """How tables name a learner: a built-in's label as in the thesis, an import path's
    attribute, an entry point's name; with its parameters."""
    head, params = plugins.split_params(spec)
    name = registry.LEARNERS[head].label if head in registry.LEARNERS else head.rpartition(":")[2]
    return plugins.spec_text(name, params)
