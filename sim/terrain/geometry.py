"""Terrain geometry from drawn parameters: block fields, draped covers, fabric folds.

Blocks are convex prisms: a 10 x 10 cm footprint from the floor up to a planar,
possibly sloped top (MuJoCo takes the convex hull of each vertex set). Soft layers are
height functions z(x, y) for the deformable ground's grids: a layer with its folds, a
cover whose lower face rests on the highest block tops.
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
    pitch_m: float  # block size + gap
    corner_tops_m: np.ndarray  # (nx, ny, 4) top heights at corners (-,-) (+,-) (+,+) (-,+)

    @property
    def heights_m(self) -> np.ndarray:
        """(nx, ny) height of each block's top centre."""
        return self.corner_tops_m.mean(axis=2)

    def locate(self, x_m: np.ndarray, y_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Block indices (i, j) of the pitch cell holding each point and the point's offset
        from that block's centre, m."""
        pitch, nx, ny = self.pitch_m, self.centres_m.shape[0], self.centres_m.shape[1]
        x0 = self.centres_m[0, 0, 0] - pitch / 2
        y0 = self.centres_m[0, 0, 1] - pitch / 2
        i = np.clip(np.floor((x_m - x0) / pitch).astype(int), 0, nx - 1)
        j = np.clip(np.floor((y_m - y0) / pitch).astype(int), 0, ny - 1)
        return i, j, x_m - self.centres_m[i, j, 0], y_m - self.centres_m[i, j, 1]

    def top_m(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """z of the rigid surface: a block's (planar) top, or the floor (0) in the gaps."""
        i, j, dx, dy = self.locate(x_m, y_m)
        on_block = (np.abs(dx) <= self.half_m) & (np.abs(dy) <= self.half_m)
        u, v = (dx / self.half_m + 1) / 2, (dy / self.half_m + 1) / 2
        return np.where(on_block, upper_quad(self.corner_tops_m[i, j], u, v), 0.0)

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
    return BlockField(centres, half, pitch, tops)


def upper_quad(corners: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Top of the convex hull of four corner heights (..., 4) (order (-,-) (+,-) (+,+)
    (-,+)) over the unit square at (u, v) in [0, 1]^2: the higher of its two
    triangulations, as MuJoCo's hull of a prism's vertices."""
    c0, c1, c2, c3 = np.moveaxis(corners, -1, 0)
    by_02 = np.where(u >= v, c0 + u * (c1 - c0) + v * (c2 - c1), c0 + u * (c2 - c3) + v * (c3 - c0))
    by_13 = np.where(u + v <= 1, c0 + u * (c1 - c0) + v * (c3 - c0), c2 + (1 - u) * (c3 - c2) + (1 - v) * (c1 - c2))
    return np.maximum(by_02, by_13)


def resting_tops(field: BlockField) -> np.ndarray:
    """(nx, ny, 4) heights of a cover's lower face at the corners of each pitch cell: each
    grid corner lies on the highest block top that meets there, so the cover spans the
    gaps and the lower blocks between its supports (a stiff carpet carries the span, a
    loose sheet hangs over it: ``SoilGrid(sheet_m=...)``).
    """
    nx, ny, _ = field.corner_tops_m.shape
    # every block top meeting at each shared grid corner (nx+1, ny+1, up to 4)
    stacks = np.full((nx + 1, ny + 1, 4), -np.inf)
    for k, (di, dj) in enumerate([(0, 0), (1, 0), (1, 1), (0, 1)]):  # block corner k's grid offset
        stacks[di : di + nx, dj : dj + ny, k] = field.corner_tops_m[..., k]
    grid = stacks.max(axis=2)
    return np.stack([grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]], axis=-1)


def cover_surface_m(field: BlockField, thickness_m: float, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """z of a cover's undeformed top over ``field`` at (x, y): its resting lower face plus
    ``thickness_m``, each pitch cell spanning its full width (the cover closes the gaps)."""
    i, j, dx, dy = field.locate(x_m, y_m)
    half = field.pitch_m / 2
    return upper_quad(resting_tops(field)[i, j], (dx / half + 1) / 2, (dy / half + 1) / 2) + thickness_m


@dataclass(frozen=True)
class Fold:
    """A fold of fabric: a ridge of loose fabric on the layer, the upper half of a
    capsule whose axis lies on the layer top."""

    start_m: np.ndarray  # (3,)
    end_m: np.ndarray  # (3,)
    radius_m: float


def layer_surface_m(thickness_m: float, folds: list[Fold], x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """z of a layer's undeformed top at (x, y): ``thickness_m`` with the fold ridges on it."""
    z = np.full(np.shape(x_m), thickness_m)
    for fold in folds:
        a, b = fold.start_m[:2], fold.end_m[:2]
        ab = b - a
        t = np.clip(((x_m - a[0]) * ab[0] + (y_m - a[1]) * ab[1]) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        d2 = (x_m - a[0] - t * ab[0]) ** 2 + (y_m - a[1] - t * ab[1]) ** 2
        z = np.maximum(z, fold.start_m[2] + np.sqrt(np.maximum(fold.radius_m ** 2 - d2, 0.0)))
    return z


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
