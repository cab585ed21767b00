"""Georeferenced feature storage (thesis 4.2.2): descriptors wait where they were seen
until the robot gets there and learns the CoT of the place.

When the robot reaches a location, every stored descriptor within ``pair_radius_m``
(planar distance) is paired with the CoT measured there and leaves the store (each
descriptor is paired once). The store holds at most ``capacity`` descriptors; when it
overflows, random ones (seeded) are dropped, so no persistent map builds up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class StoredBatch:
    positions_m: np.ndarray  # (k, 3)
    values: np.ndarray  # (k, d)
    seen_s: np.ndarray  # (k,) time the descriptor was sampled


class FeatureStore:
    def __init__(self, dim: int, capacity: int = 5000, pair_radius_m: float = 0.2,
                 rng: np.random.Generator | None = None) -> None:
        self.dim, self.capacity, self.pair_radius_m = dim, capacity, pair_radius_m
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._positions = np.empty((0, 3))
        self._values = np.empty((0, dim))
        self._seen = np.empty(0)

    def __len__(self) -> int:
        return len(self._seen)

    def add(self, positions_m: np.ndarray, values: np.ndarray, seen_s: float) -> None:
        self._positions = np.vstack([self._positions, positions_m])
        self._values = np.vstack([self._values, values])
        self._seen = np.append(self._seen, np.full(len(values), seen_s))
        if len(self) > self.capacity:
            keep = np.sort(self._rng.choice(len(self), self.capacity, replace=False))
            self._positions, self._values, self._seen = self._positions[keep], self._values[keep], self._seen[keep]

    def pair(self, location_m: np.ndarray) -> StoredBatch:
        """Remove and return the descriptors within the pairing radius of ``location_m``."""
        near = np.linalg.norm(self._positions[:, :2] - np.asarray(location_m)[:2], axis=1) <= self.pair_radius_m
        out = StoredBatch(self._positions[near], self._values[near], self._seen[near])
        self._positions, self._values, self._seen = self._positions[~near], self._values[~near], self._seen[~near]
        return out
