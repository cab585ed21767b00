"""A loose sheet's in-plane mechanics: the fabric slides and stretches over its floor.

A fabric lying loose on the floor (or on block tops) is a membrane with an in-plane
displacement field ``u`` (m) on a grid of a few cm, relative to where it was laid. Each
node of the grid is held by

- the **membrane**: a square lattice of linear springs, per cell ``k1 / 2`` on each side
  and ``k2 = k1 / 2`` on each diagonal (so ``k1`` between inner neighbours), which is an
  isotropic plane-stress sheet of in-plane stiffness ``E t = 4 k1 / 3`` (N/m) and Poisson
  ratio 1/3 for any spacing (Hrennikoff's lattice: in 2-D the springs of a continuum do
  not depend on the spacing). It is linear in compression too: a cloth would wrinkle
  instead (tension field theory); a tension-only lattice is no fix (slack lateral springs
  soften its uniaxial stretch by a third), a relaxed-energy membrane (Pipkin) would be;
- **floor friction**: Coulomb, ``mu_sf`` times the normal load the node passes down (the
  feet's load on it and the sheet's own weight), regularised as a bristle: the node
  sticks elastically within ``stick_m`` of its anchor on the floor and slides past it,
  dragging the anchor at exactly ``mu_sf N`` (the work of that slide is dissipated);
- the **feet** that stand on it: each pulls its nearest node with the foot's shear force
  (the Janosi-Hanamoto shear of :mod:`sim.terrain.ground`, foot on sheet), linearised
  about the step's start by the shear curve's tangent, so foot and sheet are solved as
  two compliances in series.

The sheet is massless (a light cloth of ~0.1 kg/m^2 under forces of newtons): each
physics step relaxes it towards equilibrium by one Gauss-Seidel pass, forward and
backward on alternate steps, warm started from the last step's field (the loads change
over hundreds of steps; a foot's own node settles within a few). A pass covers the nodes
within a margin of the feet on the sheet (the rest hold where they are: their floor
friction and the membrane beyond carry what little reaches them) and goes on after the
last foot lifts until the sheet is at rest. Nothing here is random.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from sim.energy import G_M_S2


@dataclass(frozen=True)
class SheetMechanics:
    """One loose sheet's in-plane parameters, SI units."""

    membrane_n_m: float  # in-plane stiffness E t (modulus x thickness), N/m
    floor_friction: float  # Coulomb coefficient of the sheet on its floor, mu_sf
    areal_density_kg_m2: float  # the sheet's weight per area, kg/m^2
    stick_m: float  # regularised stick range of the floor friction, m

    def __post_init__(self) -> None:
        for name in ("membrane_n_m", "floor_friction", "areal_density_kg_m2", "stick_m"):
            if not getattr(self, name) > 0:  # a weightless or frictionless node would have no stiffness at all
                raise ValueError(f"sheet mechanics: {name} must be > 0, got {getattr(self, name)}")

    @property
    def spring_n_m(self) -> tuple[float, float]:
        """The lattice's nearest and diagonal spring constants (k1, k2), N/m."""
        k1 = 0.75 * self.membrane_n_m
        return k1, 0.5 * k1


# columns of Sheet.geometry
_SOX, _SOY, _SDX, _SDY, _SNX, _SNY, _K1, _K2, _MU, _OWN, _STICK = range(11)


