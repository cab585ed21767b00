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

The relaxation is compiled (numba) and lives in :mod:`sim.terrain.ground`, inside the
soil kernel that calls it: numba's on-disk cache keys a function on its own file only,
so a kernel here would leave the soil kernel running a stale copy after an edit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.energy import G_M_S2
from sim.terrain.kernels import (NODE_COLUMNS, SHEET_AX, SHEET_AY, SHEET_FX, SHEET_FY, SHEET_LOAD, SHEET_MOVED,
                                 SHEET_SX, SHEET_SY, SHEET_UX, SHEET_UY, SHEET_WORK, sheet_geometry, sheet_node,
                                 sweep_sheet)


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


def node_counts(x_m: tuple[float, float], y_m: tuple[float, float], cell_m: float) -> tuple[int, int]:
    """(nx, ny): the nodes along x and y of a sheet over ``x_m`` x ``y_m``, at most
    ``cell_m`` apart."""
    return tuple(max(int(np.ceil((b - a) / cell_m)), 1) + 1 for a, b in (x_m, y_m))


class Sheet:
    """The displacement field of one loose sheet over the rectangle ``x_m`` x ``y_m``:
    nodes at ``x0 + i dx``, ``y0 + j dy`` (at most ``cell_m`` apart), row-major (row j
    along y). Its state is one array per node row (``nodes``, ``NODE_COLUMNS`` columns)
    and two totals, so that a ground can pack every sheet it solves into one array
    (:meth:`adopt`)."""

    def __init__(self, x_m: tuple[float, float], y_m: tuple[float, float], cell_m: float,
                 mechanics: SheetMechanics) -> None:
        self.x_m, self.y_m, self.mechanics = tuple(x_m), tuple(y_m), mechanics
        self.nx, self.ny = node_counts(x_m, y_m, cell_m)
        self.dx = (x_m[1] - x_m[0]) / (self.nx - 1)
        self.dy = (y_m[1] - y_m[0]) / (self.ny - 1)
        self.nodes = np.zeros((self.nx * self.ny, NODE_COLUMNS))
        self.totals = np.zeros(2)  # work dissipated sliding over the floor so far (J), last pass's largest move (m)
        k1, k2 = mechanics.spring_n_m
        own_n = mechanics.areal_density_kg_m2 * G_M_S2 * self.dx * self.dy  # a node's own weight
        self.geometry = sheet_geometry(x_m[0], y_m[0], self.dx, self.dy, self.nx, self.ny, k1, k2,
                                       mechanics.floor_friction, own_n, mechanics.stick_m)

    def adopt(self, nodes: np.ndarray, totals: np.ndarray) -> None:
        """Keep the state in ``nodes`` and ``totals`` from now on (views into a ground's
        packed arrays; the present state is copied there)."""
        nodes[:], totals[:] = self.nodes, self.totals
        self.nodes, self.totals = nodes, totals

    @property
    def u_m(self) -> np.ndarray:
        """Each node's displacement from where the sheet was laid (n, 2), m (a view)."""
        return self.nodes[:, SHEET_UX:SHEET_UY + 1]

    @property
    def anchor_m(self) -> np.ndarray:
        """Where each node's floor contact sticks (n, 2), m (a view)."""
        return self.nodes[:, SHEET_AX:SHEET_AY + 1]

    @property
    def load_n(self) -> np.ndarray:
        """The feet's normal load on each node this step (n,), N (a view)."""
        return self.nodes[:, SHEET_LOAD]

    @property
    def force_n(self) -> np.ndarray:
        """The feet's shear force on each node this step (n, 2), N (a view)."""
        return self.nodes[:, SHEET_FX:SHEET_FY + 1]

    @property
    def work_j(self) -> float:
        """Work dissipated sliding the sheet over its floor so far, J."""
        return float(self.totals[SHEET_WORK])

    @property
    def moved_m(self) -> float:
        """The largest node move of the last pass, m (0: at rest)."""
        return float(self.totals[SHEET_MOVED])

    def reset(self) -> None:
        """Back where it was laid, at rest."""
        self.nodes[:] = 0.0
        self.totals[:] = 0.0

    def relax(self, window: np.ndarray | None = None, backward: bool = False) -> None:
        """One Gauss-Seidel pass under the present loads (``sim.terrain.kernels.sweep_sheet``);
        the whole sheet by default."""
        whole = np.array([0, self.nx - 1, 0, self.ny - 1])
        self.nodes[:, SHEET_SX:SHEET_SY + 1] = self.u_m
        sweep_sheet(self.nodes, self.geometry, self.totals, whole if window is None else window, backward)

    def field_m(self) -> np.ndarray:
        """The displacement field (ny, nx, 2), m (a copy)."""
        return self.u_m.reshape(self.ny, self.nx, 2).copy()

    def largest_m(self) -> float:
        """The largest node displacement now, m."""
        return float(np.sqrt((self.u_m ** 2).sum(axis=1).max()))

    def displacement_at(self, x: float, y: float) -> np.ndarray:
        """Displacement (2,) of the node nearest to (x, y), m."""
        return self.u_m[sheet_node(self.geometry, x, y)].copy()
