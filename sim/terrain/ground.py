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
import numpy as np
from numba.typed import List as TypedList

from sim.terrain.kernels import NODE_COLUMNS, bekker_pa, rigid_loads, soil_step

if TYPE_CHECKING:
    from sim.terrain.sheet import Sheet


SHOWN_BASE_M = 1e-3  # the height field showing a grid reaches this far below z = 0, m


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
        return bekker_pa(self.bekker_kphi, self.bekker_kc, self.bekker_n, sinkage_m, b_m)

    def row(self) -> np.ndarray:
        """The parameters as the kernel reads them (``_SOIL_*`` columns)."""
        return np.array([self.bekker_kphi, self.bekker_kc, self.bekker_n, self.elastic_k_pa_m, self.damping_pa_s_m,
                         self.cohesion_pa, np.tan(np.deg2rad(self.friction_deg)), self.janosi_m])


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

    def sheet_under_m(self, x: float, y: float) -> np.ndarray:
        """What the loose sheets do at (x, y), m (3,): the displacement (x, y) of the node
        nearest there of the sheet lying under it (0 where none does), and the largest
        displacement of any sheet."""
        out = np.zeros(3)
        for sheet in self.sheets:
            (x0, x1), (y0, y1) = sheet.x_m, sheet.y_m
            if x0 <= x <= x1 and y0 <= y <= y1:
                out[:2] = sheet.displacement_at(x, y)
            out[2] = max(out[2], sheet.largest_m())
        return out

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
        soil_step(self._cells, self._marks, self._geometry, self._soils, self._loose, p.radius_m, flat_half, dt_s,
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
            rigid_loads(self.geom_ids, self._floor_geoms, contacts.geom, contacts.efc_address, data.efc_force,
                         self.rigid_load_n)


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
