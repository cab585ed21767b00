"""Point-cloud colour features: a sampled point's RGB / Lab (``-P``) and the means over
the 0.2 m sphere around it (``-M``). RGB in 0-1; Lab is OpenCV's CIE L*a*b* of the
float RGB (L 0-100, a and b about -127..127), converted per point before averaging."""

from __future__ import annotations

import cv2
import numba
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
    key = ("ball, flat", MEAN_RADIUS_M, centres.tobytes())  # RGB-M's and Lab-M's: joined once a step
    if key not in ctx.cache:
        neighbourhoods = ctx.neighbourhoods(centres, MEAN_RADIUS_M)
        sizes = np.fromiter(map(len, neighbourhoods), np.int64, len(neighbourhoods))
        ctx.cache[key] = (np.concatenate(neighbourhoods) if neighbourhoods else np.empty(0, np.int64),
                          np.concatenate([[0], np.cumsum(sizes)]))
    return _neighbourhood_means(table, *ctx.cache[key], own, np.zeros(1, table.dtype))


@numba.njit(cache=True)
def _neighbourhood_means(table, members, starts, own, zero):
    """The mean row of ``table`` over each neighbourhood (``members[starts[k]:starts[k + 1]]``),
    as numpy's ``table[idx].mean(axis=0)`` gives it: the rows added in order in the table's
    type (``zero``'s), then divided by the count in float64; an empty neighbourhood gives
    ``own[k]`` (the point's own colour)."""
    out = np.empty((len(starts) - 1, 3))
    for k in range(len(starts) - 1):
        first, last = starts[k], starts[k + 1]
        if first == last:
            out[k] = own[k]
            continue
        s0, s1, s2 = zero[0], zero[0], zero[0]
        for j in range(first, last):
            row = members[j]
            s0 += table[row, 0]
            s1 += table[row, 1]
            s2 += table[row, 2]
        n = float(last - first)
        out[k, 0] = zero.dtype.type(float(s0) / n)
        out[k, 1] = zero.dtype.type(float(s1) / n)
        out[k, 2] = zero.dtype.type(float(s2) / n)
    return out


def rgb_m(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return _means(ctx, centres, lab=False)


def lab_m(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return _means(ctx, centres, lab=True)
