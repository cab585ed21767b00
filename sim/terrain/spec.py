"""Typed, seeded specifications of terrains: what a terrain type is made of and shaped like.

A :class:`TerrainSpec` holds *ranges* (every one with its unit); :meth:`TerrainSpec.draw`
turns them into concrete values with a passed ``np.random.Generator``. Rigid surfaces
(PVC, wood, walls) are MuJoCo contacts: friction, ``solref`` = (time constant s, damping
ratio) / ``solimp`` = (dmin, dmax, width m). Soft layers (turf, fabric, their covers) are
deformable ground (``sim.terrain.ground``): a :class:`SoilSpec` per material, over a
rigid surface whose friction is that of the layer's underside on it.

The built-in types are in ``sim.terrain.catalogue``, their materials at the end of this
module; sources and reasoning for every value in ``sim/terrain/README.md``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Range:
    """A closed interval [low, high], drawn uniformly."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not self.low <= self.high:
            raise ValueError(f"range low {self.low} > high {self.high}")

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high)) if self.high > self.low else float(self.low)

    def scaled(self, factor: float) -> Range:
        return Range(self.low * factor, self.high * factor)

    def toward(self, other: Range, weight: float) -> Range:
        """``weight`` of the way from ``other`` to this range (1: this range itself)."""
        return Range(weight * self.low + (1.0 - weight) * other.low, weight * self.high + (1.0 - weight) * other.high)


@dataclass(frozen=True)
class Contact:
    """A surface's contact: sliding friction and MuJoCo softness."""

    friction: Range
    timeconst_s: Range = Range(0.01, 0.01)  # solref[0]: rigid (MuJoCo default 0.02; >= 2 timesteps)
    dampratio: float = 1.0  # solref[1]
    dmin: float = 0.9  # solimp[0]
    dmax: float = 0.95  # solimp[1]
    width_m: float = 0.001  # solimp[2]: penetration over which impedance goes dmin -> dmax

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        return {
            "friction": self.friction.draw(rng),
            "solref": [self.timeconst_s.draw(rng), self.dampratio],
            "solimp": [self.dmin, self.dmax, self.width_m, 0.5, 2.0],
        }


@dataclass(frozen=True)
class SoilSpec:
    """A soft material's soil parameters (see ``sim.terrain.ground.Soil`` for the model)."""

    bekker_kphi: Range  # N/m^(n+2) (Pa/m for n = 1)
    bekker_n: float
    elastic_k_pa_m: float
    damping_pa_s_m: float
    cohesion_pa: float
    friction_deg: Range
    janosi_m: float
    bekker_kc: float = 0.0  # N/m^(n+1)

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        return {"bekker_kphi": self.bekker_kphi.draw(rng), "bekker_kc": self.bekker_kc, "bekker_n": self.bekker_n,
                "elastic_k_pa_m": self.elastic_k_pa_m, "damping_pa_s_m": self.damping_pa_s_m,
                "cohesion_pa": self.cohesion_pa, "friction_deg": self.friction_deg.draw(rng),
                "janosi_m": self.janosi_m}


@dataclass(frozen=True)
class SheetSpec:
    """A loose sheet's in-plane mechanics (``sim.terrain.sheet``); its friction on the
    floor is the layer's underside friction."""

    membrane_n_m: Range  # in-plane stiffness E t, N/m
    areal_density_kg_m2: float
    stick_m: float  # regularised stick range of the floor friction, m

    def draw(self, rng: np.random.Generator) -> dict[str, float]:
        return {"membrane_n_m": self.membrane_n_m.draw(rng), "areal_density_kg_m2": self.areal_density_kg_m2,
                "stick_m": self.stick_m}


@dataclass(frozen=True)
class Look:
    """Appearance: base colour (linear RGB 0-1), procedural texture, opacity."""

    rgb: tuple[float, float, float]
    texture: str  # "pvc", "turf", "fabric", "wood"
    alpha: float = 1.0


