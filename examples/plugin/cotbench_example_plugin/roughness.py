"""A feature: the ground's roughness around a point at two scales (not among the thesis'
features): the RMS distance of the neighbours from their least-squares plane within
2 cm and within 8 cm, and the height range (5th to 95th percentile) within 8 cm, in metres."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SCALES_M = (0.02, 0.08)
MIN_NEIGHBOURS = 5


def _plane_rms(points: np.ndarray) -> float:
    """RMS distance of ``points`` (k, 3) from their least-squares plane, m."""
    centred = points - points.mean(axis=0)
    return float(np.sqrt(max(np.linalg.eigvalsh(centred.T @ centred / len(points))[0], 0.0)))


@dataclass(frozen=True)
class Roughness:
    name: str = "roughness"
    dim: int = 3
    needs_image: bool = False
    version: str = "1"  # part of the code identity, beside the module's source

    def extract(self, context, centres: np.ndarray) -> np.ndarray:
        out = np.zeros((len(centres), self.dim))
        small, large = (context.neighbourhoods(centres, r) for r in SCALES_M)
        local = context.local_points  # ground frame: z is the height above the fitted ground
        for k, (a, b) in enumerate(zip(small, large)):
            if len(a) >= MIN_NEIGHBOURS:
                out[k, 0] = _plane_rms(local[a])
            if len(b) >= MIN_NEIGHBOURS:
                out[k, 1] = _plane_rms(local[b])
                lo, hi = np.percentile(local[b, 2], [5, 95])
                out[k, 2] = hi - lo
        return out


ROUGHNESS = Roughness()
