"""Geometric features over the 0.3 m sphere around a sampled point, in the ground-plane
frame (thesis 4.1.2, after Wellington et al.'s terrain features), with eigenvalues
l1 >= l2 >= l3 of the neighbourhood's 3x3 covariance:

- ``Height`` (4, m): the point's height above the ground plane, the neighbourhood's
  mean height, its standard deviation, and its range (max - min).
- ``Shape`` (4, 1): linearity (l1 - l2)/l1, planarity (l2 - l3)/l1, scattering l3/l1,
  change of curvature l3/(l1 + l2 + l3).
- ``Ori`` (3, 1): the mean unit normal (x, y, z) of the neighbourhood, normals fitted to
  each point's 5 nearest neighbours and turned up (+z); arccos(z) is the slope.

With fewer than MIN_NEIGHBOURS points (and for normals, fewer than 3 per fit) the
fallback is: Height (h, h, 0, 0) with h the point's own height, Shape (0, 0, 0, 0),
Ori (0, 0, 1): finite, and meaning "no structure seen".
"""

from __future__ import annotations

import numpy as np

from cotbench.perception.features.context import MIN_NEIGHBOURS, FeatureContext

SPHERE_RADIUS_M = 0.3
NORMAL_NEIGHBOURS = 5
MAX_NORMALS = 64  # normals per neighbourhood (a random subset of larger ones)


def _own_height(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    return ctx.ground.local(centres)[:, 2]


def height(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    own = _own_height(ctx, centres)
    out = np.column_stack([own, own, np.zeros(len(own)), np.zeros(len(own))])
    for k, idx in enumerate(ctx.neighbourhoods(centres, SPHERE_RADIUS_M)):
        if len(idx) >= MIN_NEIGHBOURS:
            z = ctx.local_points[idx, 2]
            out[k, 1:] = z.mean(), z.std(), z.max() - z.min()
    return out


def shape(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    out = np.zeros((len(centres), 4))
    for k, idx in enumerate(ctx.neighbourhoods(centres, SPHERE_RADIUS_M)):
        if len(idx) >= MIN_NEIGHBOURS:
            l3, l2, l1 = np.clip(np.linalg.eigvalsh(np.cov(ctx.local_points[idx].T)), 0.0, None)
            if l1 > 0:
                out[k] = (l1 - l2) / l1, (l2 - l3) / l1, l3 / l1, l3 / (l1 + l2 + l3)
    return out


def orientation(ctx: FeatureContext, centres: np.ndarray) -> np.ndarray:
    out = np.tile([0.0, 0.0, 1.0], (len(centres), 1))
    chosen = {k: idx if len(idx) <= MAX_NORMALS else ctx.rng.choice(idx, MAX_NORMALS, replace=False)
              for k, idx in enumerate(ctx.neighbourhoods(centres, SPHERE_RADIUS_M)) if len(idx) >= MIN_NEIGHBOURS}
    if not chosen:
        return out
    _, nn = ctx.tree.query(ctx.points[np.concatenate(list(chosen.values()))], k=NORMAL_NEIGHBOURS)
    patches = ctx.local_points[nn]  # (m, 5, 3)
    centred = patches - patches.mean(axis=1, keepdims=True)
    normals = np.linalg.eigh(np.einsum("mki,mkj->mij", centred, centred))[1][:, :, 0]  # least-variance axis
    normals *= np.where(normals[:, 2:3] < 0, -1.0, 1.0)
    sizes = np.cumsum([len(idx) for idx in chosen.values()])[:-1]
    for k, group in zip(chosen, np.split(normals, sizes)):
        mean = group.mean(axis=0)
        norm = np.linalg.norm(mean)
        if norm > 1e-9:
            out[k] = mean / norm
    return out
