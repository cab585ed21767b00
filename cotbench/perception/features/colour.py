"""Point-cloud colour features: a sampled point's RGB / Lab (``-P``) and the means over
the 0.2 m sphere around it (``-M``). RGB in 0-1; Lab is OpenCV's CIE L*a*b* of the
float RGB (L 0-100, a and b about -127..127), converted per point before averaging."""

from __future__ import annotations

import cv2
import numpy as np

from cotbench.perception.features.context import FeatureContext

MEAN_RADIUS_M = 0.2


def to_lab(rgb: np.ndarray) -> np.ndarray:
    """(n, 3) RGB 0-1 -> (n, 3) Lab (OpenCV, D65)."""
    rgb = np.asarray(rgb, np.float32).reshape(-1, 1, 3)
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab).reshape(-1, 3).astype(np.float64)


def _nearest_colour(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    """The sampled points' own colours when known, else those of their nearest points."""
    if ctx.centre_colours is not None:
        return np.asarray(ctx.centre_colours, np.float64)
    _, idx = ctx.tree.query(centres)
    return ctx.colours[idx].astype(np.float64)


def rgb_p(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return _nearest_colour(ctx, centres)


def lab_p(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return to_lab(_nearest_colour(ctx, centres))


def _means(ctx: FeatureContext, centres: np.ndarray, lab: bool) -> np.ndarray:
    own = _nearest_colour(ctx, centres)
    if lab:
        if "lab" not in ctx.cache:
            ctx.cache["lab"] = to_lab(ctx.colours)
        table, own = ctx.cache["lab"], to_lab(own)
    else:
        table = ctx.colours
    out = np.empty((len(centres), 3))
    for k, idx in enumerate(ctx.neighbourhoods(centres, MEAN_RADIUS_M)):
        out[k] = table[idx].mean(axis=0) if len(idx) else own[k]  # fallback: the point's own
    return out


def rgb_m(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return _means(ctx, centres, lab=False)


def lab_m(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return _means(ctx, centres, lab=True)
