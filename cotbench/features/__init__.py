"""Terrain descriptors by name, as in the thesis' tables: ``extract("Lab-M Ori", ctx, points)``.

A name is one feature or several separated by spaces (concatenated in order). Each
feature declares its dimension and what it needs: the point cloud, or also the step's
image (walk scans only). Within one step (one context and point set) each feature is
computed once, however many names share it (``Set`` is ``Shape Height Ori``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from cotbench.features import colour, geometric, image
from cotbench.features.context import FeatureContext, GroundFrame


@dataclass(frozen=True)
class Feature:
    name: str
    dim: int
    needs_image: bool
    extract: Callable[[FeatureContext, np.ndarray], np.ndarray]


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
    Feature("Set", 11, False, lambda ctx, centres: _values(parse("Shape Height Ori"), ctx, centres)),
]}


def parse(name: str) -> list[Feature]:
    """The features of a (combined) name; an unknown part raises listing the known ones."""
    parts = name.split()
    unknown = [p for p in parts if p not in FEATURES]
    if unknown or not parts:
        raise ValueError(f"unknown feature {(unknown or [name])[0]!r}; expected names among "
                         f"{', '.join(FEATURES)} (combine with spaces, e.g. 'Lab-M Ori')")
    return [FEATURES[p] for p in parts]


def dimension(name: str) -> int:
    return sum(f.dim for f in parse(name))


def needs_image(name: str) -> bool:
    return any(f.needs_image for f in parse(name))


def _values(features: list[Feature], ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    """The features side by side, each computed once per context and point set."""
    out = []
    for f in features:
        key = ("feature", f.name, centres.tobytes())
        if key not in ctx.cache:
            ctx.cache[key] = f.extract(ctx, centres)
        out.append(ctx.cache[key])
    return np.hstack(out)


def extract(name: str, ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    """(k, dimension(name)) descriptors of the points ``centres`` (k, 3); always finite."""
    features = parse(name)
    if any(f.needs_image for f in features) and (ctx.image is None or ctx.pixels is None):
        raise ValueError(f"feature {name!r} needs the walk scan's image, and this data has none")
    out = _values(features, ctx, np.asarray(centres, float))
    return np.nan_to_num(out, nan=0.0, posinf=0.0, neginf=0.0)


__all__ = ["FEATURES", "Feature", "FeatureContext", "GroundFrame", "parse", "dimension", "needs_image", "extract"]
