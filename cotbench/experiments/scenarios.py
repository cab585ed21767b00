"""The thesis' experiment setups (section 5.2) and the predict-then-learn protocol.

A scenario is a learning part and an inference part, each a sequence of walks (in the
track's terrain order) with the view their descriptors come from:

- ``walk-to-walk``: learn from the first walk of every terrain (its own scan), infer on
  the second walk (its own scan).
- ``flight-to-flight``: the same walks, descriptors from the aerial scans seen along them.
- ``walk-to-flight``: learn from the first walks' scans, infer from the aerial scans
  along the second walks.
- ``exploration-walk`` / ``exploration-flight``: learn on flat, grass, black, blocks;
  infer on grass_rough, black_rough and flat (a second flat walk where there is one),
  from walk or aerial scans.

The terrains are the thesis' six tracks, in that order, then any other terrain name the
dataset's episodes carry (a robot's recordings: ``import-rosbag --terrain``, or
``unknown``): walk-to-walk, walk-to-flight and flight-to-flight take every terrain that
has walks; the exploration scenarios need the named thesis terrains.

A scenario never learns and infers on the same walk: where the dataset has one walk of a
terrain that both parts need, it is refused, or run with ``in_sample=True`` (and marked
so in its results).

Incremental learners predict every pair before learning it, over the whole stream
(learning part, then inference part); batch learners fit on the learning part and
predict the inference part. Errors are reported on the inference part for every learner.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from cotbench.data.dataset import DatasetError, episode_names
from cotbench.data.episode import Episode
from cotbench import plugins
from cotbench.experiments import learners
from cotbench.experiments.learners import Learner
from sim.terrain import TERRAIN_TYPES

EXPLORATION_LEARN = ("flat", "grass", "black", "blocks")
EXPLORATION_INFER = ("grass_rough", "black_rough", "flat")


@dataclass(frozen=True)
class Part:
    walk: str  # walk episode: trajectory, CoT and (view "walk") the descriptors
    aerial: str | None  # aerial episode whose cloud gives the descriptors, or None
    terrain: str


@dataclass(frozen=True)
class Plan:
    scenario: str
    learn: tuple[Part, ...]
    infer: tuple[Part, ...]
    in_sample: bool = False  # some walk is in both parts (only when asked for)

    @property
    def uses_images(self) -> bool:
        return all(p.aerial is None for p in self.learn + self.infer)


SCENARIOS = ("walk-to-flight", "walk-to-walk", "flight-to-flight", "exploration-walk", "exploration-flight")


def _episodes(root: Path) -> dict[str, list[str]]:
    """The dataset's episodes by ``kind:terrain`` (from each one's meta, not its folder's
    name), in the order ``dataset.json`` lists them."""
    out: dict[str, list[str]] = {}
    for name in episode_names(root):
        if not (root / name / "meta.json").is_file():
            raise DatasetError(f"{root / name}: incomplete episode (re-run cotbench generate)")
        episode = Episode.open(root / name)
        out.setdefault(f"{episode.kind}:{episode.terrain}", []).append(name)
    return out


def plan(root: str | Path, scenario: str, in_sample: bool = False) -> Plan:
    """The parts of ``scenario`` on the dataset at ``root``; a clear error when the data
    the scenario needs is not there, or when learning and inference would share a walk
    (unless ``in_sample``)."""
    if scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; expected one of {', '.join(SCENARIOS)}")
    root = Path(root)
    eps = _episodes(root)
    named = [key.split(":", 1)[1] for key in eps]  # the thesis' tracks in their order, then any other terrain
    terrains = [*TERRAIN_TYPES, *(t for t in dict.fromkeys(named) if t not in TERRAIN_TYPES)]
    walks = {t: eps.get(f"walk:{t}", []) for t in terrains}
    aerials = {t: eps.get(f"aerial:{t}", []) for t in terrains}
    flight_learn = scenario in ("flight-to-flight", "exploration-flight")
    flight_infer = scenario in ("walk-to-flight", "flight-to-flight", "exploration-flight")

    def part(terrain: str, k: int, aerial: bool) -> Part:
        if not walks[terrain]:
            raise DatasetError(f"{root}: scenario {scenario} needs a walk over {terrain}; the dataset has none")
        if aerial and not aerials[terrain]:
            raise DatasetError(f"{root}: scenario {scenario} needs an aerial scan of {terrain}; the dataset has none")
        walk = walks[terrain][min(k, len(walks[terrain]) - 1)]
        return Part(str(root / walk), str(root / aerials[terrain][0]) if aerial else None, terrain)

    if scenario.startswith("exploration"):
        learn_t, infer_t = EXPLORATION_LEARN, EXPLORATION_INFER
        learn = tuple(part(t, 0, flight_learn) for t in learn_t)
        infer = tuple(part(t, 1, flight_infer) for t in infer_t)
    else:
        present = [t for t in terrains if walks[t]]
        if not present:
            raise DatasetError(f"{root}: scenario {scenario} needs walks; the dataset has none")
        learn = tuple(part(t, 0, flight_learn) for t in present)
        infer = tuple(part(t, 1, flight_infer) for t in present)
    shared = sorted({p.terrain for p in infer} & {p.terrain for p in learn if p.walk in {q.walk for q in infer}})
    if shared and not in_sample:
        raise DatasetError(f"{root}: scenario {scenario} would learn and infer on the same walk over "
                           f"{', '.join(shared)} (one walk each; it needs two: repeats = 2 in the recipe), "
                           "or pass --in-sample to run it in-sample")
    return Plan(scenario, learn, infer, in_sample=bool(shared))


def new_learner(learner: str | Learner, y_learn: np.ndarray, seed: int = 0) -> Any:
    """An unfitted learner as the benchmark makes it (:meth:`cotbench.experiments.learners.Learner.new`):
    seeded with ``seed``, given the range of ``y_learn`` (the learning targets) where it
    takes them."""
    return (learner if isinstance(learner, Learner) else learners.resolve(learner)).new(y_learn, seed)


def run_protocol(learner: str | Learner, X: np.ndarray, y: np.ndarray, learn: np.ndarray, seed: int = 0
                 ) -> tuple[np.ndarray, object]:
    """Predictions for every pair, and the learned model; ``learn`` marks the learning
    pairs, which come first (a scenario's stream: its learning part, then its inference
    part). Incremental learners (with ``partial_fit``): predict then learn, pair by pair
    (the first pair has no prediction: NaN). Batch learners: fit on the learning pairs,
    predict the learning part (in-sample) and the inference part."""
    learn = np.asarray(learn, bool)
    n = int(learn.sum())
    if learn[n:].any():
        raise ValueError("run_protocol: the learning pairs must come first (the stream's learning part, then "
                         "its inference part)")
    return run_protocols(learner, X[:n], y[:n], [(X[n:], y[n:])], seed)[0]


def run_protocols(learner: str | Learner, X_learn: np.ndarray, y_learn: np.ndarray,
                  inferences: list[tuple[np.ndarray, np.ndarray]], seed: int = 0) -> list[tuple[np.ndarray, object]]:
    """:func:`run_protocol` for streams that share their learning part (``X_learn``,
    ``y_learn``) and go on with inference parts of their own (``inferences``: (X, y) each),
    the learning done once: each stream's predictions and model are those
    :func:`run_protocol` gives it alone. An incremental learner goes on from a copy of its
    state at the end of the learning part; a batch learner predicts each part apart
    (scikit-learn's subset invariance: a row's prediction does not depend on the others)."""
    learner = learner if isinstance(learner, Learner) else learners.resolve(learner)
    model = learner.new(y_learn, seed)
    if learners.is_incremental(model):
        learned = _predict_then_learn(learner, model, X_learn, y_learn, first=True)
        out = []
        for i, (X, y) in enumerate(inferences):
            own = model if i == len(inferences) - 1 else copy.deepcopy(model)
            out.append((np.concatenate([learned, _predict_then_learn(learner, own, X, y, first=not len(y_learn))]),
                        own))
        return out
    if len(y_learn) < 2:
        raise ValueError(f"{learner.spec} needs at least 2 learning pairs, got {len(y_learn)}")
    _learning(learner, "fit", model.fit, X_learn, y_learn)
    learned = learners.predictions(learner, model, X_learn)
    return [(np.concatenate([learned, learners.predictions(learner, model, X) if len(X) else np.empty(0)]), model)
            for X, _ in inferences]


def _predict_then_learn(learner: Learner, model: Any, X: np.ndarray, y: np.ndarray, first: bool) -> np.ndarray:
    """An incremental learner's predictions of each pair before it learns it (NaN for the
    stream's first pair, when ``first``)."""
    pred = np.full(len(y), np.nan)
    for i in range(len(y)):
        if i > 0 or not first:
            pred[i] = learners.predictions(learner, model, X[i : i + 1])[0]
        _learning(learner, "partial_fit", model.partial_fit, X[i : i + 1], y[i : i + 1])
    return pred


def _learning(learner: Learner, what: str, learn: Any, X: np.ndarray, y: np.ndarray) -> None:
    """A learner's ``fit`` or ``partial_fit``; its failure is one error naming it."""
    try:
        learn(X, y)
    except Exception as exc:  # noqa: BLE001  a plug-in's learning can fail in any way
        raise plugins.PluginError(f"learner {learner.spec!r}: {what} fails: {type(exc).__name__}: {exc}") from None
