"""Terrain geometry from drawn parameters: block fields, draped covers, fabric folds.

Blocks are convex prisms: a 10 x 10 cm footprint from the floor up to a planar,
possibly sloped top. Covers are prisms too, one per block, whose top corners follow a
drape over the block tops. MuJoCo takes the convex hull of each vertex set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import gaussian_filter


@dataclass(frozen=True)
class BlockField:
    """Blocks of one patch on a grid of (nx, ny) cells, x-major."""

    centres_m: np.ndarray  # (nx, ny, 2) block centres
    half_m: float  # half side of a block's top
    corner_tops_m: np.ndarray  # (nx, ny, 4) top heights at corners (-,-) (+,-) (+,+) (-,+)

    @property
    def heights_m(self) -> np.ndarray:
        """(nx, ny) height of each block's top centre."""
        return self.corner_tops_m.mean(axis=2)

    def prisms(self) -> list[np.ndarray]:
        """(8, 3) vertex arrays of the block prisms, from the floor (z = 0) up."""
        return [
            _prism(self.centres_m[i, j], self.half_m, self.corner_tops_m[i, j], np.zeros(4))
            for i in range(self.centres_m.shape[0])
            for j in range(self.centres_m.shape[1])
        ]


_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)


def _prism(centre: np.ndarray, half: float, tops: np.ndarray, bottoms: np.ndarray) -> np.ndarray:
    xy = centre + half * _CORNERS
    return np.vstack([np.column_stack([xy, bottoms]), np.column_stack([xy, tops])])


def _smooth_unit(rng: np.random.Generator, shape: tuple[int, int], sigma_cells: float) -> np.ndarray:
    field = gaussian_filter(rng.standard_normal(shape), sigma_cells, mode="nearest")
    return (field - field.mean()) / (field.std() + 1e-12)


def block_field(
    x_m: tuple[float, float], y_m: tuple[float, float], params: dict, rng: np.random.Generator
) -> BlockField:
    """Blocks filling the rectangle ``x_m`` x ``y_m`` with the drawn block ``params``."""
    pitch = params["pitch_m"]
    nx = max(1, int(round((x_m[1] - x_m[0]) / pitch)))
    ny = max(1, int(round((y_m[1] - y_m[0]) / pitch)))
    xs = x_m[0] + pitch * (np.arange(nx) + 0.5)
    ys = y_m[0] + pitch * (np.arange(ny) + 0.5)
    centres = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
    plateau = params["plateau_amplitude_m"] * _smooth_unit(rng, (nx, ny), 2.5)
    mask_field = _smooth_unit(rng, (nx, ny), 3.0)
    rugged = mask_field >= np.quantile(mask_field, 1.0 - params["rugged_fraction"])
    jitter = params["rugged_amplitude_m"] * rng.uniform(-1.0, 1.0, (nx, ny)) * rugged
    low, high = params["height_limits_m"]
    heights = np.clip(params["base_height_m"] + plateau + jitter, low, high)
    slope_lo, slope_hi = np.deg2rad(params["top_slope_deg"])
    slope = rng.uniform(slope_lo, slope_hi, (nx, ny))
    azimuth = rng.uniform(0.0, 2 * np.pi, (nx, ny))
    half = (pitch - params["gap_m"]) / 2.0
    # plane through the centre height; rise = tan(slope) along the azimuth direction
    grad = np.tan(slope)[..., None] * np.stack([np.cos(azimuth), np.sin(azimuth)], axis=-1)
    tops = heights[..., None] + half * np.einsum("ijk,ck->ijc", grad, _CORNERS)
    tops = np.clip(tops, low * 0.5, None)
    return BlockField(centres, half, tops)


def cover_prisms(field: BlockField, drape: str, thickness_m: float, pitch_m: float) -> list[np.ndarray]:
    """Prisms of a cover over ``field``: one per block, full pitch wide (no gaps), from
    the block's lowest top corner up to the drape plus ``thickness_m``.

    ``bridge``: each grid corner lies on the highest block top that meets there, so the
    cover spans gaps and steps (stiff turf). ``follow``: each prism follows its own
    block's top (loose fabric: it covers the gaps but bridges nothing, and its softness
    lets the feet down onto the blocks).
    """
    nx, ny, _ = field.corner_tops_m.shape
    if drape == "bridge":
        # every block top meeting at each shared grid corner (nx+1, ny+1, up to 4)
        stacks = np.full((nx + 1, ny + 1, 4), -np.inf)
        for k, (di, dj) in enumerate([(0, 0), (1, 0), (1, 1), (0, 1)]):  # block corner k's grid offset
            stacks[di : di + nx, dj : dj + ny, k] = field.corner_tops_m[..., k]
        grid = stacks.max(axis=2)
        tops = np.stack([grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]], axis=-1)
    elif drape == "follow":
        tops = field.corner_tops_m
    else:
        raise ValueError(f"unknown drape {drape!r}; expected 'bridge' or 'follow'")
    half = pitch_m / 2.0
    return [
        _prism(field.centres_m[i, j], half, tops[i, j] + thickness_m, np.full(4, field.corner_tops_m[i, j].min() - 0.002))
        for i in range(nx)
        for j in range(ny)
    ]


@dataclass(frozen=True)
class Fold:
    """A fold of fabric: a soft ridge lying on the floor (a capsule)."""

    start_m: np.ndarray  # (3,)
    end_m: np.ndarray  # (3,)
    radius_m: float


def fabric_folds(
    x_m: tuple[float, float], y_m: tuple[float, float], layer: dict, rng: np.random.Generator
) -> list[Fold]:
    """Random folds of the layer in the rectangle (count from the drawn density)."""
    area = (x_m[1] - x_m[0]) * (y_m[1] - y_m[0])
    n = rng.poisson(layer["fold_count_per_m2"] * area)
    folds = []
    for _ in range(n):
        centre = np.array([rng.uniform(*x_m), rng.uniform(*y_m)])
        length = rng.uniform(*layer["fold_length_m"])
        angle = rng.uniform(0.0, np.pi)
        half = 0.5 * length * np.array([np.cos(angle), np.sin(angle)])
        a, b = np.clip(centre - half, [x_m[0], y_m[0]], [x_m[1], y_m[1]]), np.clip(
            centre + half, [x_m[0], y_m[0]], [x_m[1], y_m[1]]
        )
        radius = rng.uniform(*layer["fold_height_m"]) / 2.0
        z = layer["thickness_m"]  # axis on the layer top: the ridge stands radius above it
        folds.append(Fold(np.append(a, z), np.append(b, z), radius))
    return folds
