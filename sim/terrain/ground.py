"""Deformable ground: soft layers as a Soil Contact Model (SCM, Krenn & Hirzinger; as in
Project Chrono's ``SCMTerrain``), coupled to MuJoCo through ``xfrc_applied``.

Every soft patch (turf, fabric, and their covers over blocks) is a :class:`SoilGrid`: a
height grid of a few mm per cell holding, per cell, the undeformed surface ``z0``, the
rigid base beneath it (floor or block top), the largest sinkage reached so far
(``yield_m``) and the plastic sinkage that stays when the load is gone (``plastic_m``).
Per physics step, each *probe* (a foot sphere, or an upright cylinder for tests) that
reaches into a grid loads the cells under it:

- **normal pressure** (Bekker-Wong): on virgin loading ``p = (k_c / b + k_phi) s^n``
  with sinkage ``s`` below ``z0`` and ``b`` the contact patch's radius (SCM's 2A/P of a
  round patch); on unloading and reloading below the yield sinkage, along the stiffer
  elastic line ``p = K_e (s - s_plastic)``, so the footprint ``s_plastic`` stays and a
  load-unload cycle dissipates its hysteresis area; ``s`` is capped at the layer's
  thickness: a fully compressed layer carries no more, and the foot meets the floor or
  block beneath through MuJoCo's own rigid contact;
- **vertical damping** ``R v`` per area (total pressure never pulls);
- **shear** (Mohr-Coulomb strength, Janosi-Hanamoto displacement): the layer holds at
  most ``T = sum (c + p tan phi) A`` and the force grows with the stance foot's shear
  displacement ``j`` as ``T (1 - exp(-|j| / K))``, opposing ``j``. Below ``4 K`` the
  displacement springs back (blades and weave recover); past it the anchor moves with
  the foot: the foot slips at 98 % of the strength, and that slip is recorded.

Normal pressure acts vertically (cell normals are not resolved: block-top slopes under
covers are at most 12 deg); only the probes touch the soil (other robot geoms meet the
rigid terrain only). All state is numpy arrays; nothing here is random.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

_SLIP_JANOSI = 4.0  # elastic shear range, in Janosi moduli: 1 - exp(-4) = 98 % of the strength


@dataclass(frozen=True)
class Soil:
    """One material's soil parameters (SCM's set), SI units."""

    bekker_kphi: float  # frictional modulus k_phi, N/m^(n+2) (Pa/m for n = 1)
    bekker_kc: float  # cohesive modulus k_c, N/m^(n+1)
    bekker_n: float  # sinkage exponent n
    elastic_k_pa_m: float  # unloading stiffness per area K_e, Pa/m (> the loading slope)
    damping_pa_s_m: float  # vertical damping per area R, Pa s/m
    cohesion_pa: float  # Mohr-Coulomb cohesion c, Pa
    friction_deg: float  # Mohr-Coulomb friction angle phi, deg
    janosi_m: float  # Janosi-Hanamoto shear modulus K, m

    def pressure_pa(self, sinkage_m: np.ndarray | float, b_m: np.ndarray | float) -> np.ndarray:
        """Bekker-Wong loading pressure at sinkage ``s`` under a patch of radius ``b``."""
        return (self.bekker_kc / np.asarray(b_m) + self.bekker_kphi) * np.maximum(sinkage_m, 0.0) ** self.bekker_n


HeightFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


class SoilGrid:
    """Height grid of one soft patch: samples at ``x0 + i dx``, ``y0 + j dy`` covering the
    rectangle ``x_m`` x ``y_m``; arrays are (ny, nx), row j along y.

    Parameters
    ----------
    x_m, y_m : the patch rectangle, m.
    cell_m : target cell size, m (the rectangle is split evenly, cells at most this).
    surface : z of the undeformed soft surface at (x, y) arrays, m.
    base : z of the rigid surface beneath, m.
    soil : the layer's material.
    reach_m : the largest probe radius the grid serves, m (its border of empty cells).
    """

    def __init__(self, x_m: tuple[float, float], y_m: tuple[float, float], cell_m: float, surface: HeightFn,
                 base: HeightFn, soil: Soil, reach_m: float = 0.05) -> None:
        self.x_m, self.y_m, self.soil, self.reach_m = tuple(x_m), tuple(y_m), soil, reach_m
        self.nx = int(np.ceil((x_m[1] - x_m[0]) / cell_m)) + 1
        self.ny = int(np.ceil((y_m[1] - y_m[0]) / cell_m)) + 1
        self.dx = (x_m[1] - x_m[0]) / (self.nx - 1)
        self.dy = (y_m[1] - y_m[0]) / (self.ny - 1)
        self.cell_area_m2 = self.dx * self.dy
        xs = x_m[0] + self.dx * np.arange(self.nx)
        ys = y_m[0] + self.dy * np.arange(self.ny)
        gx, gy = np.meshgrid(xs, ys)
        z0 = np.asarray(surface(gx, gy), dtype=float)
        # per cell: undeformed surface, rigid base, yield sinkage, plastic sinkage (m), packed
        # so that one gather serves a probe's window; a border of cells with no soil (far
        # below anything) lets windows run off the grid without clipping
        self._pad = int(np.ceil(reach_m / min(self.dx, self.dy))) + 2
        p, wide = self._pad, self.nx + 2 * self._pad
        cells = np.full((self.ny + 2 * p, wide, 4), -1.0)
        cells[..., 2:] = 0.0
        cells[p:-p, p:-p, 0] = z0
        cells[p:-p, p:-p, 1] = np.minimum(np.asarray(base(gx, gy), dtype=float), z0)
        self._cells = cells.reshape(-1, 4)
        self._wide = wide
        self._origin = np.array([x_m[0] - p * self.dx, y_m[0] - p * self.dy])  # padded cell (0, 0)
        self._spacing = np.array([self.dx, self.dy])
        self.z0_m, self.base_m, self.yield_m, self.plastic_m = (cells[p:-p, p:-p, k] for k in range(4))
        self.top_m = float(z0.max())
        self.hfield: str | None = None  # the scene's height field that shows this grid
        self.trodden = False  # footprints changed since the height field was last written
        self._tan_phi = float(np.tan(np.deg2rad(soil.friction_deg)))
        self._low, self._high = np.array([x_m[0], y_m[0]]), np.array([x_m[1], y_m[1]])

    @property
    def surface_m(self) -> np.ndarray:
        """The visible surface: undeformed height minus the footprints, (ny, nx) m."""
        return self.z0_m - self.plastic_m

    def press(self, centre_m: np.ndarray, vz_m_s: np.ndarray, probe: _Probe, b_m: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Load the cells under ``k`` probes at ``centre_m`` (k, 3) moving down at
        ``-vz_m_s`` (k,); update the plastic state. Returns per probe the normal force
        (N), the shear strength (N), the contact area (m^2) and the deepest sinkage (m)."""
        soil, k = self.soil, len(centre_m)
        steps_x, steps_y = probe.window(self.dx, self.dy)
        cell = np.floor((centre_m[:, :2] - probe.radius_m - self._origin) / self._spacing).astype(np.intp)  # (k, 2)
        ii, jj = cell[:, :1] + steps_x, cell[:, 1:] + steps_y  # padded indices (k, wx), (k, wy)
        offset = self._origin - centre_m[:, :2]
        dx2 = (self.dx * ii + offset[:, :1]) ** 2
        dy2 = (self.dy * jj + offset[:, 1:]) ** 2
        d2 = (dy2[:, :, None] + dx2[:, None, :]).reshape(k, -1)  # (k, wy * wx)
        flat = (jj[:, :, None] * self._wide + ii[:, None, :]).reshape(k, -1)
        window = np.take(self._cells, flat, axis=0)
        z0, base, yielded, plastic = window[..., 0], window[..., 1], window[..., 2], window[..., 3]
        sinkage = np.minimum(z0 - probe.bottom_m(centre_m[:, 2], d2), z0 - base)
        touch = (d2 < probe.radius_m ** 2) & (sinkage > plastic)
        if not touch.any():
            return np.zeros(k), np.zeros(k), np.zeros(k), np.zeros(k)
        loading = touch & (sinkage > yielded)
        virgin = soil.pressure_pa(sinkage, b_m[:, None])
        pressure = np.where(loading, virgin, soil.elastic_k_pa_m * (sinkage - plastic))
        pressure *= touch
        if loading.any():  # the yield point moves out along the Bekker curve
            cells, s = flat[loading], sinkage[loading]
            self._cells[cells, 2] = s
            self._cells[cells, 3] = np.maximum(s - virgin[loading] / soil.elastic_k_pa_m, 0.0)
            self.trodden = True
        damped = np.maximum(pressure - (soil.damping_pa_s_m * vz_m_s)[:, None] * touch, 0.0)
        a = self.cell_area_m2
        normal = damped.sum(axis=1) * a
        strength = (soil.cohesion_pa * touch + self._tan_phi * pressure).sum(axis=1) * a
        area = touch.sum(axis=1) * a
        return normal, strength, area, (sinkage * touch).max(axis=1)

    def near(self, centre_m: np.ndarray, low_m: np.ndarray, margin_m: float) -> np.ndarray:
        """Which probes (centres (k, 3), lowest points (k,)) may touch this grid."""
        xy = centre_m[:, :2]
        return (low_m < self.top_m) & ((xy > self._low - margin_m) & (xy < self._high + margin_m)).all(axis=1)


