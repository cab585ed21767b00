"""Deformable ground: soft layers as a Soil Contact Model (SCM, Krenn & Hirzinger; as in
Project Chrono's ``SCMTerrain``), coupled to MuJoCo through ``xfrc_applied``.

Every soft patch (turf, fabric, and their covers over blocks) is a :class:`SoilGrid`: a
height grid of a few mm per cell holding, per cell, the undeformed surface ``z0``, the
rigid base beneath it (floor or block top), the largest sinkage reached so far
(``yield_m``), the plastic sinkage that stays when the load is gone (``plastic_m``) and,
under a loose sheet (fabric), the air between the sheet and the base (``void_m``: over
its folds, the gaps and the lower blocks it spans).
Per physics step, each *probe* (a foot sphere, or an upright cylinder for tests) that
reaches into a grid loads the cells under it:

- **normal pressure** (Bekker-Wong): on virgin loading ``p = (k_c / b + k_phi) s^n``
  with sinkage ``s`` below ``z0`` (less the void: a loose sheet gives way freely until it
  lies on the base) and ``b`` the contact patch's radius (SCM's 2A/P of a round patch);
  on unloading and reloading below the yield sinkage, along the stiffer
  elastic line ``p = K_e (s - s_plastic)``, so the footprint ``s_plastic`` stays and a
  load-unload cycle dissipates its hysteresis area; ``s`` is capped at the layer's
  thickness: a fully compressed layer carries no more, and the foot meets the floor or
  block beneath through MuJoCo's own rigid contact;
- **vertical damping** ``R v`` per area (total pressure never pulls);
- **shear** (Mohr-Coulomb strength, Janosi-Hanamoto displacement): the layer holds at
  most ``T = sum (c + p tan phi) A`` and the force grows with the stance foot's shear
  displacement ``j`` as ``T (1 - exp(-|j| / K))``, opposing ``j``. As in SCM, ``j`` is
  integrated from the motion of the foot's material point at the contact (a foot that
  rolls over the ground, its tibia turning, shears nothing). Below ``4 K`` the
  displacement springs back (blades and weave recover); past it the foot slips at 98 %
  of the strength, and that slip is recorded.

A loose sheet (fabric) also moves in its plane (:mod:`sim.terrain.sheet`): the stance
foot's shear displacement ``j`` is counted against the sheet beneath it, the foot's shear
force pulls the sheet, and the sheet slides and stretches over its floor. The floor or
block beneath a sheet is frictionless in MuJoCo (``condim`` 1): whatever it carries of a
foot's load is passed down through the sheet, so it adds ``tan phi`` times that load to
the foot's grip on the sheet and ``mu_sf`` times it to the sheet's grip on the floor
(read after each step, :meth:`DeformableGround.after_step`, and used in the next).

Normal pressure acts vertically (cell normals are not resolved: block-top slopes under
covers are at most 12 deg); only the probes touch the soil (other robot geoms meet the
rigid terrain only). All state is numpy arrays; nothing here is random. The per-step
work is one compiled kernel (numba): a physics step costs a few microseconds of soil on
top of MuJoCo's own, where numpy's per-call overhead cost several times ``mj_step``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numba
import numpy as np
from numba.typed import List as TypedList

if TYPE_CHECKING:
    from sim.terrain.sheet import Sheet


SHOWN_BASE_M = 1e-3  # the height field showing a grid reaches this far below z = 0, m
_SLIP_JANOSI = 4.0  # elastic shear range, in Janosi moduli: 1 - exp(-4) = 98 % of the strength
_SHEET_REST_M = 1e-7  # a sheet no foot stands on whose last sweep moved no node this far is at rest, m
_SHEET_MARGIN_M = 0.3  # a sheet is relaxed this far around the feet on it, m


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

    def pressure_pa(self, sinkage_m: float, b_m: float) -> float:
        """Bekker-Wong loading pressure at sinkage ``s`` under a patch of radius ``b``."""
        return _bekker_pa(self.bekker_kphi, self.bekker_kc, self.bekker_n, sinkage_m, b_m)

    def row(self) -> np.ndarray:
        """The parameters as the kernel reads them (``_SOIL_*`` columns)."""
        return np.array([self.bekker_kphi, self.bekker_kc, self.bekker_n, self.elastic_k_pa_m, self.damping_pa_s_m,
                         self.cohesion_pa, np.tan(np.deg2rad(self.friction_deg)), self.janosi_m])


_KPHI, _KC, _N, _KE, _DAMP, _COH, _TANPHI, _JANOSI = range(8)  # columns of Soil.row()
_OX, _OY, _DX, _DY, _WIDE, _LOX, _LOY, _HIX, _HIY, _TOP = range(10)  # columns of SoilGrid.geometry


@numba.njit(cache=True)
def _bekker_pa(kphi: float, kc: float, n: float, sinkage_m: float, b_m: float) -> float:
    return (kc / b_m + kphi) * max(sinkage_m, 0.0) ** n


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
    sheet_m : the layer is a loose sheet this thick, m (fabric): only the sheet carries;
        where its surface stands higher than that over the base, the air beneath gives way
        freely (no pressure) until the sheet lies on the base. None: the layer fills down
        to its base (turf: its backing carries the spans).
    sheet : the loose sheet's in-plane state (it slides and stretches over its floor); None:
        it stays where it lies. Only with ``sheet_m``.
    """

    def __init__(self, x_m: tuple[float, float], y_m: tuple[float, float], cell_m: float, surface: HeightFn,
                 base: HeightFn, soil: Soil, reach_m: float = 0.05, sheet_m: float | None = None,
                 sheet: Sheet | None = None) -> None:
        if sheet is not None and sheet_m is None:
            raise ValueError("only a loose sheet (sheet_m) slides over its floor")
        self.x_m, self.y_m, self.soil, self.reach_m = tuple(x_m), tuple(y_m), soil, reach_m
        self.loose, self.sheet = sheet_m is not None, sheet
        self.nx = int(np.ceil((x_m[1] - x_m[0]) / cell_m)) + 1
        self.ny = int(np.ceil((y_m[1] - y_m[0]) / cell_m)) + 1
        self.dx = (x_m[1] - x_m[0]) / (self.nx - 1)
        self.dy = (y_m[1] - y_m[0]) / (self.ny - 1)
        self.cell_area_m2 = self.dx * self.dy
        xs = x_m[0] + self.dx * np.arange(self.nx)
        ys = y_m[0] + self.dy * np.arange(self.ny)
        gx, gy = np.meshgrid(xs, ys)
        z0 = np.asarray(surface(gx, gy), dtype=float)
        # per cell: undeformed surface, rigid base, yield sinkage, plastic sinkage, void (m),
        # packed so that one gather serves a probe's window; a border of cells with no soil
        # (far below anything) lets windows run off the grid without clipping
        self._pad = int(np.ceil(reach_m / min(self.dx, self.dy))) + 2
        p, wide = self._pad, self.nx + 2 * self._pad
        cells = np.full((self.ny + 2 * p, wide, 5), -1.0)
        cells[..., 2:] = 0.0
        z_base = np.minimum(np.asarray(base(gx, gy), dtype=float), z0)
        cells[p:-p, p:-p, 0], cells[p:-p, p:-p, 1] = z0, z_base
        if sheet_m is not None:
            cells[p:-p, p:-p, 4] = np.maximum(z0 - sheet_m - z_base, 0.0)
        self._cells = cells.reshape(-1, 5)
        self._wide = wide
        self._origin = np.array([x_m[0] - p * self.dx, y_m[0] - p * self.dy])  # padded cell (0, 0)
        self._spacing = np.array([self.dx, self.dy])
        self.z0_m, self.base_m, self.yield_m, self.plastic_m, self.void_m = (cells[p:-p, p:-p, k] for k in range(5))
        self.top_m = float(z0.max())
        self.hfield: str | None = None  # the scene's height field that shows this grid
        self.shown_m = z0.copy()  # the surface that height field was last given (show_soil)
        self._trodden = np.zeros(1, dtype=np.bool_)  # the kernel marks it where it leaves prints
        self._low, self._high = np.array([x_m[0], y_m[0]]), np.array([x_m[1], y_m[1]])

    @property
    def surface_m(self) -> np.ndarray:
        """The visible surface: undeformed height minus the footprints, (ny, nx) m."""
        return self.z0_m - self.plastic_m

    def reset(self) -> None:
        """Untrodden again: no yield or plastic sinkage anywhere, a sheet back where it was laid."""
        self.yield_m[:] = 0.0
        self.plastic_m[:] = 0.0
        if self.sheet is not None:
            self.sheet.reset()
        self.trodden = True  # the height field still shows the old prints

    @property
    def trodden(self) -> bool:
        """Footprints changed since the height field was last written."""
        return bool(self._trodden[0])

    @trodden.setter
    def trodden(self, value: bool) -> None:
        self._trodden[0] = value

    def unshown_points(self, margin_cells: int = 2) -> np.ndarray:
        """World points (n, 3) of the height field's triangles that writing the present
        surface would move: over the cells changed since :func:`show_soil` and
        ``margin_cells`` around them (a vertex moves the triangles and normals of its
        neighbours), at the old and new surface and at the field's bottom (its side walls)."""
        surface = self.surface_m
        j, i = np.nonzero(surface != self.shown_m)
        if len(j) == 0:
            return np.empty((0, 3))
        steps = np.arange(-margin_cells, margin_cells + 1)
        j = np.clip((j[:, None, None] + steps[:, None]).ravel(), 0, self.ny - 1)
        i = np.clip((i[:, None, None] + steps).ravel(), 0, self.nx - 1)
        j, i = np.unique(np.column_stack([j, i]), axis=0).T
        x, y = self.x_m[0] + self.dx * i, self.y_m[0] + self.dy * j
        zs = [self.shown_m[j, i], surface[j, i], np.full(len(j), -SHOWN_BASE_M)]
        return np.vstack([np.column_stack([x, y, z]) for z in zs])

    @property
    def geometry(self) -> np.ndarray:
        """Where the packed cells lie, as the kernel reads it (``_OX`` ... ``_TOP``)."""
        return np.array([*self._origin, self.dx, self.dy, self._wide, *self._low, *self._high, self.top_m])