class Sheet:
    """The displacement field of one loose sheet over the rectangle ``x_m`` x ``y_m``:
    nodes at ``x0 + i dx``, ``y0 + j dy`` (at most ``cell_m`` apart), arrays (ny * nx, 2)
    row-major (row j along y)."""

    def __init__(self, x_m: tuple[float, float], y_m: tuple[float, float], cell_m: float,
                 mechanics: SheetMechanics) -> None:
        self.x_m, self.y_m, self.mechanics = tuple(x_m), tuple(y_m), mechanics
        self.nx = max(int(np.ceil((x_m[1] - x_m[0]) / cell_m)), 1) + 1
        self.ny = max(int(np.ceil((y_m[1] - y_m[0]) / cell_m)), 1) + 1
        self.dx = (x_m[1] - x_m[0]) / (self.nx - 1)
        self.dy = (y_m[1] - y_m[0]) / (self.ny - 1)
        n = self.nx * self.ny
        self.u_m = np.zeros((n, 2))  # displacement of each node from where the sheet was laid
        self.anchor_m = np.zeros((n, 2))  # where each node's floor contact sticks
        self.work_j = np.zeros(1)  # work dissipated sliding the sheet over its floor so far
        self.moved = np.zeros(1)  # largest node move of the last sweep, m (0: at rest)
        k1, k2 = mechanics.spring_n_m
        own_n = mechanics.areal_density_kg_m2 * G_M_S2 * self.dx * self.dy  # a node's own weight
        self.geometry = np.array([x_m[0], y_m[0], self.dx, self.dy, self.nx, self.ny, k1, k2,
                                  mechanics.floor_friction, own_n, mechanics.stick_m])

    def reset(self) -> None:
        """Back where it was laid, at rest."""
        for state in (self.u_m, self.anchor_m, self.work_j, self.moved):
            state[:] = 0.0

    def field_m(self) -> np.ndarray:
        """The displacement field (ny, nx, 2), m (a copy)."""
        return self.u_m.reshape(self.ny, self.nx, 2).copy()

    def largest_m(self) -> float:
        """The largest node displacement now, m."""
        return float(np.sqrt((self.u_m ** 2).sum(axis=1).max()))

    def displacement_at(self, x: float, y: float) -> np.ndarray:
        """Displacement (2,) of the node nearest to (x, y), m."""
        return self.u_m[_node(self.geometry, x, y)].copy()


@numba.njit(cache=True)
def _node(geometry: np.ndarray, x: float, y: float) -> int:
    """Index of the node nearest to (x, y) (clamped onto the sheet)."""
    nx, ny = int(geometry[_SNX]), int(geometry[_SNY])
    i = min(max(int(np.floor((x - geometry[_SOX]) / geometry[_SDX] + 0.5)), 0), nx - 1)
    j = min(max(int(np.floor((y - geometry[_SOY]) / geometry[_SDY] + 0.5)), 0), ny - 1)
    return j * nx + i


@numba.njit(cache=True)
def _relax_node(u: np.ndarray, anchor: np.ndarray, geometry: np.ndarray, c: int, i: int, j: int,
                load_n: float, force_x: float, force_y: float, tangent: float, start_x: float, start_y: float
                ) -> float:
    """Gauss-Seidel update of node ``c`` = (i, j): membrane springs to its neighbours'
    present displacements, the feet's force (linearised: ``force - tangent (u - start)``)
    and the floor's bristle friction; returns the friction work of its slide (J)."""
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
def sweep(u: np.ndarray, anchor: np.ndarray, geometry: np.ndarray, load_n: np.ndarray, force_n: np.ndarray,
          tangent_n_m: np.ndarray, start_m: np.ndarray, work_j: np.ndarray, moved: np.ndarray, window: np.ndarray,
          backward: bool) -> None:
    """One Gauss-Seidel pass over the nodes in ``window`` (i0, i1, j0, j1, inclusive; the
    rest hold where they are), backward or forward (alternate them: a symmetric sweep).
    Per node: ``load_n`` (n,) the normal load passed down by the feet, N; ``force_n`` (n, 2)
    their shear force on it at the step's start, N; ``tangent_n_m`` (n,) its slope, N/m;
    ``start_m`` (n, 2) the field at the step's start. Adds the sliding work to ``work_j``
    and stores the largest node move in ``moved``."""
    nx = int(geometry[_SNX])
    i0, i1, j0, j1 = window[0], window[1], window[2], window[3]
    wide = i1 - i0 + 1
    count = wide * (j1 - j0 + 1)
    largest = 0.0
    for step in range(count):
        k = count - 1 - step if backward else step
        i, j = i0 + k % wide, j0 + k // wide
        c = j * nx + i
        before_x, before_y = u[c, 0], u[c, 1]
        work_j[0] += _relax_node(u, anchor, geometry, c, i, j, load_n[c], force_n[c, 0], force_n[c, 1],
                                 tangent_n_m[c], start_m[c, 0], start_m[c, 1])
        largest = max(largest, abs(u[c, 0] - before_x), abs(u[c, 1] - before_y))
    moved[0] = largest


@numba.njit(cache=True)
def window_around(geometry: np.ndarray, nodes: np.ndarray, margin_m: float, window: np.ndarray) -> None:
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