@functools.lru_cache(maxsize=8)
def _window(radius_m: float, dx: float, dy: float) -> tuple[np.ndarray, np.ndarray]:
    return np.arange(int(np.ceil(2 * radius_m / dx)) + 1), np.arange(int(np.ceil(2 * radius_m / dy)) + 1)


@dataclass(frozen=True)
class _Probe:
    """The lower surface of a round probe: a sphere, or an upright cylinder (flat disc)."""

    radius_m: float
    half_height_m: float | None  # None: a sphere

    def window(self, dx: float, dy: float) -> tuple[np.ndarray, np.ndarray]:
        """Cell steps (along x, along y) of a window that covers the probe's footprint."""
        return _window(self.radius_m, dx, dy)

    def bottom_m(self, centre_z_m: np.ndarray, d2_m2: np.ndarray) -> np.ndarray:
        """z of the probe's underside above cells (k, m) at squared distance ``d2`` from its axis."""
        if self.half_height_m is None:
            return centre_z_m[:, None] - np.sqrt(np.maximum(self.radius_m ** 2 - d2_m2, 0.0))
        return np.broadcast_to((centre_z_m - self.half_height_m)[:, None], d2_m2.shape)

    @classmethod
    def of_geom(cls, model: mujoco.MjModel, geom_id: int) -> _Probe:
        kind, size = model.geom_type[geom_id], model.geom_size[geom_id]
        if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
            return cls(float(size[0]), None)
        if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
            return cls(float(size[0]), float(size[1]))
        raise ValueError(f"geom {model.geom(geom_id).name!r}: soil probes are spheres or cylinders")