@dataclass(frozen=True)
class Layer:
    """A continuous layer lying on the floor (turf carpet, fabric)."""

    thickness_m: float
    soil: SoilSpec
    underside: Contact  # the layer's underside on the floor: friction once it is compressed
    look: Look
    fold_count_per_m2: Range = Range(0.0, 0.0)  # random folds (fabric)
    fold_height_m: Range = Range(0.0, 0.0)  # fold ridge height above the layer
    fold_length_m: Range = Range(0.2, 0.6)
    sheet: SheetSpec | None = None  # a loose sheet (fabric; see SoilGrid's sheet_m); None: it fills down to the floor


@dataclass(frozen=True)
class Blocks:
    """Wooden blocks on a square grid; heights combine a smooth field (plateaus) with a
    per-block jitter that is strong only in 'rugged' areas."""

    pitch_m: float = 0.115  # block size + gap
    gap_m: float = 0.015
    base_height_m: Range = Range(0.025, 0.04)  # mean block height of the patch
    plateau_amplitude_m: Range = Range(0.008, 0.015)  # smooth height variation (std)
    rugged_amplitude_m: Range = Range(0.012, 0.02)  # per-block jitter in rugged areas
    rugged_fraction: Range = Range(0.3, 0.6)  # share of the patch that is rugged
    height_limits_m: tuple[float, float] = (0.01, 0.07)
    top_slope_deg: Range = Range(0.0, 12.0)
    contact: Contact = Contact(friction=Range(0.5, 0.6))  # rubber on varnished wood
    look: Look = Look((0.70, 0.52, 0.32), "wood")


@dataclass(frozen=True)
class Cover:
    """A cover over blocks, resting on the highest block top at each block corner: a stiff
    carpet (turf) carries the gaps and steps it spans, a loose sheet (fabric) hangs over
    them and gives way until it lies on the blocks."""

    thickness_m: float
    soil: SoilSpec
    underside: Contact  # the cover's underside on the blocks: friction once it is compressed
    look: Look
    sheet: SheetSpec | None = None  # a loose sheet (see SoilGrid's sheet_m); None: it carries what it spans


@dataclass(frozen=True)
class TerrainSpec:
    name: str
    floor: Contact = Contact(friction=Range(0.75, 0.85))  # rubber on PVC
    floor_look: Look = Look((0.80, 0.78, 0.74), "pvc")
    layer: Layer | None = None
    blocks: Blocks | None = None
    cover: Cover | None = None

    def draw(self, rng: np.random.Generator) -> dict[str, Any]:
        """Concrete values of every range, as a JSON-serialisable dict (goes to metadata)."""
        out: dict[str, Any] = {"name": self.name, "floor": self.floor.draw(rng)}
        if self.layer is not None:
            lay = self.layer
            out["layer"] = {
                "thickness_m": lay.thickness_m,
                "soil": lay.soil.draw(rng),
                "underside": lay.underside.draw(rng),
                "fold_count_per_m2": lay.fold_count_per_m2.draw(rng),
                "fold_height_m": [lay.fold_height_m.low, lay.fold_height_m.high],
                "fold_length_m": [lay.fold_length_m.low, lay.fold_length_m.high],
                "loose": lay.sheet is not None,
            }
            if lay.sheet is not None:
                out["layer"]["sheet"] = lay.sheet.draw(rng)
        if self.blocks is not None:
            b = self.blocks
            contact = b.contact if self.cover is None else self.cover.underside
            out["blocks"] = {
                "pitch_m": b.pitch_m,
                "gap_m": b.gap_m,
                "base_height_m": b.base_height_m.draw(rng),
                "plateau_amplitude_m": b.plateau_amplitude_m.draw(rng),
                "rugged_amplitude_m": b.rugged_amplitude_m.draw(rng),
                "rugged_fraction": b.rugged_fraction.draw(rng),
                "height_limits_m": list(b.height_limits_m),
                "top_slope_deg": [b.top_slope_deg.low, b.top_slope_deg.high],
                "contact": contact.draw(rng),
            }
        if self.cover is not None:
            c = self.cover
            out["cover"] = {"thickness_m": c.thickness_m, "soil": c.soil.draw(rng), "loose": c.sheet is not None}
            if c.sheet is not None:
                out["cover"]["sheet"] = c.sheet.draw(rng)
        return out

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def at_difficulty(self, difficulty: float) -> TerrainSpec:
        """This terrain scaled to ``difficulty`` in [0, 1] (1: as specified). Geometry: the
        blocks' height variation (plateaus, rugged jitter) and top slopes, the fabric's
        folds, scale with it (0: every block at the patch's base height, level tops; no
        folds). Soft layers: their thickness scales with it (a thinner layer bottoms out
        sooner) and their underside friction moves from the bare surface's beneath (PVC,
        wood) at 0 to the layer's own at 1. The materials themselves stay."""
        if not 0.0 <= difficulty <= 1.0:
            raise ValueError(f"difficulty must be in [0, 1], got {difficulty}")
        d = float(difficulty)
        layer, blocks, cover = self.layer, self.blocks, self.cover
        if blocks is not None:
            blocks = replace(blocks, plateau_amplitude_m=blocks.plateau_amplitude_m.scaled(d),
                             rugged_amplitude_m=blocks.rugged_amplitude_m.scaled(d),
                             top_slope_deg=blocks.top_slope_deg.scaled(d))
        if layer is not None:
            layer = replace(layer, thickness_m=layer.thickness_m * d,
                            underside=_toward(layer.underside, self.floor, d),
                            fold_count_per_m2=layer.fold_count_per_m2.scaled(d),
                            fold_height_m=layer.fold_height_m.scaled(d))
        if cover is not None:
            cover = replace(cover, thickness_m=cover.thickness_m * d,
                            underside=_toward(cover.underside, self.blocks.contact, d))
        return replace(self, layer=layer, blocks=blocks, cover=cover)


