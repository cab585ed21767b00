"""Image features of walk scans, at the pixel where a sampled point falls in the step's
image (they need the image, so aerial scans have none).

- ``RGB-S`` (3, 0-1), ``Lab-S`` (3, OpenCV Lab), ``ab-S`` (2): channel means of the
  pixel's SLIC segment; SLIC (scikit-image's, compiled: :mod:`.superpixels`) segments the
  image in (OpenCV's) Lab, SLIC_SEGMENTS per image.
- ``Wave`` (3): Daubechies-2 level-1 DWT of the grey image (PyWavelets); the energy
  (mean squared coefficient) of the horizontal, vertical and diagonal detail responses
  over the WAVE_WINDOW_PX x WAVE_WINDOW_PX neighbourhood of the raw image, from integral
  images (cumulative sums). Grey levels are 0-1.
"""

from __future__ import annotations

import numpy as np
import pywt

from cotbench.perception.features.colour import to_lab
from cotbench.perception.features.context import FeatureContext
from cotbench.perception.features.superpixels import slic

SLIC_SEGMENTS = 200
SLIC_COMPACTNESS = 10.0
WAVE_WINDOW_PX = 72


def _pixel_index(ctx: FeatureContext) -> tuple[np.ndarray, np.ndarray]:
    h, w = ctx.image.shape[:2]
    u = np.clip(np.round(ctx.pixels[:, 0]).astype(int), 0, w - 1)
    v = np.clip(np.round(ctx.pixels[:, 1]).astype(int), 0, h - 1)
    return u, v


def _segment_means(ctx: FeatureContext) -> tuple[np.ndarray, np.ndarray]:
    """SLIC labels (H, W) and each segment's mean RGB (n_segments, 3), cached per image."""
    if "slic" not in ctx.cache:
        rgb = ctx.image.astype(np.float32) / 255.0
        lab = to_lab(rgb.reshape(-1, 3)).reshape(rgb.shape)
        labels = slic(lab, SLIC_SEGMENTS, SLIC_COMPACTNESS)
        counts = np.bincount(labels.ravel())
        means = np.stack([np.bincount(labels.ravel(), rgb[..., c].ravel()) for c in range(3)], axis=1)
        ctx.cache["slic"] = (labels, means / np.maximum(counts, 1)[:, None])
    return ctx.cache["slic"]


def _segment_colour(ctx: FeatureContext) -> np.ndarray:
    labels, means = _segment_means(ctx)
    u, v = _pixel_index(ctx)
    return means[labels[v, u]]


def rgb_s(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return _segment_colour(ctx)


def lab_s(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return to_lab(_segment_colour(ctx))


def ab_s(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return to_lab(_segment_colour(ctx))[:, 1:]


def wavelet_energy_maps(grey: np.ndarray) -> list[np.ndarray]:
    """Integral images (h+1, w+1) of the squared H, V, D level-1 db2 coefficients."""
    _, details = pywt.dwt2(grey, "db2")
    maps = []
    for c in details:
        integral = np.zeros((c.shape[0] + 1, c.shape[1] + 1))
        integral[1:, 1:] = np.cumsum(np.cumsum(c**2, axis=0), axis=1)
        maps.append(integral)
    return maps


def wave(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    if "wave" not in ctx.cache:
        grey = ctx.image.astype(np.float64).mean(axis=2) / 255.0
        ctx.cache["wave"] = wavelet_energy_maps(grey)
    u, v = _pixel_index(ctx)
    half = WAVE_WINDOW_PX // 4  # coefficients are at half resolution: 72 px -> 36 coefficients
    out = np.empty((len(u), 3))
    for c, integral in enumerate(ctx.cache["wave"]):
        h, w = integral.shape[0] - 1, integral.shape[1] - 1
        r0, r1 = np.clip(v // 2 - half, 0, h), np.clip(v // 2 + half, 0, h)
        c0, c1 = np.clip(u // 2 - half, 0, w), np.clip(u // 2 + half, 0, w)
        area = np.maximum((r1 - r0) * (c1 - c0), 1)
        out[:, c] = (integral[r1, c1] - integral[r0, c1] - integral[r1, c0] + integral[r0, c0]) / area
    return out