class DeformableGround:
    """The soft patches of a scene and the geoms that press into them.

    Call :meth:`apply` once per physics step, between ``mj_step1`` and ``mj_step2`` (so
    that it sees the present step's positions: forces from the last step's would lag by
    one step, and a lagging stiff soil pumps energy into the robot). It sets the probes'
    bodies' ``xfrc_applied`` from the soil's response and accumulates the work done on
    the ground and the stance slip.

    Parameters
    ----------
    grids : the soft patches.
    model : the compiled scene.
    probe_geoms : names of the geoms that touch the soil (all of one shape and size).
    """

    def __init__(self, grids: Sequence[SoilGrid], model: mujoco.MjModel, probe_geoms: Sequence[str]) -> None:
        self.grids = list(grids)
        self.geom_ids = np.array([model.geom(n).id for n in probe_geoms])
        probes = {_Probe.of_geom(model, g) for g in self.geom_ids}
        if len(probes) != 1:
            raise ValueError("soil probes must all have one shape and size")
        self.probe = probes.pop()
        if any(self.probe.radius_m > grid.reach_m for grid in self.grids):
            raise ValueError(f"soil probes of radius {self.probe.radius_m} m reach past the grids' borders")
        self.body_ids = model.geom_bodyid[self.geom_ids]
        self._reach_m = self.probe.radius_m if self.probe.half_height_m is None else self.probe.half_height_m
        n = len(self.geom_ids)
        self._last_m: np.ndarray | None = None
        self._pressing = False  # some probe touched the soil last step
        self._b_m = np.full(n, self.probe.radius_m / 2)  # contact radius, from the last step
        self.anchor_m = np.full((n, 2), np.nan)  # where each probe's shear displacement is zero
        self.force_n = np.zeros((n, 3))  # last force on each probe
        self.sinkage_m = np.zeros(n)  # last deepest sinkage under each probe, m
        self.work_j = 0.0  # work done on the ground by the probes
        self.slip_m = np.zeros(n)  # shear slip accumulated by each probe
        self._wrench = np.zeros((n, 6))

    def apply(self, data: mujoco.MjData, dt_s: float) -> None:
        """Soil forces on the probes for the coming step (writes ``data.xfrc_applied``)."""
        centre = data.geom_xpos[self.geom_ids]
        velocity = np.zeros_like(centre) if self._last_m is None else (centre - self._last_m) / dt_s
        self._last_m = centre  # fancy indexing made it a copy
        low, margin = centre[:, 2] - self._reach_m, self.probe.radius_m
        near = [(grid, mask) for grid in self.grids if (mask := grid.near(centre, low, margin)).any()]
        if not near and not self._pressing:
            return  # nothing touches the soil, and nothing did last step
        normal, strength, area, janosi, sinkage = np.zeros((5, len(centre)))
        for grid, mask in near:
            fn, ts, a, s = grid.press(centre[mask], velocity[mask, 2], self.probe, self._b_m[mask])
            normal[mask] += fn
            strength[mask] += ts
            area[mask] += a
            janosi[mask] += ts * grid.soil.janosi_m
            sinkage[mask] = np.maximum(sinkage[mask], s)
        touching = area > 0
        self._pressing = bool(touching.any())
        self._b_m = np.where(touching, np.sqrt(area / np.pi), self._b_m)
        wrench = self._wrench
        wrench[:, :2] = self._shear(centre[:, :2], strength, janosi, touching)
        wrench[:, 2] = normal
        force = wrench[:, :3]
        self.force_n, self.sinkage_m = force.copy(), sinkage
        self.work_j -= float((force * velocity).sum()) * dt_s
        ax, ay, az = (centre - data.xipos[self.body_ids]).T
        az -= self._reach_m  # forces act at the probe's underside
        fx, fy, fz = wrench[:, 0], wrench[:, 1], wrench[:, 2]
        wrench[:, 3], wrench[:, 4], wrench[:, 5] = ay * fz - az * fy, az * fx - ax * fz, ax * fy - ay * fx
        data.xfrc_applied[self.body_ids] = wrench

    def _shear(self, xy_m: np.ndarray, strength_n: np.ndarray, janosi_weighted: np.ndarray, touching: np.ndarray
               ) -> np.ndarray:
        """Janosi-Hanamoto shear force (n, 2) from each probe's displacement off its anchor."""
        anchor = self.anchor_m
        fresh = touching & np.isnan(anchor[:, 0])
        anchor[fresh] = xy_m[fresh]
        anchor[~touching] = np.nan
        j = np.where(touching[:, None], xy_m - anchor, 0.0)
        k = np.where(touching, janosi_weighted / np.where(touching, strength_n, 1.0), 1.0)
        size = np.hypot(j[:, 0], j[:, 1])
        limit = _SLIP_JANOSI * k
        slipping = size > limit
        if slipping.any():  # past the elastic range the anchor follows the foot: slip
            self.slip_m += np.where(slipping, size - limit, 0.0)
            j *= np.where(slipping, limit / np.where(slipping, size, 1.0), 1.0)[:, None]
            anchor[slipping] = xy_m[slipping] - j[slipping]
            size = np.minimum(size, limit)
        magnitude = strength_n * -np.expm1(-size / k)
        return -j * (magnitude / np.maximum(size, 1e-12))[:, None]


def show_soil(model: mujoco.MjModel, grids: Sequence[SoilGrid]) -> list[int]:
    """Write the visible surface of each grid (footprints included) into its height field;
    returns the ids of the height fields that changed (a renderer re-uploads those)."""
    changed = []
    for grid in grids:
        if grid.hfield is None:
            continue
        h = model.hfield(grid.hfield).id
        adr, top = model.hfield_adr[h], model.hfield_size[h, 2]
        model.hfield_data[adr : adr + grid.nx * grid.ny] = (np.maximum(grid.surface_m, 0.0) / top).ravel()
        grid.trodden = False
        changed.append(int(h))
    return changed