def _toward(contact: Contact, bare: Contact, weight: float) -> Contact:
    return replace(contact, friction=contact.friction.toward(bare.friction, weight))


# The materials of the built-in terrains (``sim.terrain.catalogue``). Sources and reasoning
# for every value: sim/terrain/README.md ("Deformable ground").
TURF = SoilSpec(bekker_kphi=Range(3.5e7, 4.5e7), bekker_n=1.0, elastic_k_pa_m=5.0e7, damping_pa_s_m=2.0e4,
                cohesion_pa=1.0e3, friction_deg=Range(40.0, 44.0), janosi_m=0.006)
# The fabric's friction angle and Janosi modulus are calibrated to the thesis' terrain ordering (cotbench
# calibrate, docs/results/thesis-ground.toml: 12.02 deg and 3.24 mm, rounded; sim/terrain/README.md).
FABRIC = SoilSpec(bekker_kphi=Range(3.5e6, 4.5e6), bekker_n=1.0, elastic_k_pa_m=1.0e7, damping_pa_s_m=2.0e4,
                  cohesion_pa=0.0, friction_deg=Range(10.6, 13.4), janosi_m=0.0032)
FABRIC_SHEET = SheetSpec(membrane_n_m=Range(800.0, 2500.0), areal_density_kg_m2=0.1, stick_m=5e-4)
TURF_ON_PVC = Contact(friction=Range(0.6, 0.7))  # latex turf backing on PVC
FABRIC_ON_PVC = Contact(friction=Range(0.3, 0.4))
FABRIC_ON_WOOD = Contact(friction=Range(0.3, 0.4))
TURF_ON_WOOD = Contact(friction=Range(0.6, 0.7))
TURF_LOOK = Look((0.18, 0.45, 0.12), "turf")
FABRIC_LOOK = Look((0.05, 0.05, 0.06), "fabric", alpha=0.85)
TURF_LAYER_M, TURF_COVER_M = 0.008, 0.008  # grass's layer, grass_rough's cover
FABRIC_LAYER_M, FABRIC_COVER_M = 0.005, 0.006  # black's layer, black_rough's cover
FABRIC_FOLDS_PER_M2, FABRIC_FOLD_HEIGHT_M = Range(3.0, 6.0), Range(0.008, 0.02)  # black's folds
