"""Terrain descriptors by name, as in the thesis' tables: ``extract("Lab-M Ori", ctx, points)``.

A name is one feature or several separated by spaces (concatenated in order), resolved
once into a :class:`FeatureSet` (``feature_set``) where a run starts; the per-step path
takes that object and parses nothing. A part is a
built-in name or a plug-in spec (``package.module:attr``, an entry point of the group
``cotbench.features``: :mod:`cotbench.plugins`). Each feature declares its dimension and
what it needs: the point cloud, or also the step's image (walk scans only). Within one
step (one context and point set) each feature is computed once, however many names
share it (``Set`` is ``Shape Height Ori``).

The built-in features share the context's random stream, so they are one unit: the
thesis' stack. A plug-in feature gets a copy of the context with a random stream of its
own (``plugin_rngs``), so that no plug-in changes another feature's values.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from dataclasses import dataclass
from typing import Any

import numpy as np

from cotbench import plugins

from cotbench.perception.features import colour, geometric, image
from cotbench.perception.features.context import FeatureContext, GroundFrame


@dataclass(frozen=True)
class Feature:
    name: str
    dim: int
    needs_image: bool
    extract: Callable[[FeatureContext, np.ndarray], np.ndarray]


def _set_values(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    """``Set``: Shape, Height and Ori side by side."""
    return _values(_SET, ctx, centres, None)


FEATURES: dict[str, Feature] = {f.name: f for f in [
    Feature("RGB-S", 3, True, image.rgb_s),
    Feature("Lab-S", 3, True, image.lab_s),
    Feature("ab-S", 2, True, image.ab_s),
    Feature("Wave", 3, True, image.wave),
    Feature("RGB-P", 3, False, colour.rgb_p),
    Feature("Lab-P", 3, False, colour.lab_p),
    Feature("RGB-M", 3, False, colour.rgb_m),
    Feature("Lab-M", 3, False, colour.lab_m),
    Feature("Height", 4, False, geometric.height),
    Feature("Shape", 4, False, geometric.shape),
    Feature("Ori", 3, False, geometric.orientation),
    Feature("Set", 11, False, _set_values),
]}


@dataclass(frozen=True)
class FeatureSet:
    """A (combined) feature name resolved: its parts and the feature object of each.

    Parameters
    ----------
    name : the name as given (results, caches and tables use it).
    parts : the name's parts, in order.
    features : each part's feature (built-in, given from Python, or a plug-in).
    """

    name: str
    parts: tuple[str, ...]
    features: tuple[Any, ...]

    @property
    def dim(self) -> int:
        """Columns of the descriptor."""
        return sum(f.dim for f in self.features)

    @property
    def needs_image(self) -> bool:
        """Whether a part needs the step's image (walk scans only)."""
        return any(f.needs_image for f in self.features)

    @property
    def plugin_parts(self) -> tuple[str, ...]:
        """The parts that are not built in."""
        return tuple(p for p in self.parts if p not in FEATURES)


def feature_set(name: str | FeatureSet, given: dict[str, Any] | None = None) -> FeatureSet:
    """``name`` resolved once; an unknown part raises listing the known ones (a
    :class:`FeatureSet` passes through)."""
    if isinstance(name, FeatureSet):
        return name
    parts = plugins.split_combined(name)
    if not parts:
        raise ValueError(f"unknown feature {name!r}; expected names among {', '.join(FEATURES)} (combine with "
                         "spaces, e.g. 'Lab-M Ori')")
    return FeatureSet(name, tuple(parts), tuple(resolve(p, given) for p in parts))


def _check(feature: Any, spec: str) -> Any:
    """A plug-in feature's declarations, checked (one error naming the spec)."""
    ok = (isinstance(getattr(feature, "name", None), str) and isinstance(getattr(feature, "dim", None), int)
          and getattr(feature, "dim") > 0 and isinstance(getattr(feature, "needs_image", None), bool)
          and callable(getattr(feature, "extract", None)))
    if not ok:
        raise plugins.PluginError(f"feature {spec!r}: expected an object with name (str), dim (int > 0), "
                                  "needs_image (bool) and extract(context, centres) -> (n, dim)")
    return feature


def resolve(part: str, given: dict[str, Any] | None = None) -> Feature | Any:
    """The feature one part of a name stands for: built-in, given from Python, or a plug-in."""
    if part in FEATURES:
        return FEATURES[part]
    if given and part in given:
        return _check(given[part], part)
    return _plugin(part)


@cache
def _plugin(part: str) -> Any:
    """A plug-in spec resolved once per process (every step of a walk asks again)."""
    head, params = plugins.split_params(part)
    obj = plugins.locate(head, plugins.FEATURE_GROUP, FEATURES)
    if callable(obj) and not hasattr(obj, "extract"):  # a factory or class of features
        try:
            obj = obj(**params)
        except Exception as exc:  # noqa: BLE001  a plug-in's constructor can fail in any way
            raise plugins.PluginError(f"feature {part!r}: {head} fails with {params}: {type(exc).__name__}: "
                                      f"{exc}") from None
    elif params:
        raise plugins.PluginError(f"feature {part!r}: {head} is no factory; it takes no parameters")
    return _check(obj, part)