@dataclass(frozen=True)
class _Probe:
    """The lower surface of a round probe: a sphere, or an upright cylinder (flat disc)."""

    radius_m: float
    half_height_m: float | None  # None: a sphere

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
    one step, and a lagging stiff soil pumps energy into the robot), and :meth:`after_step`
    after ``mj_step2`` where a loose sheet lies (it reads what the rigid floor beneath the
    sheet carried). It sets the probes' bodies' ``xfrc_applied`` from the soil's response
    every step (those bodies' applied wrenches are the soil's alone) and accumulates the
    work done on the ground, the work of sliding the sheets and the stance slip.

    Parameters
    ----------
    grids : the soft patches.
    model : the compiled scene.
    probe_geoms : names of the geoms that touch the soil (all of one shape and size).
    sheets : solve the loose sheets' in-plane mechanics; False pins every sheet to its floor
        (the foot's grip on the sheet alone: for comparisons and timing).
    """

    def __init__(self, grids: Sequence[SoilGrid], model: mujoco.MjModel, probe_geoms: Sequence[str],
                 sheets: bool = True) -> None:
        self.grids = tuple(grids)
        if not self.grids:
            raise ValueError("a deformable ground needs at least one soil grid")
        self.geom_ids = np.array([model.geom(n).id for n in probe_geoms])
        probes = {_Probe.of_geom(model, g) for g in self.geom_ids}
        if len(probes) != 1:
            raise ValueError("soil probes must all have one shape and size")
        self.probe = probes.pop()
        if any(self.probe.radius_m > grid.reach_m for grid in self.grids):
            raise ValueError(f"soil probes of radius {self.probe.radius_m} m reach past the grids' borders")
        self.body_ids = model.geom_bodyid[self.geom_ids]
        n = len(self.geom_ids)
        self._cells, self._marks = TypedList(), TypedList()
        for grid in self.grids:
            self._cells.append(grid._cells)
            self._marks.append(grid._trodden)
        self._geometry = np.array([grid.geometry for grid in self.grids]).reshape(-1, 10)
        self._soils = np.array([grid.soil.row() for grid in self.grids]).reshape(-1, 8)
        # loose sheets: which grids pass a rigid load down through a sheet, and the sheets solved
        self._loose = np.array([grid.loose for grid in self.grids], dtype=np.bool_)
        self.sheets = tuple(grid.sheet for grid in self.grids if sheets and grid.sheet is not None)
        self._sheet_of = np.full(len(self.grids), -1, dtype=np.int64)
        # every sheet's nodes packed into one array (rows from _sheet_rows[q]) for the kernel
        sizes = [sheet.nx * sheet.ny for sheet in self.sheets]
        self._sheet_rows = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        self._sheet_nodes = np.zeros((int(self._sheet_rows[-1]), NODE_COLUMNS))
        self._sheet_totals = np.zeros((len(self.sheets), 2))
        self._sheet_geometry = np.zeros((len(self.sheets), 11))
        self._sheet_window = np.zeros((len(self.sheets), 4), dtype=np.int64)  # the nodes last relaxed
        self._steps = np.zeros(1, dtype=np.int64)  # physics steps so far: the passes' direction alternates
        for q, sheet in enumerate(self.sheets):
            self._sheet_of[next(g for g, grid in enumerate(self.grids) if grid.sheet is sheet)] = q
            sheet.adopt(self._sheet_nodes[self._sheet_rows[q]:self._sheet_rows[q + 1]], self._sheet_totals[q])
            self._sheet_geometry[q] = sheet.geometry
        self._any_loose = bool(self._loose.any())
        self._floor_geoms = (model.geom_condim == 1) & (model.geom_bodyid == 0)  # beneath a loose sheet
        # the probes' state between steps: body poses (the contact points' motion), contact
        # radius b, touching, shear displacement j off where each stance began (against the
        # sheet beneath, on a loose sheet), the rigid load carried beneath a sheet last step
        self._pose = np.empty((n, 12))  # per probe body: position (3), rotation matrix (9); NaN: not seen
        self._b_m = np.empty(n)
        self._touching = np.empty(n, dtype=np.bool_)
        self._shear_m = np.empty((n, 2))
        self._work_j = np.empty(1)
        self.rigid_load_n = np.empty(n)  # last step's load on the rigid floor beneath a sheet, per probe
        self.force_n = np.empty((n, 3))  # last force on each probe
        self.sinkage_m = np.empty(n)  # last deepest sinkage under each probe, m
        self.slip_m = np.empty(n)  # shear slip accumulated by each probe
        self.reset(grids=False)

    def reset(self, grids: bool = True) -> None:
        """No probe touching, nothing done on the ground yet; with ``grids`` the soil untrodden
        (and the sheets back where they were laid) too."""
        self._pose[:] = np.nan
        self._b_m[:] = self.probe.radius_m / 2
        self._touching[:] = False
        for state in (self._shear_m, self._work_j, self.rigid_load_n, self.force_n, self.sinkage_m, self.slip_m,
                      self._steps):
            state[:] = 0
        self._sheet_totals[:, 0] = 0.0  # the sheets' sliding work
        for grid in self.grids if grids else ():
            grid.reset()

    @property
    def work_j(self) -> float:
        """Work done on the ground by the probes so far, J (the sheets' sliding included)."""
        return float(self._work_j[0])

    @property
    def sheet_work_j(self) -> float:
        """Work dissipated sliding the loose sheets over their floors so far, J (part of :attr:`work_j`)."""
        return float(sum(sheet.work_j for sheet in self.sheets))

    def apply(self, data: mujoco.MjData, dt_s: float) -> None:
        """Soil forces on the probes for the coming step (writes ``data.xfrc_applied``), and
        the sheets' response to them."""
        p = self.probe
        flat_half = -1.0 if p.half_height_m is None else p.half_height_m
        _soil_step(self._cells, self._marks, self._geometry, self._soils, self._loose, p.radius_m, flat_half, dt_s,
                   self.geom_ids, self.body_ids, data.geom_xpos, data.xpos, data.xmat, data.xipos,
                   data.xfrc_applied, self._pose, self._b_m, self._touching, self._shear_m, self._work_j,
                   self.rigid_load_n, self.force_n, self.sinkage_m, self.slip_m, self._sheet_of,
                   self._sheet_rows, self._sheet_nodes, self._sheet_totals, self._sheet_geometry,
                   self._sheet_window, self._steps)

    def after_step(self, data: mujoco.MjData) -> None:
        """Read the normal load each probe put on the rigid floor beneath a loose sheet in
        the step just solved (``mj_step2``); the next :meth:`apply` passes it through the sheet."""
        if self._any_loose:
            contacts = data.contact
            _rigid_loads(self.geom_ids, self._floor_geoms, contacts.geom, contacts.efc_address, data.efc_force,
                         self.rigid_load_n)


@numba.njit(cache=True)
def _rigid_loads(geom_ids, floor_geoms, pairs, efc_address, efc_force, rigid_load_n) -> None:
    """Per probe, the normal force of its contacts with frictionless floors (condim 1: the
    contact's one constraint row is its normal force)."""
    rigid_load_n[:] = 0.0
    for c in range(len(efc_address)):
        if efc_address[c] < 0:
            continue
        g1, g2 = pairs[c, 0], pairs[c, 1]
        for k in range(len(geom_ids)):
            if (g1 == geom_ids[k] and floor_geoms[g2]) or (g2 == geom_ids[k] and floor_geoms[g1]):
                rigid_load_n[k] += efc_force[efc_address[c]]


@numba.njit(cache=True)
def _press(cells: np.ndarray, geometry: np.ndarray, soil: np.ndarray, cx: float, cy: float, cz: float,
           vz: float, radius: float, flat_half: float, b: float) -> tuple[float, float, float, float, bool]:
    """Load the cells of one grid under one probe (centre ``c``, rising at ``vz`` m/s; a
    sphere, or a flat disc ``flat_half`` below the centre when that is >= 0) and update
    their plastic state. Returns the normal force (N), the shear strength (N), the contact
    area (m^2), the deepest sinkage (m) and whether a print changed."""
    ox, oy, dx, dy = geometry[_OX], geometry[_OY], geometry[_DX], geometry[_DY]
    wide = int(geometry[_WIDE])
    kphi, kc, n, ke = soil[_KPHI], soil[_KC], soil[_N], soil[_KE]
    i0, j0 = int(np.floor((cx - radius - ox) / dx)), int(np.floor((cy - radius - oy) / dy))
    wx, wy = int(np.ceil(2.0 * radius / dx)) + 1, int(np.ceil(2.0 * radius / dy)) + 1
    r2 = radius * radius
    normal = strength = count = deepest = 0.0
    trodden = False
    for j in range(j0, j0 + wy):
        dy2 = (oy + dy * j - cy) ** 2
        for i in range(i0, i0 + wx):
            d2 = (ox + dx * i - cx) ** 2 + dy2
            if d2 >= r2:
                continue
            c = j * wide + i
            z0, plastic = cells[c, 0], cells[c, 3]
            bottom = cz - flat_half if flat_half >= 0.0 else cz - np.sqrt(r2 - d2)
            s = min(z0 - bottom, z0 - cells[c, 1])  # below the surface, at most down to the base
            if s <= plastic:
                continue
            if s > cells[c, 2]:  # virgin loading: the yield point moves out along the Bekker curve
                pressure = _bekker_pa(kphi, kc, n, s - cells[c, 4], b)
                cells[c, 2], cells[c, 3] = s, max(s - pressure / ke, 0.0)
                trodden = True
            else:  # unloading / reloading along the elastic line
                pressure = ke * (s - plastic)
            normal += max(pressure - soil[_DAMP] * vz, 0.0)
            strength += soil[_COH] + soil[_TANPHI] * pressure
            count += 1.0
            deepest = max(deepest, s)
    area = dx * dy
    return normal * area, strength * area, count * area, deepest, trodden


@numba.njit(cache=True)
def _material_step(pose: np.ndarray, x: np.ndarray, r: np.ndarray, px: float, py: float, pz: float
                   ) -> tuple[float, float, float]:
    """Displacement since the last step of the body point now at ``p`` (body at ``x``,
    rotation ``r`` row-major now; ``pose`` = last step's position and rotation, NaN before
    the first step: then zero). Stores the present pose in ``pose``."""
    dx, dy, dz = px - x[0], py - x[1], pz - x[2]
    rel0 = r[0] * dx + r[3] * dy + r[6] * dz  # body frame: R^T (p - x)
    rel1 = r[1] * dx + r[4] * dy + r[7] * dz
    rel2 = r[2] * dx + r[5] * dy + r[8] * dz
    sx = sy = sz = 0.0
    if not np.isnan(pose[0]):
        sx = px - (pose[0] + pose[3] * rel0 + pose[4] * rel1 + pose[5] * rel2)
        sy = py - (pose[1] + pose[6] * rel0 + pose[7] * rel1 + pose[8] * rel2)
        sz = pz - (pose[2] + pose[9] * rel0 + pose[10] * rel1 + pose[11] * rel2)
    pose[:3] = x
    pose[3:] = r
    return sx, sy, sz


@numba.njit(cache=True)
def _soil_step(cells, marks, geometry, soils, loose, radius, flat_half, dt, geom_ids, body_ids, geom_xpos, xpos,
               xmat, xipos, xfrc_applied, pose, b_m, touching, shear_m, work_j, rigid_load_n, force_n, sinkage_m,
               slip_m, sheet_of, sheet_rows, sheet_nodes, sheet_totals, sheet_geometry, sheet_window, steps) -> None:
    """One physics step of soil on every probe, then of the loose sheets under them: see
    :class:`DeformableGround`."""
    reach = radius if flat_half < 0.0 else flat_half
    n = len(geom_ids)
    on_sheet = np.full(n, -1, dtype=np.int64)  # the sheet each probe stands on this step, and its node
    on_node = np.zeros(n, dtype=np.int64)
    for k in range(n):
        g_id, b_id = geom_ids[k], body_ids[k]
        # the probe's underside now, and how far that material point of the body moved since last step
        px, py, pz = geom_xpos[g_id, 0], geom_xpos[g_id, 1], geom_xpos[g_id, 2] - reach
        sx, sy, sz = _material_step(pose[k], xpos[b_id], xmat[b_id], px, py, pz)
        normal = strength = area = janosi = deepest = 0.0
        loose_g = -1
        for g in range(len(cells)):
            geo = geometry[g]
            if (pz >= geo[_TOP] or px <= geo[_LOX] - radius or px >= geo[_HIX] + radius
                    or py <= geo[_LOY] - radius or py >= geo[_HIY] + radius):
                continue
            fn, ts, a_g, s, trod = _press(cells[g], geo, soils[g], px, py, pz + reach, sz / dt, radius,
                                          flat_half, b_m[k])
            normal += fn
            strength += ts
            area += a_g
            janosi += ts * soils[g, _JANOSI]
            deepest = max(deepest, s)
            if trod:
                marks[g][0] = True
            if a_g > 0.0 and loose[g]:
                loose_g = g
        fx = fy = 0.0
        carried = normal  # the load this probe passes down into a sheet's floor
        if area > 0.0:
            if loose_g >= 0:  # the rigid floor's share of the load presses the sheet too
                carried += rigid_load_n[k]
                strength += soils[loose_g, _TANPHI] * rigid_load_n[k]
                janosi += soils[loose_g, _TANPHI] * rigid_load_n[k] * soils[loose_g, _JANOSI]
            b_m[k] = np.sqrt(area / np.pi)
            if touching[k]:  # shear displacement: the contact point's motion over the stance
                shear_m[k, 0] += sx
                shear_m[k, 1] += sy
            else:
                shear_m[k, 0] = shear_m[k, 1] = 0.0
            touching[k] = True
            tangent = 0.0  # the shear force's slope against the foot's displacement, N/m
            if strength > 0.0:
                janosi_m = janosi / strength
                size = np.hypot(shear_m[k, 0], shear_m[k, 1])
                limit = _SLIP_JANOSI * janosi_m
                if size > limit:  # past the elastic range the foot slips
                    slip_m[k] += size - limit
                    shear_m[k, 0] *= limit / size
                    shear_m[k, 1] *= limit / size
                    size = limit
                else:
                    tangent = strength / janosi_m * np.exp(-size / janosi_m)
                magnitude = strength * -np.expm1(-size / janosi_m) / max(size, 1e-12)
                fx, fy = -shear_m[k, 0] * magnitude, -shear_m[k, 1] * magnitude
            if loose_g >= 0 and sheet_of[loose_g] >= 0:  # the foot's reaction pulls the sheet's nearest node
                q = sheet_of[loose_g]
                on_sheet[k] = q
                on_node[k] = _load_sheet_node(sheet_nodes[sheet_rows[q]:sheet_rows[q + 1]], sheet_geometry[q], px, py,
                                       carried, -fx, -fy, tangent)
        else:
            touching[k] = False
        work_j[0] -= fx * sx + fy * sy + normal * sz
        force_n[k, 0], force_n[k, 1], force_n[k, 2] = fx, fy, normal
        sinkage_m[k] = deepest
        # the force acts at the underside: its moment about the body's centre of mass
        ax, ay, az = px - xipos[b_id, 0], py - xipos[b_id, 1], pz - xipos[b_id, 2]
        w = xfrc_applied[b_id]
        w[0], w[1], w[2] = fx, fy, normal
        w[3], w[4], w[5] = ay * normal - az * fy, az * fx - ax * normal, ax * fy - ay * fx
    steps[0] += 1
    for q in range(len(sheet_geometry)):
        nodes = sheet_nodes[sheet_rows[q]:sheet_rows[q + 1]]
        feet = on_node[on_sheet == q]
        if len(feet) > 0:
            _sheet_window(sheet_geometry[q], feet, _SHEET_MARGIN_M, sheet_window[q])
        elif sheet_totals[q, SHEET_MOVED] < _SHEET_REST_M:
            continue
        _begin_sheet_step(nodes, sheet_geometry[q], sheet_window[q])
        sweep_sheet(nodes, sheet_geometry[q], sheet_totals[q], sheet_window[q], steps[0] % 2 == 1)
        for k in range(n):
            if on_sheet[k] == q:  # the sheet moved under the foot: the foot's shear against it shrinks
                mx, my = _unload_sheet_node(nodes, on_node[k])
                shear_m[k, 0] -= mx
                shear_m[k, 1] -= my


# --------------------------------------------------------------------------- loose sheets


# a loose sheet (sim.terrain.sheet): columns of its geometry row ...
_SOX, _SOY, _SDX, _SDY, _SNX, _SNY, _K1, _K2, _MU, _OWN, _STICK = range(11)
# ... of its node rows: displacement, floor anchor, the feet's shear force on it and the
# field at the step's start (x, y each), the feet's normal load, their shear tangent ...
(SHEET_UX, SHEET_UY, SHEET_AX, SHEET_AY, SHEET_FX, SHEET_FY, SHEET_SX, SHEET_SY, SHEET_LOAD,
 SHEET_TANGENT) = range(10)
NODE_COLUMNS = 10
SHEET_WORK, SHEET_MOVED = range(2)  # ... and of its totals


def sheet_geometry(x0_m: float, y0_m: float, dx_m: float, dy_m: float, nx: int, ny: int, k1_n_m: float,
                   k2_n_m: float, floor_friction: float, own_weight_n: float, stick_m: float) -> np.ndarray:
    """A sheet's geometry row as the kernel reads it: node grid origin and spacing (m),
    its size, the lattice springs (N/m), the floor friction, a node's own weight (N), the
    stick range (m)."""
    return np.array([x0_m, y0_m, dx_m, dy_m, nx, ny, k1_n_m, k2_n_m, floor_friction, own_weight_n, stick_m])


@numba.njit(cache=True)
def sheet_node(geometry: np.ndarray, x: float, y: float) -> int:
    """Index of the node nearest to (x, y) (clamped onto the sheet)."""
    nx, ny = int(geometry[_SNX]), int(geometry[_SNY])
    i = min(max(int(np.floor((x - geometry[_SOX]) / geometry[_SDX] + 0.5)), 0), nx - 1)
    j = min(max(int(np.floor((y - geometry[_SOY]) / geometry[_SDY] + 0.5)), 0), ny - 1)
    return j * nx + i


@numba.njit(cache=True)
def _relax_sheet_node(nodes: np.ndarray, geometry: np.ndarray, c: int, i: int, j: int) -> float:
    """Gauss-Seidel update of node ``c`` = (i, j): membrane springs to its neighbours'
    present displacements, the feet's force (linearised: ``force - tangent (u - start)``)
    and the floor's bristle friction; returns the friction work of its slide (J)."""
    u, anchor = nodes[:, SHEET_UX:SHEET_UY + 1], nodes[:, SHEET_AX:SHEET_AY + 1]
    force_x, force_y, tangent = nodes[c, SHEET_FX], nodes[c, SHEET_FY], nodes[c, SHEET_TANGENT]
    start_x, start_y, load_n = nodes[c, SHEET_SX], nodes[c, SHEET_SY], nodes[c, SHEET_LOAD]
    nx, ny = int(geometry[_SNX]), int(geometry[_SNY])
    k1, k2 = geometry[_K1], geometry[_K2]
    axx, ayy, axy = tangent, tangent, 0.0  # the node's stiffness (2 x 2, symmetric; the feet's is isotropic) ...
    bx, by = force_x + tangent * start_x, force_y + tangent * start_y  # ... and its load
    # nearest neighbours along x and along y: each cell gives k1 / 2 to each of its four sides,
    # so a side on the sheet's edge (one cell) has half an inner side's stiffness
    kx = 0.5 * k1 * ((j > 0) + (j < ny - 1))
    ky = 0.5 * k1 * ((i > 0) + (i < nx - 1))
    for di in (-1, 1):
        if 0 <= i + di < nx:
            axx += kx
            bx += kx * u[c + di, 0]
        if 0 <= j + di < ny:
            ayy += ky
            by += ky * u[c + di * nx, 1]
    for di in (-1, 1):  # diagonals: k2 e e^T with e = (di, dj) / sqrt(2)
        for dj in (-1, 1):
            if 0 <= i + di < nx and 0 <= j + dj < ny:
                n = c + dj * nx + di
                s = 0.5 * k2
                along = u[n, 0] + di * dj * u[n, 1]
                axx += s
                ayy += s
                axy += s * di * dj
                bx += s * along
                by += s * di * dj * along
    mu_n, stick = geometry[_MU] * (load_n + geometry[_OWN]), geometry[_STICK]
    kf = mu_n / stick  # sticking: a bristle of this stiffness to the anchor
    ax, ay = anchor[c, 0], anchor[c, 1]
    det = (axx + kf) * (ayy + kf) - axy * axy
    tx = ((ayy + kf) * (bx + kf * ax) - axy * (by + kf * ay)) / det
    ty = ((axx + kf) * (by + kf * ay) - axy * (bx + kf * ax)) / det
    ex, ey = tx - ax, ty - ay
    reach = np.hypot(ex, ey)
    if reach <= stick:
        u[c, 0], u[c, 1] = tx, ty
        return 0.0
    ex, ey = ex / reach, ey / reach  # sliding: the floor holds back with mu N, against the slide
    bx, by = bx - mu_n * ex, by - mu_n * ey
    det = axx * ayy - axy * axy
    ux, uy = (ayy * bx - axy * by) / det, (axx * by - axy * bx) / det
    nax, nay = ux - stick * ex, uy - stick * ey  # the anchor follows, a stick range behind
    slide = np.hypot(nax - ax, nay - ay)
    u[c, 0], u[c, 1] = ux, uy
    anchor[c, 0], anchor[c, 1] = nax, nay
    return mu_n * slide


@numba.njit(cache=True)
def sweep_sheet(nodes: np.ndarray, geometry: np.ndarray, totals: np.ndarray, window: np.ndarray, backward: bool) -> None:
    """One Gauss-Seidel pass over the nodes in ``window`` (i0, i1, j0, j1, inclusive; the
    rest hold where they are), backward or forward (alternate them: a symmetric sweep),
    under the loads in ``nodes`` (the feet's normal load, N, their shear force at the
    step's start, N, and its tangent, N/m, about the field at the step's start). Adds the
    sliding work to ``totals`` and stores the largest node move there."""
    nx = int(geometry[_SNX])
    i0, i1, j0, j1 = window[0], window[1], window[2], window[3]
    wide = i1 - i0 + 1
    count = wide * (j1 - j0 + 1)
    largest = 0.0
    for step in range(count):
        k = count - 1 - step if backward else step
        i, j = i0 + k % wide, j0 + k // wide
        c = j * nx + i
        before_x, before_y = nodes[c, SHEET_UX], nodes[c, SHEET_UY]
        totals[SHEET_WORK] += _relax_sheet_node(nodes, geometry, c, i, j)
        largest = max(largest, abs(nodes[c, SHEET_UX] - before_x), abs(nodes[c, SHEET_UY] - before_y))
    totals[SHEET_MOVED] = largest


@numba.njit(cache=True)
def _load_sheet_node(nodes: np.ndarray, geometry: np.ndarray, x: float, y: float, load_n: float, force_x: float,
              force_y: float, tangent_n_m: float) -> int:
    """A foot at (x, y) loads its nearest node: normal load (N), shear force on the sheet
    (N) and that force's tangent (N/m) add up. Returns the node."""
    c = sheet_node(geometry, x, y)
    nodes[c, SHEET_LOAD] += load_n
    nodes[c, SHEET_FX] += force_x
    nodes[c, SHEET_FY] += force_y
    nodes[c, SHEET_TANGENT] += tangent_n_m
    return c


@numba.njit(cache=True)
def _begin_sheet_step(nodes: np.ndarray, geometry: np.ndarray, window: np.ndarray) -> None:
    """The field at the step's start over the nodes a pass in ``window`` will move (the
    feet's nodes among them), for the feet's linearised force."""
    nx = int(geometry[_SNX])
    for j in range(window[2], window[3] + 1):
        for c in range(j * nx + window[0], j * nx + window[1] + 1):
            nodes[c, SHEET_SX] = nodes[c, SHEET_UX]
            nodes[c, SHEET_SY] = nodes[c, SHEET_UY]


@numba.njit(cache=True)
def _unload_sheet_node(nodes: np.ndarray, c: int) -> tuple[float, float]:
    """Clear the feet's loads on node ``c`` after a pass; returns how far it moved in the step (m)."""
    nodes[c, SHEET_LOAD] = nodes[c, SHEET_TANGENT] = nodes[c, SHEET_FX] = nodes[c, SHEET_FY] = 0.0
    return nodes[c, SHEET_UX] - nodes[c, SHEET_SX], nodes[c, SHEET_UY] - nodes[c, SHEET_SY]


@numba.njit(cache=True)
def _sheet_window(geometry: np.ndarray, nodes: np.ndarray, margin_m: float, window: np.ndarray) -> None:
    """The nodes within ``margin_m`` of the bounding box of ``nodes`` (indices), clamped to
    the sheet, into ``window`` (i0, i1, j0, j1)."""
    nx, ny = int(geometry[_SNX]), int(geometry[_SNY])
    mi, mj = int(np.ceil(margin_m / geometry[_SDX])), int(np.ceil(margin_m / geometry[_SDY]))
    i0, i1, j0, j1 = nx, -1, ny, -1
    for c in nodes:
        i, j = c % nx, c // nx
        i0, i1, j0, j1 = min(i0, i), max(i1, i), min(j0, j), max(j1, j)
    window[0], window[1] = max(i0 - mi, 0), min(i1 + mi, nx - 1)
    window[2], window[3] = max(j0 - mj, 0), min(j1 + mj, ny - 1)


def show_soil(model: mujoco.MjModel, grids: Sequence[SoilGrid]) -> list[int]:
    """Write the visible surface of each grid (footprints included) into its height field;
    returns the ids of the height fields that changed (a renderer re-uploads those)."""
    changed = []
    for grid in grids:
        if grid.hfield is None:
            continue
        h = model.hfield(grid.hfield).id
        adr, top = model.hfield_adr[h], model.hfield_size[h, 2]
        grid.shown_m = grid.surface_m
        model.hfield_data[adr : adr + grid.nx * grid.ny] = (np.maximum(grid.shown_m, 0.0) / top).ravel()
        grid.trodden = False
        changed.append(int(h))
    return changed
