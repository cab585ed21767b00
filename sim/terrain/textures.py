"""Procedural textures (no downloaded assets), seeded: RGB uint8 images.

PVC light and nearly uniform; turf green with blade streaks; fabric black with a weave;
wood with grain. Colours are the spec's base colour modulated by structured noise, so
colour and texture features have something real to see.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import gaussian_filter

SIZE_PX = 256


def _noise(rng: np.random.Generator, sigma_x: float, sigma_y: float) -> np.ndarray:
    """Zero-mean, unit-std Gaussian-blurred white noise, (SIZE_PX, SIZE_PX)."""
    field = gaussian_filter(rng.standard_normal((SIZE_PX, SIZE_PX)), (sigma_y, sigma_x), mode="wrap")  # tileable
    return (field - field.mean()) / (field.std() + 1e-9)


def _pvc(rng: np.random.Generator) -> np.ndarray:
    return 1.0 + 0.03 * _noise(rng, 6, 6) + 0.01 * _noise(rng, 1, 1)


def _turf(rng: np.random.Generator) -> np.ndarray:
    blades = _noise(rng, 0.7, 4.0)  # thin, mostly vertical streaks
    return 1.0 + 0.35 * np.tanh(blades) + 0.1 * _noise(rng, 10, 10)


def _fabric(rng: np.random.Generator) -> np.ndarray:
    y, x = np.mgrid[0:SIZE_PX, 0:SIZE_PX] * (2 * np.pi / 8.0)  # one thread per 4 px
    weave = np.sin(x) * np.sin(y)
    return 1.0 + 0.5 * weave + 0.3 * _noise(rng, 2, 2)


def _wood(rng: np.random.Generator) -> np.ndarray:
    y, x = np.mgrid[0:SIZE_PX, 0:SIZE_PX].astype(np.float32)
    warp = 6.0 * _noise(rng, 20, 40)
    grain = np.sin((x + warp) * (2 * np.pi / rng.uniform(10, 16)))
    return 1.0 + 0.18 * grain + 0.06 * _noise(rng, 0.8, 6)


_PATTERNS = {"pvc": _pvc, "turf": _turf, "fabric": _fabric, "wood": _wood}


def texture(kind: str, rgb: tuple[float, float, float], rng: np.random.Generator) -> np.ndarray:
    """A (SIZE_PX, SIZE_PX, 3) uint8 texture of ``kind`` around base colour ``rgb``."""
    shade = _PATTERNS[kind](rng)[..., None]
    return np.clip(np.asarray(rgb)[None, None] * shade * 255.0, 0, 255).astype(np.uint8)
