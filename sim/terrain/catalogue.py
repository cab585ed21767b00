"""The terrain catalogue: every terrain type as one object, and plug-in terrains.

A terrain is named by a *reference*: a built-in's name (``black``), an import path
``package.module:attr`` of a :class:`TerrainType`, or the name of an entry point of the
group ``cotbench.terrains``. Every list of terrains (the label ids, the track's order,
the figures' colours, what a recipe, a course, a walk or an environment accepts) is
derived from here. A label id is stored with its type, never a list position: a new
type changes no existing dataset's labels.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

from sim.imports import ImportFailure, import_attr, load_entry_point
from sim.terrain.materials import BUILT_IN, Materials
from sim.terrain.spec import (FABRIC, FABRIC_COVER_M, FABRIC_FOLD_HEIGHT_M, FABRIC_FOLDS_PER_M2, FABRIC_LAYER_M,
                              FABRIC_LOOK, FABRIC_ON_PVC, FABRIC_ON_WOOD, FABRIC_SHEET, TURF, TURF_COVER_M,
                              TURF_LAYER_M, TURF_LOOK, TURF_ON_PVC, TURF_ON_WOOD, Blocks, Cover, Layer, TerrainSpec)

TERRAIN_GROUP = "cotbench.terrains"
PLUGIN_LABELS = range(64, 255)  # a plug-in terrain's label ids: 0-63 are the built-ins', 255 no terrain
_NAME = re.compile(r"^[a-z][a-z0-9_]*$")  # a name goes into episode names and file names
_COLOUR = re.compile(r"^#[0-9a-fA-F]{6}$")


@dataclass(frozen=True)
class TerrainType:
    """One terrain type.

    Parameters
    ----------
    name : its name in episode names, label maps and tables (lower case, digits, ``_``).
    label : its id in label maps (0-63 the built-ins', 64-254 a plug-in's).
    spec : what it is made of and shaped like (``spec.name`` is ``name``).
    description : one line.
    colour : its colour in figures, ``#rrggbb``.
    track : its place on the thesis track (built-ins); other types follow in the order named.
    """

    name: str
    label: int
    spec: TerrainSpec
    description: str
    colour: str = "#ffffff"
    track: int | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(f"terrain name {self.name!r}: expected lower-case letters, digits and '_'")
        if self.spec.name != self.name:
            raise ValueError(f"terrain {self.name!r}: its spec is named {self.spec.name!r}")
        if isinstance(self.label, bool) or not isinstance(self.label, int) or not 0 <= self.label < PLUGIN_LABELS.stop:
            raise ValueError(f"terrain {self.name!r}: label {self.label!r}; expected an integer in 0-254")
        if not _COLOUR.match(self.colour):
            raise ValueError(f"terrain {self.name!r}: colour {self.colour!r}; expected #rrggbb")


BUILTIN: tuple[TerrainType, ...] = (
    TerrainType("flat", 0, TerrainSpec("flat"), "PVC floor: rigid, rubber-on-PVC friction", "#d9d4c7", track=0),
    TerrainType("grass", 1, TerrainSpec("grass", layer=Layer(TURF_LAYER_M, TURF, TURF_ON_PVC, TURF_LOOK)),
                "turf carpet on the floor: a firm deformable layer of high shear strength, shear-compliant blades",
                "#8fc97a", track=1),
    TerrainType("black", 2, TerrainSpec("black", layer=Layer(FABRIC_LAYER_M, FABRIC, FABRIC_ON_PVC, FABRIC_LOOK,
                                                             fold_count_per_m2=FABRIC_FOLDS_PER_M2,
                                                             fold_height_m=FABRIC_FOLD_HEIGHT_M, sheet=FABRIC_SHEET)),
                "soft fabric on the floor: a thin layer of low shear strength in random folds of a loose sheet "
                "that slides and stretches over the floor", "#555555", track=2),
    TerrainType("blocks", 3, TerrainSpec("blocks", blocks=Blocks()),
                "10 x 10 cm wooden blocks of random heights and top slopes, plateaus and rugged areas",
                "#d8a46a", track=3),
    TerrainType("grass_rough", 4, TerrainSpec("grass_rough", blocks=Blocks(),
                                              cover=Cover(TURF_COVER_M, TURF, TURF_ON_WOOD, TURF_LOOK)),
                "blocks under turf resting on the highest block at each corner: it bridges the gaps and steps",
                "#4f9a3a", track=4),
    TerrainType("black_rough", 5, TerrainSpec("black_rough", blocks=Blocks(),
                                              cover=Cover(FABRIC_COVER_M, FABRIC, FABRIC_ON_WOOD, FABRIC_LOOK,
                                                          sheet=FABRIC_SHEET)),
                "blocks under a loose fabric sheet: it hides the gaps and steps but hangs over them, gives way "
                "until the feet reach the blocks and slides over the wood", "#222222", track=5),
)
_BY_NAME = {t.name: t for t in BUILTIN}
TERRAIN_TYPES: tuple[str, ...] = tuple(t.name for t in sorted(BUILTIN, key=lambda t: t.track))  # the thesis track
EXPECTED = (f"one of {', '.join(TERRAIN_TYPES)}, an import path package.module:attr of a TerrainType, or an "
            f"entry point of the group {TERRAIN_GROUP}")


def terrain_type(ref: str) -> TerrainType:
    """The terrain type ``ref`` names (a built-in's name, an import path or an entry point);
    a ``ValueError`` of one line where it names none, or a plug-in that would take a
    built-in's name or label."""
    if not isinstance(ref, str):  # a recipe's list or table, say: no key to look up
        raise ValueError(f"unknown terrain {ref!r}; expected {EXPECTED}")
    return _BY_NAME[ref] if ref in _BY_NAME else _plugin(ref)


@cache
def _plugin(ref: str) -> TerrainType:
    """A plug-in terrain, resolved once per process."""
    try:
        found = import_attr(ref) if ":" in ref else load_entry_point(TERRAIN_GROUP, ref)
    except ImportFailure as exc:
        raise ValueError(f"terrain {exc}") from None
    if found is None:
        raise ValueError(f"unknown terrain {ref!r}; expected {EXPECTED}")
    if not isinstance(found, TerrainType):
        raise ValueError(f"terrain {ref!r}: expected a sim.terrain.TerrainType, got {type(found).__name__}")
    if found.name in _BY_NAME:
        raise ValueError(f"terrain {ref!r}: its name {found.name!r} is a built-in terrain's")
    if found.label not in PLUGIN_LABELS:
        raise ValueError(f"terrain {ref!r}: label {found.label}; a plug-in terrain's is in "
                         f"{PLUGIN_LABELS.start}-{PLUGIN_LABELS.stop - 1} (below are the built-ins')")
    return found


def is_builtin(ref: str) -> bool:
    return ref in _BY_NAME


def spec_for(ref: str, difficulty: float = 1.0, materials: Materials = BUILT_IN) -> TerrainSpec:
    """The spec of terrain ``ref`` made of ``materials`` (``sim.terrain.materials``) at
    ``difficulty`` (:meth:`TerrainSpec.at_difficulty`)."""
    spec = materials.apply(terrain_type(ref).spec)
    return spec if difficulty == 1.0 else spec.at_difficulty(difficulty)