def is_builtin(name: str) -> bool:
    return not plugin_parts(name)


def plugin_parts(name: str) -> list[str]:
    """The parts of a name that are plug-ins (not built in)."""
    return [p for p in plugins.split_combined(name) if p not in FEATURES]


def identity(part: str, given: dict[str, Any] | None = None) -> str:
    """A plug-in feature's code identity (its module's source, version, parameters)."""
    return plugins.code_identity(resolve(part, given), plugins.split_params(part)[1] if part not in (given or {}) else {})


def _values(chosen: FeatureSet, ctx: FeatureContext, centres: np.ndarray,
            plugin_rngs: dict[str, np.random.Generator] | None) -> np.ndarray:
    """The features side by side, each computed once per context and point set."""
    out = []
    for part, f in zip(chosen.parts, chosen.features):
        key = ("feature", part, centres.tobytes())
        if key not in ctx.cache:
            ctx.cache[key] = f.extract(ctx, centres) if part in FEATURES else _plugin_values(
                part, f, ctx, centres, plugin_rngs)
        out.append(ctx.cache[key])
    return np.hstack(out)


def _plugin_values(part: str, f: Any, ctx: FeatureContext, centres: np.ndarray,
                   plugin_rngs: dict[str, np.random.Generator] | None) -> np.ndarray:
    """A plug-in's values on a read-only copy of the context with its own random stream,
    checked."""
    own = ctx.read_only((plugin_rngs if plugin_rngs is not None else {}).setdefault(part, plugins.stream(0, part)))
    try:
        values = np.asarray(f.extract(own, _read_only_copy(centres)), dtype=float)
    except Exception as exc:  # noqa: BLE001  a plug-in can fail in any way
        raise plugins.PluginError(f"feature {part!r}: extract fails: {type(exc).__name__}: {exc}") from None
    if values.shape != (len(centres), f.dim):
        raise plugins.PluginError(f"feature {part!r}: extract gave shape {values.shape} for {len(centres)} points; "
                                  f"expected ({len(centres)}, {f.dim}) (its dim)")
    if not np.isfinite(values).all():
        raise plugins.PluginError(f"feature {part!r}: extract gave non-finite values (NaN or inf) for "
                                  f"{int((~np.isfinite(values)).any(axis=1).sum())} of {len(centres)} points")
    return values


def _read_only_copy(array: np.ndarray) -> np.ndarray:
    out = np.array(array)
    out.setflags(write=False)
    return out


PROBE_POINTS, PROBE_CENTRES = 2000, 5  # a synthetic patch every plug-in is tried on before any work


def probe(name: str | FeatureSet, given: dict[str, Any] | None = None) -> None:
    """Resolve ``name`` and, for a plug-in, try it on a synthetic patch of ground (a seeded
    random cloud, and an image where it needs one): its output is checked as in a run."""
    chosen = feature_set(name, given)
    if not chosen.plugin_parts:
        return
    rng = np.random.default_rng(0)
    points = np.column_stack([rng.uniform(0, 0.5, (PROBE_POINTS, 2)), rng.normal(0, 0.005, PROBE_POINTS)])
    centres = points[:PROBE_CENTRES]
    ctx = FeatureContext(points, rng.uniform(0, 1, (PROBE_POINTS, 3)), rng, ground=None,
                         image=rng.integers(0, 256, (48, 64, 3), dtype=np.uint8),
                         pixels=rng.uniform(8, 40, (PROBE_CENTRES, 2)), centre_colours=rng.uniform(0, 1, (PROBE_CENTRES, 3)))
    extract(chosen, ctx, centres, plugin_rngs={})


def extract(chosen: FeatureSet | str, ctx: FeatureContext, centres: np.ndarray, given: dict[str, Any] | None = None,
            plugin_rngs: dict[str, np.random.Generator] | None = None) -> np.ndarray:
    """(k, ``chosen.dim``) descriptors of the points ``centres`` (k, 3); always finite (a
    built-in's NaN is 0; a plug-in's is an error). A name is resolved here: a run resolves
    it once (:func:`feature_set`) and passes the set."""
    chosen = feature_set(chosen, given)
    if chosen.needs_image and (ctx.image is None or ctx.pixels is None):
        raise ValueError(f"feature {chosen.name!r} needs the walk scan's image, and this data has none")
    out = _values(chosen, ctx, np.asarray(centres, float), plugin_rngs)
    return np.nan_to_num(out, nan=0.0, posinf=0.0, neginf=0.0)


_SET = feature_set("Shape Height Ori")  # what ``Set`` stands for

__all__ = ["FEATURES", "Feature", "FeatureContext", "FeatureSet", "GroundFrame", "feature_set", "resolve",
           "is_builtin", "plugin_parts", "identity", "extract"]
