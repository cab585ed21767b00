"""The compiled kernels of the deformable ground (``sim.terrain.ground``) and its loose
sheets (``sim.terrain.sheet``), in one module: numba's cache keys a compiled function on
its own file only, so a kernel that calls a kernel of another file could run stale
compiled code after that file changed (``tests/sim/terrain/test_kernels.py`` holds it).

Everything is numpy arrays and scalars; nothing here is random. The physics and its
sources are in ``sim.terrain.ground``'s docstring and ``sim/terrain/README.md``.
"""

from __future__ import annotations

import numba
import numpy as np

_SLIP_JANOSI = 4.0  # elastic shear range, in Janosi moduli: 1 - exp(-4) = 98 % of the strength
_SHEET_REST_M = 1e-7  # a sheet no foot stands on whose last sweep moved no node this far is at rest, m
_SHEET_MARGIN_M = 0.3  # a sheet is relaxed this far around the feet on it, m
_KPHI, _KC, _N, _KE, _DAMP, _COH, _TANPHI, _JANOSI = range(8)  # columns of Soil.row()
_OX, _OY, _DX, _DY, _WIDE, _LOX, _LOY, _HIX, _HIY, _TOP = range(10)  # columns of SoilGrid.geometry


@numba.njit(cache=True)
def bekker_pa(kphi: float, kc: float, n: float, sinkage_m: float, b_m: float) -> float:
    return (kc / b_m + kphi) * max(sinkage_m, 0.0) ** n


@numba.njit(cache=True)
def rigid_loads(geom_ids, floor_geoms, pairs, efc_address, efc_force, rigid_load_n) -> None:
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
                pressure = bekker_pa(kphi, kc, n, s - cells[c, 4], b)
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
def soil_step(cells, marks, geometry, soils, loose, radius, flat_half, dt, geom_ids, body_ids, geom_xpos, xpos,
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
def _relax_sheet_node(nodes: np.ndarray, c: int, i: int, j: int, nx: int, ny: int, k1: float, k2: float,
                      friction: float, own_n: float, stick: float) -> float:
    """Gauss-Seidel update of node ``c`` = (i, j) of an ``nx`` x ``ny`` sheet (lattice
    springs ``k1``, ``k2``, N/m; floor friction, a node's own weight, N, stick range, m):
    membrane springs to its neighbours' present displacements, the feet's force
    (linearised: ``force - tangent (u - start)``) and the floor's bristle friction; returns
    the friction work of its slide (J)."""
    tangent = nodes[c, SHEET_TANGENT]
    axx, ayy, axy = tangent, tangent, 0.0  # the node's stiffness (2 x 2, symmetric; the feet's is isotropic) ...
    bx = nodes[c, SHEET_FX] + tangent * nodes[c, SHEET_SX]  # ... and its load
    by = nodes[c, SHEET_FY] + tangent * nodes[c, SHEET_SY]
    # nearest neighbours along x and along y: each cell gives k1 / 2 to each of its four sides,
    # so a side on the sheet's edge (one cell) has half an inner side's stiffness
    kx = 0.5 * k1 * ((j > 0) + (j < ny - 1))
    ky = 0.5 * k1 * ((i > 0) + (i < nx - 1))
    left, right, below, above = i > 0, i < nx - 1, j > 0, j < ny - 1
    if left:
        axx += kx
        bx += kx * nodes[c - 1, SHEET_UX]
    if below:
        ayy += ky
        by += ky * nodes[c - nx, SHEET_UY]
    if right:
        axx += kx
        bx += kx * nodes[c + 1, SHEET_UX]
    if above:
        ayy += ky
        by += ky * nodes[c + nx, SHEET_UY]
    # diagonals: k2 e e^T with e = (di, dj) / sqrt(2), summed in the order (-1, -1), (-1, 1),
    # (1, -1), (1, 1); ``sign`` = di dj
    s = 0.5 * k2
    for on, n, sign in ((left and below, c - nx - 1, 1.0), (left and above, c + nx - 1, -1.0),
                        (right and below, c - nx + 1, -1.0), (right and above, c + nx + 1, 1.0)):
        if on:
            along = nodes[n, SHEET_UX] + sign * nodes[n, SHEET_UY]
            axx += s
            ayy += s
            axy += sign * s
            bx += s * along
            by += sign * s * along
    mu_n = friction * (nodes[c, SHEET_LOAD] + own_n)
    kf = mu_n / stick  # sticking: a bristle of this stiffness to the anchor
    ax, ay = nodes[c, SHEET_AX], nodes[c, SHEET_AY]
    det = (axx + kf) * (ayy + kf) - axy * axy
    tx = ((ayy + kf) * (bx + kf * ax) - axy * (by + kf * ay)) / det
    ty = ((axx + kf) * (by + kf * ay) - axy * (bx + kf * ax)) / det
    ex, ey = tx - ax, ty - ay
    reach = np.hypot(ex, ey)
    if reach <= stick:
        nodes[c, SHEET_UX], nodes[c, SHEET_UY] = tx, ty
        return 0.0
    ex, ey = ex / reach, ey / reach  # sliding: the floor holds back with mu N, against the slide
    bx, by = bx - mu_n * ex, by - mu_n * ey
    det = axx * ayy - axy * axy
    ux, uy = (ayy * bx - axy * by) / det, (axx * by - axy * bx) / det
    nax, nay = ux - stick * ex, uy - stick * ey  # the anchor follows, a stick range behind
    slide = np.hypot(nax - ax, nay - ay)
    nodes[c, SHEET_UX], nodes[c, SHEET_UY] = ux, uy
    nodes[c, SHEET_AX], nodes[c, SHEET_AY] = nax, nay
    return mu_n * slide


@numba.njit(cache=True)
def sweep_sheet(nodes: np.ndarray, geometry: np.ndarray, totals: np.ndarray, window: np.ndarray, backward: bool) -> None:
    """One Gauss-Seidel pass over the nodes in ``window`` (i0, i1, j0, j1, inclusive; the
    rest hold where they are), row by row, backward or forward (alternate them: a
    symmetric sweep), under the loads in ``nodes`` (the feet's normal load, N, their shear
    force at the step's start, N, and its tangent, N/m, about the field at the step's
    start). Adds the sliding work to ``totals`` and stores the largest node move there."""
    nx, ny = int(geometry[_SNX]), int(geometry[_SNY])
    k1, k2, friction, own_n, stick = geometry[_K1], geometry[_K2], geometry[_MU], geometry[_OWN], geometry[_STICK]
    i0, i1, j0, j1 = window[0], window[1], window[2], window[3]
    largest = 0.0
    for row in range(j1 - j0 + 1):
        j = j1 - row if backward else j0 + row
        for column in range(i1 - i0 + 1):
            i = i1 - column if backward else i0 + column
            c = j * nx + i
            before_x, before_y = nodes[c, SHEET_UX], nodes[c, SHEET_UY]
            totals[SHEET_WORK] += _relax_sheet_node(nodes, c, i, j, nx, ny, k1, k2, friction, own_n, stick)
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
